//! The default figure (spec §10): the committed `assets/figure.obj` and
//! `assets/figure.bvh` are what `personviewer::figure::generate` makes; the mesh is one closed,
//! outward-oriented surface with unit normals around a humanoid skeleton; it rigs cleanly; and
//! the motion bends and twists the limbs and loops.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DMat3, DMat4, DQuat, DVec3};
use personviewer::app::scene::{load_scene, Reporter};
use personviewer::figure::generate;
use personviewer::io::bvh::{read_bvh, write_bvh_text};
use personviewer::io::obj::{read_obj, write_obj_text};
use personviewer::model::mesh::ObjMesh;
use personviewer::model::motion::{Bvh, NodeKind};
use personviewer::model::skeleton::{world_transforms, Skeleton};
use personviewer::rig::connected_components;

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets")
        .join(name)
}

fn figure_mesh() -> ObjMesh {
    read_obj(&asset("figure.obj")).expect("assets/figure.obj reads")
}

fn figure_motion() -> Bvh {
    read_bvh(&asset("figure.bvh")).expect("assets/figure.bvh reads")
}

/// Fails with the first line where `actual` (generated) and the committed file differ.
fn assert_same_text(name: &str, generated: &str) {
    let committed = std::fs::read_to_string(asset(name))
        .unwrap_or_else(|e| panic!("cannot read assets/{name}: {e}"));
    if committed == generated {
        return;
    }
    let mut committed_lines = committed.lines();
    let mut generated_lines = generated.lines();
    for line in 1.. {
        let (c, g) = (committed_lines.next(), generated_lines.next());
        if c != g {
            panic!(
                "assets/{name} is not what figure::generate makes (run \
                 `cargo run --release --bin make-figure` and commit): line {line} is {c:?} \
                 in the file but {g:?} generated"
            );
        }
        if c.is_none() {
            break;
        }
    }
    panic!("assets/{name} differs from the generated text only in line endings");
}

#[test]
fn committed_figure_files_are_exactly_what_the_generator_makes() {
    let (mesh, bvh) = generate();
    assert_same_text("figure.obj", &write_obj_text(&mesh));
    assert_same_text("figure.bvh", &write_bvh_text(&bvh));
    // And it does so every time (no randomness, no order from parallel work).
    let (mesh_again, bvh_again) = generate();
    assert_eq!(
        write_obj_text(&mesh),
        write_obj_text(&mesh_again),
        "two runs of generate() gave different meshes"
    );
    assert_eq!(
        write_bvh_text(&bvh),
        write_bvh_text(&bvh_again),
        "two runs of generate() gave different motions"
    );
}

/// Generalised winding number of the closed mesh around `p` (≈1 inside, ≈0 outside), from
/// the solid angles of its triangles (Van Oosterom & Strackee 1983).
fn winding_number(positions: &[DVec3], triangles: &[[u32; 3]], p: DVec3) -> f64 {
    let mut total = 0.0;
    for t in triangles {
        let [a, b, c] = t.map(|v| positions[v as usize] - p);
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let numerator = a.dot(b.cross(c));
        let denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
        total += 2.0 * numerator.atan2(denominator);
    }
    total / (4.0 * std::f64::consts::PI)
}

#[test]
fn figure_mesh_is_one_closed_outward_component_with_unit_gradient_normals() {
    let mesh = figure_mesh();
    let v = mesh.vertex_count();
    assert!(
        (3000..=8000).contains(&v),
        "expected 3 000 to 8 000 vertices, found {v}"
    );
    assert_eq!(
        mesh.normals.len(),
        v,
        "expected one normal per vertex (faces a//a)"
    );
    for (f, face) in mesh.faces().enumerate() {
        assert_eq!(face.len(), 3, "face {} is not a triangle", f + 1);
        for c in face {
            assert_eq!(
                (c.vt, c.vn),
                (None, Some(c.v)),
                "face {} corner of vertex {} is not written a//a",
                f + 1,
                c.v + 1
            );
        }
    }
    let triangles = mesh.triangles();

    // Closed and consistently oriented: every directed edge once, and its reverse once.
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for (t, &[a, b, c]) in triangles.iter().enumerate() {
        for edge in [(a, b), (b, c), (c, a)] {
            if let Some(other) = directed.insert(edge, t) {
                panic!(
                    "edge {}-{} has the same direction in triangles {} and {}: not a \
                     consistently oriented manifold",
                    edge.0 + 1,
                    edge.1 + 1,
                    other + 1,
                    t + 1
                );
            }
        }
    }
    for &(a, b) in directed.keys() {
        assert!(
            directed.contains_key(&(b, a)),
            "edge {}-{} has only one triangle: the mesh has a hole",
            a + 1,
            b + 1
        );
    }
    // Manifold at every vertex: the triangles around a vertex form one fan. Each triangle
    // (v, b, c) contributes the link edge b→c; the links must be single cycles.
    let mut link: Vec<HashMap<u32, u32>> = vec![HashMap::new(); v];
    for &[a, b, c] in &triangles {
        link[a as usize].insert(b, c);
        link[b as usize].insert(c, a);
        link[c as usize].insert(a, b);
    }
    for (i, next) in link.iter().enumerate() {
        assert!(!next.is_empty(), "vertex {} is in no triangle", i + 1);
        let start = *next.keys().min().unwrap();
        let (mut at, mut steps) = (start, 0);
        loop {
            at = *next
                .get(&at)
                .unwrap_or_else(|| panic!("the triangles around vertex {} are open", i + 1));
            steps += 1;
            if at == start {
                break;
            }
        }
        assert_eq!(
            steps,
            next.len(),
            "the triangles around vertex {} form more than one fan (non-manifold vertex)",
            i + 1
        );
    }
    // One piece, and a sphere: V − E + F = 2.
    let edges = mesh.edges();
    let component = connected_components(v, &edges);
    let pieces = component.iter().max().map_or(0, |&c| c + 1);
    assert_eq!(
        pieces, 1,
        "expected one connected mesh, found {pieces} pieces"
    );
    let euler = v as i64 - edges.len() as i64 + triangles.len() as i64;
    assert_eq!(
        euler, 2,
        "expected a closed surface of genus 0 (V − E + F = 2)"
    );

    // Outward: positive enclosed volume, and each vertex normal agrees with its triangles.
    let p = &mesh.positions;
    let mut volume = 0.0;
    let mut area_normals = vec![DVec3::ZERO; v];
    let mut smallest_area = f64::INFINITY;
    for &[a, b, c] in &triangles {
        let (pa, pb, pc) = (p[a as usize], p[b as usize], p[c as usize]);
        volume += pa.dot(pb.cross(pc)) / 6.0;
        let n = (pb - pa).cross(pc - pa);
        smallest_area = smallest_area.min(n.length() / 2.0);
        for i in [a, b, c] {
            area_normals[i as usize] += n;
        }
    }
    assert!(
        volume > 0.0,
        "expected triangles wound counter-clockwise seen from outside (positive volume), found volume {volume}"
    );
    assert!(
        smallest_area > 1e-4,
        "expected no degenerate triangles, the smallest has area {smallest_area}"
    );
    for (i, n) in mesh.normals.iter().enumerate() {
        assert!(
            (n.length() - 1.0).abs() < 1e-5,
            "normal of vertex {} has length {}, expected 1",
            i + 1,
            n.length()
        );
        let faces = area_normals[i].normalize();
        assert!(
            n.dot(faces) > 0.7,
            "normal of vertex {} points {n}, but its triangles face {faces}",
            i + 1
        );
    }

    // The skeleton sits inside the mesh (spec §1): points along every bone are enclosed.
    let skeleton = Skeleton::new(&figure_motion());
    for (b, bone) in skeleton.bones.iter().enumerate() {
        for t in [0.1, 0.5, 0.9] {
            let q = bone.head.lerp(bone.tail, t);
            let w = winding_number(p, &triangles, q);
            assert!(
                (w - 1.0).abs() < 1e-6,
                "bone {} at {q} is not inside the mesh (winding number {w})",
                b + 1
            );
        }
    }
    // The limbs stand apart in the rest pose (so the rig does not glue them together): the
    // gap between the knees, and under each upper arm, is outside the mesh.
    let rest = skeleton.rest_positions();
    let bvh = figure_motion();
    let at = |name: &str| rest[bvh.nodes.iter().position(|n| n.name == name).unwrap()];
    let gaps = [
        ("between the knees", (at("LeftLeg") + at("RightLeg")) / 2.0),
        (
            "between the thighs",
            (at("LeftLeg") + at("RightLeg")) / 2.0 + 2.0 * DVec3::Y,
        ),
        (
            "under the left upper arm",
            at("LeftArm").lerp(at("LeftForeArm"), 0.5) - 1.5 * DVec3::Y,
        ),
        (
            "under the right upper arm",
            at("RightArm").lerp(at("RightForeArm"), 0.5) - 1.5 * DVec3::Y,
        ),
        ("far away", DVec3::new(30.0, 9.0, 0.0)),
    ];
    for (what, q) in gaps {
        let w = winding_number(p, &triangles, q);
        assert!(
            w.abs() < 1e-6,
            "expected {q} ({what}) outside the mesh, winding number {w}"
        );
    }
}

#[test]
fn figure_is_a_standing_humanoid_of_about_course_size() {
    let bvh = figure_motion();
    let root = &bvh.nodes[0];
    assert_eq!(
        (root.kind, root.name.as_str(), root.channels.len()),
        (NodeKind::Root, "Hips", 6),
        "expected ROOT Hips with 6 channels"
    );
    let names: Vec<&str> = bvh.nodes.iter().map(|n| n.name.as_str()).collect();
    for side in ["Left", "Right"] {
        for part in [
            "UpLeg", "Leg", "Foot", "ToeBase", "Shoulder", "Arm", "ForeArm", "Hand",
        ] {
            let name = format!("{side}{part}");
            assert!(names.contains(&name.as_str()), "no joint {name}");
        }
    }
    for name in ["Spine", "Chest", "Neck", "Head"] {
        assert!(names.contains(&name), "no joint {name}");
    }
    let end_sites = bvh
        .nodes
        .iter()
        .filter(|n| n.kind == NodeKind::EndSite)
        .count();
    assert_eq!(
        end_sites, 5,
        "expected End Sites at the head, hands and toes"
    );

    let mesh = figure_mesh();
    let (mut min, mut max) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for &p in &mesh.positions {
        min = min.min(p);
        max = max.max(p);
    }
    let height = max.y - min.y;
    assert!(
        (15.0..=20.0).contains(&height),
        "expected a figure 15 to 20 units tall along +Y, found {height}"
    );
    assert!(
        min.y.abs() < 0.2,
        "expected the soles at y = 0, found {}",
        min.y
    );
    let skeleton = Skeleton::new(&bvh);
    let rest = skeleton.rest_positions();
    let at = |name: &str| rest[names.iter().position(|n| *n == name).unwrap()];
    assert!(at("Head").y > at("Chest").y && at("Chest").y > at("Hips").y);
    assert!(at("Hips").y > at("LeftLeg").y && at("LeftLeg").y > at("LeftFoot").y);
    // Left is +X for a figure facing +Z; arms held out (T-pose), well away from the torso.
    assert!(at("LeftHand").x > 6.0 && at("RightHand").x < -6.0);
    assert!(
        at("LeftToeBase").z > at("LeftFoot").z,
        "the feet point forward (+Z)"
    );
}

#[test]
fn figure_rigs_cleanly_every_vertex_sees_a_bone() {
    let scene = load_scene(
        &asset("figure.obj"),
        &asset("figure.bvh"),
        &Reporter { quiet: true },
    )
    .expect("the default figure loads and rigs");
    assert_eq!(
        scene.rig.fallback_components, 0,
        "expected no piece of the figure to need the closest-bone fallback"
    );
    let blind: Vec<usize> = (0..scene.rig.vertex_count)
        .filter(|&i| scene.rig.visible.row(i).is_empty())
        .map(|i| i + 1)
        .collect();
    assert!(
        blind.is_empty(),
        "expected every vertex to see a bone; {} do not, e.g. vertices {:?}",
        blind.len(),
        &blind[..blind.len().min(10)]
    );
}

/// Angle in degrees between two directions.
fn angle_between(a: DVec3, b: DVec3) -> f64 {
    a.normalize()
        .dot(b.normalize())
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// The rotation of `local` about `axis` (swing–twist decomposition), degrees in [0, 180].
fn twist_about(local: DMat4, axis: DVec3) -> f64 {
    let q = DQuat::from_mat3(&DMat3::from_mat4(local));
    let along = q.xyz().dot(axis.normalize());
    2.0 * along.abs().atan2(q.w.abs()).to_degrees()
}

#[test]
fn figure_motion_bends_and_twists_the_limbs_and_loops() {
    let bvh = figure_motion();
    assert_eq!(bvh.frame_time, 0.0083333, "expected 120 frames per second");
    let seconds = bvh.frame_count as f64 * bvh.frame_time;
    assert!(
        (2.0..=10.0).contains(&seconds),
        "expected a motion of a few seconds, found {seconds} s"
    );
    let size = std::fs::metadata(asset("figure.bvh")).unwrap().len();
    assert!(
        size < 1 << 20,
        "expected figure.bvh under 1 MB, found {size} bytes"
    );

    let index = |name: &str| {
        bvh.nodes
            .iter()
            .position(|n| n.name == name)
            .unwrap_or_else(|| panic!("no joint {name}"))
    };
    let children = bvh.children();
    let frames: Vec<Vec<DMat4>> = (0..bvh.frame_count)
        .map(|f| world_transforms(&bvh, Some(bvh.frame(f))))
        .collect();
    let position = |f: usize, node: usize| frames[f][node].w_axis.truncate();

    // Bends: the angle between a limb's two segments at its middle joint.
    let mut largest_bend: Vec<(&str, f64)> = Vec::new();
    for (upper, middle, lower) in [
        ("LeftArm", "LeftForeArm", "LeftHand"),
        ("RightArm", "RightForeArm", "RightHand"),
        ("LeftUpLeg", "LeftLeg", "LeftFoot"),
        ("RightUpLeg", "RightLeg", "RightFoot"),
    ] {
        let (a, b, c) = (index(upper), index(middle), index(lower));
        let bend = (0..bvh.frame_count)
            .map(|f| {
                angle_between(
                    position(f, b) - position(f, a),
                    position(f, c) - position(f, b),
                )
            })
            .fold(0.0, f64::max);
        largest_bend.push((middle, bend));
    }
    for &(joint, bend) in &largest_bend {
        assert!(
            bend >= 60.0,
            "expected {joint} to bend at least 60°, it bends at most {bend:.1}° (all: {largest_bend:?})"
        );
    }

    // Twists: each bone's rotation about its own rest direction, relative to its parent.
    let mut largest_twist = (0.0, String::new());
    for (node, kids) in children.iter().enumerate() {
        let Some(parent) = bvh.nodes[node].parent else {
            continue;
        };
        for &child in kids {
            let axis = bvh.nodes[child].offset;
            if axis.length() == 0.0 {
                continue;
            }
            for world in &frames {
                let local = world[parent].inverse() * world[node];
                let twist = twist_about(local, axis);
                if twist > largest_twist.0 {
                    largest_twist = (twist, format!("{} → child {}", bvh.nodes[node].name, child));
                }
            }
        }
    }
    assert!(
        largest_twist.0 >= 60.0,
        "expected some bone to twist at least 60° about its axis, the most is {:.1}° ({})",
        largest_twist.0,
        largest_twist.1
    );
    let spine_twist = (0..bvh.frame_count)
        .map(|f| {
            let chest = frames[f][index("Chest")];
            let hips = frames[f][index("Hips")];
            twist_about(hips.inverse() * chest, DVec3::Y)
        })
        .fold(0.0, f64::max);
    assert!(
        spine_twist >= 60.0,
        "expected the spine to twist the chest at least 60° against the hips, found {spine_twist:.1}°"
    );

    // Loops: stepping from the last frame back to the first moves no joint further than the
    // largest step within the clip does.
    let step = |f: usize, g: usize| {
        (0..bvh.nodes.len())
            .map(|n| position(f, n).distance(position(g, n)))
            .fold(0.0, f64::max)
    };
    let largest_step = (1..bvh.frame_count)
        .map(|f| step(f - 1, f))
        .fold(0.0, f64::max);
    let wrap = step(bvh.frame_count - 1, 0);
    assert!(
        wrap <= largest_step * 1.01,
        "expected the last frame to run into the first: the wrap moves a joint {wrap}, the largest step in the clip is {largest_step}"
    );
    assert!(
        largest_step < 0.5,
        "expected smooth motion, a joint jumps {largest_step} in one frame"
    );
}
