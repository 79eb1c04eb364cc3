//! The default figure's skeleton in its rest pose (a T-pose) and its marching motion.

use std::f64::consts::TAU;

use glam::DVec3;

use super::{FRAME_COUNT, FRAME_TIME};
use crate::model::motion::{Bvh, Channel, Node, NodeKind};

/// Frames per marching step cycle (left and right leg each lifted once): two seconds.
const STEP_CYCLE: usize = 240;

const ROTATION_ZYX: [Channel; 3] = [Channel::Zrotation, Channel::Yrotation, Channel::Xrotation];
const ROOT_CHANNELS: [Channel; 6] = [
    Channel::Xposition,
    Channel::Yposition,
    Channel::Zposition,
    Channel::Zrotation,
    Channel::Yrotation,
    Channel::Xrotation,
];

/// Node indices of the joints the motion and the body refer to; `[left, right]` pairs.
pub(super) struct Joints {
    pub hips: usize,
    pub up_leg: [usize; 2],
    pub leg: [usize; 2],
    pub foot: [usize; 2],
    pub toe: [usize; 2],
    pub toe_end: [usize; 2],
    pub spine: usize,
    pub chest: usize,
    pub neck: usize,
    pub head: usize,
    pub collar: [usize; 2],
    pub arm: [usize; 2],
    pub fore_arm: [usize; 2],
    pub hand: [usize; 2],
    pub hand_end: [usize; 2],
}

/// Nodes in depth-first order of the text (spec §2), as the reader would produce them.
struct SkeletonBuilder {
    nodes: Vec<Node>,
    channel_count: usize,
}

impl SkeletonBuilder {
    fn add(&mut self, parent: Option<usize>, name: &str, offset: [f64; 3]) -> usize {
        let (kind, channels): (NodeKind, &[Channel]) = match parent {
            None => (NodeKind::Root, &ROOT_CHANNELS),
            Some(_) if name.is_empty() => (NodeKind::EndSite, &[]),
            Some(_) => (NodeKind::Joint, &ROTATION_ZYX),
        };
        self.nodes.push(Node {
            kind,
            name: name.to_string(),
            parent,
            offset: DVec3::from_array(offset),
            channels: channels.to_vec(),
            first_channel: self.channel_count,
            line: 0,
        });
        self.channel_count += channels.len();
        self.nodes.len() - 1
    }
}

/// The hierarchy in its rest pose (every channel zero: a T-pose), with an empty motion.
pub(super) fn skeleton() -> (Bvh, Joints) {
    let mut b = SkeletonBuilder {
        nodes: Vec::new(),
        channel_count: 0,
    };
    let hips = b.add(None, "Hips", [0.0, 9.0, 0.0]);
    let [up_leg, leg, foot, toe, toe_end] = add_legs(&mut b, hips);
    let spine = b.add(Some(hips), "Spine", [0.0, 1.2, 0.0]);
    let chest = b.add(Some(spine), "Chest", [0.0, 1.4, 0.0]);
    let neck = b.add(Some(chest), "Neck", [0.0, 1.8, 0.0]);
    let head = b.add(Some(neck), "Head", [0.0, 0.9, 0.0]);
    b.add(Some(head), "", [0.0, 2.2, 0.0]);
    let [collar, arm, fore_arm, hand, hand_end] = add_arms(&mut b, chest);
    let bvh = Bvh {
        nodes: b.nodes,
        channel_count: b.channel_count,
        frame_time: FRAME_TIME,
        motion: Vec::new(),
        frame_count: 0,
    };
    let joints = Joints {
        hips,
        up_leg,
        leg,
        foot,
        toe,
        toe_end,
        spine,
        chest,
        neck,
        head,
        collar,
        arm,
        fore_arm,
        hand,
        hand_end,
    };
    (bvh, joints)
}

/// Both legs under the hips, left then right, each from the hip to the tip of the toes:
/// `[up_leg, leg, foot, toe, toe_end]`, each `[left, right]`.
fn add_legs(b: &mut SkeletonBuilder, hips: usize) -> [[usize; 2]; 5] {
    let mut up_leg = [0; 2];
    let mut leg = [0; 2];
    let mut foot = [0; 2];
    let mut toe = [0; 2];
    let mut toe_end = [0; 2];
    for (side, prefix) in ["Left", "Right"].into_iter().enumerate() {
        // The figure faces +Z with +Y up, so its left is +X.
        let x = if side == 0 { 1.05 } else { -1.05 };
        up_leg[side] = b.add(Some(hips), &format!("{prefix}UpLeg"), [x, -0.4, 0.0]);
        leg[side] = b.add(
            Some(up_leg[side]),
            &format!("{prefix}Leg"),
            [0.0, -3.9, 0.0],
        );
        foot[side] = b.add(Some(leg[side]), &format!("{prefix}Foot"), [0.0, -3.85, 0.0]);
        toe[side] = b.add(
            Some(foot[side]),
            &format!("{prefix}ToeBase"),
            [0.0, -0.5, 1.35],
        );
        toe_end[side] = b.add(Some(toe[side]), "", [0.0, 0.0, 0.6]);
    }
    [up_leg, leg, foot, toe, toe_end]
}

/// Both arms under the chest, left then right, each from the shoulder to the tip of the hand:
/// `[collar, arm, fore_arm, hand, hand_end]`, each `[left, right]`.
fn add_arms(b: &mut SkeletonBuilder, chest: usize) -> [[usize; 2]; 5] {
    let mut collar = [0; 2];
    let mut arm = [0; 2];
    let mut fore_arm = [0; 2];
    let mut hand = [0; 2];
    let mut hand_end = [0; 2];
    for (side, prefix) in ["Left", "Right"].into_iter().enumerate() {
        let s = if side == 0 { 1.0 } else { -1.0 };
        collar[side] = b.add(
            Some(chest),
            &format!("{prefix}Shoulder"),
            [0.45 * s, 1.4, 0.0],
        );
        arm[side] = b.add(
            Some(collar[side]),
            &format!("{prefix}Arm"),
            [1.55 * s, 0.0, 0.0],
        );
        fore_arm[side] = b.add(
            Some(arm[side]),
            &format!("{prefix}ForeArm"),
            [2.9 * s, 0.0, 0.0],
        );
        hand[side] = b.add(
            Some(fore_arm[side]),
            &format!("{prefix}Hand"),
            [2.6 * s, 0.0, 0.0],
        );
        hand_end[side] = b.add(Some(hand[side]), "", [1.0 * s, 0.0, 0.0]);
    }
    [collar, arm, fore_arm, hand, hand_end]
}

/// Rounds to `decimals` places, so the text is short and the same on every machine.
pub(super) fn round_to(value: f64, decimals: i32) -> f64 {
    let scale = 10f64.powi(decimals);
    let rounded = (value * scale).round() / scale;
    // No "-0" in the files.
    if rounded == 0.0 {
        0.0
    } else {
        rounded
    }
}

/// Marching in place (see the module docs). Angles in degrees, channel order Z, Y, X.
///
/// Signs, worked out for the T-pose (left arm along +X, legs along −Y, facing +Z): a negative
/// X rotation swings a leg forward; a positive one bends the knee back; a negative Z rotation
/// lowers the left arm (positive the right); then a positive Y rotation swings both arms'
/// ends backward on the left and forward on the right; the elbow bends the forearm forward
/// with a negative (left) or positive (right) Y rotation, and its X rotation twists the forearm
/// about its own axis (X is applied first, spec §3).
pub(super) fn fill_motion(bvh: &mut Bvh, j: &Joints) {
    let count = bvh.channel_count;
    bvh.frame_count = FRAME_COUNT;
    bvh.motion = vec![0.0; FRAME_COUNT * count];
    for f in 0..FRAME_COUNT {
        // Step phase (two cycles per clip) and twist phase (one cycle per clip).
        let step = TAU * f as f64 / STEP_CYCLE as f64;
        let twist = TAU * f as f64 / FRAME_COUNT as f64;
        let (step_sin, twist_sin) = (step.sin(), twist.sin());
        // sin² of the step phase: 0 with both feet down, 1 with one knee at the top.
        let bob = 0.5 - 0.5 * (2.0 * step).cos();
        let row = &mut bvh.motion[f * count..(f + 1) * count];
        let mut set = |node: usize, values: &[f64]| {
            let first = bvh.nodes[node].first_channel;
            for (k, &v) in values.iter().enumerate() {
                row[first + k] = round_to(v, 4);
            }
        };
        // Weight shifts over the standing leg; the hips rise a little at each lifted knee.
        set(
            j.hips,
            &[
                -0.15 * step_sin,
                0.1 * bob,
                0.0,
                3.0 * step_sin,
                6.0 * step_sin,
                0.0,
            ],
        );
        for side in 0..2 {
            let s = if side == 0 { 1.0 } else { -1.0 };
            // The left leg lifts while sin > 0, the right while sin < 0; smooth (C¹) lifts.
            let lift = (s * step_sin).max(0.0).powi(2);
            set(j.up_leg[side], &[0.0, 0.0, -75.0 * lift]);
            set(j.leg[side], &[0.0, 0.0, 5.0 + 85.0 * lift]);
            set(j.foot[side], &[0.0, 0.0, -5.0 + 15.0 * lift]);
            set(j.toe[side], &[0.0, 0.0, -10.0 * lift]);

            // Each arm swings forward while the other side's knee is up.
            let forward = 0.5 - 0.5 * s * step_sin;
            set(j.collar[side], &[s * 4.0 * bob, 0.0, 0.0]);
            set(j.arm[side], &[-s * 68.0, 35.0 * step_sin, 0.0]);
            set(
                j.fore_arm[side],
                &[0.0, -s * (25.0 + 60.0 * forward), s * 90.0 * twist_sin],
            );
            set(j.hand[side], &[s * 12.0 * (2.0 * step).sin(), 0.0, 0.0]);
        }
        // The spine twists ±90° in all, half at each joint; the neck and head turn back 60°.
        set(
            j.spine,
            &[0.0, 45.0 * twist_sin, 4.0 + 2.0 * (2.0 * step).sin()],
        );
        set(j.chest, &[3.0 * step_sin, 45.0 * twist_sin, 0.0]);
        set(j.neck, &[0.0, -30.0 * twist_sin, -2.0]);
        set(j.head, &[0.0, -30.0 * twist_sin, 5.0 * (2.0 * step).sin()]);
    }
}
