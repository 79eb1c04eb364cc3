//! Characters as people have them (spec §15): glTF files of several primitives, materials and
//! an embedded image, made here (`character_check`), and the default figure exported by the
//! program and read back. Each is read in world space at rest, rigged with its seams joined,
//! posed without a crack, and given back whole by `--gltf` (the Khronos validator, three.js).

mod character_check;
mod common;
mod gltf_check;

use std::path::Path;
use std::process::Command;

use character_check::{bounds, figure_mesh, planar_uv, write_split_figure, Layout, FIGURE_BVH};
use common::{figure_height, TempDir};
use gltf_check::{assert_valid, PROGRAM};
use personviewer::app::scene::{load_scene, Reporter};
use personviewer::io::gltf::read_gltf;
use personviewer::model::character::AlphaMode;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(PROGRAM)
        .args(args)
        .output()
        .expect("the program runs")
}

/// `--gltf out` of the character at `path` played with the figure's motion, which must succeed.
fn export_character(path: &Path, out: &Path) {
    let output = run(&[
        path.to_str().unwrap(),
        FIGURE_BVH,
        "--gltf",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    succeeded(&output, "--gltf of the split figure");
}

fn succeeded(output: &std::process::Output, what: &str) {
    assert!(
        output.status.success(),
        "{what} should succeed, exit {:?}: {}",
        output.status.code(),
        String::from_utf8_lossy(&output.stderr)
    );
}

#[test]
fn a_split_figure_reads_every_primitive_in_world_space_with_uvs_materials_and_its_image() {
    let dir = TempDir::new("characters-read");
    let (path, pieces) = write_split_figure(&dir.0, "split", Layout::default());
    let (mesh, character) = read_gltf(&path).expect("the split figure reads");
    let figure = figure_mesh();
    let height = figure_height(&figure.positions);
    let (min, max) = bounds(&figure.positions);
    assert_eq!(character.primitives.len(), 3, "§15: a primitive a piece");
    assert_eq!(character.mesh_count, 3);
    let expected: usize = pieces.iter().map(|p| p.vertices.len()).sum();
    assert_eq!(
        mesh.vertex_count(),
        expected,
        "§15: nothing merged or split"
    );
    assert!(
        expected > figure.vertex_count(),
        "the cut must split vertices for the test to mean anything"
    );
    // Numbering: the pieces one after another, each in its own accessor order.
    let mut v = 0;
    let mut worst = 0.0f64;
    for (k, piece) in pieces.iter().enumerate() {
        let primitive = &character.primitives[k];
        assert_eq!(
            primitive.vertices,
            v as u32..(v + piece.vertices.len()) as u32
        );
        assert_eq!(primitive.material, Some(k as u32));
        for &f in &piece.vertices {
            let p = figure.positions[f as usize];
            worst = worst.max((mesh.positions[v] - p).length() / height);
            let [u, t] = planar_uv(p, min, max);
            let read = &mesh.texcoords[v];
            assert!(
                (read[0] - f64::from(u)).abs() < 1e-7
                    && (read[1] - (1.0 - f64::from(t))).abs() < 1e-7,
                "vertex {v}: UV (u, 1 − v) = ({u}, {}) expected, read {read:?}",
                1.0 - t
            );
            v += 1;
        }
    }
    assert!(
        worst < 1e-5,
        "§15: positions in world space (the parent's translation applied) within 1e-5 of the \
         height, worst {worst:.2e}"
    );
    // Triangles: each piece's, in order.
    let triangles = mesh.triangles();
    assert_eq!(
        triangles.len(),
        pieces.iter().map(|p| p.triangles.len()).sum::<usize>()
    );
    assert_eq!(character.materials.len(), 3);
    let [skin, cloth, glass] = &character.materials[..] else {
        unreachable!()
    };
    assert_eq!(skin.name, "skin");
    assert_eq!(skin.alpha_mode, AlphaMode::Opaque);
    assert!(skin.base_colour_texture.is_some());
    assert_eq!(skin.roughness, f64::from(0.7f32));
    assert_eq!(cloth.alpha_mode, AlphaMode::Mask(f64::from(0.4f32)));
    assert!(cloth.double_sided);
    assert_eq!(glass.alpha_mode, AlphaMode::Blend);
    assert_eq!(character.images.len(), 1);
    assert_eq!(character.images[0].bytes, character_check::checker_png(4));
    assert_eq!(character.images[0].mime_type, "image/png");
    assert_eq!(character.samplers.len(), 1);
    let s = character.samplers[0];
    assert_eq!(
        (s.mag_filter, s.min_filter, s.wrap_s, s.wrap_t),
        (Some(9728), Some(9986), 33071, 10497)
    );
    assert!(character.skeleton.is_none());
    // Normals: the file's for the first piece, computed for the others.
    assert_eq!(mesh.normals.len(), pieces[0].vertices.len());
}

#[test]
fn the_gltf_form_with_its_bin_beside_reads_as_the_glb() {
    let dir = TempDir::new("characters-gltf");
    let (glb, _) = write_split_figure(&dir.0, "split", Layout::default());
    let layout = Layout {
        separate_bin: true,
        ..Layout::default()
    };
    let (gltf, _) = write_split_figure(&dir.0, "split", layout);
    assert_eq!(gltf.extension().unwrap(), "gltf");
    let (a, ca) = read_gltf(&glb).expect("the GLB reads");
    let (b, cb) = read_gltf(&gltf).expect("the .gltf reads");
    assert_eq!(a, b, "the same mesh from both forms");
    assert_eq!(ca, cb, "the same character from both forms");
}

/// The `v` lines of an OBJ file as written (the text, so "to the bit" is the digits).
fn v_lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .expect("read the OBJ")
        .lines()
        .filter(|l| l.starts_with("v "))
        .map(str::to_string)
        .collect()
}

#[test]
fn a_seam_stays_closed_when_posed_in_every_skinning() {
    let dir = TempDir::new("characters-seam");
    let (path, pieces) = write_split_figure(&dir.0, "split", Layout::default());
    // Which vertices of the file are one figure vertex (one point of the surface).
    let mut copies: std::collections::HashMap<u32, Vec<usize>> = Default::default();
    let mut v = 0;
    for piece in &pieces {
        for &f in &piece.vertices {
            copies.entry(f).or_default().push(v);
            v += 1;
        }
    }
    let seams: Vec<&Vec<usize>> = copies.values().filter(|c| c.len() > 1).collect();
    assert!(seams.len() > 50, "the cuts make a seam of many points");
    for skin in ["linear", "spherical", "dq"] {
        let out = dir.0.join(format!("posed-{skin}.obj"));
        let output = run(&[
            path.to_str().unwrap(),
            FIGURE_BVH,
            "--pose-out",
            out.to_str().unwrap(),
            "--frame",
            "200",
            "--skin",
            skin,
            "--quiet",
        ]);
        succeeded(&output, "--pose-out on the split figure");
        let lines = v_lines(&out);
        assert_eq!(lines.len(), v);
        for copies in &seams {
            for &other in &copies[1..] {
                assert_eq!(
                    lines[copies[0]],
                    lines[other],
                    "§15 ({skin}): vertices {} and {} are one point of the surface and must \
                     stay together to the bit when posed",
                    copies[0] + 1,
                    other + 1
                );
            }
        }
    }
}

#[test]
fn the_rig_joins_a_seam_and_gives_its_vertices_one_row_of_every_matrix() {
    let dir = TempDir::new("characters-rig");
    let (path, pieces) = write_split_figure(&dir.0, "split", Layout::default());
    let scene = load_scene(&path, Path::new(FIGURE_BVH), &Reporter { quiet: true })
        .expect("the split figure rigs");
    let rig = &scene.rig;
    assert_eq!(
        rig.fallback_components, 0,
        "§15: the pieces are counted over the joined surface, so no piece is blind"
    );
    let mut first_copy: std::collections::HashMap<u32, usize> = Default::default();
    let mut v = 0;
    let mut joined = 0;
    for piece in &pieces {
        for &f in &piece.vertices {
            if let Some(&a) = first_copy.get(&f) {
                joined += 1;
                assert_eq!(rig.closest.row(a), rig.closest.row(v), "S");
                assert_eq!(rig.visible.row(a), rig.visible.row(v), "C");
                assert_eq!(rig.heat[a].to_bits(), rig.heat[v].to_bits(), "h");
                assert_eq!(rig.weight_row(a), rig.weight_row(v), "W");
                let neighbours: Vec<u32> = rig.laplacian.row(v).map(|(c, _)| c).collect();
                assert!(
                    neighbours.contains(&(a as u32)),
                    "§15: vertices {} and {} at one point are adjacent in L",
                    a + 1,
                    v + 1
                );
            } else {
                first_copy.insert(f, v);
            }
            v += 1;
        }
    }
    assert!(joined > 50);
    // The joined rig is the figure's own: the same weights as the OBJ's, point for point.
    let obj = load_scene(
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.obj")),
        Path::new(FIGURE_BVH),
        &Reporter { quiet: true },
    )
    .expect("the figure rigs");
    let mut worst = 0.0f64;
    let mut v = 0;
    for piece in &pieces {
        for &f in &piece.vertices {
            for (a, b) in rig.weight_row(v).iter().zip(obj.rig.weight_row(f as usize)) {
                worst = worst.max((a - b).abs());
            }
            v += 1;
        }
    }
    assert!(
        worst < 1e-3,
        "the split figure's joined rig should be the figure's (positions rounded to f32), \
         largest weight difference {worst:.2e}"
    );
}

#[test]
fn the_report_names_meshes_vertices_materials_images_and_the_skeleton() {
    let dir = TempDir::new("characters-report");
    let (path, pieces) = write_split_figure(&dir.0, "split", Layout::default());
    let output = run(&[
        path.to_str().unwrap(),
        FIGURE_BVH,
        "--write",
        "--out-dir",
        dir.0.to_str().unwrap(),
    ]);
    succeeded(&output, "--write on the split figure");
    let stderr = String::from_utf8_lossy(&output.stderr);
    let count: usize = pieces.iter().map(|p| p.vertices.len()).sum();
    let grouped = format!("{} {:03}", count / 1000, count % 1000);
    let expected = format!(
        "personviewer: {}: 3 meshes, {grouped} vertices, 3 materials, 1 image, no skeleton of its own",
        path.display()
    );
    assert!(
        stderr.lines().any(|l| l == expected),
        "§15: the character is reported as\n{expected}\ngot:\n{stderr}"
    );
    // meshout.obj holds what OBJ can: the positions, UVs, and faces of every primitive.
    let meshout = std::fs::read_to_string(dir.0.join("meshout.obj")).expect("meshout.obj");
    assert_eq!(
        meshout.lines().filter(|l| l.starts_with("v ")).count(),
        count
    );
    assert_eq!(
        meshout.lines().filter(|l| l.starts_with("vt ")).count(),
        count
    );
    let w = std::fs::read_to_string(dir.0.join("W.out")).expect("W.out");
    assert_eq!(w.lines().count(), count, "W.out: a row a vertex");
}

#[test]
fn the_character_is_given_back_whole_valid_and_read_back_the_same() {
    let dir = TempDir::new("characters-export");
    let (path, _) = write_split_figure(&dir.0, "split", Layout::default());
    let (mesh, character) = read_gltf(&path).expect("reads");
    for name in ["back.glb", "back.gltf"] {
        let out = dir.0.join(name);
        export_character(&path, &out);
        assert_valid(&out);
        let (back, back_character) = read_gltf(&out).expect("the export reads back");
        assert_eq!(
            back.vertex_count(),
            mesh.vertex_count(),
            "§15: the same vertices"
        );
        assert_eq!(
            back_character.primitives.len(),
            3,
            "§15: a primitive per input primitive"
        );
        assert_eq!(back_character.mesh_count, 1, "§15: one skinned mesh");
        assert_eq!(back_character.materials.len(), character.materials.len());
        assert_eq!(back_character.images.len(), character.images.len());
        assert_eq!(back_character.images[0].bytes, character.images[0].bytes);
        for (a, b) in back_character.materials.iter().zip(&character.materials) {
            assert_eq!(a, b, "§15: each material given back as read");
        }
        assert_eq!(back_character.samplers, character.samplers);
        assert_eq!(back.texcoords, mesh.texcoords, "§15: the UVs given back");
        let height = figure_height(&mesh.positions);
        let worst = back
            .positions
            .iter()
            .zip(&mesh.positions)
            .map(|(a, b)| (*a - *b).length() / height)
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-5,
            "the export skinned at rest stands where the input did, worst {worst:.2e}"
        );
        let skeleton = back_character
            .skeleton
            .expect("§15: the export's skin is read as the character's own skeleton");
        assert_eq!(
            skeleton.joints.len(),
            21,
            "the figure's joints that move a bone"
        );
        assert!(
            skeleton.joints.iter().all(|j| j.weighted),
            "§15: every joint of the export's skin has weight on some vertex (read as weighted)"
        );
    }
}

#[test]
fn three_js_plays_the_character_export_as_the_program() {
    let dir = TempDir::new("characters-three");
    let (path, _) = write_split_figure(&dir.0, "split", Layout::default());
    let out = dir.0.join("three.glb");
    export_character(&path, &out);
    let mut scene = load_scene(&path, Path::new(FIGURE_BVH), &Reporter { quiet: true })
        .expect("the split figure rigs");
    let (same, full) = gltf_check::three_js_against_the_program(&mut scene, &out, &dir.0);
    assert!(
        same <= 1e-4 && full <= 3e-3,
        "§12/§15: three.js should play the character as --influences 4 within 1e-4 of the \
         height (got {same:.3e}) and the full weights within 3e-3 (got {full:.3e})"
    );
}

#[test]
fn the_default_figure_exported_and_read_back_gives_the_same_positions_and_rig() {
    let dir = TempDir::new("characters-roundtrip");
    let figure = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.obj");
    let out = dir.0.join("figure.glb");
    let output = run(&[
        figure,
        FIGURE_BVH,
        "--gltf",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    succeeded(&output, "--gltf of the figure");
    let original = load_scene(
        Path::new(figure),
        Path::new(FIGURE_BVH),
        &Reporter { quiet: true },
    )
    .expect("the figure rigs");
    let back = load_scene(&out, Path::new(FIGURE_BVH), &Reporter { quiet: true })
        .expect("the exported figure reads and rigs");
    assert_eq!(back.mesh.vertex_count(), original.mesh.vertex_count());
    assert_eq!(
        back.triangles, original.triangles,
        "§15: the same triangles in order"
    );
    let height = figure_height(&original.mesh.positions);
    let worst = back
        .mesh
        .positions
        .iter()
        .zip(&original.mesh.positions)
        .map(|(a, b)| (*a - *b).length() / height)
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-5,
        "positions within 1e-5 of the height, worst {worst:.2e}"
    );
    let character = back.character.as_ref().expect("a glTF is a character");
    assert_eq!(
        character.skeleton.as_ref().map(|s| s.joints.len()),
        Some(21)
    );
    // The rig of the read-back figure is the figure's (its positions rounded to f32).
    let mut worst_w = 0.0f64;
    let mut differing_s = 0;
    for v in 0..back.mesh.vertex_count() {
        if back.rig.closest.row(v) != original.rig.closest.row(v) {
            differing_s += 1;
        }
        for (a, b) in back
            .rig
            .weight_row(v)
            .iter()
            .zip(original.rig.weight_row(v))
        {
            worst_w = worst_w.max((a - b).abs());
        }
    }
    assert!(
        worst_w < 1e-3 && differing_s == 0,
        "the read-back figure rigs as the figure: largest weight difference {worst_w:.2e}, \
         {differing_s} vertices with another S"
    );
}

#[test]
fn render_and_influences_work_on_a_character() {
    let dir = TempDir::new("characters-render");
    let (path, _) = write_split_figure(&dir.0, "split", Layout::default());
    let png = dir.0.join("split.png");
    let output = run(&[
        path.to_str().unwrap(),
        FIGURE_BVH,
        "--render",
        png.to_str().unwrap(),
        "--frame",
        "120",
        "--camera",
        "pose",
        "--quiet",
    ]);
    succeeded(&output, "--render of the split figure");
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png).expect("the picture"),
    ));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut pixels = vec![0; reader.output_buffer_size().expect("a size")];
    reader.next_frame(&mut pixels).expect("its pixels");
    let lit = pixels.chunks_exact(3).filter(|p| p[0] > 40).count();
    assert!(
        lit > pixels.len() / 3 / 20,
        "the character is drawn: {lit} lit pixels of {}",
        pixels.len() / 3
    );
    // --influences 2: what is played is what the export with 2 joints writes (§12), and a
    // seam stays closed with the reduced weights too.
    let posed = dir.0.join("posed2.obj");
    let output = run(&[
        path.to_str().unwrap(),
        FIGURE_BVH,
        "--pose-out",
        posed.to_str().unwrap(),
        "--frame",
        "120",
        "--influences",
        "2",
        "--quiet",
    ]);
    succeeded(&output, "--pose-out --influences 2 on the split figure");
    let (mesh, _) = read_gltf(&path).expect("reads");
    let lines = v_lines(&posed);
    let mut first: std::collections::HashMap<[u64; 3], usize> = Default::default();
    for (v, p) in mesh.positions.iter().enumerate() {
        if let Some(&a) = first.get(&p.to_array().map(f64::to_bits)) {
            assert_eq!(
                lines[a], lines[v],
                "a seam with 2 joints a vertex, vertices {a} and {v}"
            );
        } else {
            first.insert(p.to_array().map(f64::to_bits), v);
        }
    }
}

/// A skin joint that no vertex has weight on (an exporter's end marker, as Mixamo's
/// `HeadTop_End`) is read as unweighted, and the fitting's reading of the skeleton makes it
/// its parent's End Site: the export of the figure, with the node of its head's End Site added
/// to the skin; with a mesh node below it, the joint moves that mesh and is weighted.
/// The split figure exported (a GLB's JSON and binary chunk) with one more joint in its skin:
/// the head's End Site node `Head_end` (the index returned), an identity inverse bind matrix
/// and no vertex weighted to it.
fn export_with_end_marker(dir: &Path) -> (serde_json::Value, Vec<u8>, usize) {
    let (path, _) = write_split_figure(dir, "split", Layout::default());
    let export = dir.join("back.glb");
    export_character(&path, &export);
    let (mut json, mut bin) = character_check::glb_parts(&std::fs::read(&export).expect("read"));
    let marker = json["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .position(|n| n["name"] == "Head_end")
        .expect("the export names the head's End Site Head_end");
    // The skin's inverse bind matrices again, one more (identity: no vertex uses it).
    let ibm = json["skins"][0]["inverseBindMatrices"]
        .as_u64()
        .expect("IBMs") as usize;
    let view = json["accessors"][ibm]["bufferView"]
        .as_u64()
        .expect("a view") as usize;
    let start = json["bufferViews"][view]["byteOffset"]
        .as_u64()
        .unwrap_or(0) as usize
        + json["accessors"][ibm]["byteOffset"].as_u64().unwrap_or(0) as usize;
    let count = json["accessors"][ibm]["count"].as_u64().expect("a count") as usize;
    while bin.len() % 16 != 0 {
        bin.push(0);
    }
    let offset = bin.len();
    let old = bin[start..start + 64 * count].to_vec();
    bin.extend_from_slice(&old);
    for k in 0..16 {
        let one: f32 = if k % 5 == 0 { 1.0 } else { 0.0 };
        bin.extend_from_slice(&one.to_le_bytes());
    }
    json["buffers"][0]["byteLength"] = serde_json::json!(bin.len());
    let views = json["bufferViews"].as_array_mut().expect("views");
    views.push(
        serde_json::json!({"buffer": 0, "byteOffset": offset, "byteLength": 64 * (count + 1)}),
    );
    let new_view = views.len() - 1;
    let accessors = json["accessors"].as_array_mut().expect("accessors");
    accessors.push(serde_json::json!({
        "bufferView": new_view, "componentType": 5126, "count": count + 1, "type": "MAT4"
    }));
    json["skins"][0]["inverseBindMatrices"] = serde_json::json!(accessors.len() - 1);
    json["skins"][0]["joints"]
        .as_array_mut()
        .expect("joints")
        .push(serde_json::json!(marker));
    (json, bin, marker)
}

/// The edited GLB written as `name` in `dir` and read back.
fn read_edited(
    dir: &Path,
    name: &str,
    json: &serde_json::Value,
    bin: &[u8],
) -> personviewer::model::character::Character {
    let edited = dir.join(name);
    std::fs::write(
        &edited,
        character_check::glb(&serde_json::to_vec(json).unwrap(), bin),
    )
    .expect("write");
    let (_, character) =
        read_gltf(&edited).unwrap_or_else(|e| panic!("the edited {name} reads: {e}"));
    character
}

#[test]
fn an_unweighted_end_joint_of_a_skin_is_its_parents_end_site_until_a_mesh_node_hangs_from_it() {
    let dir = TempDir::new("characters-end-marker");
    let (mut json, bin, marker) = export_with_end_marker(&dir.0);
    // The edited GLB written as `name` and read back: its own skeleton.
    let skeleton_of = |json: &serde_json::Value, name: &str| {
        read_edited(&dir.0, name, json, &bin)
            .skeleton
            .expect("its skin is its own skeleton")
    };
    let skeleton = skeleton_of(&json, "marker.glb");
    assert_eq!(
        skeleton.joints.len(),
        22,
        "the figure's 21 joints and the marker"
    );
    for joint in &skeleton.joints {
        assert_eq!(
            joint.weighted,
            joint.name != "Head_end",
            "{}: weighted exactly when some vertex has weight on it",
            joint.name
        );
    }
    let own = personviewer::fit::own::own_bvh(&skeleton);
    assert!(
        own.nodes.iter().all(|n| n.name != "Head_end"),
        "the marker is not a joint of the fitting's reading"
    );
    let head = own
        .nodes
        .iter()
        .position(|n| n.name == "Head")
        .expect("the head");
    let end = own
        .nodes
        .iter()
        .find(|n| n.parent == Some(head))
        .expect("the head's End Site");
    let joint_at = |name: &str| {
        skeleton
            .joints
            .iter()
            .find(|j| j.name == name)
            .map(|j| j.position)
            .unwrap_or_else(|| panic!("the skin has a joint {name}"))
    };
    let (at, head_at) = (joint_at("Head_end"), joint_at("Head"));
    assert!(
        (end.offset - (at - head_at)).length() < 1e-9,
        "the head's End Site is where the marker is: {:?} against {:?}",
        end.offset,
        at - head_at
    );
    // A mesh node without a skin below the marker moves with it (glTF: a child node), so the
    // marker carries that mesh: weighted, and a joint of the fitting's reading (a robot's rigid
    // head or shin hangs from its joint so).
    let nodes = json["nodes"].as_array_mut().expect("nodes");
    nodes.push(serde_json::json!({"mesh": 0, "name": "hat"}));
    let hat = nodes.len() - 1;
    nodes[marker]["children"] = serde_json::json!([hat]);
    let skeleton = skeleton_of(&json, "hat.glb");
    for joint in &skeleton.joints {
        assert!(
            joint.weighted,
            "{}: weighted (Head_end moves the hat's mesh)",
            joint.name
        );
    }
    let own = personviewer::fit::own::own_bvh(&skeleton);
    assert!(
        own.nodes.iter().any(|n| n.name == "Head_end"),
        "the joint that moves the hat is a joint of the fitting's reading"
    );
}

#[test]
fn a_joint_whose_position_overflows_leaves_the_skeleton_out_with_a_line() {
    // Eleven nodes of scale 1e30 (each a finite f32) between the head and its End Site joint:
    // the joint's world origin is 1e330, past f64's range, and no vertex depends on it.
    let dir = TempDir::new("characters-joint-overflow");
    let (mut json, bin, marker) = export_with_end_marker(&dir.0);
    let nodes = json["nodes"].as_array_mut().expect("nodes");
    let head = nodes
        .iter()
        .position(|n| {
            n["children"]
                .as_array()
                .is_some_and(|c| c.contains(&serde_json::json!(marker)))
        })
        .expect("the marker's parent");
    let mut below = marker;
    for k in 0..11 {
        nodes.push(
            serde_json::json!({"name": format!("far{k}"), "scale": [1e30, 1e30, 1e30],
            "children": [below]}),
        );
        below = nodes.len() - 1;
    }
    let children = nodes[head]["children"].as_array_mut().expect("children");
    for child in children
        .iter_mut()
        .filter(|c| **c == serde_json::json!(marker))
    {
        *child = serde_json::json!(below);
    }
    let character = read_edited(&dir.0, "overflow.glb", &json, &bin);
    assert_eq!(
        character.skeleton, None,
        "a skeleton with a joint at infinity is no skeleton to fit by"
    );
    assert_eq!(
        character.dropped,
        vec![r#"its own skeleton: joint "Head_end"'s position at rest is not finite"#.to_string()],
        "one line says what was left out"
    );
}
