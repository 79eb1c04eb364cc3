//! The glTF export of spec §12 on the project's own data: the default figure (assets/), and
//! small figures written here (quads with texture coordinates, two ROOTs). Each is checked by
//! the Khronos glTF Validator (0 errors, 0 warnings) and played back by our own reader
//! (`gltf_check`) against the program's linear blend skinning; the file's layout, numbering,
//! skin and animation are checked against the scene they came from; bad targets fail with one
//! line and leave nothing behind.

mod common;
mod gltf_check;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::TempDir;
use gltf_check::{
    assert_valid, difference_from_linear_skinning, difference_with_the_files_weights, export,
    export_with, play, read_back, PROGRAM,
};
use personviewer::app::scene::{load_scene, Reporter, Scene};
use personviewer::error::Error;
use personviewer::export::gltf::{build_gltf, write_gltf};
use personviewer::figure::variants::{TextStyle, Variant};
use personviewer::model::motion::NodeKind;

const FIGURE_MESH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.obj");
const FIGURE_MOTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.bvh");

fn load(mesh: &Path, motion: &Path) -> Scene {
    load_scene(mesh, motion, &Reporter { quiet: true }).expect("the figure loads and rigs")
}

fn figure() -> Scene {
    load(Path::new(FIGURE_MESH), Path::new(FIGURE_MOTION))
}

/// Validates and plays both forms of the export of `mesh` + `motion` (`more`: further
/// arguments, `--influences N`); returns the largest difference from linear skinning with the
/// full W over every frame (fraction of the height).
fn check_both_forms(mesh: &Path, motion: &Path, dir: &Path, more: &[&str]) -> f64 {
    let scene = load(mesh, motion);
    let frames: Vec<usize> = (0..scene.bvh.frame_count).collect();
    let mut worst: f64 = 0.0;
    for name in ["export.glb", "export.gltf"] {
        let file = dir.join(name);
        export_with(mesh, motion, &file, more);
        assert_valid(&file);
        let played = play(&read_back(&file));
        let own = difference_with_the_files_weights(&scene, &played, &frames);
        assert!(
            own <= 1e-5,
            "{name}: the file should play as linear skinning with its own weights to f32 \
             rounding (1e-5 of the height), got {own:.3e}"
        );
        let full = difference_from_linear_skinning(&scene, &played, &frames);
        println!("{name} {more:?}: over all frames {full:.3e} of the height from the full W, {own:.3e} from its own weights");
        worst = worst.max(full);
    }
    worst
}

#[test]
fn default_figure_glb_and_gltf_are_valid_and_4_joints_stay_within_3e_3_of_the_full_weights() {
    let dir = TempDir::new("gltf-figure");
    let worst = check_both_forms(
        Path::new(FIGURE_MESH),
        Path::new(FIGURE_MOTION),
        &dir.0,
        &[],
    );
    assert!(
        worst <= 3e-3,
        "§12: the default figure's glTF (4 joints a vertex) should match linear skinning with \
         the full weights within 3e-3 of the height at every frame, got {worst:.3e}"
    );
}

#[test]
fn with_influences_8_both_forms_are_valid_hold_two_sets_and_stay_closer() {
    let dir = TempDir::new("gltf-figure-8");
    let (mesh, motion) = (Path::new(FIGURE_MESH), Path::new(FIGURE_MOTION));
    let worst = check_both_forms(mesh, motion, &dir.0, &["--influences", "8"]);
    let four = load(mesh, motion)
        .reduce_influences(4)
        .difference
        .of_height();
    assert!(
        worst <= four,
        "8 joints a vertex ({worst:.3e} of the height) should be no further from the full \
         weights than 4 ({four:.3e})"
    );
    let read = read_back(&dir.0.join("export.glb"));
    let primitive = read.primitive();
    for semantic in [gltf::Semantic::Joints(1), gltf::Semantic::Weights(1)] {
        assert!(
            primitive.get(&semantic).is_some(),
            "§12: --influences 8 writes a second set ({semantic:?})"
        );
    }
}

/// three.js (GLTFLoader, which reads JOINTS_0/WEIGHTS_0 only) plays the default export of
/// `mesh` + `motion` as the program does with `--influences 4` (within 1e-4 of the height at
/// every frame) and within 3e-3 of the full weights.
fn check_three_js(mesh: &Path, motion: &Path, dir: &Path) {
    let file = dir.join("three.glb");
    export(mesh, motion, &file);
    let mut scene = load(mesh, motion);
    let (same, full) = gltf_check::three_js_against_the_program(&mut scene, &file, dir);
    assert!(
        same <= 1e-4,
        "§12: three.js should play {} as --pose-out --influences 4 within 1e-4 of the height, \
         got {same:.3e}",
        mesh.display()
    );
    assert!(
        full <= 3e-3,
        "§12: three.js should play {} within 3e-3 of the height of the full weights, got \
         {full:.3e}",
        mesh.display()
    );
}

#[test]
fn three_js_plays_the_default_figure_as_the_program_with_4_joints_and_near_the_full_weights() {
    let dir = TempDir::new("gltf-three-figure");
    check_three_js(Path::new(FIGURE_MESH), Path::new(FIGURE_MOTION), &dir.0);
}

#[test]
fn three_js_plays_a_variant_with_a_blind_piece_a_vertex_on_a_bone_quads_and_uvs_alike() {
    let dir = TempDir::new("gltf-three-variant");
    let variant = Variant {
        blind_piece: true,
        vertex_on_bone: true,
        polygons: true,
        texcoords: true,
        groups: false,
    };
    let (mesh, motion) = common::write_figure(&dir.0, "variant", variant, TextStyle::default());
    check_three_js(&mesh, &motion, &dir.0);
}

/// The `v` lines of an OBJ file, in order.
fn obj_positions(path: &Path) -> Vec<glam::DVec3> {
    let text = std::fs::read_to_string(path).expect("read the posed OBJ");
    text.lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|rest| {
            let xyz: Vec<f64> = rest
                .split_whitespace()
                .map(|x| x.parse().expect("a number"))
                .collect();
            glam::DVec3::new(xyz[0], xyz[1], xyz[2])
        })
        .collect()
}

/// `--pose-out --frame k --skin linear --influences N` writes what the file exported with
/// `--influences N` plays at key k (read back by our own glTF reader), for N = 4 and 8.
#[test]
fn pose_out_with_influences_n_is_what_the_export_with_n_plays() {
    let dir = TempDir::new("gltf-pose-influences");
    let scene = figure();
    let height = common::figure_height(&scene.mesh.positions);
    let frame = 300;
    for n in ["4", "8"] {
        let file = dir.0.join(format!("n{n}.glb"));
        export_with(
            Path::new(FIGURE_MESH),
            Path::new(FIGURE_MOTION),
            &file,
            &["--influences", n],
        );
        let played = play(&read_back(&file));
        let theirs = played.skin_at(played.times[frame]);
        let pose = dir.0.join(format!("pose{n}.obj"));
        let frame_text = frame.to_string();
        let out = run(
            &[
                "--pose-out",
                pose.to_str().expect("UTF-8"),
                "--frame",
                &frame_text,
                "--skin",
                "linear",
                "--influences",
                n,
            ],
            &dir.0,
        );
        assert!(
            out.status.success(),
            "--pose-out --influences {n}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let ours = obj_positions(&pose);
        assert_eq!(ours.len(), theirs.len(), "one pose vertex per glTF vertex");
        let worst = ours
            .iter()
            .zip(&theirs)
            .map(|(a, b)| a.distance(*b) / height)
            .fold(0.0, f64::max);
        println!("--influences {n}, frame {frame}: --pose-out against the file {worst:.3e} of the height");
        assert!(
            worst <= 1e-4,
            "§12: --pose-out --influences {n} should be what the file plays, within 1e-4 of \
             the height, got {worst:.3e}"
        );
    }
}

/// GLB chunks: (type, contents).
fn glb_chunks(bytes: &[u8]) -> Vec<(u32, &[u8])> {
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
    assert_eq!(word(0), 0x4654_6C67, "GLB magic 'glTF'");
    assert_eq!(word(4), 2, "GLB version 2");
    assert_eq!(
        word(8) as usize,
        bytes.len(),
        "the header's length is the file's"
    );
    let mut chunks = Vec::new();
    let mut at = 12;
    while at < bytes.len() {
        let (length, kind) = (word(at) as usize, word(at + 4));
        assert_eq!(length % 4, 0, "chunk {} is padded to 4 bytes", chunks.len());
        chunks.push((kind, &bytes[at + 8..at + 8 + length]));
        at += 8 + length;
    }
    chunks
}

fn component_size(component_type: u64) -> u64 {
    match component_type {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        _ => 4,
    }
}

#[test]
fn glb_is_one_json_and_one_bin_chunk_aligned_and_the_gltf_holds_the_same() {
    let dir = TempDir::new("gltf-layout");
    let (glb, gltf) = (dir.0.join("f.glb"), dir.0.join("f.gltf"));
    export(Path::new(FIGURE_MESH), Path::new(FIGURE_MOTION), &glb);
    export(Path::new(FIGURE_MESH), Path::new(FIGURE_MOTION), &gltf);
    let bytes = std::fs::read(&glb).expect("read the GLB");
    let chunks = glb_chunks(&bytes);
    assert_eq!(chunks.len(), 2, "a JSON chunk and one BIN chunk");
    let ((json_type, json), (bin_type, bin)) = (chunks[0], chunks[1]);
    assert_eq!(json_type, 0x4E4F_534A, "the first chunk is JSON");
    assert_eq!(bin_type, 0x004E_4942, "the second chunk is BIN");
    let text = std::str::from_utf8(json).expect("the JSON chunk is UTF-8");
    assert!(
        text.trim_end_matches(' ').ends_with('}') && text.len() - text.trim_end().len() < 4,
        "the JSON chunk is the document padded with fewer than 4 spaces"
    );
    let document: serde_json::Value = serde_json::from_str(text).expect("JSON");
    let byte_length = document["buffers"][0]["byteLength"]
        .as_u64()
        .expect("byteLength") as usize;
    assert!(
        byte_length <= bin.len() && bin.len() - byte_length < 4,
        "the buffer's byteLength {byte_length} fills the BIN chunk ({} bytes) but its padding",
        bin.len()
    );
    assert!(
        document["buffers"][0].get("uri").is_none(),
        "the GLB buffer has no uri"
    );
    let views = document["bufferViews"].as_array().expect("bufferViews");
    for (k, accessor) in document["accessors"]
        .as_array()
        .expect("accessors")
        .iter()
        .enumerate()
    {
        let view = &views[accessor["bufferView"].as_u64().expect("bufferView") as usize];
        let offset =
            view["byteOffset"].as_u64().unwrap_or(0) + accessor["byteOffset"].as_u64().unwrap_or(0);
        let size = component_size(accessor["componentType"].as_u64().expect("componentType"));
        assert_eq!(
            offset % size.max(4),
            0,
            "accessor {k} starts at byte {offset}, which should be a multiple of 4 (vertex \
             attributes and matrices) and of its component size {size}"
        );
    }
    // The .gltf: the same document with the buffer at uri f.bin, and f.bin the BIN chunk.
    let mut from_gltf: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&gltf).expect("read the .gltf")).expect("JSON");
    assert_eq!(
        from_gltf["buffers"][0]["uri"], "f.bin",
        "the .bin by relative uri"
    );
    from_gltf["buffers"][0]
        .as_object_mut()
        .expect("a buffer")
        .remove("uri");
    assert_eq!(from_gltf, document, "the .gltf holds the GLB's document");
    let bin_file = std::fs::read(dir.0.join("f.bin")).expect("read f.bin");
    assert_eq!(
        &bin_file[..],
        &bin[..byte_length],
        "f.bin is the GLB's buffer"
    );
}

#[test]
fn nodes_mesh_skin_and_animation_follow_the_scene() {
    let scene = figure();
    let reduced = scene.reduce_influences(4);
    let asset =
        build_gltf(&scene.figure(&reduced), "figure", "figure").expect("the figure exports");
    let dir = TempDir::new("gltf-structure");
    let file = dir.0.join("figure.glb");
    std::fs::write(&file, asset.to_glb()).expect("write the GLB");
    let read = read_back(&file);
    let played = play(&read);
    let gltf = &read.gltf;
    let bvh = &scene.bvh;
    let nodes: Vec<gltf::Node> = gltf.nodes().collect();

    // Nodes: BVH node n is glTF node n, named as the BVH (End Site NAME_end), OFFSET as
    // translation, the same children; then the mesh node, a root of its own.
    assert_eq!(
        nodes.len(),
        bvh.nodes.len() + 1,
        "one node per BVH node and the mesh's"
    );
    for (n, node) in bvh.nodes.iter().enumerate() {
        let expected = match node.kind {
            NodeKind::EndSite => format!("{}_end", bvh.nodes[node.parent.expect("a parent")].name),
            _ => node.name.clone(),
        };
        assert_eq!(nodes[n].name(), Some(expected.as_str()), "node {n}'s name");
        let (t, r, _) = nodes[n].transform().decomposed();
        assert_eq!(
            glam::Vec3::from(t),
            node.offset.as_vec3(),
            "node {n} ({expected}) has its OFFSET as translation"
        );
        assert_eq!(r, [0.0, 0.0, 0.0, 1.0], "node {n} has no rest rotation");
        assert_eq!(played.parent[n], node.parent, "node {n}'s parent");
    }
    let mesh_node = played.mesh_node;
    assert_eq!(
        mesh_node,
        bvh.nodes.len(),
        "the mesh node follows the skeleton"
    );
    assert_eq!(
        played.parent[mesh_node], None,
        "the skinned mesh node is a root"
    );
    let roots: Vec<usize> = gltf
        .default_scene()
        .expect("a default scene")
        .nodes()
        .map(|n| n.index())
        .collect();
    assert_eq!(
        roots,
        vec![0, mesh_node],
        "the scene holds the skeleton's root and the mesh"
    );

    // Mesh: vertex k = OBJ vertex k + 1, in f32; normals unit; the triangles of §4.
    assert_eq!(played.positions.len(), scene.mesh.vertex_count());
    for (k, (p, q)) in played
        .positions
        .iter()
        .zip(&scene.mesh.positions)
        .enumerate()
    {
        assert_eq!(
            p.as_vec3(),
            q.as_vec3(),
            "vertex {k} is OBJ vertex {}",
            k + 1
        );
    }
    for (k, (n, m)) in played.normals.iter().zip(&scene.rest_normals).enumerate() {
        assert!(
            (n.length() - 1.0).abs() < 1e-6 && n.distance(*m) < 1e-6,
            "normal {k} should be the unit rest normal {m}, is {n}"
        );
    }
    let triangles: Vec<u32> = scene.triangles.iter().flatten().copied().collect();
    assert_eq!(
        played.indices, triangles,
        "the triangles of §4, fan-triangulated"
    );

    // Skin: the joints are the nodes with children; IBM = rest world inverse.
    let with_children: Vec<usize> = (0..bvh.nodes.len())
        .filter(|&n| bvh.nodes.iter().any(|c| c.parent == Some(n)))
        .collect();
    assert_eq!(
        played.joints, with_children,
        "the joints are the parent ends of bones"
    );
    for (j, (&node, ibm)) in played.joints.iter().zip(&played.inverse_bind).enumerate() {
        let expected = scene.skeleton.rest_world_inverse[node];
        assert!(
            ibm.abs_diff_eq(expected, 1e-6),
            "joint {j}'s inverse bind matrix should be the inverse of node {node}'s rest \
             transform {expected}, is {ibm}"
        );
    }
    for (k, row) in played.influences.iter().enumerate() {
        let used: Vec<usize> = row.iter().filter(|x| x.1 > 0.0).map(|x| x.0).collect();
        let sum: f64 = row.iter().map(|x| x.1).sum();
        assert!(
            used.len() <= 8,
            "vertex {k} uses at most 8 joints, uses {}",
            used.len()
        );
        assert!(
            (sum - 1.0).abs() <= 1e-7,
            "vertex {k}'s f32 weights sum to 1, got {sum}"
        );
        let mut distinct = used.clone();
        distinct.sort_unstable();
        distinct.dedup();
        assert_eq!(
            distinct.len(),
            used.len(),
            "vertex {k} names each joint once"
        );
        for &(j, w) in row {
            assert!(w > 0.0 || j == 0, "vertex {k}: an unused slot is joint 0");
        }
    }

    // Animation: named after the motion, a rotation channel per node with rotation channels
    // and a translation channel per node with position channels, keys at k × Frame Time.
    let animation = gltf.animations().next().expect("one animation");
    assert_eq!(
        animation.name(),
        Some("figure"),
        "named after the BVH's stem"
    );
    for (n, node) in bvh.nodes.iter().enumerate() {
        let has = |rotation: bool| {
            played
                .tracks
                .iter()
                .any(|t| t.node == n && t.rotation == rotation)
        };
        assert_eq!(
            has(true),
            node.channels.iter().any(|c| c.is_rotation()),
            "node {n}: rotation channel"
        );
        assert_eq!(
            has(false),
            node.channels.iter().any(|c| !c.is_rotation()),
            "node {n}: translation channel"
        );
    }
    for track in &played.tracks {
        assert_eq!(track.times.len(), bvh.frame_count, "a key per frame");
        for (k, &t) in track.times.iter().enumerate() {
            assert_eq!(
                t,
                f64::from((k as f64 * bvh.frame_time) as f32),
                "key {k} at k × Frame Time"
            );
        }
    }
}

#[test]
fn a_figure_whose_vertices_need_at_most_4_joints_has_one_set() {
    let mut scene = figure();
    let (v, b) = (scene.rig.vertex_count, scene.rig.bone_count);
    for i in 0..v {
        for j in 0..b {
            scene.rig.weights[j * v + i] = if j == i % b { 1.0 } else { 0.0 };
        }
    }
    let reduced = scene.reduce_influences(8);
    let asset = build_gltf(&scene.figure(&reduced), "figure", "figure").expect("exports");
    let gltf = gltf::Gltf::from_slice(&asset.to_glb()).expect("reads back");
    let primitive = gltf
        .meshes()
        .next()
        .expect("mesh")
        .primitives()
        .next()
        .expect("primitive");
    let names: Vec<String> = primitive.attributes().map(|(s, _)| s.to_string()).collect();
    assert!(
        names.contains(&"JOINTS_0".to_string()) && names.contains(&"WEIGHTS_0".to_string()),
        "{names:?}"
    );
    assert!(
        !names.iter().any(|n| n.ends_with("_1")),
        "no JOINTS_1/WEIGHTS_1 when no vertex needs them: {names:?}"
    );
}

/// A box (8 vertices, 6 quads, texture coordinates) around x = cx, from y = −0.5 to 2.5, with
/// vertex numbers from `first`; `vt` gives vertex k its own coordinate (k/16, k/32).
fn box_obj(cx: f64, first: usize, shared_vt_conflict: bool) -> String {
    let mut text = String::new();
    let corners = [
        (-0.5, -0.5, -0.5),
        (0.5, -0.5, -0.5),
        (0.5, 2.5, -0.5),
        (-0.5, 2.5, -0.5),
        (-0.5, -0.5, 0.5),
        (0.5, -0.5, 0.5),
        (0.5, 2.5, 0.5),
        (-0.5, 2.5, 0.5),
    ];
    for (k, (x, y, z)) in corners.iter().enumerate() {
        text.push_str(&format!(
            "v {} {y} {z}\nvt {} {}\n",
            cx + x,
            (first + k) as f64 / 16.0,
            (first + k) as f64 / 32.0
        ));
    }
    let quads = [
        [1, 4, 3, 2],
        [5, 6, 7, 8],
        [1, 2, 6, 5],
        [4, 8, 7, 3],
        [1, 5, 8, 4],
        [2, 3, 7, 6],
    ];
    for (f, quad) in quads.iter().enumerate() {
        text.push('f');
        for (c, &k) in quad.iter().enumerate() {
            let v = first + k;
            // The conflict: the last face uses vertex 2 of the box with another vertex's vt.
            let vt = if shared_vt_conflict && f == 5 && c == 0 {
                v + 1
            } else {
                v
            };
            text.push_str(&format!(" {v}/{vt}"));
        }
        text.push('\n');
    }
    text
}

const TWO_ROOTS: &str = "HIERARCHY
ROOT a
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
\tJOINT a1
\t{
\t\tOFFSET 0 1 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 1 0
\t\t}
\t}
}
ROOT b
{
\tOFFSET 3 0 0
\tCHANNELS 3 Xrotation Yrotation Zrotation
\tJOINT b1
\t{
\t\tOFFSET 0 1 0
\t\tCHANNELS 1 Zrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 1 0
\t\t}
\t}
}
MOTION
Frames: 4
Frame Time: 0.1
0 0 0 0 0 0 0 0 0 0 0 0 0
0.5 0 0 10 20 30 40 -30 20 15 -25 35 60
1 0.2 -0.3 170 -100 60 -80 10 190 200 0 0 -170
-1 0 0.5 -170 100 -60 80 -10 -190 -200 30 0 170
";

fn write_two_box_figure(dir: &Path, conflict: bool) -> (PathBuf, PathBuf) {
    let (mesh, motion) = (dir.join("boxes.obj"), dir.join("two-roots.bvh"));
    let text = box_obj(0.0, 0, false) + &box_obj(3.0, 8, conflict);
    std::fs::write(&mesh, text).expect("write the mesh");
    std::fs::write(&motion, TWO_ROOTS).expect("write the motion");
    (mesh, motion)
}

#[test]
fn two_roots_hang_under_one_common_root_and_quads_with_uvs_keep_their_coordinates() {
    let dir = TempDir::new("gltf-two-roots");
    let (mesh, motion) = write_two_box_figure(&dir.0, false);
    let worst = check_both_forms(&mesh, &motion, &dir.0, &[]);
    assert!(
        worst <= 1e-3,
        "the two-root figure should play like linear skinning, got {worst:.3e}"
    );

    let scene = load(&mesh, &motion);
    let read = read_back(&dir.0.join("export.glb"));
    let skin = read.gltf.skins().next().expect("a skin");
    let root = skin.skeleton().expect("the skin names its common root");
    let children: Vec<usize> = root.children().map(|n| n.index()).collect();
    let roots: Vec<usize> = (0..scene.bvh.nodes.len())
        .filter(|&n| scene.bvh.nodes[n].parent.is_none())
        .collect();
    assert_eq!(children, roots, "the common root holds both ROOTs");
    assert_eq!(
        root.transform().matrix(),
        glam::Mat4::IDENTITY.to_cols_array_2d(),
        "and moves nothing"
    );
    let buffers = |b: gltf::Buffer| Some(&read.buffers[b.index()][..]);
    let primitive = read.primitive();
    let uv: Vec<[f32; 2]> = primitive
        .reader(buffers)
        .read_tex_coords(0)
        .expect("TEXCOORD_0 when every vertex has one vt")
        .into_f32()
        .collect();
    for (k, t) in uv.iter().enumerate() {
        let (u, v) = (k as f64 / 16.0, k as f64 / 32.0);
        assert_eq!(*t, [u as f32, (1.0 - v) as f32], "vertex {k}: (u, 1 − v)");
    }
    let played = play(&read);
    let triangles: Vec<u32> = scene.triangles.iter().flatten().copied().collect();
    assert_eq!(
        played.indices, triangles,
        "quads fanned from their first corner (§4)"
    );
    assert_eq!(played.indices.len(), 12 * 2 * 3, "12 quads, 24 triangles");
}

#[test]
fn a_vertex_with_two_texture_coordinates_means_no_texcoord_0() {
    let dir = TempDir::new("gltf-uv-conflict");
    let (mesh, motion) = write_two_box_figure(&dir.0, true);
    let file = dir.0.join("boxes.glb");
    export(&mesh, &motion, &file);
    assert_valid(&file);
    let read = read_back(&file);
    let primitive = read.primitive();
    assert!(
        primitive.get(&gltf::Semantic::TexCoords(0)).is_none(),
        "a vertex used with two different vt cannot be one glTF vertex: no TEXCOORD_0"
    );
}

fn run(args: &[&str], dir: &Path) -> std::process::Output {
    run_on(FIGURE_MESH, FIGURE_MOTION, args, dir)
}

/// `personviewer MESH MOTION ARGS` in `dir`.
fn run_on(mesh: &str, motion: &str, args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(PROGRAM)
        .args([mesh, motion])
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run personviewer")
}

fn one_error_line(output: &std::process::Output, what: &str, expected: &str) {
    let line = common::one_line_failure(output, what);
    assert!(
        line.contains(expected),
        "{what}: the line should say '{expected}', got: {line}"
    );
}

#[test]
fn written_paths_are_listed_and_quiet_lists_nothing() {
    let dir = TempDir::new("gltf-listing");
    let listed = |args: &[&str]| -> String {
        let out = run(args, &dir.0);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    // §12: after the files, the largest difference from the full weights and its vertex.
    let scene = figure();
    let difference = |n: usize| {
        let d = scene.reduce_influences(n).difference;
        format!(
            "{n} joints a vertex: largest difference from the full weights over the motion \
             {:.2e} of the figure's height (vertex {}, frame {})\n",
            d.of_height(),
            d.vertex + 1,
            d.frame.expect("the motion has frames")
        )
    };
    assert_eq!(
        listed(&["--gltf", "fig.glb"]),
        format!("fig.glb\n{}", difference(4)),
        "the GLB listed, then the difference of the default 4 joints a vertex"
    );
    assert_eq!(
        listed(&["--gltf", "fig.gltf", "--influences", "8"]),
        format!("fig.bin\nfig.gltf\n{}", difference(8)),
        "both files listed, then the difference of 8 joints a vertex"
    );
    assert_eq!(
        listed(&["--gltf", "quiet.glb", "--quiet"]),
        "",
        "--quiet prints nothing"
    );
    assert_eq!(
        dir.entries(),
        ["fig.bin", "fig.glb", "fig.gltf", "quiet.glb"],
        "nothing else left"
    );
}

#[test]
fn bad_targets_fail_with_one_line_and_leave_nothing() {
    let dir = TempDir::new("gltf-bad");
    one_error_line(
        &run(&["--gltf", "missing/x.glb"], &dir.0),
        "a missing folder",
        "missing/x.glb: cannot write",
    );
    one_error_line(
        &run(&["--gltf", "missing/x.gltf"], &dir.0),
        "a missing folder (.gltf)",
        "cannot write",
    );
    one_error_line(
        &run(&["--gltf", "x.obj"], &dir.0),
        "another extension",
        ".glb or .gltf",
    );
    one_error_line(
        &run(&["--gltf", "x"], &dir.0),
        "no extension",
        ".glb or .gltf",
    );
    one_error_line(
        &run(&["--gltf", "x.glb", "--write"], &dir.0),
        "with --write",
        "each run alone",
    );
    one_error_line(
        &run(
            &["--gltf", "x.glb", "--pose-out", "p.obj", "--frame", "1"],
            &dir.0,
        ),
        "with --pose-out",
        "each run alone",
    );
    one_error_line(
        &run(&["--gltf", "x.glb", "--frame", "3"], &dir.0),
        "with --frame",
        "--frame does not apply to --gltf",
    );
    assert_eq!(dir.entries(), Vec::<String>::new(), "nothing written");

    // A .gltf whose name is taken by a folder: the .bin beside it, written first, is put back.
    std::fs::create_dir(dir.0.join("pair.gltf")).expect("a folder in the way");
    std::fs::write(dir.0.join("pair.bin"), b"the old buffer").expect("an old .bin");
    one_error_line(
        &run(&["--gltf", "pair.gltf"], &dir.0),
        "a folder named pair.gltf",
        "pair.gltf: cannot write",
    );
    assert_eq!(
        std::fs::read(dir.0.join("pair.bin")).expect("pair.bin is still there"),
        b"the old buffer",
        "a failed pair leaves the old .bin as it was"
    );
    assert_eq!(
        dir.entries(),
        ["pair.bin", "pair.gltf"],
        "no temporary file left"
    );
}

#[test]
fn key_times_that_f32_cannot_tell_apart_are_an_error_of_the_file_written() {
    let dir = TempDir::new("gltf-frame-time");
    let mut scene = figure();
    scene.bvh.frame_time = 1e-50;
    let frames = scene.bvh.frame_count;
    let expected = format!(
        "a Frame Time of 1e-50 s over {frames} frames gives key times that glTF's f32 cannot tell apart"
    );
    let target = dir.0.join("instant.glb");
    let (mesh, motion) = (Path::new(FIGURE_MESH), Path::new(FIGURE_MOTION));
    let reduced = scene.reduce_influences(4);
    match write_gltf(&target, &scene.figure(&reduced), mesh, motion) {
        Err(Error::Output { file, message }) => {
            assert_eq!(file, target, "the error names the file being written");
            assert_eq!(message, expected, "the error says which limit");
        }
        other => panic!(
            "expected an output error for {}, got {other:?}",
            target.display()
        ),
    }

    // The command line: the same as one line, and nothing written.
    let text = std::fs::read_to_string(FIGURE_MOTION).expect("read the figure's motion");
    let instant: String = text
        .lines()
        .map(|line| {
            if line.starts_with("Frame Time:") {
                "Frame Time: 1e-50\n".to_string()
            } else {
                format!("{line}\n")
            }
        })
        .collect();
    std::fs::write(dir.0.join("instant.bvh"), instant).expect("write the motion");
    let output = Command::new(PROGRAM)
        .args([FIGURE_MESH, "instant.bvh", "--gltf", "instant.gltf"])
        .current_dir(&dir.0)
        .output()
        .expect("run personviewer");
    let line = common::one_line_failure(&output, "a Frame Time of 1e-50 s");
    assert_eq!(line, format!("personviewer: instant.gltf: {expected}"));
    assert_eq!(dir.entries(), ["instant.bvh"], "nothing written");
}

#[test]
fn a_gltf_names_its_bin_by_an_escaped_relative_uri() {
    let dir = TempDir::new("gltf-uri");
    let file = dir.0.join("two words%.gltf");
    export(Path::new(FIGURE_MESH), Path::new(FIGURE_MOTION), &file);
    let document: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&file).expect("read the .gltf")).expect("JSON");
    assert_eq!(
        document["buffers"][0]["uri"], "two%20words%25.bin",
        "the .bin's name percent-encoded (RFC 3986)"
    );
    assert_valid(&file);
    let played = play(&read_back(&file));
    assert_eq!(
        played.positions.len(),
        personviewer::io::obj::read_obj(Path::new(FIGURE_MESH))
            .expect("the figure reads")
            .vertex_count(),
        "the buffer reads back"
    );
}

#[test]
fn a_motion_without_frames_exports_the_rest_pose_and_says_at_rest() {
    let dir = TempDir::new("gltf-still");
    let motion = std::fs::read_to_string(FIGURE_MOTION).expect("read the figure's motion");
    let hierarchy = &motion[..motion.find("MOTION").expect("a MOTION section")];
    std::fs::write(
        dir.0.join("still.bvh"),
        format!("{hierarchy}MOTION\nFrames: 0\nFrame Time: 0.0083333\n"),
    )
    .expect("write still.bvh");
    let output = run_on(FIGURE_MESH, "still.bvh", &["--gltf", "still.glb"], &dir.0);
    assert!(
        output.status.success(),
        "a motion of 0 frames should export: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    // Every joint at rest moves nothing: the reduced weights cannot differ from the full ones,
    // and there is no frame to name.
    assert_eq!(
        String::from_utf8_lossy(&output.stdout),
        "still.glb\n4 joints a vertex: largest difference from the full weights over the motion \
         0.00e0 of the figure's height (vertex 1, at rest)\n",
        "the file, then the difference at rest"
    );
    let file = dir.0.join("still.glb");
    assert_valid(&file);
    let read = read_back(&file);
    assert_eq!(
        read.gltf.animations().count(),
        0,
        "no frame, no animation: the file is the figure in its rest pose"
    );
    assert_eq!(read.gltf.skins().count(), 1, "the skin is still there");
}
