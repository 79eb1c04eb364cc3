//! The motion moved onto the fitted rest pose (spec §13). With `Y` the one turn about the
//! vertical that faces the skeleton the way the mesh faces and `C_j` each joint's correction
//! (the inverse of [`Embedding::turns`]: it takes the fitted rest directions of the joint's
//! children back to the skeleton's, turned), the fitted joint's world rotation in every frame is
//! `Y · Q_j(t) · Y⁻¹ · C_j`, `Q_j(t)` the source's. Every fitted bone then points where the
//! turned source bone points, and turns about itself as the source bone does. Its own channels
//! hold the local rotation `C_p⁻¹ · Y R_j(t) Y⁻¹ · C_j` (p the parent). The root's translation
//! is turned by `Y` and scaled by the ratio of the fitted to the source leg length; a joint
//! below the root with translation channels has them turned into the fitted parent's frame and
//! scaled with its bone.

use glam::{DQuat, DVec3};

use super::embed::Embedding;
use super::euler::{decompose, rotation_axes};
use crate::model::motion::Bvh;
use crate::model::skeleton::local_rotation;

/// `bvh` with the fitted rest pose of `embedding` and its motion moved onto it. `turn` is the
/// turn about the vertical; `translation_scale` the ratio of leg lengths.
pub fn retarget(bvh: &Bvh, embedding: &Embedding, turn: DQuat, translation_scale: f64) -> Bvh {
    let mut fitted = bvh.clone();
    for (i, node) in fitted.nodes.iter_mut().enumerate() {
        node.offset = match node.parent {
            Some(p) => embedding.positions[i] - embedding.positions[p],
            None => embedding.positions[i],
        };
    }
    let corrections: Vec<DQuat> = embedding.turns.iter().map(|t| t.inverse()).collect();
    let bone_scale: Vec<f64> = (0..bvh.nodes.len())
        .map(|i| {
            let (from, to) = (
                bvh.nodes[i].offset.length(),
                fitted.nodes[i].offset.length(),
            );
            if bvh.nodes[i].parent.is_some() && from > 0.0 {
                to / from
            } else {
                translation_scale
            }
        })
        .collect();
    let count = bvh.channel_count;
    let mut previous = vec![0.0; count];
    for f in 0..bvh.frame_count {
        let row = retarget_row(
            bvh,
            bvh.frame(f),
            &corrections,
            &bone_scale,
            turn,
            &previous,
        );
        fitted.motion[f * count..(f + 1) * count].copy_from_slice(&row);
        previous = row;
    }
    fitted
}

/// One frame's channel values for the fitted skeleton, each rotation near `previous`.
fn retarget_row(
    bvh: &Bvh,
    values: &[f64],
    corrections: &[DQuat],
    bone_scale: &[f64],
    turn: DQuat,
    previous: &[f64],
) -> Vec<f64> {
    let mut row = values.to_vec();
    for (i, node) in bvh.nodes.iter().enumerate() {
        if node.channels.is_empty() {
            continue;
        }
        let parent_correction = node.parent.map_or(DQuat::IDENTITY, |p| corrections[p]);
        let first = node.first_channel;
        let own = &values[first..first + node.channels.len()];
        // The position channels alone (the OFFSET is the fitted skeleton's own).
        let mut translation = DVec3::ZERO;
        for (&channel, &value) in node.channels.iter().zip(own) {
            if !channel.is_rotation() {
                translation[channel.axis()] += value;
            }
        }
        let local: DQuat = local_rotation(node, own);
        let fitted_local =
            parent_correction.inverse() * turn * local * turn.inverse() * corrections[i];
        let fitted_translation =
            bone_scale[i] * (parent_correction.inverse() * (turn * translation));
        let was: Vec<f64> = node
            .channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.is_rotation())
            .map(|(k, _)| previous[first + k])
            .collect();
        let mut rotations =
            decompose(fitted_local, &rotation_axes(&node.channels), &was).into_iter();
        for (k, channel) in node.channels.iter().enumerate() {
            row[first + k] = if channel.is_rotation() {
                rotations.next().expect("one angle per rotation channel")
            } else {
                fitted_translation[channel.axis()]
            };
        }
    }
    row
}
