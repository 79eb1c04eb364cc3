//! Foreign skeletons and how well they fit (spec §13): a mesh's own skeleton changed as a
//! motion library's skeleton differs from it — scale, position, limb lengths, arms down at rest,
//! facing, names, more and fewer joints — and the checks that the fitting undoes it: the
//! fitted joints against the mesh's true ones, every joint inside the mesh, left on the left, and
//! the retargeted motion pointing every bone where the source points it.

#![allow(dead_code)]

use glam::{DMat4, DQuat, DVec3};
use personviewer::fit::euler::{compose, decompose, rotation_axes};
use personviewer::model::mesh::ObjMesh;
use personviewer::model::motion::{Bvh, Channel, Node, NodeKind};
use personviewer::model::skeleton::{world_transforms, Skeleton};

/// The 13 joints every humanoid has, by the names the figure and the course skeleton share.
pub const HUMANOID: [&str; 13] = [
    "LeftUpLeg",
    "RightUpLeg",
    "LeftLeg",
    "RightLeg",
    "LeftFoot",
    "RightFoot",
    "LeftArm",
    "RightArm",
    "LeftForeArm",
    "RightForeArm",
    "LeftHand",
    "RightHand",
    "Head",
];

/// One way a skeleton differs from the mesh's.
#[derive(Clone, Copy, Debug)]
pub enum Change {
    /// Every length times this (centimetres against metres).
    Scale(f64),
    /// The whole skeleton moved.
    Move(DVec3),
    /// The legs' bones times the first, the arms' times the second.
    Limbs(f64, f64),
    /// Both arms lowered by this many degrees at rest, the motion corrected to play the same.
    ArmsDown(f64),
    /// The skeleton (rest and motion) turned about the vertical by this many degrees.
    Facing(f64),
    /// Every joint named `j1`, `j2`, … in order.
    Renamed,
    /// Five fingers of three joints on each hand.
    Fingers,
    /// Hip joints, collars and all but one spine and neck joint taken out.
    Fewer,
    /// Each knee and elbow moved along its limb to this share of the limb's length from the
    /// hip or shoulder (each limb as long as before): a performer's proportions.
    Bends(f64),
    /// The head's joint this many times as far above the neck's.
    Neck(f64),
    /// A twist joint halfway along each thigh (as rigs have for skinning).
    ThighTwists,
}

/// A foreign skeleton: its motion and, for each node, the name it had in the mesh's skeleton.
pub struct Foreign {
    pub bvh: Bvh,
    pub origin: Vec<Option<String>>,
}

impl Foreign {
    /// The node that was `name` in the mesh's skeleton.
    pub fn node(&self, name: &str) -> usize {
        self.origin
            .iter()
            .position(|o| o.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no node came from {name}"))
    }
}

/// `truth` with `changes` applied in order.
pub fn foreign(truth: &Bvh, changes: &[Change]) -> Foreign {
    let mut f = Foreign {
        bvh: truth.clone(),
        origin: truth.nodes.iter().map(|n| Some(n.name.clone())).collect(),
    };
    for &change in changes {
        match change {
            Change::Scale(k) => scale(&mut f.bvh, k),
            Change::Move(v) => f.bvh.nodes[0].offset += v,
            Change::Limbs(legs, arms) => limbs(&mut f, legs, arms),
            Change::ArmsDown(degrees) => arms_down(&mut f, degrees),
            Change::Facing(degrees) => facing(&mut f.bvh, degrees),
            Change::Renamed => rename(&mut f.bvh),
            Change::Fingers => f = fingers(&f),
            Change::Fewer => f = fewer(&f),
            Change::Bends(share) => bends(&mut f, share),
            Change::ThighTwists => f = thigh_twists(&f),
            Change::Neck(k) => {
                let head = f.node("Head");
                f.bvh.nodes[head].offset *= k;
            }
        }
    }
    f
}

fn scale(bvh: &mut Bvh, k: f64) {
    for node in &mut bvh.nodes {
        node.offset *= k;
    }
    for_translations(bvh, |v| *v *= k);
}

/// Calls `change` on every translation channel value of every frame.
fn for_translations(bvh: &mut Bvh, mut change: impl FnMut(&mut f64)) {
    let columns: Vec<usize> = bvh
        .nodes
        .iter()
        .flat_map(|n| {
            n.channels
                .iter()
                .enumerate()
                .filter(|(_, c)| !c.is_rotation())
                .map(move |(k, _)| n.first_channel + k)
        })
        .collect();
    for f in 0..bvh.frame_count {
        for &c in &columns {
            change(&mut bvh.motion[f * bvh.channel_count + c]);
        }
    }
}

fn children_named(f: &Foreign, name: &str) -> Vec<usize> {
    let at = f.node(name);
    subtree(&f.bvh, at).into_iter().skip(1).collect()
}

fn subtree(bvh: &Bvh, node: usize) -> Vec<usize> {
    let mut nodes = vec![node];
    let mut k = 0;
    while k < nodes.len() {
        let n = nodes[k];
        nodes.extend((0..bvh.nodes.len()).filter(|&c| bvh.nodes[c].parent == Some(n)));
        k += 1;
    }
    nodes
}

fn limbs(f: &mut Foreign, legs: f64, arms: f64) {
    for (limb, k) in [
        ("LeftUpLeg", legs),
        ("RightUpLeg", legs),
        ("LeftArm", arms),
        ("RightArm", arms),
    ] {
        // The bones down to the wrist or the ankle; hands and feet keep their size.
        let end = if limb.contains("Leg") { "Foot" } else { "Hand" };
        let side = if limb.starts_with("Left") {
            "Left"
        } else {
            "Right"
        };
        let stop = f.node(&format!("{side}{end}"));
        let mut n = stop;
        while let Some(p) = f.bvh.nodes[n].parent {
            f.bvh.nodes[n].offset *= k;
            if f.origin[p].as_deref() == Some(limb) {
                break;
            }
            n = p;
        }
    }
}

fn bends(f: &mut Foreign, share: f64) {
    for (middle, end) in [
        ("LeftLeg", "LeftFoot"),
        ("RightLeg", "RightFoot"),
        ("LeftForeArm", "LeftHand"),
        ("RightForeArm", "RightHand"),
    ] {
        let (m, e) = (f.node(middle), f.node(end));
        let (upper, lower) = (f.bvh.nodes[m].offset, f.bvh.nodes[e].offset);
        let length = upper.length() + lower.length();
        f.bvh.nodes[m].offset = upper.normalize() * share * length;
        f.bvh.nodes[e].offset = lower.normalize() * (1.0 - share) * length;
    }
}

/// Rotation channels of `node` in frame `frame` as a rotation.
fn local_rotation(bvh: &Bvh, node: usize, frame: usize) -> DQuat {
    let n = &bvh.nodes[node];
    let values = bvh.frame(frame);
    let axes = rotation_axes(&n.channels);
    let angles: Vec<f64> = n
        .channels
        .iter()
        .enumerate()
        .filter(|(_, c)| c.is_rotation())
        .map(|(k, _)| values[n.first_channel + k])
        .collect();
    compose(&axes, &angles)
}

/// Sets `node`'s rotation channels in `frame` to `rotation`.
fn set_rotation(bvh: &mut Bvh, node: usize, frame: usize, rotation: DQuat) {
    let n = bvh.nodes[node].clone();
    let axes = rotation_axes(&n.channels);
    let row = frame * bvh.channel_count;
    let rotations: Vec<usize> = (0..n.channels.len())
        .filter(|&k| n.channels[k].is_rotation())
        .collect();
    let previous: Vec<f64> = rotations
        .iter()
        .map(|&k| bvh.motion[row + n.first_channel + k])
        .collect();
    let angles = decompose(rotation, &axes, &previous);
    for (&k, a) in rotations.iter().zip(angles) {
        bvh.motion[row + n.first_channel + k] = a;
    }
}

/// The subtree of each arm turned down about its shoulder; each joint of it turned back in
/// every frame so that every bone points where it did.
fn arms_down(f: &mut Foreign, degrees: f64) {
    for side in ["LeftArm", "RightArm"] {
        let shoulder = f.node(side);
        let below = subtree(&f.bvh, shoulder);
        let elbow = below[1];
        let arm = f.bvh.nodes[elbow].offset.normalize();
        let axis = arm.cross(DVec3::NEG_Y).normalize();
        let r = DQuat::from_axis_angle(axis, degrees.to_radians());
        for &n in &below[1..] {
            f.bvh.nodes[n].offset = r * f.bvh.nodes[n].offset;
        }
        for frame in 0..f.bvh.frame_count {
            let l = local_rotation(&f.bvh, shoulder, frame);
            set_rotation(&mut f.bvh, shoulder, frame, l * r.inverse());
            for &n in &below[1..] {
                if f.bvh.nodes[n].channels.iter().any(|c| c.is_rotation()) {
                    let l = local_rotation(&f.bvh, n, frame);
                    set_rotation(&mut f.bvh, n, frame, r * l * r.inverse());
                }
            }
        }
    }
}

fn facing(bvh: &mut Bvh, degrees: f64) {
    let y = DQuat::from_rotation_y(degrees.to_radians());
    for node in &mut bvh.nodes {
        node.offset = y * node.offset;
    }
    for frame in 0..bvh.frame_count {
        for n in 0..bvh.nodes.len() {
            if bvh.nodes[n].channels.iter().any(|c| c.is_rotation()) {
                let l = local_rotation(bvh, n, frame);
                set_rotation(bvh, n, frame, y * l * y.inverse());
            }
            let node = bvh.nodes[n].clone();
            let row = frame * bvh.channel_count + node.first_channel;
            let mut t = DVec3::ZERO;
            let mut any = false;
            for (k, c) in node.channels.iter().enumerate() {
                if !c.is_rotation() {
                    t[c.axis()] = bvh.motion[row + k];
                    any = true;
                }
            }
            if any {
                let t = y * t;
                for (k, c) in node.channels.iter().enumerate() {
                    if !c.is_rotation() {
                        bvh.motion[row + k] = t[c.axis()];
                    }
                }
            }
        }
    }
}

fn rename(bvh: &mut Bvh) {
    let mut k = 0;
    for node in &mut bvh.nodes {
        if node.kind != NodeKind::EndSite {
            k += 1;
            node.name = format!("j{k}");
        }
    }
}

/// A node of a skeleton being rebuilt: where it came from (its channels' values with it).
struct Draft {
    from: Option<usize>,
    name: String,
    kind: NodeKind,
    parent: Option<usize>,
    offset: DVec3,
    channels: Vec<Channel>,
}

/// The skeleton of `drafts` (in depth-first order) with the motion of the nodes they came from.
fn rebuild(f: &Foreign, drafts: Vec<Draft>) -> Foreign {
    let old = &f.bvh;
    let mut nodes = Vec::new();
    let mut first = 0;
    for d in &drafts {
        nodes.push(Node {
            kind: d.kind,
            name: d.name.clone(),
            parent: d.parent,
            offset: d.offset,
            channels: d.channels.clone(),
            first_channel: first,
            line: 0,
        });
        first += d.channels.len();
    }
    let mut motion = vec![0.0; first * old.frame_count];
    for frame in 0..old.frame_count {
        let values = old.frame(frame);
        for (node, d) in nodes.iter().zip(&drafts) {
            if let Some(from) = d.from {
                let o = &old.nodes[from];
                for k in 0..node.channels.len() {
                    motion[frame * first + node.first_channel + k] = values[o.first_channel + k];
                }
            }
        }
    }
    Foreign {
        bvh: Bvh {
            nodes,
            channel_count: first,
            frame_time: old.frame_time,
            motion,
            frame_count: old.frame_count,
        },
        origin: drafts
            .iter()
            .map(|d| d.from.and_then(|n| f.origin[n].clone()))
            .collect(),
    }
}

fn draft_of(bvh: &Bvh, n: usize, parent: Option<usize>) -> Draft {
    let node = &bvh.nodes[n];
    Draft {
        from: Some(n),
        name: node.name.clone(),
        kind: node.kind,
        parent,
        offset: node.offset,
        channels: node.channels.clone(),
    }
}

/// A twist joint halfway along each thigh (the bone to `LeftLeg` and `RightLeg`), still at
/// rest in every frame. (One in a forearm would be read as the wrist: it lies within a hand's
/// reach of the fingertips, docs/fitting.md.)
fn thigh_twists(f: &Foreign) -> Foreign {
    let bvh = &f.bvh;
    let ends = ["LeftLeg", "RightLeg"].map(|name| f.node(name));
    let mut drafts: Vec<Draft> = Vec::new();
    let mut new_index = vec![0usize; bvh.nodes.len()];
    for n in 0..bvh.nodes.len() {
        let mut parent = bvh.nodes[n].parent.map(|p| new_index[p]);
        let mut draft = draft_of(bvh, n, parent);
        if ends.contains(&n) {
            draft.offset = 0.5 * bvh.nodes[n].offset;
            drafts.push(Draft {
                from: None,
                name: format!("{}Twist", bvh.nodes[n].name),
                kind: NodeKind::Joint,
                parent,
                offset: draft.offset,
                channels: vec![Channel::Zrotation, Channel::Yrotation, Channel::Xrotation],
            });
            parent = Some(drafts.len() - 1);
            draft.parent = parent;
        }
        new_index[n] = drafts.len();
        drafts.push(draft);
    }
    rebuild(f, drafts)
}

/// Five fingers of three bones each below both wrists, spread across the hand, before its
/// other children.
fn fingers(f: &Foreign) -> Foreign {
    let bvh = &f.bvh;
    let hands = [f.node("LeftHand"), f.node("RightHand")];
    let mut drafts: Vec<Draft> = Vec::new();
    let mut new_index = vec![0usize; bvh.nodes.len()];
    for n in 0..bvh.nodes.len() {
        let parent = bvh.nodes[n].parent.map(|p| new_index[p]);
        new_index[n] = drafts.len();
        drafts.push(draft_of(bvh, n, parent));
        if let Some(side) = hands.iter().position(|&h| h == n) {
            let forearm = bvh.nodes[n].offset;
            let along = forearm.normalize();
            let across = along.cross(DVec3::Y).normalize_or_zero();
            let bone = 0.12 * forearm.length();
            let hand = new_index[n];
            for finger in 0..5 {
                let spread = (finger as f64 - 2.0) * 0.25 * bone;
                let mut parent = hand;
                for joint in 0..3 {
                    let offset = if joint == 0 {
                        along * 1.5 * bone + across * spread
                    } else {
                        along * bone
                    };
                    drafts.push(Draft {
                        from: None,
                        name: format!("{}Finger{finger}{joint}", ["L", "R"][side]),
                        kind: NodeKind::Joint,
                        parent: Some(parent),
                        offset,
                        channels: vec![Channel::Zrotation, Channel::Yrotation, Channel::Xrotation],
                    });
                    parent = drafts.len() - 1;
                }
                drafts.push(Draft {
                    from: None,
                    name: String::new(),
                    kind: NodeKind::EndSite,
                    parent: Some(parent),
                    offset: along * 0.6 * bone,
                    channels: Vec::new(),
                });
            }
        }
    }
    rebuild(f, drafts)
}

/// Joints a smaller skeleton does without: their children hang from their parent.
const LEFT_OUT: [&str; 9] = [
    "LHipJoint",
    "RHipJoint",
    "LowerBack",
    "Spine1",
    "Chest",
    "Neck1",
    "LeftShoulder",
    "RightShoulder",
    "LeftFingerBase",
];

fn fewer(f: &Foreign) -> Foreign {
    let bvh = &f.bvh;
    let dropped = |n: usize| {
        f.origin[n]
            .as_deref()
            .is_some_and(|name| LEFT_OUT.contains(&name) || name == "RightFingerBase")
            && bvh.nodes[n].parent.is_some()
    };
    let mut drafts: Vec<Draft> = Vec::new();
    let mut new_index: Vec<Option<usize>> = vec![None; bvh.nodes.len()];
    let mut carried = vec![DVec3::ZERO; bvh.nodes.len()];
    for n in 0..bvh.nodes.len() {
        let mut parent = bvh.nodes[n].parent;
        let mut offset = bvh.nodes[n].offset;
        if let Some(p) = parent {
            offset += carried[p];
        }
        if dropped(n) {
            carried[n] = offset;
            new_index[n] = parent.and_then(|p| new_index[p]);
            continue;
        }
        while let Some(p) = parent {
            if !dropped(p) {
                break;
            }
            parent = bvh.nodes[p].parent;
        }
        new_index[n] = Some(drafts.len());
        let mut draft = draft_of(bvh, n, parent.and_then(|p| new_index[p]));
        draft.offset = offset;
        drafts.push(draft);
    }
    rebuild(f, drafts)
}

/// How well a fitted skeleton matches the mesh's true one.
#[derive(Clone, Debug)]
pub struct Accuracy {
    /// Mean and worst distance of the 13 [`HUMANOID`] joints from their true places, as shares
    /// of the mesh's height.
    pub mean: f64,
    pub worst: f64,
    pub worst_joint: &'static str,
    /// Joints that are not End Sites lying outside the mesh, of how many.
    pub outside: usize,
    pub joints: usize,
    /// Every left joint of the 13 on the true left joint's side of the body's middle.
    pub left_on_left: bool,
}

impl Accuracy {
    /// The target of spec §13's checks: a mean error of at most 2.5 % and none over 5 % of
    /// the height, every joint inside, left on the left.
    pub fn meets_target(&self) -> bool {
        self.mean <= 0.025 && self.worst <= 0.05 && self.outside == 0 && self.left_on_left
    }

    /// The row of BENCHMARKS.md's accuracy table after `label`'s cells.
    pub fn table_row(&self, label: &str) -> String {
        format!(
            "| {label} | {:.2} % | {:.2} % ({}) | {} of {} |",
            100.0 * self.mean,
            100.0 * self.worst,
            self.worst_joint,
            self.outside,
            self.joints
        )
    }
}

/// The message of a test that fitted skeletons and found `failures` off the target.
pub const TARGET: &str =
    "expected a mean error ≤ 2.5 % and none over 5 % of the height, every joint inside, left on the left";

/// The winding number of the closed triangle mesh at `p` (1 inside, 0 outside).
pub fn winding_number(positions: &[DVec3], triangles: &[[u32; 3]], p: DVec3) -> f64 {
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

pub fn mesh_height(mesh: &ObjMesh) -> f64 {
    let (low, high) = mesh
        .positions
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.y), h.max(p.y))
        });
    high - low
}

/// The fitted skeleton of `foreign` against `truth`, the mesh's own skeleton.
pub fn accuracy(mesh: &ObjMesh, truth: &Bvh, foreign: &Foreign, fitted: &Bvh) -> Accuracy {
    let height = mesh_height(mesh);
    let true_rest = Skeleton::new(truth).rest_positions();
    let fitted_rest = Skeleton::new(fitted).rest_positions();
    let true_at = |name: &str| {
        let n = truth.nodes.iter().position(|n| n.name == name).expect(name);
        true_rest[n]
    };
    let (mut sum, mut worst, mut worst_joint) = (0.0, 0.0, HUMANOID[0]);
    for name in HUMANOID {
        let error = fitted_rest[foreign.node(name)].distance(true_at(name)) / height;
        sum += error;
        if error > worst {
            (worst, worst_joint) = (error, name);
        }
    }
    let middle = (true_at("LeftUpLeg") + true_at("RightUpLeg")) / 2.0;
    let side = true_at("LeftUpLeg") - true_at("RightUpLeg");
    let left_on_left = HUMANOID
        .iter()
        .filter(|n| n.starts_with("Left"))
        .all(|name| (fitted_rest[foreign.node(name)] - middle).dot(side) > 0.0);
    let triangles = mesh.triangles();
    let mut outside = 0;
    let mut joints = 0;
    for (node, &p) in fitted.nodes.iter().zip(&fitted_rest) {
        if node.kind == NodeKind::EndSite {
            continue;
        }
        joints += 1;
        if winding_number(&mesh.positions, &triangles, p) < 0.5 {
            outside += 1;
        }
    }
    Accuracy {
        mean: sum / HUMANOID.len() as f64,
        worst,
        worst_joint,
        outside,
        joints,
        left_on_left,
    }
}

/// The largest angle, in degrees over every frame and bone, between a fitted bone turned back
/// by `turn` and its source bone, and between the two joints' turns since the first frame
/// (which says the twist is kept).
pub fn motion_error(source: &Bvh, fitted: &Bvh, turn: DQuat) -> (f64, f64) {
    let (mut direction, mut twist) = (0.0f64, 0.0f64);
    let first_s = world_transforms(source, Some(source.frame(0)));
    let first_f = world_transforms(fitted, Some(fitted.frame(0)));
    for frame in 0..source.frame_count {
        let s = world_transforms(source, Some(source.frame(frame)));
        let f = world_transforms(fitted, Some(fitted.frame(frame)));
        for (c, node) in source.nodes.iter().enumerate() {
            let Some(p) = node.parent else { continue };
            let bone = |w: &[DMat4]| (w[c].w_axis - w[p].w_axis).truncate();
            let (a, b) = (turn * bone(&s), bone(&f));
            if a.length() > 1e-9 * source_scale(source) && b.length() > 0.0 {
                direction = direction.max(a.angle_between(b).to_degrees());
            }
        }
        for j in 0..source.nodes.len() {
            let rotation = |w: &[DMat4]| DQuat::from_mat4(&w[j]);
            let moved_s = turn * rotation(&s) * rotation(&first_s).inverse() * turn.inverse();
            let moved_f = rotation(&f) * rotation(&first_f).inverse();
            twist = twist.max(moved_s.angle_between(moved_f).to_degrees());
        }
    }
    (direction, twist)
}

fn source_scale(bvh: &Bvh) -> f64 {
    bvh.nodes
        .iter()
        .map(|n| n.offset.length())
        .fold(0.0, f64::max)
}

/// The baseline a fitting must beat: `source` turned by `turn` (the fitting's facing), scaled so
/// that its rest pose is as tall as the mesh, centred on the mesh's box across and standing on
/// its bottom. The motion is left as it is (only the rest pose is compared).
pub fn box_scaled(source: &Bvh, mesh: &ObjMesh, turn: DQuat) -> Bvh {
    let mut bvh = source.clone();
    for node in &mut bvh.nodes {
        node.offset = turn * node.offset;
    }
    let extent = |points: &[DVec3]| {
        points.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(low, high), p| (low.min(*p), high.max(*p)),
        )
    };
    let (low, high) = extent(&Skeleton::new(&bvh).rest_positions());
    let (mesh_low, mesh_high) = extent(&mesh.positions);
    let k = (mesh_high.y - mesh_low.y) / (high.y - low.y);
    for node in &mut bvh.nodes {
        node.offset *= k;
    }
    let middle = |a: DVec3, b: DVec3| (a + b) / 2.0;
    let mut shift = middle(mesh_low, mesh_high) - k * middle(low, high);
    shift.y = mesh_low.y - k * low.y;
    bvh.nodes[0].offset += shift;
    bvh
}
