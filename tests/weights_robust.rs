//! `--weights robust` (spec §16) on the project's own figures: on the default figure (one
//! closed skin whose every vertex sees a bone near it) it binds §4's bones, its h scaled to be
//! the same in any unit; a piece with no
//! bone inside it is carried by the surface nearest it, a piece hidden by the body around it
//! is bound to the bones inside it; every row sums to 1. (`visible`'s warning of far-visible vertices is checked on person-small, in
//! the course suite, and on the figure of pieces in `tests/weights_pieces.rs`.)

mod character_check;
mod common;

use character_check::{write_split_figure, Layout};
use common::TempDir;
use glam::DVec3;
use personviewer::figure::variants::{figure, Variant, BLIND_CUBE_VERTICES};
use personviewer::io::gltf::read_gltf;
use personviewer::model::mesh::{Corner, ObjMesh};
use personviewer::model::skeleton::Skeleton;
use personviewer::rig::{rig_with, Attachment, Rig};

fn rig_one(
    mesh: &ObjMesh,
    skeleton: &Skeleton,
    attachment: Attachment,
) -> Result<Rig, personviewer::error::Error> {
    let (triangles, edges) = (mesh.triangles(), mesh.edges());
    rig_with(mesh, &triangles, &edges, skeleton, attachment, &mut |_| {})
}

fn rig_both(mesh: &ObjMesh, skeleton: &Skeleton) -> (Rig, Rig) {
    let rig = |attachment| rig_one(mesh, skeleton, attachment).expect("rigs");
    (rig(Attachment::Visible), rig(Attachment::Robust))
}

fn assert_rows_sum_to_one(rig: &Rig, what: &str) {
    for v in 0..rig.vertex_count {
        let sum: f64 = rig.weight_row(v).iter().sum();
        assert!(
            (sum - 1.0).abs() < 1e-9,
            "{what}: vertex {} has weights summing to {sum}, expected 1",
            v + 1
        );
    }
}

/// The largest difference of one weight between two rigs of the same mesh.
fn largest_difference(a: &Rig, b: &Rig) -> f64 {
    a.weights
        .iter()
        .zip(&b.weights)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn on_the_default_figure_robust_binds_section_4s_bones_and_is_the_same_in_any_unit() {
    let (mesh, bvh) = figure(Variant::default());
    let skeleton = Skeleton::new(&bvh);
    let (visible, robust) = rig_both(&mesh, &skeleton);
    assert!(
        visible.far_visible.iter().all(|&f| !f),
        "every vertex of the figure sees a bone near it"
    );
    assert_eq!(visible.closest, robust.closest, "the same S");
    assert_eq!(
        visible.visible, robust.visible,
        "§16: on one closed skin with every bone inside, robust binds each vertex to §4's C"
    );
    assert_rows_sum_to_one(&robust, "robust");
    // The same figure in centimetres (×100): §4's h = 1/d² shrinks 10 000 times against L and
    // its weights blur; robust's h = 10 (e/d)² does not change.
    let scale = |m: &ObjMesh| {
        let mut m = m.clone();
        for p in &mut m.positions {
            *p *= 100.0;
        }
        m
    };
    let mut big_bvh = bvh.clone();
    for node in &mut big_bvh.nodes {
        node.offset *= 100.0;
    }
    let big_skeleton = Skeleton::new(&big_bvh);
    let (big_visible, big_robust) = rig_both(&scale(&mesh), &big_skeleton);
    let (robust_change, visible_change) = (
        largest_difference(&robust, &big_robust),
        largest_difference(&visible, &big_visible),
    );
    let dominant_changes = (0..robust.vertex_count)
        .filter(|&v| {
            let (a, b) = (visible.weight_row(v), robust.weight_row(v));
            let top = |r: &[f64]| (0..r.len()).max_by(|&x, &y| r[x].total_cmp(&r[y]));
            top(&a) != top(&b)
        })
        .count();
    println!(
        "largest weight change at ×100: robust {robust_change:.2e}, §4 {visible_change:.3}; \
         largest robust − §4 {:.3}; vertices whose heaviest bone differs {dominant_changes}",
        largest_difference(&visible, &robust)
    );
    assert!(
        robust_change < 1e-9,
        "robust's weights do not depend on the unit (changed by {robust_change:.2e} at ×100)"
    );
    assert!(
        visible_change > 0.1,
        "§4's do (h = 1/d² against a unitless L): {visible_change:.3} at ×100"
    );
    assert!(
        50 * dominant_changes < robust.vertex_count,
        "§16: robust agrees with §4 closely on one closed skin: {dominant_changes} vertices' \
         heaviest bone differs (under 2 % expected)"
    );
}

#[test]
fn a_figure_too_large_in_its_unit_for_section_4_says_so_and_robust_rigs_it() {
    // The default figure × 1e9 (a person in nanometres): §4's h = 1/d² is about 1e-19 of L's
    // diagonal and the system cannot be factorised in f64; the error says why and names
    // --weights robust, whose h has no unit and which rigs it as at × 1.
    let (mut mesh, mut bvh) = figure(Variant::default());
    let robust_at_one =
        rig_one(&mesh, &Skeleton::new(&bvh), Attachment::Robust).expect("robust rigs at × 1");
    for p in &mut mesh.positions {
        *p *= 1e9;
    }
    for node in &mut bvh.nodes {
        node.offset *= 1e9;
    }
    let skeleton = Skeleton::new(&bvh);
    let rig = |attachment| rig_one(&mesh, &skeleton, attachment);
    let error = match rig(Attachment::Visible) {
        Ok(_) => panic!("§4 at × 1e9 was expected to fail to factorise (h about 1e-19 of L)"),
        Err(e) => e.to_string(),
    };
    assert!(
        error.contains("too large in its unit") && error.contains("--weights robust"),
        "the error says why and what to use: {error}"
    );
    let robust = rig(Attachment::Robust).expect("robust rigs the figure at × 1e9");
    assert_rows_sum_to_one(&robust, "robust at × 1e9");
    let change = largest_difference(&robust_at_one, &robust);
    assert!(
        change < 1e-6,
        "robust's weights at × 1e9 are those at × 1 (changed by {change:.2e})"
    );
}

#[test]
fn a_piece_with_no_bone_inside_is_carried_by_the_surface_nearest_it() {
    let variant = Variant {
        blind_piece: true,
        ..Variant::default()
    };
    let (mesh, bvh) = figure(variant);
    let skeleton = Skeleton::new(&bvh);
    let (visible, robust) = rig_both(&mesh, &skeleton);
    assert_eq!(visible.fallback_components, 1, "§4: the cube sees no bone");
    assert_eq!(
        robust.fallback_components, 0,
        "§16: no piece is left to the fallback"
    );
    assert_rows_sum_to_one(&robust, "robust");
    let body = 0..mesh.vertex_count() - BLIND_CUBE_VERTICES;
    let dominant = |v: usize| {
        let row = robust.weight_row(v);
        (0..row.len())
            .max_by(|&a, &b| row[a].total_cmp(&row[b]))
            .expect("bones")
    };
    for v in body.end..mesh.vertex_count() {
        assert!(
            robust.visible.row(v).is_empty(),
            "§16: cube vertex {} has no bone of its own (C empty)",
            v + 1
        );
        let p = mesh.positions[v];
        let nearest = body
            .clone()
            .min_by(|&a, &b| {
                (mesh.positions[a].distance(p)).total_cmp(&mesh.positions[b].distance(p))
            })
            .expect("a body");
        assert_eq!(
            dominant(v),
            dominant(nearest),
            "§16: cube vertex {} moves with the body's surface nearest it (vertex {})",
            v + 1,
            nearest + 1
        );
    }
}

/// A closed box of `half` half-sides centred at `centre`, appended to `mesh` as a piece of
/// its own (the figure's own boxes); returns its vertices.
fn add_box(mesh: &mut ObjMesh, centre: DVec3, half: f64) -> std::ops::Range<usize> {
    let first = mesh.positions.len();
    personviewer::figure::variants::add_box(mesh, centre, DVec3::splat(half));
    first..mesh.positions.len()
}

/// Two bones, each the root of its own skeleton: from (x, 1, 2) straight up to (x, 9, 2).
fn upright_bones(roots: [(&str, f64); 2]) -> Skeleton {
    let root = |(name, x): (&str, f64)| {
        format!(
            "ROOT {name}\n{{\nOFFSET {x} 1 2\nCHANNELS 3 Zrotation Xrotation Yrotation\n\
             End Site\n{{\nOFFSET 0 8 0\n}}\n}}\n"
        )
    };
    let text = format!(
        "HIERARCHY\n{}{}MOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0 0 0\n",
        root(roots[0]),
        root(roots[1])
    );
    let bvh = personviewer::io::bvh::parse_bvh(std::path::Path::new("two.bvh"), &text)
        .expect("two bones");
    Skeleton::new(&bvh)
}

/// Two pieces side by side, each round a bone of its own: a box and, 0.5 beside it, a thin
/// slab whose bone is nearer to the box's facing corners than the box's own bone is (2.24
/// against 2.83). Seen past the slab's surface alone (as robust's own-piece visibility sees),
/// the slab's bone is the corners' closest visible bone; but it is not inside the box, so
/// under robust the box keeps its own bone — as a shin keeps its own beside a hanging hand.
#[test]
fn under_robust_a_piece_takes_only_the_bones_inside_it_however_near_another_is() {
    let mut mesh = ObjMesh::default();
    let boxed = add_box(&mut mesh, DVec3::new(2.0, 5.0, 2.0), 2.0);
    let slab = mesh.positions.len()..mesh.positions.len() + 8;
    personviewer::figure::variants::add_box(
        &mut mesh,
        DVec3::new(5.0, 5.0, 2.0),
        DVec3::new(0.5, 5.0, 2.0),
    );
    let skeleton = upright_bones([("box", 2.0), ("slab", 5.0)]);
    let own = |v: usize| {
        let x = if boxed.contains(&v) { 2.0 } else { 5.0 };
        skeleton
            .bones
            .iter()
            .position(|b| b.head.x == x)
            .expect("a bone in each piece")
    };
    let (_, robust) = rig_both(&mesh, &skeleton);
    assert_rows_sum_to_one(&robust, "robust");
    for v in boxed.clone().chain(slab) {
        assert!(
            robust.weight(v, own(v)) > 0.99,
            "§16: vertex {} at {:?} should follow the bone inside its own piece, has {:.3} on it",
            v + 1,
            mesh.positions[v],
            robust.weight(v, own(v))
        );
    }
}

#[test]
fn under_robust_a_pad_round_the_knee_follows_the_knee() {
    let (mut mesh, bvh) = figure(Variant::default());
    let skeleton = Skeleton::new(&bvh);
    let rest = skeleton.rest_positions();
    let knee = bvh
        .nodes
        .iter()
        .position(|n| n.name == "LeftLeg")
        .expect("the figure's left knee");
    // A box round the knee, wider than the leg: its corners stand outside the leg, which
    // hides the knee's bones from them. (§4 gives the same here through its fallback: the box
    // sees no bone at all; what this checks is that robust, seeing them past the leg, does.)
    let pad = add_box(&mut mesh, rest[knee], 0.9);
    let (visible, robust) = rig_both(&mesh, &skeleton);
    assert_rows_sum_to_one(&robust, "robust");
    let near_knee: Vec<usize> = skeleton
        .bones
        .iter()
        .enumerate()
        .filter(|(_, b)| b.parent == knee || b.child == knee)
        .map(|(j, _)| j)
        .collect();
    let on_knee = |rig: &Rig, v: usize| near_knee.iter().map(|&j| rig.weight(v, j)).sum::<f64>();
    for v in pad.clone() {
        assert!(
            on_knee(&robust, v) > 0.5,
            "§16: pad vertex {} should follow the knee's bones, has {:.3} on them (visible: {:.3})",
            v + 1,
            on_knee(&robust, v),
            on_knee(&visible, v)
        );
    }
    println!(
        "pad vertices' weight on the knee's bones: visible {:?}, robust {:?}",
        pad.clone()
            .map(|v| format!("{:.2}", on_knee(&visible, v)))
            .collect::<Vec<_>>(),
        pad.map(|v| format!("{:.2}", on_knee(&robust, v)))
            .collect::<Vec<_>>()
    );
}

#[test]
fn robust_gives_an_obj_seam_one_row_and_visible_keeps_the_obj_as_written() {
    // The default figure cut into three primitives (a seam where each cut runs), as an OBJ:
    // one `v` line a vertex of the cut, so each point of the seam is two `v` lines.
    let dir = TempDir::new("weights-robust-seam");
    let (glb, _) = write_split_figure(&dir.0, "split", Layout::default());
    let (mesh, _) = read_gltf(&glb).expect("the split figure reads");
    let obj = dir.0.join("split.obj");
    std::fs::write(&obj, personviewer::io::obj::write_obj_text(&mesh)).expect("write the OBJ");
    let mut same_point: std::collections::HashMap<[u64; 3], usize> = Default::default();
    let mut pairs = Vec::new();
    for (v, p) in mesh.positions.iter().enumerate() {
        let key = p.to_array().map(f64::to_bits);
        match same_point.get(&key) {
            Some(&a) => pairs.push((a, v)),
            None => {
                same_point.insert(key, v);
            }
        }
    }
    assert!(pairs.len() > 50, "the cuts make a seam");
    let weights_of = |weights: &str| {
        let out = dir.0.join(weights);
        std::fs::create_dir_all(&out).unwrap();
        let output = std::process::Command::new(env!("CARGO_BIN_EXE_personviewer"))
            .arg(&obj)
            .arg(character_check::FIGURE_BVH)
            .args(["--write", "--quiet", "--weights", weights, "--out-dir"])
            .arg(&out)
            .output()
            .expect("runs");
        assert!(
            output.status.success(),
            "{weights}: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        let w = std::fs::read_to_string(out.join("W.out")).expect("W.out");
        w.lines()
            .map(|l| l.split_once(' ').map_or("", |(_, rest)| rest).to_string())
            .collect::<Vec<String>>()
    };
    let robust = weights_of("robust");
    for &(a, b) in &pairs {
        assert_eq!(
            robust[a],
            robust[b],
            "§16: vertices {} and {} of the OBJ are at one position and get one row",
            a + 1,
            b + 1
        );
    }
    let visible = weights_of("visible");
    let split = pairs
        .iter()
        .filter(|&&(a, b)| visible[a] != visible[b])
        .count();
    assert!(
        split > 0,
        "§4 rigs an OBJ as written: the two sides of its seam are rigged apart"
    );
}

/// The default figure cut across its waist into two pieces that share no vertex, the upper
/// one lifted by a thousandth of the height: the two borders face each other, touching.
fn figure_cut_at_the_waist() -> (ObjMesh, usize) {
    let (mesh, _) = figure(Variant::default());
    let pieces = character_check::split(&mesh, &[0.58]);
    assert_eq!(pieces.len(), 2, "the cut makes two pieces");
    let (lo, hi) = character_check::bounds(&mesh.positions);
    let lift = DVec3::Y * 1e-3 * (hi - lo).max_element();
    let mut cut = ObjMesh::default();
    let mut lower_count = 0;
    for (k, piece) in pieces.iter().enumerate() {
        let first = cut.positions.len() as u32;
        for &v in &piece.vertices {
            let p = mesh.positions[v as usize];
            cut.positions.push(if k == 1 { p + lift } else { p });
        }
        for t in &piece.triangles {
            for &c in t {
                cut.corners.push(Corner {
                    v: first + c,
                    vt: None,
                    vn: None,
                });
            }
            cut.face_start.push(cut.corners.len() as u32 - 3);
        }
        if k == 0 {
            lower_count = cut.positions.len();
        }
    }
    cut.face_start.push(cut.corners.len() as u32);
    (cut, lower_count)
}

/// §16: the weights are continuous where pieces touch. Across the waist cut, each vertex of
/// the lower border against its own copy in the upper piece, a thousandth of the height
/// above (the sum of the rows' differences; one vertex in the uncut figure, so 0 there):
/// §4 solves each piece alone and the two sides meet with different weights; robust joins
/// the borders in the mesh graph, and they meet.
#[test]
fn where_pieces_touch_robust_weights_run_on_across() {
    let (mesh, lower) = figure_cut_at_the_waist();
    let bvh = figure(Variant::default()).1;
    let skeleton = Skeleton::new(&bvh);
    let (visible, robust) = rig_both(&mesh, &skeleton);
    assert_rows_sum_to_one(&robust, "robust, cut figure");
    let (lo, hi) = character_check::bounds(&mesh.positions);
    let height = (hi - lo).max_element();
    // The lower piece's vertices at the cut: within a hundredth of the height of the upper
    // piece.
    let jump = |rig: &Rig| {
        let mut jumps = Vec::new();
        for a in 0..lower {
            let pa = mesh.positions[a];
            let (b, d) = (lower..mesh.vertex_count())
                .map(|b| (b, mesh.positions[b].distance(pa)))
                .min_by(|x, y| x.1.total_cmp(&y.1))
                .unwrap();
            if d < 0.002 * height {
                let (ra, rb) = (rig.weight_row(a), rig.weight_row(b));
                jumps.push(ra.iter().zip(&rb).map(|(x, y)| (x - y).abs()).sum::<f64>());
            }
        }
        assert!(jumps.len() > 20, "vertices at the cut: {}", jumps.len());
        let mean = jumps.iter().sum::<f64>() / jumps.len() as f64;
        (mean, jumps.iter().cloned().fold(0.0, f64::max))
    };
    let (visible_mean, visible_max) = jump(&visible);
    let (robust_mean, robust_max) = jump(&robust);
    println!(
        "jump across the cut: §4 mean {visible_mean:.4}, max {visible_max:.4}; robust mean \
         {robust_mean:.4}, max {robust_max:.4}"
    );
    assert!(
        robust_mean < 0.15 * visible_mean && robust_max < 0.3,
        "robust's rows meet across the cut: mean jump {robust_mean:.4} (§4: {visible_mean:.4}), \
         max {robust_max:.4} (§4: {visible_max:.4}), expected under 0.15 of §4's and 0.3"
    );
}

/// A piece with no bone inside that comes nearer to a bone than to any piece with bones (a
/// robot's plate beside its forearm, with the boned pieces far off) takes the bone near it,
/// not the weights of the far surface: a box round one bone, and a plate 0.5 beside a second
/// bone 6 away, which no piece encloses.
#[test]
fn under_robust_a_plate_on_no_surface_follows_the_bone_beside_it() {
    let mut mesh = ObjMesh::default();
    let boxed = add_box(&mut mesh, DVec3::new(2.0, 5.0, 2.0), 2.0);
    let plate = mesh.positions.len()..mesh.positions.len() + 8;
    personviewer::figure::variants::add_box(
        &mut mesh,
        DVec3::new(8.6, 5.0, 2.0),
        DVec3::new(0.1, 1.0, 0.5),
    );
    let skeleton = upright_bones([("box", 2.0), ("bar", 8.0)]);
    let bone_at = |x: f64| {
        skeleton
            .bones
            .iter()
            .position(|b| b.head.x == x)
            .expect("a bone there")
    };
    let (_, robust) = rig_both(&mesh, &skeleton);
    assert_rows_sum_to_one(&robust, "robust");
    for (vertices, bone, what) in [
        (boxed, bone_at(2.0), "the box"),
        (plate, bone_at(8.0), "the bar"),
    ] {
        for v in vertices {
            assert!(
                robust.weight(v, bone) > 0.99,
                "§16: vertex {} at {:?} should follow {what}'s bone, has {:.3} on it",
                v + 1,
                mesh.positions[v],
                robust.weight(v, bone)
            );
        }
    }
}

/// A chain of two bones up the y axis, 1 long each: from (0, 0, 0) to (0, 1, 0), and on to
/// (0, 2, 0).
fn chain_of_two() -> Skeleton {
    let text = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n\
                JOINT Knee\n{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n\
                End Site\n{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0 0 0 0\n";
    let bvh = personviewer::io::bvh::parse_bvh(std::path::Path::new("chain.bvh"), text)
        .expect("a chain of two bones");
    Skeleton::new(&bvh)
}

/// A ball round the middle joint of a chain (both bones pierce it) with ten beads on its
/// surface, pieces with no bone inside. The ball is the only piece with bones, so the beads are
/// carried by it (a ball carries nothing while another piece with bones can), and every vertex
/// turns with the joint: weight 1 on the bone from it.
#[test]
fn under_robust_a_ball_round_a_joint_turns_with_it_and_carries_when_nothing_else_can() {
    use personviewer::figure::pieces::add_sphere;
    let skeleton = chain_of_two();
    let joint = DVec3::Y;
    let mut mesh = ObjMesh::default();
    let ball = add_sphere(&mut mesh, joint, 0.3);
    for k in 0..10 {
        let angle = std::f64::consts::TAU * f64::from(k) / 10.0;
        let out = DVec3::new(angle.cos(), 0.2 * f64::from(k % 3) - 0.2, angle.sin()).normalize();
        add_sphere(&mut mesh, joint + 0.352 * out, 0.05);
    }
    let from_joint = skeleton
        .bones
        .iter()
        .position(|b| b.head == joint)
        .expect("the bone from the middle joint");
    let robust = rig_one(&mesh, &skeleton, Attachment::Robust).expect("rigs");
    assert_rows_sum_to_one(&robust, "robust");
    assert_eq!(
        robust.fallback_components, 0,
        "§16: no piece left to the fallback"
    );
    for v in 0..mesh.vertex_count() {
        let what = if ball.contains(&v) { "ball" } else { "bead" };
        assert!(
            robust.weight(v, from_joint) > 1.0 - 1e-12,
            "§16: {what} vertex {} should turn with the joint (weight 1 on bone {}), has {:?}",
            v + 1,
            from_joint + 1,
            robust.weight_row(v)
        );
    }
}
