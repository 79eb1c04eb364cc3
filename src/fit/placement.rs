//! Where each joint goes in the mesh, before the refinement (spec §13: hips, knees and ankles,
//! shoulders, elbows, wrists and the head where a rigger would put them). What the mesh shows
//! plainly is read from it; what it does not show (the knee of a straight leg, the elbow of a
//! straight arm) comes from the skeleton's own proportions between the points that it does:
//!
//! - each ankle a leg's radius up from where the leg's medial path turns from the foot up into
//!   the leg;
//! - each hip on the line of the leg's upper part, as high as the bottom of the buttocks'
//!   fullest part (the pelvis's depth from front to back, cut exactly between the thighs above
//!   the crotch), in the middle of the pelvis from front to back;
//! - the torso's scale from the height of the shoulders above the hips, the shoulders where each
//!   arm's path is as far from the body's middle as the skeleton's shoulders are, scaled by the
//!   hips' spacing;
//! - the knee halfway along the leg's path from hip to ankle and the elbow at 0.52 of the arm's
//!   from shoulder to wrist (riggers' shares), the joints between in the skeleton's proportions;
//!   the wrist where the hand joins the forearm (an arm without a hand: the elbow at its
//!   narrowing, the wrist at its end);
//! - the pelvis and the chest from the hips and the shoulders as the skeleton has them, the
//!   spine between them, the neck up the head's path;
//! - feet, hands and head (each extremity) as the skeleton has them, scaled with their limb and
//!   turned to point where the mesh's foot, hand or head points.
//!
//! Every place here is in the mesh's frame, on a skeleton already turned to face the mesh.

use glam::{DQuat, DVec3};

use super::body::{foot_turn, junction, section, wrist_arc, MeshLimb};
use super::chains::SourceSkeleton;
use super::distance::{DistanceField, MARGIN_CELLS};
use super::interior::Interior;
use super::matching::horizontal;
use super::person::{MeshPerson, SkeletonPerson};

/// How far above the crotch the hip joints lie, in radii of the thigh at the crotch: the head of
/// the thigh bone sits about that high in the pelvis.
pub const HIP_ABOVE_CROTCH: f64 = 1.4;

/// What the placement works on.
pub struct Scene<'a> {
    /// The skeleton, turned to face the way the mesh faces.
    pub source: &'a SourceSkeleton,
    pub person: &'a SkeletonPerson,
    pub limbs: &'a [MeshLimb],
    pub mesh: &'a MeshPerson,
    /// The mesh's surface.
    pub positions: &'a [DVec3],
    pub triangles: &'a [[u32; 3]],
    pub interior: &'a Interior,
    pub field: &'a DistanceField,
    /// Vertical extent of the mesh's interior.
    pub low: f64,
    pub high: f64,
    /// The mesh has no head (the last of `limbs` stands in for it): the head's joints lie
    /// above the body, outside it.
    pub open_neck: bool,
}

/// The places found, and the scales they were found with.
#[derive(Clone, Debug)]
pub struct Placement {
    /// A place for every node.
    pub targets: Vec<DVec3>,
    /// Mesh size over skeleton size of the torso (and neck and head).
    pub torso_scale: f64,
}

/// A leg as the mesh shows it.
struct MeshLeg {
    hip: DVec3,
    ankle: DVec3,
    /// From the hip down to the ankle.
    curve: Vec<DVec3>,
}

/// Places every node of the skeleton in the mesh.
pub fn place(scene: &Scene) -> Placement {
    let src = scene.source;
    let person = scene.person;
    let mut targets: Vec<Option<DVec3>> = vec![None; src.rest.len()];
    let leg_limbs = [0, 1].map(|side| &scene.limbs[scene.mesh.legs[side]]);
    let arcs = leg_limbs.map(|limb| ankle_and_crotch(scene, limb));
    let crotches = [0, 1].map(|side| leg_limbs[side].at(arcs[side].1));
    let pelvis = pelvis_cut(scene, crotches);
    let legs = [0, 1].map(|side| mesh_leg(scene, leg_limbs[side], arcs[side], pelvis));
    let leg_scale = [0, 1].map(|side| {
        let leg = &person.legs[side];
        let from_hip = src.path_down(leg.hip, leg.ankle).expect("hip above ankle");
        polyline_length(&legs[side].curve) / src.length(&from_hip).max(1e-300)
    });
    let (shoulders, shoulder_arcs, torso_scale) =
        shoulders(scene, [legs[0].hip, legs[1].hip], leg_scale);
    for side in 0..2 {
        place_leg(scene, side, &legs[side], leg_scale[side], &mut targets);
    }
    for side in [0, 1] {
        place_arm(scene, side, shoulder_arcs[side], &mut targets);
    }
    place_torso(
        scene,
        torso_scale,
        [legs[0].hip, legs[1].hip],
        shoulders,
        &mut targets,
    );
    place_neck(scene, torso_scale, &mut targets);
    // Whatever is left (a tail, a prop, nodes above the pelvis) moves with its parent.
    let mut placed = vec![DVec3::ZERO; src.rest.len()];
    for n in 0..src.rest.len() {
        placed[n] = match (targets[n], src.parent[n]) {
            (Some(t), _) => t,
            (None, Some(p)) => placed[p] + torso_scale * (src.rest[n] - src.rest[p]),
            (None, None) => {
                let pelvis = person.pelvis;
                targets[pelvis].unwrap_or(src.rest[pelvis])
                    + torso_scale * (src.rest[n] - src.rest[pelvis])
            }
        };
    }
    Placement {
        targets: placed,
        torso_scale,
    }
}

/// Where along a leg's path its ankle and its crotch are (arc lengths from the toes).
fn ankle_and_crotch(scene: &Scene, limb: &MeshLimb) -> (f64, f64) {
    let height = scene.high - scene.low;
    let cell = scene.interior.grid.cell;
    // The path turns up in the middle of the foot's height; the ankle is a radius of the leg
    // there above it.
    let turn = foot_turn(limb, cell, DVec3::Y).unwrap_or(0.0);
    let ankle_arc = turn + scene.field.sample(limb.at(turn)).max(0.0);
    let crotch_arc = junction(
        scene.interior,
        limb,
        ankle_arc + 0.15 * height,
        limb.length(),
    )
    .unwrap_or_else(|| arc_at_height(limb, scene.low + 0.45 * height));
    (ankle_arc, crotch_arc)
}

/// The ankle, the crotch and the hip of one leg, and the curve between hip and ankle. The hip is
/// at the `pelvis`'s height on the line of the thigh, moved to the pelvis's middle from front to
/// back (both from [`pelvis_cut`]; where it shows none, [`HIP_ABOVE_CROTCH`] thigh radii above the
/// crotch, on the line).
fn mesh_leg(
    scene: &Scene,
    limb: &MeshLimb,
    arcs: (f64, f64),
    pelvis: Option<(f64, f64)>,
) -> MeshLeg {
    let hip_height = pelvis.map(|p| p.0);
    let cell = scene.interior.grid.cell;
    let (ankle_arc, crotch_arc) = arcs;
    let crotch = limb.at(crotch_arc);
    let thigh = scene.field.sample(crotch).max(cell);
    let hip_height = hip_height.unwrap_or(crotch.y + HIP_ABOVE_CROTCH * thigh);
    // The leg's upper three quarters as a line, followed up to the hip's height.
    let from = ankle_arc + 0.25 * (crotch_arc - ankle_arc);
    let points: Vec<DVec3> = (0..limb.points.len())
        .filter(|&k| limb.arc[k] >= from && limb.arc[k] <= crotch_arc)
        .map(|k| limb.points[k])
        .collect();
    let hip = match line_through(&points) {
        Some((centre, direction)) if direction.y.abs() > 0.5 => {
            centre + direction * ((hip_height - centre.y) / direction.y)
        }
        _ => DVec3::new(crotch.x, hip_height, crotch.z),
    };
    // From front to back, in the middle of the pelvis at that height.
    let forward = horizontal(scene.mesh.forward).normalize_or_zero();
    let hip = match pelvis {
        Some((_, middle)) => hip + forward * (middle - hip.dot(forward)),
        None => hip,
    };
    let mut curve = vec![hip];
    curve.extend(
        (0..limb.points.len())
            .rev()
            .filter(|&k| limb.arc[k] < crotch_arc && limb.arc[k] > ankle_arc)
            .map(|k| limb.points[k]),
    );
    let ankle = limb.at(ankle_arc);
    curve.push(ankle);
    MeshLeg { hip, ankle, curve }
}

/// The height of the hip joints and the middle of the pelvis there from front to back (along
/// the mesh's forward): where the pelvis, between the thighs' axes at the crotch,
/// first comes within [`FULL_DEPTH`] of its greatest depth from front to back — the bottom of
/// the buttocks' fullest part, level with the ball of the femur (the crotch's corner lies
/// below it by anything from nothing to a thigh's thickness). Searched from [`PELVIS_BELOW`]
/// below the crotch to [`PELVIS_ABOVE`] above it (shares of the height) on exact cuts of the
/// mesh's surface, every [`LEVEL_STEP`] of the height; `None` where the cuts find no pelvis.
fn pelvis_cut(scene: &Scene, crotches: [DVec3; 2]) -> Option<(f64, f64)> {
    let height = scene.high - scene.low;
    let forward = horizontal(scene.mesh.forward).normalize_or_zero();
    let side = DVec3::Y.cross(forward).normalize_or_zero();
    let middle = (crotches[0] + crotches[1]) / 2.0;
    let half_width = crotches
        .iter()
        .map(|c| (*c - middle).dot(side).abs())
        .fold(0.0, f64::max);
    let (bottom, step) = (middle.y - PELVIS_BELOW * height, LEVEL_STEP * height);
    let levels = ((PELVIS_BELOW + PELVIS_ABOVE) / LEVEL_STEP).round() as usize + 1;
    if step.is_nan() || step <= 0.0 || half_width <= 0.0 || forward == DVec3::ZERO {
        return None;
    }
    // The back-most and front-most crossing of the surface with each level's plane.
    let mut extent = vec![(f64::INFINITY, f64::NEG_INFINITY); levels];
    level_crossings(scene, bottom, step, levels, |k, at, _| {
        if (at - middle).dot(side).abs() <= half_width {
            let along = at.dot(forward);
            let (least, most) = &mut extent[k];
            (*least, *most) = (least.min(along), most.max(along));
        }
    });
    let depth: Vec<f64> = extent.iter().map(|&(a, b)| (b - a).max(0.0)).collect();
    let deepest = depth.iter().copied().fold(0.0, f64::max);
    if deepest <= 0.0 {
        return None;
    }
    let k = depth.iter().position(|&d| d >= FULL_DEPTH * deepest)?;
    Some((bottom + k as f64 * step, (extent[k].0 + extent[k].1) / 2.0))
}

/// How near its greatest depth the pelvis is at the hips' height.
const FULL_DEPTH: f64 = 0.98;
/// The range of [`pelvis_cut`]'s cuts, as shares of the height.
const PELVIS_BELOW: f64 = 0.05;
const PELVIS_ABOVE: f64 = 0.15;
/// How far apart the level cuts of the surface are, of [`pelvis_cut`] and of [`neck_top`], as
/// a share of the height.
const LEVEL_STEP: f64 = 0.0025;

/// Where the mesh's triangles' edges cross the `levels` horizontal planes `bottom + k step`:
/// `visit(k, point, rising)` for each crossing of each triangle's edge, `rising` when the edge
/// runs up from its first corner (an edge two triangles share rises in one of them only).
fn level_crossings(
    scene: &Scene,
    bottom: f64,
    step: f64,
    levels: usize,
    mut visit: impl FnMut(usize, DVec3, bool),
) {
    for t in scene.triangles {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            let (p, q) = (scene.positions[a as usize], scene.positions[b as usize]);
            let (low, high) = (p.y.min(q.y), p.y.max(q.y));
            if high <= low {
                continue;
            }
            let first = ((low - bottom) / step).ceil().max(0.0) as usize;
            let last = ((high - bottom) / step).floor();
            if last < 0.0 {
                continue;
            }
            for k in first..(last as usize).saturating_add(1).min(levels) {
                let y = bottom + k as f64 * step;
                visit(k, p.lerp(q, (y - p.y) / (q.y - p.y)), p.y < q.y);
            }
        }
    }
}

/// How far along `limb` it first comes down (from its root end) to height `y`.
fn arc_at_height(limb: &MeshLimb, y: f64) -> f64 {
    (0..limb.points.len())
        .rev()
        .find(|&k| limb.points[k].y <= y)
        .map_or(0.0, |k| limb.arc[k])
}

/// The least-squares line through `points`: a point on it and its direction.
fn line_through(points: &[DVec3]) -> Option<(DVec3, DVec3)> {
    if points.len() < 2 {
        return None;
    }
    let centre = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    // The direction of most spread, by power iteration on the scatter matrix.
    let mut direction = (points[points.len() - 1] - points[0]).normalize_or_zero();
    if direction == DVec3::ZERO {
        return None;
    }
    for _ in 0..20 {
        let mut next = DVec3::ZERO;
        for p in points {
            let d = *p - centre;
            next += d * d.dot(direction);
        }
        direction = next.normalize_or_zero();
        if direction == DVec3::ZERO {
            return None;
        }
    }
    Some((centre, direction))
}

pub fn polyline_length(points: &[DVec3]) -> f64 {
    points.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// The point `s` along a polyline from its first point (clamped).
fn along(points: &[DVec3], s: f64) -> DVec3 {
    let mut left = s.max(0.0);
    for w in points.windows(2) {
        let length = w[0].distance(w[1]);
        if left <= length && length > 0.0 {
            return w[0].lerp(w[1], left / length);
        }
        left -= length;
    }
    *points.last().expect("a polyline has points")
}

/// The shoulders in the mesh, how far along each arm's path from the fingertips they lie, and
/// the torso's scale. Each shoulder is where its arm's path comes as near the body's middle as
/// the skeleton's shoulder is, scaled by the body's breadth (the hips' spacing in the mesh over
/// the skeleton's: a stocky character's shoulders are narrow for its height); the scale is the
/// mesh's height of the shoulders above the hips over the skeleton's. Where the skeleton's hips
/// are not apart, the shoulders' spacing is scaled by the torso's scale instead, the two found
/// in turn from each other, starting from the legs' scale.
fn shoulders(scene: &Scene, hips: [DVec3; 2], leg_scale: [f64; 2]) -> ([DVec3; 2], [f64; 2], f64) {
    let src = scene.source;
    let person = scene.person;
    let src_hips = person.legs.each_ref().map(|l| src.rest[l.hip]);
    let src_shoulders = person.arms.each_ref().map(|a| src.rest[a.shoulder]);
    let src_rise = (src_shoulders[0].y + src_shoulders[1].y - src_hips[0].y - src_hips[1].y) / 2.0;
    let src_half_width = horizontal(src_shoulders[0] - src_shoulders[1]).length() / 2.0;
    let middle = horizontal(hips[0] + hips[1]) / 2.0;
    let side = DVec3::Y.cross(scene.mesh.forward).normalize_or_zero();
    // The body's breadth: the hips' spacing in the mesh over the skeleton's.
    let src_hip_width = horizontal(src_hips[0] - src_hips[1]).length();
    let hip_width = horizontal(hips[0] - hips[1]).length();
    let breadth = (src_hip_width > 1e-9 * src_half_width.max(src_rise.abs()) && hip_width > 0.0)
        .then(|| hip_width / src_hip_width);
    let mut scale = (leg_scale[0] + leg_scale[1]) / 2.0;
    let mut arcs = [0.0; 2];
    for _ in 0..6 {
        let reach = breadth.unwrap_or(scale) * src_half_width;
        for (k, arc) in arcs.iter_mut().enumerate() {
            let limb = &scene.limbs[scene.mesh.arms[k]];
            *arc = arc_at_side_distance(limb, middle, side, reach);
        }
        let heights = [0, 1].map(|k| scene.limbs[scene.mesh.arms[k]].at(arcs[k]).y);
        let rise = (heights[0] + heights[1] - hips[0].y - hips[1].y) / 2.0;
        if src_rise > 0.0 && rise > 0.0 {
            scale = rise / src_rise;
        }
    }
    let points = [0, 1].map(|k| scene.limbs[scene.mesh.arms[k]].at(arcs[k]));
    (points, arcs, scale)
}

/// How far along `limb` from its extremity it first comes within `reach` of the vertical
/// plane through `middle` across `side`.
fn arc_at_side_distance(limb: &MeshLimb, middle: DVec3, side: DVec3, reach: f64) -> f64 {
    let distance = |p: DVec3| (horizontal(p) - middle).dot(side).abs();
    for k in 1..limb.points.len() {
        let (a, b) = (distance(limb.points[k - 1]), distance(limb.points[k]));
        if b <= reach {
            let t = if a > b {
                ((a - reach) / (a - b)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            return limb.arc[k - 1] + t * (limb.arc[k] - limb.arc[k - 1]);
        }
    }
    limb.length()
}

/// The similarity (scale, turn, shift) that takes the segment `from` onto `to`, applied to `p`;
/// a segment of no length is taken with `scale` and no turn.
fn map_segment(from: [DVec3; 2], to: [DVec3; 2], scale: f64, p: DVec3) -> DVec3 {
    let (a, b) = (from[1] - from[0], to[1] - to[0]);
    if a.length() <= 1e-12 * scale.abs().max(1.0) || b.length() <= 0.0 {
        return to[0] + scale * (p - from[0]);
    }
    let turn = DQuat::from_rotation_arc(a.normalize(), b.normalize());
    to[0] + (b.length() / a.length()) * (turn * (p - from[0]))
}

/// The leg's nodes from the hip to the ankle along the leg's curve in the skeleton's
/// proportions, and the foot below the ankle turned to point where the mesh's foot points.
fn place_leg(scene: &Scene, side: usize, leg: &MeshLeg, scale: f64, targets: &mut [Option<DVec3>]) {
    let src = scene.source;
    let chain = &scene.person.legs[side];
    let from_hip = src
        .path_down(chain.hip, chain.ankle)
        .expect("hip above ankle");
    let curve_length = polyline_length(&leg.curve);
    let shares = shares_along(src, &from_hip, KNEE_SHARE);
    for (&n, share) in from_hip.iter().zip(shares) {
        targets[n] = Some(along(&leg.curve, share * curve_length));
    }
    let limb = &scene.limbs[scene.mesh.legs[side]];
    let foot: Vec<usize> = src.subtree(chain.ankle).into_iter().skip(1).collect();
    let ankle = src.rest[chain.ankle];
    let toes = farthest(src, ankle, &foot);
    let turn = match toes {
        Some(toe) => {
            let (a, b) = (
                horizontal(src.rest[toe] - ankle),
                horizontal(limb.tip() - leg.ankle),
            );
            if a.length() > 0.0 && b.length() > 0.0 {
                DQuat::from_rotation_arc(a.normalize(), b.normalize())
            } else {
                DQuat::IDENTITY
            }
        }
        None => DQuat::IDENTITY,
    };
    for n in foot {
        targets[n] = Some(leg.ankle + scale * (turn * (src.rest[n] - ankle)));
    }
}

/// Where the knee lies between hip and ankle, and the elbow between shoulder and wrist, as a
/// share of the limb's length from its top. A straight limb's mesh shows no crease (the cuts
/// across the legs and arms of the characters measured in docs/fitting.md narrow steadily from
/// top to bottom), and a motion's skeleton has its performer's proportions, not the mesh's
/// (the CMU run's elbow lies at 0.46 of its arm, the default figure's at 0.53): so the middle
/// of what riggers do. The seven rigged characters measured put the knee at 0.46–0.52 of the
/// leg and the elbow at 0.45–0.57 of the arm.
pub const KNEE_SHARE: f64 = 0.5;
pub const ELBOW_SHARE: f64 = 0.52;

/// How far along `path` (a chain of the skeleton) each of its nodes lies, as shares of the
/// chain's length, with its middle joint (the inner node nearest half the length: the knee,
/// the elbow, whatever twist joints a rig has beside them) moved to `share` and the nodes on
/// either side of it in the skeleton's proportions.
fn shares_along(src: &SourceSkeleton, path: &[usize], share: f64) -> Vec<f64> {
    let total = src.length(path).max(1e-300);
    let mut covered = 0.0;
    let mut own: Vec<f64> = Vec::with_capacity(path.len());
    for (k, &n) in path.iter().enumerate() {
        if k > 0 {
            covered += src.rest[n].distance(src.rest[path[k - 1]]);
        }
        own.push(covered / total);
    }
    let Some(middle) = (1..path.len().saturating_sub(1))
        .min_by(|&a, &b| (own[a] - 0.5).abs().total_cmp(&(own[b] - 0.5).abs()))
    else {
        return own;
    };
    let at = own[middle];
    if !(at > 0.0 && at < 1.0) {
        return own;
    }
    own.iter()
        .map(|&x| {
            if x <= at {
                x / at * share
            } else {
                share + (x - at) / (1.0 - at) * (1.0 - share)
            }
        })
        .collect()
}

/// Of `nodes`, the one farthest from `from`.
fn farthest(src: &SourceSkeleton, from: DVec3, nodes: &[usize]) -> Option<usize> {
    nodes.iter().copied().max_by(|&a, &b| {
        src.rest[a]
            .distance_squared(from)
            .total_cmp(&src.rest[b].distance_squared(from))
    })
}

/// The most of an arm's path, from the shoulder to the fingertips, that its hand may take: the
/// narrowing found by [`wrist_arc`] is the wrist only nearer the tip (the hands of nine meshes,
/// cartoons included, take 0.20–0.36 of it; a human's about a quarter). Farther in it is the
/// elbow of an arm without a hand: Mixamo's Ely has none, its forearm's armour reads as a palm
/// and its narrower elbow as the wrist, a "hand" of 0.48–0.54 of the arm.
const HAND_SHARE_MAX: f64 = 0.42;

/// The arm's nodes from the shoulder to the wrist along the arm's path, scaled so that the wrist
/// is where the mesh's hand joins its forearm (where the mesh does not show it, so that the
/// skeleton's hand reaches the mesh's fingertips), and the hand turned to point along the
/// mesh's hand. An arm whose narrowing would leave its "hand" more than [`HAND_SHARE_MAX`] of
/// it has no hand: its elbow is at the narrowing and its wrist in the middle of its end
/// ([`cuff_centre`]).
fn place_arm(scene: &Scene, side: usize, shoulder_arc: f64, targets: &mut [Option<DVec3>]) {
    let src = scene.source;
    let chain = &scene.person.arms[side];
    let limb = &scene.limbs[scene.mesh.arms[side]];
    let to_wrist = src
        .path_down(chain.shoulder, chain.wrist)
        .expect("shoulder above wrist");
    let hand: Vec<usize> = src.subtree(chain.wrist).into_iter().skip(1).collect();
    let wrist = src.rest[chain.wrist];
    let fingertip = farthest(src, wrist, &hand);
    let hand_length = fingertip.map_or(0.0, |f| src.rest[f].distance(wrist));
    let arm_length = src.length(&to_wrist);
    let height = scene.high - scene.low;
    let narrowing = wrist_arc(scene.interior, limb, height);
    // A "hand" longer than a hand is a forearm beyond the elbow: the arm has no hand, and the
    // narrowing is its elbow.
    let handless_elbow = narrowing.filter(|&w| w >= HAND_SHARE_MAX * shoulder_arc);
    let (scale, elbow_share) = match (handless_elbow, narrowing) {
        (Some(elbow_arc), _) => (
            shoulder_arc / arm_length.max(1e-300),
            1.0 - elbow_arc / shoulder_arc,
        ),
        (None, Some(wrist_arc)) => (
            (shoulder_arc - wrist_arc) / arm_length.max(1e-300),
            ELBOW_SHARE,
        ),
        (None, None) => (
            shoulder_arc / (arm_length + hand_length).max(1e-300),
            ELBOW_SHARE,
        ),
    };
    let shares = shares_along(src, &to_wrist, elbow_share);
    for (&n, share) in to_wrist.iter().zip(shares) {
        targets[n] = Some(limb.at(shoulder_arc - scale * share * arm_length));
    }
    if let Some(centre) = handless_elbow.and_then(|elbow_arc| cuff_centre(scene, limb, elbow_arc)) {
        targets[chain.wrist] = Some(centre);
    }
    let wrist_at = targets[chain.wrist].expect("placed above");
    let turn = match fingertip {
        Some(f) => {
            let (a, b) = (src.rest[f] - wrist, limb.tip() - wrist_at);
            if a.length() > 0.0 && b.length() > 0.0 {
                DQuat::from_rotation_arc(a.normalize(), b.normalize())
            } else {
                DQuat::IDENTITY
            }
        }
        None => DQuat::IDENTITY,
    };
    for n in hand {
        targets[n] = Some(wrist_at + scale * (turn * (src.rest[n] - wrist)));
    }
}

/// The middle of a handless arm's end. The forearm's axis runs from the elbow at `elbow_arc`
/// along `limb` through the path's point halfway to the end (its last cells may run off to a
/// corner of the cuff); going back in from where that axis leaves the arm, the wrist is the
/// centroid of the first cut across it that lies as deep inside as the refinement wants a
/// joint to be.
fn cuff_centre(scene: &Scene, limb: &MeshLimb, elbow_arc: f64) -> Option<DVec3> {
    let interior = scene.interior;
    let cell = interior.grid.cell;
    let elbow = limb.at(elbow_arc);
    let outward = (limb.at(elbow_arc / 2.0) - elbow).normalize_or_zero();
    let mut end = 0.0;
    while outward != DVec3::ZERO
        && end < 2.0 * elbow_arc
        && interior.contains(elbow + (end + cell) * outward)
    {
        end += cell;
    }
    let depth = MARGIN_CELLS * cell;
    (0..)
        .map(|k| end - k as f64 * cell)
        .take_while(|&t| t > end / 2.0)
        .filter_map(|t| section(interior, elbow + t * outward, outward, f64::INFINITY))
        .map(|cut| cut.centroid)
        .find(|&c| scene.field.sample(c) >= depth)
}

/// The pelvis and chest from the hips and shoulders as the skeleton has them, the spine between
/// them and the nodes between pelvis and hips and between chest and shoulders.
fn place_torso(
    scene: &Scene,
    scale: f64,
    hips: [DVec3; 2],
    shoulders: [DVec3; 2],
    targets: &mut [Option<DVec3>],
) {
    let src = scene.source;
    let person = scene.person;
    let src_hips = person.legs.each_ref().map(|l| src.rest[l.hip]);
    let src_shoulders = person.arms.each_ref().map(|a| src.rest[a.shoulder]);
    let pelvis = (hips[0] + hips[1]) / 2.0
        + scale * (src.rest[person.pelvis] - (src_hips[0] + src_hips[1]) / 2.0);
    let chest = (shoulders[0] + shoulders[1]) / 2.0
        + scale * (src.rest[person.chest] - (src_shoulders[0] + src_shoulders[1]) / 2.0);
    let (src_pelvis, src_chest) = (src.rest[person.pelvis], src.rest[person.chest]);
    if let Some(spine) = src.path_down(person.pelvis, person.chest) {
        for &n in &spine {
            targets[n] = Some(map_segment(
                [src_pelvis, src_chest],
                [pelvis, chest],
                scale,
                src.rest[n],
            ));
        }
    }
    targets[person.pelvis] = Some(pelvis);
    targets[person.chest] = Some(chest);
    for side in 0..2 {
        let (hip, shoulder) = (person.legs[side].hip, person.arms[side].shoulder);
        for (top, top_at, end, end_at) in [
            (person.pelvis, pelvis, hip, hips[side]),
            (person.chest, chest, shoulder, shoulders[side]),
        ] {
            let between = src.path_down(top, end).expect("a limb below its joint");
            for &n in &between[1..between.len() - 1] {
                targets[n] = Some(map_segment(
                    [src.rest[top], src.rest[end]],
                    [top_at, end_at],
                    scale,
                    src.rest[n],
                ));
            }
        }
    }
}

/// The neck's nodes and the head's joints on the way to its top up the head's path, each as
/// high above the shoulders as the skeleton has it in the torso's scale (the chest may lie off
/// the path, below where it starts); the rest of the head (End Sites, eyes, a jaw) as the
/// skeleton has it below its parent, scaled.
fn place_neck(scene: &Scene, scale: f64, targets: &mut [Option<DVec3>]) {
    let src = scene.source;
    let person = scene.person;
    let limb = &scene.limbs[scene.mesh.head];
    let chest = targets[person.chest].expect("the chest is placed first");
    let shoulders = person.arms.each_ref().map(|a| a.shoulder);
    let mesh_level = shoulders
        .iter()
        .map(|&s| targets[s].expect("the shoulders are placed first").y)
        .sum::<f64>()
        / 2.0;
    let src_level = shoulders.iter().map(|&s| src.rest[s].y).sum::<f64>() / 2.0;
    // The neck and, within the head, the joints on the way to its top: by their height.
    let anchor = *person.neck.last().expect("the neck ends at the head");
    let top = person
        .head
        .iter()
        .copied()
        .max_by(|&a, &b| src.rest[a].y.total_cmp(&src.rest[b].y))
        .unwrap_or(anchor);
    let mut chain = person.neck.clone();
    if let Some(up) = src.path_down(anchor, top) {
        chain.extend(
            up.into_iter()
                .skip(1)
                .filter(|&n| !src.children[n].is_empty()),
        );
    }
    // The skull's base at the top of the mesh's neck: the joint that the skeleton's own
    // proportions put nearest it goes there, the joints between it and the shoulders in the
    // skeleton's proportions, those above it as the skeleton has them, scaled.
    let own_height = |n: usize| mesh_level + scale * (src.rest[n].y - src_level);
    let snapped = neck_top(scene, limb, mesh_level).and_then(|y| {
        let n = chain
            .iter()
            .copied()
            .skip(1)
            .filter(|&n| src.rest[n].y > src_level)
            .min_by(|&a, &b| {
                (own_height(a) - y)
                    .abs()
                    .total_cmp(&(own_height(b) - y).abs())
            })?;
        (y > mesh_level).then_some((src.rest[n].y, y))
    });
    for &n in chain.iter().skip(1) {
        let y = match snapped {
            Some((src_head, mesh_head)) if src.rest[n].y <= src_head => {
                mesh_level
                    + (src.rest[n].y - src_level) * (mesh_head - mesh_level)
                        / (src_head - src_level)
            }
            Some((src_head, mesh_head)) => mesh_head + scale * (src.rest[n].y - src_head),
            None => own_height(n),
        };
        // Above a body without a head, straight on up from the path's top.
        let tip = limb.tip();
        targets[n] = Some(if scene.open_neck && y > tip.y {
            tip + DVec3::Y * (y - tip.y)
        } else {
            limb.at(arc_down_to(limb, y))
        });
    }
    for &n in &person.head {
        if targets[n].is_none() {
            let p = src.parent[n].expect("below the neck");
            let parent_at = targets[p].unwrap_or(chest);
            targets[n] = Some(parent_at + scale * (src.rest[n] - src.rest[p]));
        }
    }
}

/// How much wider than the neck at its narrowest a cut must be to be the head's.
const NECK_GROWTH: f64 = 1.15;

/// The height of the top of the mesh's neck: going up the head's path from the shoulders'
/// `level`, the first level cut of the surface that is [`NECK_GROWTH`] times as wide as the
/// neck's narrowest (the narrowest in the lower 70 % between the shoulders and the top, a
/// cut's width the median distance of its crossings from the path, within [`NECK_REACH`] of
/// the height). `None` where the cuts show no neck.
fn neck_top(scene: &Scene, limb: &MeshLimb, level: f64) -> Option<f64> {
    let height = scene.high - scene.low;
    let step = LEVEL_STEP * height;
    let span = scene.high - level;
    if !(step > 0.0 && span > 4.0 * step) {
        return None;
    }
    let levels = (span / step) as usize;
    let centres: Vec<DVec3> = (0..levels)
        .map(|k| limb.at(arc_down_to(limb, level + k as f64 * step)))
        .collect();
    let reach = NECK_REACH * height;
    let mut distances: Vec<Vec<f64>> = vec![Vec::new(); levels];
    // Each edge once: where it rises.
    level_crossings(scene, level, step, levels, |k, at, rising| {
        let d = horizontal(at - centres[k]).length();
        if rising && d <= reach {
            distances[k].push(d);
        }
    });
    let widths: Vec<Option<f64>> = distances
        .iter_mut()
        .map(|d| {
            (d.len() >= 3).then(|| {
                d.sort_by(f64::total_cmp);
                d[d.len() / 2]
            })
        })
        .collect();
    let lower = (0.7 * levels as f64) as usize;
    let (narrowest, least) = (0..lower)
        .filter_map(|k| widths[k].map(|w| (k, w)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    (narrowest + 1..levels)
        .find(|&k| widths[k].is_some_and(|w| w > NECK_GROWTH * least))
        .map(|k| level + k as f64 * step)
}

/// How far from the head's path a crossing of a level cut may lie to count in [`neck_top`], as
/// a share of the height.
const NECK_REACH: f64 = 0.12;

/// How far along `limb` from its extremity it first comes down to height `y`.
fn arc_down_to(limb: &MeshLimb, y: f64) -> f64 {
    for k in 1..limb.points.len() {
        let (a, b) = (limb.points[k - 1].y, limb.points[k].y);
        if b <= y {
            let t = if a > b {
                ((a - y) / (a - b)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            return limb.arc[k - 1] + t * (limb.arc[k] - limb.arc[k - 1]);
        }
    }
    limb.length()
}
