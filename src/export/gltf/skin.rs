//! The skin: which nodes are joints, which joints each vertex keeps with which weights, and
//! where that goes in the file (`JOINTS_n`/`WEIGHTS_n` and the inverse bind matrices).
//!
//! Bone b (p → c) moves rigidly with p (§3), so its weight goes to joint p and the weights of
//! bones sharing a parent add up. glTF's joint matrix `G_p(t) · IBM_p` with
//! `IBM_p = G_p(rest)⁻¹` is then exactly §3's `M_b(t)`, and glTF's skinning is §7's linear
//! blend. The choice of each vertex's joints is [`joint_weights`]; writing them is
//! [`push_joint_sets`].

use std::collections::BTreeMap;

use rayon::prelude::*;

use super::buffer::BufferBuilder;
use super::json::ARRAY_BUFFER;
use super::{Limit, RiggedFigure};

/// A vertex keeps at most this many joints (SPEC §12): sets of four, `JOINTS_0`/`WEIGHTS_0`,
/// then `JOINTS_1`/`WEIGHTS_1` when any vertex needs more than four. Blender reads every set
/// (scripts/blender_gltf_check.py; with 12 it reads `JOINTS_2` as well); some engines read only
/// the first (three.js's loader, for one). On person-tiny eight is not enough for §12's 1e-3
/// of the height (docs/gltf.md): twelve would be.
pub const MAX_JOINTS_PER_VERTEX: usize = 8;

/// A vertex drops its smallest joint weights as long as together they sum to at most this,
/// then is renormalised (SPEC §12). Heat-diffusion weights never reach zero, and a joint that
/// carries 1e-5 of a vertex only costs a slot.
pub const JOINT_WEIGHT_PRUNE_TOTAL: f64 = 1e-4;

/// A vertex's joints and weights as the file stores them: `slots` per vertex (4 or 8), the
/// heaviest first, unused slots joint 0 with weight 0; each vertex's f32 weights sum to 1 to
/// within f32 rounding of the heaviest.
#[derive(Clone, Debug, PartialEq)]
pub struct JointWeights {
    pub slots: usize,
    /// `slots` joint indices per vertex (indices into the skin's joint list).
    pub joints: Vec<u16>,
    pub weights: Vec<f32>,
}

/// The skin's joints: the nodes that are the parent end of a bone, in node order, and the
/// joint of every bone (its parent's).
#[derive(Clone, Debug, PartialEq)]
pub struct Joints {
    pub nodes: Vec<usize>,
    pub of_bone: Vec<u16>,
}

impl Joints {
    pub fn new(figure: &RiggedFigure) -> Result<Joints, Limit> {
        let bones = &figure.skeleton.bones;
        let mut is_joint = vec![false; figure.bvh.nodes.len()];
        for bone in bones {
            is_joint[bone.parent] = true;
        }
        let nodes: Vec<usize> = (0..is_joint.len()).filter(|&n| is_joint[n]).collect();
        if nodes.len() > usize::from(u16::MAX) + 1 {
            return Err(Limit(format!(
                "the skeleton has {} joints; a glTF skin holds at most 65536",
                nodes.len()
            )));
        }
        let mut joint_of_node = vec![0u16; is_joint.len()];
        for (joint, &node) in nodes.iter().enumerate() {
            joint_of_node[node] = joint as u16;
        }
        let of_bone = bones
            .iter()
            .map(|bone| joint_of_node[bone.parent])
            .collect();
        Ok(Joints { nodes, of_bone })
    }
}

/// Each vertex's weights per joint (W summed over the bones of each joint), cut as §12 says:
/// heaviest first, the smallest dropped while together they stay within
/// [`JOINT_WEIGHT_PRUNE_TOTAL`], at most [`MAX_JOINTS_PER_VERTEX`] kept, renormalised to sum 1.
/// Weights ≤ 0 are dropped first (glTF has no negative weights; the rig's are ≥ 0 but for
/// rounding). The sum is made 1 in f32 as stored: the heaviest weight is 1 minus the others'
/// f32 values. A vertex with no positive weight (not possible from the rig, whose rows sum to
/// 1) goes with the parent joint of its closest bone.
pub fn joint_weights(figure: &RiggedFigure, joints: &Joints) -> JointWeights {
    const K: usize = MAX_JOINTS_PER_VERTEX;
    // Vertices per task: W's columns are read a chunk at a time, and person-small's 3561
    // vertices are four tasks for the two cores.
    const CHUNK: usize = 1024;
    let rig = &figure.rig;
    let (v, b) = (rig.vertex_count, rig.bone_count);
    let joint_count = joints.nodes.len();
    let mut kept_joints = vec![[0u16; K]; v];
    let mut kept_weights = vec![[0f32; K]; v];
    let most = kept_joints
        .par_chunks_mut(CHUNK)
        .zip(kept_weights.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(chunk, (out_joints, out_weights))| {
            let (first, len) = (chunk * CHUNK, out_joints.len());
            // The chunk's joint sums, joint after joint: each bone's column of W (column-major)
            // is added to its joint's row in one contiguous pass.
            let mut sums = vec![0f64; joint_count * len];
            for j in 0..b {
                let column = &rig.weights[j * v + first..j * v + first + len];
                let joint = usize::from(joints.of_bone[j]);
                for (sum, &w) in sums[joint * len..(joint + 1) * len].iter_mut().zip(column) {
                    *sum += w;
                }
            }
            let mut row: Vec<(u16, f64)> = Vec::with_capacity(joint_count);
            let mut most = 0;
            for (k, (slot_joints, slot_weights)) in out_joints
                .iter_mut()
                .zip(out_weights.iter_mut())
                .enumerate()
            {
                row.clear();
                row.extend((0..joint_count).filter_map(|joint| {
                    let w = sums[joint * len + k];
                    (w > 0.0).then_some((joint as u16, w))
                }));
                let kept = cut_row(&mut row);
                if kept == 0 {
                    let closest = rig
                        .closest
                        .row(first + k)
                        .first()
                        .map_or(0, |&b| b as usize);
                    row.clear();
                    row.push((joints.of_bone.get(closest).copied().unwrap_or(0), 1.0));
                }
                let row = &row[..kept.max(1)];
                let total: f64 = row.iter().map(|&(_, w)| w).sum();
                let mut rest = 0.0;
                for (slot, &(joint, w)) in row.iter().enumerate().skip(1) {
                    let w = (w / total) as f32;
                    slot_joints[slot] = joint;
                    slot_weights[slot] = w;
                    rest += f64::from(w);
                }
                slot_joints[0] = row[0].0;
                slot_weights[0] = (1.0 - rest) as f32;
                most = most.max(row.len());
            }
            most
        })
        .max()
        .unwrap_or(0);
    // Whole sets of four: 4 when no vertex needs more, else 8.
    let slots = most.div_ceil(4).max(1) * 4;
    let (mut joints_out, mut weights_out) =
        (Vec::with_capacity(v * slots), Vec::with_capacity(v * slots));
    for (j, w) in kept_joints.iter().zip(&kept_weights) {
        joints_out.extend_from_slice(&j[..slots]);
        weights_out.extend_from_slice(&w[..slots]);
    }
    JointWeights {
        slots,
        joints: joints_out,
        weights: weights_out,
    }
}

/// Orders the first entries of `row` (joint, weight > 0) heaviest first (ties by joint) and
/// returns how many of them are kept: the smallest dropped while together they stay within
/// [`JOINT_WEIGHT_PRUNE_TOTAL`] (never the last one), then at most [`MAX_JOINTS_PER_VERTEX`].
/// Only the heaviest eight need an order: when the rest sum to more than the allowance, the
/// dropping stops among them and the cut keeps the eight; otherwise all of them go and the
/// dropping goes on among the eight.
fn cut_row(row: &mut [(u16, f64)]) -> usize {
    const K: usize = MAX_JOINTS_PER_VERTEX;
    let heavier = |a: &(u16, f64), b: &(u16, f64)| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0));
    let mut dropped = 0.0;
    if row.len() > K {
        row.select_nth_unstable_by(K - 1, heavier);
        dropped = row[K..].iter().map(|&(_, w)| w).sum();
        if dropped > JOINT_WEIGHT_PRUNE_TOTAL {
            row[..K].sort_unstable_by(heavier);
            return K;
        }
    }
    let top = row.len().min(K);
    row[..top].sort_unstable_by(heavier);
    let mut kept = top;
    while kept > 1 && dropped + row[kept - 1].1 <= JOINT_WEIGHT_PRUNE_TOTAL {
        dropped += row[kept - 1].1;
        kept -= 1;
    }
    kept
}

/// `JOINTS_n`/`WEIGHTS_n` for each set of four slots of `weights` (n = 0, 1, …), appended to
/// `buffer` and named in `attributes`: joint indices as u8 when the skin has at most 256
/// joints, else u16; weights as f32.
pub fn push_joint_sets(
    weights: &JointWeights,
    joints: &Joints,
    vertex_count: usize,
    buffer: &mut BufferBuilder,
    attributes: &mut BTreeMap<String, usize>,
) {
    let slots = weights.slots;
    for set in 0..slots / 4 {
        let columns = |v: usize| set * 4 + v * slots..set * 4 + v * slots + 4;
        let joint_values: Vec<u16> = (0..vertex_count)
            .flat_map(|v| weights.joints[columns(v)].iter().copied())
            .collect();
        let joint_accessor = if joints.nodes.len() <= 256 {
            let bytes: Vec<u8> = joint_values.iter().map(|&j| j as u8).collect();
            buffer.push(&bytes, 4, Some(ARRAY_BUFFER), false)
        } else {
            buffer.push(&joint_values, 4, Some(ARRAY_BUFFER), false)
        };
        let weight_values: Vec<f32> = (0..vertex_count)
            .flat_map(|v| weights.weights[columns(v)].iter().copied())
            .collect();
        let weight_accessor = buffer.push(&weight_values, 4, Some(ARRAY_BUFFER), false);
        attributes.insert(format!("JOINTS_{set}"), joint_accessor);
        attributes.insert(format!("WEIGHTS_{set}"), weight_accessor);
    }
}

/// The skin's inverse bind matrices, one per joint, appended to `buffer`; returns their
/// accessor. `G_p(rest)⁻¹` is a translation (the rest pose has no rotation), in column-major
/// order.
pub fn push_inverse_bind_matrices(
    figure: &RiggedFigure,
    joints: &Joints,
    buffer: &mut BufferBuilder,
) -> usize {
    let mut inverse_bind = Vec::with_capacity(16 * joints.nodes.len());
    for &node in &joints.nodes {
        let matrix = figure.skeleton.rest_world_inverse[node];
        inverse_bind.extend(matrix.to_cols_array().iter().map(|&x| x as f32));
    }
    buffer.push(&inverse_bind, 16, None, false)
}
