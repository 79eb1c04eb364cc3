//! The continuous refinement (spec §13: every joint inside the mesh, chains along the middle of
//! their part of it). The placement puts the limbs' joints on the medial paths; the spine and
//! the neck, placed on straight lines between the hips, the shoulders and the head, are moved
//! to the middle of the body's cut across them. Then the fitted rest pose is embedded (one
//! correction per joint, [`embed`]) and every joint that the embedding leaves outside the body,
//! or nearer its surface than [`MARGIN_CELLS`] cells, has its target moved inward up the
//! distance field (or, where the body is too thin for that, drawn back along its bone); the
//! embedding is made again, and so on for a few rounds: a joint whose parent
//! has several children cannot always be put where its target is, but the parent's correction
//! leans towards the moved target.

use glam::DVec3;

use super::body::section;
use super::distance::MARGIN_CELLS;
use super::embed::{embed, Embedding};
use super::placement::Scene;
use crate::model::motion::{Bvh, NodeKind};

/// Rounds of push and embed at most.
const ROUNDS: usize = 6;

/// The fitted rest pose from the placement's `targets`, refined.
pub fn refine(scene: &Scene, bvh: &Bvh, mut targets: Vec<DVec3>) -> Embedding {
    centre_chains(scene, &mut targets);
    let cell = scene.interior.grid.cell;
    let margin = MARGIN_CELLS * cell;
    let mut embedding = embed(bvh, scene.source, &targets);
    // A body without a head: the head's joints stay above it, where the placement put them.
    let mut outside_body = vec![false; bvh.nodes.len()];
    if scene.open_neck {
        for &n in &scene.person.head {
            outside_body[n] = true;
        }
    }
    for _ in 0..ROUNDS {
        let mut moved = false;
        for (n, node) in bvh.nodes.iter().enumerate() {
            if node.kind == NodeKind::EndSite || outside_body[n] {
                continue;
            }
            let at = embedding.positions[n];
            if scene.field.sample(at) < margin {
                let mut inward = push_inside(scene, at, 2.0 * margin);
                if let Some(parent) = node.parent.filter(|_| scene.field.sample(inward) < margin) {
                    inward = towards(scene, inward, embedding.positions[parent], margin);
                }
                targets[n] += inward - at;
                moved = true;
            }
        }
        if !moved {
            break;
        }
        embedding = embed(bvh, scene.source, &targets);
    }
    embedding
}

/// `p` moved up the distance field in half-cell steps until it is `depth` inside (or no deeper
/// place is near).
fn push_inside(scene: &Scene, mut p: DVec3, depth: f64) -> DVec3 {
    let step = 0.5 * scene.interior.grid.cell;
    for _ in 0..64 {
        if scene.field.sample(p) >= depth {
            break;
        }
        let up = scene.field.gradient(p).normalize_or_zero();
        if up == DVec3::ZERO {
            break;
        }
        p += step * up;
    }
    p
}

/// The first point from `p` towards `parent`, in tenths of the way, that is `depth` inside: a
/// joint in a part of the body too thin for the margin (a finger's tip) drawn back along its
/// bone; nine tenths of the way if none is.
fn towards(scene: &Scene, p: DVec3, parent: DVec3, depth: f64) -> DVec3 {
    (1..10)
        .map(|k| p.lerp(parent, k as f64 / 10.0))
        .find(|&q| scene.field.sample(q) >= depth)
        .unwrap_or_else(|| p.lerp(parent, 0.9))
}

/// How far across the chain (in radii of the body at the joint) the cut that centres a joint
/// reaches.
const CUT_RADII: f64 = 2.5;

/// The joints strictly between the pelvis and the chest, and between the chest and the head,
/// moved to the centroid of the body's cut across their chain.
fn centre_chains(scene: &Scene, targets: &mut [DVec3]) {
    let person = scene.person;
    let src = scene.source;
    let spine = src
        .path_down(person.pelvis, person.chest)
        .unwrap_or_default();
    for chain in [spine, person.neck.clone()] {
        if chain.len() < 3 {
            continue;
        }
        let (first, last) = (targets[chain[0]], targets[chain[chain.len() - 1]]);
        let along = (last - first).normalize_or_zero();
        if along == DVec3::ZERO {
            continue;
        }
        for &n in &chain[1..chain.len() - 1] {
            // Within a few radii of the body there: a neck at the shoulders' height must not
            // be pulled towards an arm.
            let radius = scene.field.sample(targets[n]).max(scene.interior.grid.cell);
            if let Some(cut) = section(scene.interior, targets[n], along, CUT_RADII * radius) {
                // Only across the chain: the joint keeps its height along it.
                let shift = cut.centroid - targets[n];
                targets[n] += shift - shift.dot(along) * along;
            }
        }
    }
}
