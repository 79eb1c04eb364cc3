//! The skin: which nodes are joints, which joints each vertex keeps with which weights, and
//! where that goes in the file (`JOINTS_n`/`WEIGHTS_n` and the inverse bind matrices).
//!
//! Bone b (p → c) moves rigidly with p (§3), so its weight goes to joint p and the weights of
//! bones sharing a parent add up. glTF's joint matrix `G_p(t) · IBM_p` with
//! `IBM_p = G_p(rest)⁻¹` is then exactly §3's `M_b(t)`, and glTF's skinning is §7's linear
//! blend. Each vertex's joints and weights come chosen (`skinning::influences`, spec §12);
//! [`joint_weights`] lays them out in sets of four and [`push_joint_sets`] writes them.

use std::collections::BTreeMap;

use rayon::prelude::*;

use super::buffer::BufferBuilder;
use super::json::ARRAY_BUFFER;
use super::{Limit, RiggedFigure};
use crate::skinning::influences::Reduced;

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

/// The skin's joints: the nodes at the parent end of a bone, in node order, as the reduction
/// numbered them (`skinning::influences::Joints`, whose indices the weights use); a skin's
/// joint indices are u16, so at most 65536.
pub fn skin_joints<'a>(figure: &RiggedFigure<'a>) -> Result<&'a [usize], Limit> {
    let nodes = &figure.influences.joints.nodes;
    if nodes.len() > usize::from(u16::MAX) + 1 {
        return Err(Limit(format!(
            "the skeleton has {} joints; a glTF skin holds at most 65536",
            nodes.len()
        )));
    }
    Ok(nodes)
}

/// The reduced weights (`skinning::influences`) in the file's layout: sets of four slots a
/// vertex, one set when no vertex uses more than four joints, else two; each vertex's used
/// slots heaviest first, the others joint 0 with weight 0. The joints are numbered as
/// [`skin_joints`] lists them.
pub fn joint_weights(reduced: &Reduced) -> JointWeights {
    let slots = if reduced.most_used() <= 4 { 4 } else { 8 };
    let v = reduced.vertex_count();
    let (mut joints, mut weights) = (vec![0u16; v * slots], vec![0f32; v * slots]);
    joints
        .par_chunks_mut(slots)
        .zip(weights.par_chunks_mut(slots))
        .enumerate()
        .for_each(|(i, (joints, weights))| {
            for (slot, (joint, w)) in reduced.row(i).enumerate() {
                joints[slot] = joint as u16;
                weights[slot] = w;
            }
        });
    JointWeights {
        slots,
        joints,
        weights,
    }
}

/// `JOINTS_n`/`WEIGHTS_n` for each set of four slots of `weights` (n = 0, 1, …), appended to
/// `buffer`, one accessor of each for each run of vertices in `ranges` (a primitive's), named
/// in that primitive's `attributes`: joint indices as u8 when the skin has at most 256
/// joints, else u16; weights as f32.
pub fn push_joint_sets(
    weights: &JointWeights,
    joints: &[usize],
    vertex_count: usize,
    ranges: &[std::ops::Range<usize>],
    buffer: &mut BufferBuilder,
    attributes: &mut [BTreeMap<String, usize>],
) {
    let slots = weights.slots;
    for set in 0..slots / 4 {
        let columns = |v: usize| set * 4 + v * slots..set * 4 + v * slots + 4;
        let joint_values: Vec<u16> = (0..vertex_count)
            .flat_map(|v| weights.joints[columns(v)].iter().copied())
            .collect();
        let joint_accessors = if joints.len() <= 256 {
            let bytes: Vec<u8> = joint_values.iter().map(|&j| j as u8).collect();
            buffer.push_ranges(&bytes, 4, Some(ARRAY_BUFFER), false, ranges)
        } else {
            buffer.push_ranges(&joint_values, 4, Some(ARRAY_BUFFER), false, ranges)
        };
        let weight_values: Vec<f32> = (0..vertex_count)
            .flat_map(|v| weights.weights[columns(v)].iter().copied())
            .collect();
        let weight_accessors =
            buffer.push_ranges(&weight_values, 4, Some(ARRAY_BUFFER), false, ranges);
        for ((attributes, j), w) in attributes
            .iter_mut()
            .zip(joint_accessors)
            .zip(weight_accessors)
        {
            attributes.insert(format!("JOINTS_{set}"), j);
            attributes.insert(format!("WEIGHTS_{set}"), w);
        }
    }
}

/// The skin's inverse bind matrices, one per joint, appended to `buffer`; returns their
/// accessor. `G_p(rest)⁻¹` is a translation (the rest pose has no rotation), in column-major
/// order.
pub fn push_inverse_bind_matrices(
    figure: &RiggedFigure,
    joints: &[usize],
    buffer: &mut BufferBuilder,
) -> usize {
    let mut inverse_bind = Vec::with_capacity(16 * joints.len());
    for &node in joints {
        let matrix = figure.skeleton.rest_world_inverse[node];
        inverse_bind.extend(matrix.to_cols_array().iter().map(|&x| x as f32));
    }
    buffer.push(&inverse_bind, 16, None, false)
}
