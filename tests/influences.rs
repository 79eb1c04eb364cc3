//! The reduction to N joints a vertex (spec §12, `skinning::influences`) on the default figure:
//! what it writes is what a glTF reader can take (at most N joints, weights ≥ 0 summing to 1
//! as f32 stores them), a vertex that has at most N joints keeps them, the largest difference
//! it reports is the largest over every vertex and frame, and it is closer to the full weights
//! than the N heaviest joints renormalised (what a reader that drops the rest would play).

mod common;

use std::path::Path;

use common::figure_height;
use personviewer::app::scene::{load_scene, Reporter, Scene};
use personviewer::skinning::influences::Reduced;
use personviewer::skinning::{SkinMethod, Skinning};

const FIGURE_MESH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.obj");
const FIGURE_MOTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.bvh");

fn figure() -> Scene {
    load_scene(
        Path::new(FIGURE_MESH),
        Path::new(FIGURE_MOTION),
        &Reporter { quiet: true },
    )
    .expect("the default figure loads and rigs")
}

/// Vertex i's weights per joint from the rig's W, heaviest first (no pruning).
fn full_joint_row(scene: &Scene, reduced: &Reduced, i: usize) -> Vec<(u32, f64)> {
    let v = scene.rig.vertex_count;
    let mut row: Vec<(u32, f64)> = Vec::new();
    for (b, &joint) in reduced.joints.of_bone.iter().enumerate() {
        let w = scene.rig.weights[b * v + i];
        if w > 0.0 {
            match row.iter_mut().find(|(j, _)| *j == joint) {
                Some(entry) => entry.1 += w,
                None => row.push((joint, w)),
            }
        }
    }
    row.sort_by(|x, y| y.1.total_cmp(&x.1));
    row
}

/// The largest distance over every frame between linear blend skinning with `a` and with `b`,
/// as a fraction of the height, and where.
fn largest_over_the_motion(scene: &Scene, a: &Skinning, b: &Skinning) -> (f64, usize, usize) {
    let height = figure_height(&scene.mesh.positions);
    let mut worst = (0.0, 0, 0);
    for frame in 0..scene.bvh.frame_count {
        let bones = scene.skeleton.bone_transforms_at(&scene.bvh, Some(frame));
        let pa = a.skin_positions_f64(SkinMethod::Linear, &bones);
        let pb = b.skin_positions_f64(SkinMethod::Linear, &bones);
        for (i, (p, q)) in pa.iter().zip(&pb).enumerate() {
            let d = p.distance(*q) / height;
            if d > worst.0 {
                worst = (d, i, frame);
            }
        }
    }
    worst
}

fn reduced_skinning(scene: &Scene, reduced: &Reduced) -> Skinning {
    let bones = scene.rig.bone_count;
    let weights = reduced.bone_weights(&scene.rig.weights, bones);
    Skinning::from_weights(&scene.mesh.positions, &scene.rest_normals, &weights, bones)
}

#[test]
fn every_vertex_keeps_at_most_n_joints_with_weights_that_sum_to_1_in_f32() {
    let scene = figure();
    for n in 1..=8 {
        let reduced = scene.reduce_influences(n);
        assert_eq!(reduced.per_vertex, n);
        assert_eq!(reduced.vertex_count(), scene.mesh.vertex_count());
        for i in 0..reduced.vertex_count() {
            let slots = i * n..(i + 1) * n;
            let weights = &reduced.slot_weights[slots.clone()];
            let joints = &reduced.slot_joints[slots];
            assert!(
                weights.iter().all(|&w| w >= 0.0),
                "N = {n}, vertex {}: weights ≥ 0, got {weights:?}",
                i + 1
            );
            let sum: f32 = weights.iter().sum();
            assert!(
                (sum - 1.0).abs() <= 2.0 * f32::EPSILON,
                "N = {n}, vertex {}: the f32 weights should sum to 1, got {sum}",
                i + 1
            );
            let used: Vec<u32> = reduced.row(i).map(|(j, _)| j).collect();
            let mut distinct = used.clone();
            distinct.sort_unstable();
            distinct.dedup();
            assert_eq!(
                distinct.len(),
                used.len(),
                "N = {n}, vertex {}: each joint once, got {joints:?}",
                i + 1
            );
            for (slot, (&j, &w)) in joints.iter().zip(weights).enumerate() {
                assert!(
                    w > 0.0 || j == 0,
                    "N = {n}, vertex {}: an unused slot ({slot}) is joint 0",
                    i + 1
                );
            }
        }
    }
}

#[test]
fn a_vertex_with_at_most_n_joints_keeps_its_own_weights() {
    // Heat diffusion gives every vertex of the figure some weight on every joint: every 7th
    // vertex whose third heaviest joint has at least 1e-3 keeps only its 3 heaviest joints'
    // bones, renormalised.
    let mut scene = figure();
    let joints = scene.reduce_influences(4).joints;
    let v = scene.rig.vertex_count;
    let mut changed = Vec::new();
    for i in (0..v).step_by(7) {
        let mut sums = vec![0.0; joints.count()];
        for (b, &joint) in joints.of_bone.iter().enumerate() {
            sums[joint as usize] += scene.rig.weights[b * v + i];
        }
        let mut order: Vec<usize> = (0..sums.len()).collect();
        order.sort_by(|&x, &y| sums[y].total_cmp(&sums[x]));
        let kept = &order[..3];
        if sums[kept[2]] < 1e-3 {
            continue;
        }
        changed.push(i);
        let total: f64 = kept.iter().map(|&j| sums[j]).sum();
        for (b, &joint) in joints.of_bone.iter().enumerate() {
            let w = &mut scene.rig.weights[b * v + i];
            *w = if kept.contains(&(joint as usize)) {
                *w / total
            } else {
                0.0
            };
        }
    }
    assert!(
        changed.len() > 100,
        "enough vertices with 3 joints that matter"
    );
    let reduced = scene.reduce_influences(4);
    for &i in &changed {
        let full = full_joint_row(&scene, &reduced, i);
        assert_eq!(full.len(), 3, "vertex {}: 3 joints left", i + 1);
        let ours: Vec<(u32, f32)> = reduced.row(i).collect();
        assert_eq!(
            ours.len(),
            3,
            "vertex {}: its 3 joints kept, got {ours:?}",
            i + 1
        );
        for (&(j, w), &(our_j, our_w)) in full.iter().zip(&ours) {
            assert!(
                j == our_j && (f64::from(our_w) - w).abs() <= 1e-7,
                "vertex {}: joint {j} with {w} expected, got joint {our_j} with {our_w}",
                i + 1
            );
        }
    }
}

#[test]
fn the_reported_difference_is_the_largest_over_every_vertex_and_frame() {
    let scene = figure();
    let full = scene.skinning();
    for n in [2, 4, 8] {
        let reduced = scene.reduce_influences(n);
        let played = reduced_skinning(&scene, &reduced);
        let (largest, vertex, frame) = largest_over_the_motion(&scene, &full, &played);
        let reported = reduced.difference;
        println!(
            "N = {n}: reported {:.6e} of the height (vertex {}, frame {:?}); every vertex and \
             frame played: {largest:.6e} (vertex {}, frame {frame})",
            reported.of_height(),
            reported.vertex + 1,
            reported.frame,
            vertex + 1
        );
        assert!(
            (reported.of_height() - largest).abs() <= 1e-6 * largest.max(1e-3),
            "N = {n}: the reported largest difference {:.6e} should be the one found by playing \
             every vertex at every frame, {largest:.6e}",
            reported.of_height()
        );
    }
}

/// W with each vertex's N heaviest joints renormalised, each joint's weight on its bones as the
/// rig shared it.
fn heaviest_n(scene: &Scene, reduced: &Reduced, n: usize) -> Skinning {
    let (v, b) = (scene.rig.vertex_count, scene.rig.bone_count);
    let mut weights = vec![0.0; v * b];
    for i in 0..v {
        let row = full_joint_row(scene, reduced, i);
        let kept = &row[..row.len().min(n)];
        let total: f64 = kept.iter().map(|&(_, w)| w).sum();
        for &(joint, _) in kept {
            for (bone, &j) in reduced.joints.of_bone.iter().enumerate() {
                if j == joint {
                    weights[bone * v + i] = scene.rig.weights[bone * v + i].max(0.0) / total;
                }
            }
        }
    }
    Skinning::from_weights(&scene.mesh.positions, &scene.rest_normals, &weights, b)
}

#[test]
fn four_joints_chosen_by_the_motion_stay_closer_than_the_4_heaviest_and_within_3e_3() {
    let scene = figure();
    let full = scene.skinning();
    let reduced = scene.reduce_influences(4);
    let (heaviest, at, frame) =
        largest_over_the_motion(&scene, &full, &heaviest_n(&scene, &reduced, 4));
    let ours = reduced.difference.of_height();
    println!(
        "default figure, 4 joints a vertex: the 4 heaviest renormalised {heaviest:.3e} of the \
         height (vertex {}, frame {frame}); chosen over the motion {ours:.3e} (vertex {})",
        at + 1,
        reduced.difference.vertex + 1
    );
    assert!(
        ours < heaviest,
        "the reduction ({ours:.3e}) should beat the 4 heaviest joints ({heaviest:.3e})"
    );
    assert!(
        ours <= 3e-3,
        "§12: within 3e-3 of the height of the full weights, got {ours:.3e}"
    );
}
