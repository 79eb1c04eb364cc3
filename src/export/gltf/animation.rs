//! The motion as one glTF animation: a `rotation` channel per node with rotation channels
//! (the model's local rotation of §3 as a quaternion, kept on one side of the
//! sphere from frame to frame so LINEAR's slerp takes the short way) and a `translation`
//! channel (OFFSET + position channels) per node with position channels, keys at
//! `k × Frame Time`.

use glam::DQuat;
use rayon::prelude::*;

use super::buffer::BufferBuilder;
use super::json::{AnimationChannel, AnimationJson, Sampler, Target};
use super::Limit;
use crate::io::numfmt::push_f64;
use crate::model::motion::{Bvh, Node};
use crate::model::skeleton::{local_rotation, local_translation};

/// One node's keys, f32 as stored: its rotations (four per frame) when it has rotation
/// channels, its translations (three per frame) when it has position channels.
fn node_keys(bvh: &Bvh, node: &Node) -> (Option<Vec<f32>>, Option<Vec<f32>>) {
    let values = |f: usize| node.values(bvh.frame(f));
    let rotations = node.channels.iter().any(|c| c.is_rotation()).then(|| {
        let mut rotations = Vec::with_capacity(4 * bvh.frame_count);
        let mut previous = DQuat::IDENTITY;
        for f in 0..bvh.frame_count {
            let mut q = local_rotation::<DQuat>(node, values(f)).normalize();
            // q and −q are the same rotation; the one nearer the last key keeps slerp between
            // keys on the short arc.
            if q.dot(previous) < 0.0 {
                q = -q;
            }
            previous = q;
            rotations.extend(q.to_array().map(|x| x as f32));
        }
        rotations
    });
    let translations = node.channels.iter().any(|c| !c.is_rotation()).then(|| {
        let mut translations = Vec::with_capacity(3 * bvh.frame_count);
        for f in 0..bvh.frame_count {
            let t = local_translation(node, values(f));
            translations.extend(t.to_array().map(|x| x as f32));
        }
        translations
    });
    (rotations, translations)
}

/// The motion as one animation (none for a motion without frames or a skeleton without
/// channels).
pub fn animation(
    bvh: &Bvh,
    name: &str,
    buffer: &mut BufferBuilder,
) -> Result<Vec<AnimationJson>, Limit> {
    let animated = bvh.nodes.iter().any(|n| !n.channels.is_empty());
    if bvh.frame_count == 0 || !animated {
        return Ok(Vec::new());
    }
    let times: Vec<f32> = (0..bvh.frame_count)
        .map(|k| (k as f64 * bvh.frame_time) as f32)
        .collect();
    if times.windows(2).any(|t| t[1] <= t[0]) {
        let mut frame_time = String::new();
        push_f64(&mut frame_time, bvh.frame_time);
        return Err(Limit(format!(
            "a Frame Time of {frame_time} s over {} frames gives key times that glTF's f32 cannot tell apart",
            bvh.frame_count
        )));
    }
    let input = buffer.push(&times, 1, None, true);
    let mut channels = Vec::new();
    let mut samplers = Vec::new();
    let mut add = |node: usize, path: &'static str, accessor: usize| {
        samplers.push(Sampler {
            input,
            output: accessor,
            interpolation: "LINEAR",
        });
        channels.push(AnimationChannel {
            sampler: samplers.len() - 1,
            target: Target { node, path },
        });
    };
    // The keys of every node at once (on all cores), then into the buffer in node order.
    let keys: Vec<_> = bvh
        .nodes
        .par_iter()
        .map(|node| node_keys(bvh, node))
        .collect();
    for (n, (rotations, translations)) in keys.iter().enumerate() {
        if let Some(rotations) = rotations {
            let accessor = buffer.push(rotations, 4, None, false);
            add(n, "rotation", accessor);
        }
        if let Some(translations) = translations {
            let accessor = buffer.push(translations, 3, None, false);
            add(n, "translation", accessor);
        }
    }
    Ok(vec![AnimationJson {
        name: name.to_string(),
        channels,
        samplers,
    }])
}
