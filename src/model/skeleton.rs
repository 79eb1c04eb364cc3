//! The skeleton as the rig and the skinning see it: bones numbered as spec §2, rest pose and
//! forward kinematics as §3.

use std::ops::Mul;

use glam::{DMat4, DQuat, DVec3};

use crate::model::motion::{Bvh, Channel, Node};

/// Bone b (0-based here, b + 1 in files): the segment from its parent node's rest position to
/// its child node's rest position. It moves rigidly with the parent node (§3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bone {
    pub parent: usize,
    pub child: usize,
    pub head: DVec3,
    pub tail: DVec3,
}

/// Bones and rest pose of a BVH skeleton.
#[derive(Clone, Debug)]
pub struct Skeleton {
    pub bones: Vec<Bone>,
    /// World transform of every node in the rest pose (every channel zero).
    pub rest_world: Vec<DMat4>,
    /// Inverse of `rest_world` (rest-pose transforms are translations, so this is exact).
    pub rest_world_inverse: Vec<DMat4>,
}

impl Skeleton {
    /// Bones in depth-first order of their child node (§2): with one ROOT, B = nodes − 1.
    pub fn new(bvh: &Bvh) -> Skeleton {
        let rest_world = world_transforms(bvh, None);
        let rest_world_inverse = rest_world
            .iter()
            .map(|m| {
                // The rest pose has no rotation: the inverse is the negated translation,
                // computed exactly rather than by a general 4×4 inversion.
                DMat4::from_translation(-m.w_axis.truncate())
            })
            .collect();
        let bones = bvh
            .nodes
            .iter()
            .enumerate()
            .filter_map(|(child, node)| {
                node.parent.map(|parent| Bone {
                    parent,
                    child,
                    head: rest_world[parent].w_axis.truncate(),
                    tail: rest_world[child].w_axis.truncate(),
                })
            })
            .collect();
        Skeleton {
            bones,
            rest_world,
            rest_world_inverse,
        }
    }

    /// Rest position of every node.
    pub fn rest_positions(&self) -> Vec<DVec3> {
        self.rest_world
            .iter()
            .map(|m| m.w_axis.truncate())
            .collect()
    }

    /// `M_b(t) = G_p(t) · G_p(rest)⁻¹` for every bone b with parent node p (§3), given the
    /// world transforms of the nodes at t.
    pub fn bone_transforms(&self, world: &[DMat4]) -> Vec<DMat4> {
        self.bones
            .iter()
            .map(|bone| world[bone.parent] * self.rest_world_inverse[bone.parent])
            .collect()
    }

    /// Bone transforms at motion frame `frame`, or at the rest pose for `None` (identities).
    pub fn bone_transforms_at(&self, bvh: &Bvh, frame: Option<usize>) -> Vec<DMat4> {
        let values = frame.map(|f| bvh.frame(f));
        self.bone_transforms(&world_transforms(bvh, values))
    }
}

/// World transform of every node for one row of channel values (`None`: rest pose, all zero).
/// Local = `T(`[`local_translation`]`) · `[`local_rotation`] (§3); world = parent world · local.
pub fn world_transforms(bvh: &Bvh, values: Option<&[f64]>) -> Vec<DMat4> {
    let mut world: Vec<DMat4> = Vec::with_capacity(bvh.nodes.len());
    for node in &bvh.nodes {
        let (translation, rotation) = match values {
            Some(row) => {
                let own = node.values(row);
                (local_translation(node, own), local_rotation(node, own))
            }
            None => (node.offset, DMat4::IDENTITY),
        };
        let local = DMat4::from_translation(translation) * rotation;
        // Nodes come in depth-first order, so the parent is already done.
        let g = match node.parent {
            Some(p) => world[p] * local,
            None => local,
        };
        world.push(g);
    }
    world
}

/// A form §3's local rotation can be built in: a matrix for the world transforms, a
/// quaternion for glTF's keys. Both multiply the same axis rotations in the same order.
pub trait AxisRotation: Copy + Mul<Output = Self> {
    const IDENTITY: Self;
    /// The rotation by `radians` about the axis of the rotation channel `channel`.
    fn about(channel: Channel, radians: f64) -> Self;
}

impl AxisRotation for DMat4 {
    const IDENTITY: Self = DMat4::IDENTITY;
    fn about(channel: Channel, radians: f64) -> Self {
        match channel {
            Channel::Xrotation => DMat4::from_rotation_x(radians),
            Channel::Yrotation => DMat4::from_rotation_y(radians),
            _ => DMat4::from_rotation_z(radians),
        }
    }
}

impl AxisRotation for DQuat {
    const IDENTITY: Self = DQuat::IDENTITY;
    fn about(channel: Channel, radians: f64) -> Self {
        match channel {
            Channel::Xrotation => DQuat::from_rotation_x(radians),
            Channel::Yrotation => DQuat::from_rotation_y(radians),
            _ => DQuat::from_rotation_z(radians),
        }
    }
}

/// The translation of `node`'s local transform (§3) for its own channel values `own`
/// ([`Node::values`]): OFFSET plus its position channels.
pub fn local_translation(node: &Node, own: &[f64]) -> DVec3 {
    let mut translation = node.offset;
    for (&channel, &value) in node.channels.iter().zip(own) {
        if !channel.is_rotation() {
            translation[channel.axis()] += value;
        }
    }
    translation
}

/// The rotation of `node`'s local transform (§3) for its own channel values `own`
/// ([`Node::values`]): the rotations of its rotation channels, in degrees, multiplied in the
/// order the channels are listed (column vectors); the identity for a node without them.
pub fn local_rotation<R: AxisRotation>(node: &Node, own: &[f64]) -> R {
    let mut rotation = R::IDENTITY;
    for (&channel, &degrees) in node.channels.iter().zip(own) {
        if channel.is_rotation() {
            rotation = rotation * R::about(channel, degrees.to_radians());
        }
    }
    rotation
}
