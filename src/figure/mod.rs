//! The default figure (issue 2, SPEC §10): a humanoid skeleton with a marching motion, and one
//! closed mesh around it, both made here so that the README's run command needs nothing from
//! `../shared/data`.
//!
//! - Skeleton: ROOT `Hips` (6 channels) with two legs (hip, knee, ankle, toe, End Site), a
//!   spine (spine, chest, neck, head, End Site) and two arms (collar, shoulder, elbow, wrist,
//!   End Site), standing along +Y in a T-pose, facing +Z, about 16.5 units tall (the course
//!   data is about 15). Every joint rotates `Zrotation Yrotation Xrotation`, as the course data
//!   does (SPEC §3: R = Rz·Ry·Rx).
//! - Motion: four seconds at 120 frames per second of marching in place: knees lifted to 90°,
//!   arms swinging against the legs with elbows bending to 85°, forearms twisting ±90° about
//!   their own axis and the spine twisting ±90° (split between spine and chest) with the head
//!   turning back. Every channel is a sum of sinusoids whose periods divide the clip, so the
//!   last frame runs smoothly into the first.
//! - Mesh: the zero set of an implicit function — a smooth union of round cones around the
//!   bones, an ellipsoid head, a flattened torso — polygonised with surface nets on a regular
//!   grid (one vertex per cell the surface crosses, pulled onto the surface along the gradient;
//!   one quad per grid edge the surface crosses, split along its shorter diagonal). That gives
//!   one closed, consistently oriented, manifold component without the slivers of marching
//!   cubes. Normals are the normalised gradient of the implicit function.
//!
//! Everything is deterministic: no randomness, no parallel reductions, and numbers are rounded
//! to a few decimals before they are written (1e-5 units for positions, 1e-6 for normals, 1e-4
//! degrees for channels), which also keeps the files small.

use std::f64::consts::TAU;

use glam::DVec3;

use crate::model::mesh::{Corner, ObjMesh};
use crate::model::motion::{Bvh, Channel, Node, NodeKind};

/// BVH frame time: 120 frames per second, written as the course data writes it.
pub const FRAME_TIME: f64 = 0.0083333;
/// Frames in the clip: four seconds at 120 fps.
pub const FRAME_COUNT: usize = 480;
/// Frames per marching step cycle (left and right leg each lifted once): two seconds.
const STEP_CYCLE: usize = 240;

/// Edge length of the polygonisation grid. With the limb radii below (the thinnest part, the
/// flattened hand, is 0.42 thick) it resolves every part with at least two cells across, and
/// gives about 5 000 vertices.
pub const GRID_STEP: f64 = 0.2;
/// Width of the smooth union (units): large enough to round the joints into one skin, small
/// enough that the thighs (0.58 apart at the crotch) and the arms stay apart.
const BLEND: f64 = 0.35;
/// Rounds of tangential relaxation of the surface-nets vertices (see [`surface_nets`]).
const RELAXATION_ROUNDS: usize = 6;

const ROTATION_ZYX: [Channel; 3] = [Channel::Zrotation, Channel::Yrotation, Channel::Xrotation];
const ROOT_CHANNELS: [Channel; 6] = [
    Channel::Xposition,
    Channel::Yposition,
    Channel::Zposition,
    Channel::Zrotation,
    Channel::Yrotation,
    Channel::Xrotation,
];

/// The generated mesh and motion.
pub fn generate() -> (ObjMesh, Bvh) {
    let (mut bvh, joints) = skeleton();
    fill_motion(&mut bvh, &joints);
    let body = Body::new(&bvh, &joints);
    let mesh = surface_nets(&body);
    (mesh, bvh)
}

/// Node indices of the joints the motion and the body refer to; `[left, right]` pairs.
struct Joints {
    hips: usize,
    up_leg: [usize; 2],
    leg: [usize; 2],
    foot: [usize; 2],
    toe: [usize; 2],
    toe_end: [usize; 2],
    spine: usize,
    chest: usize,
    neck: usize,
    head: usize,
    collar: [usize; 2],
    arm: [usize; 2],
    fore_arm: [usize; 2],
    hand: [usize; 2],
    hand_end: [usize; 2],
}

/// Nodes in depth-first order of the text (SPEC §2), as the reader would produce them.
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
fn skeleton() -> (Bvh, Joints) {
    let mut b = SkeletonBuilder {
        nodes: Vec::new(),
        channel_count: 0,
    };
    let hips = b.add(None, "Hips", [0.0, 9.0, 0.0]);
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
    let spine = b.add(Some(hips), "Spine", [0.0, 1.2, 0.0]);
    let chest = b.add(Some(spine), "Chest", [0.0, 1.4, 0.0]);
    let neck = b.add(Some(chest), "Neck", [0.0, 1.8, 0.0]);
    let head = b.add(Some(neck), "Head", [0.0, 0.9, 0.0]);
    b.add(Some(head), "", [0.0, 2.2, 0.0]);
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

/// Rounds to `decimals` places, so the text is short and the same on every machine.
fn round_to(value: f64, decimals: i32) -> f64 {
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
/// about its own axis (X is applied first, SPEC §3).
fn fill_motion(bvh: &mut Bvh, j: &Joints) {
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

/// A round cone: the convex hull of a sphere of radius `ra` at `a` and one of radius `rb` at
/// `b`, measured after dividing offsets from `a` by `scale` (a flattened cross-section for the
/// torso and the hands).
#[derive(Clone, Copy, Debug)]
struct RoundCone {
    a: DVec3,
    b: DVec3,
    ra: f64,
    rb: f64,
    inverse_scale: DVec3,
}

impl RoundCone {
    fn new(a: DVec3, b: DVec3, ra: f64, rb: f64) -> Self {
        RoundCone {
            a,
            b,
            ra,
            rb,
            inverse_scale: DVec3::ONE,
        }
    }

    fn scaled(self, scale: DVec3) -> Self {
        RoundCone {
            inverse_scale: DVec3::ONE / scale,
            ..self
        }
    }

    /// Signed distance to the round cone (Quilez, "sdRoundCone"; exact when not scaled):
    /// negative inside. Its sides are tangent to both end spheres, so round cones chained
    /// end to end with matching radii join without a crease or a bulge.
    fn value(&self, p: DVec3) -> f64 {
        let pa = (p - self.a) * self.inverse_scale;
        let ba = (self.b - self.a) * self.inverse_scale;
        let l2 = ba.length_squared();
        let rr = self.ra - self.rb;
        let a2 = l2 - rr * rr;
        let il2 = 1.0 / l2;
        let y = pa.dot(ba);
        let z = y - l2;
        let x2 = (pa * l2 - ba * y).length_squared();
        let y2 = y * y * l2;
        let z2 = z * z * l2;
        let k = sign(rr) * rr * rr * x2;
        if sign(z) * a2 * z2 > k {
            // Beyond b: the sphere at b.
            (x2 + z2).sqrt() * il2 - self.rb
        } else if sign(y) * a2 * y2 < k {
            // Before a: the sphere at a.
            (x2 + y2).sqrt() * il2 - self.ra
        } else {
            // The conical side.
            ((x2 * a2 * il2).sqrt() + y * rr) * il2 - self.ra
        }
    }

    fn bounds(&self) -> (DVec3, DVec3) {
        let r = self.ra.max(self.rb) / self.inverse_scale;
        (self.a.min(self.b) - r, self.a.max(self.b) + r)
    }
}

/// GLSL's `sign`: 0 at 0 (Rust's `signum` gives ±1 there, which the round cone must not see).
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// An ellipsoid (the head), as an approximate distance: the radial excess scaled by the
/// smallest radius.
#[derive(Clone, Copy, Debug)]
struct Ellipsoid {
    centre: DVec3,
    radii: DVec3,
}

impl Ellipsoid {
    fn value(&self, p: DVec3) -> f64 {
        ((p - self.centre) / self.radii).length() * self.radii.min_element()
            - self.radii.min_element()
    }
}

/// Polynomial smooth minimum (Quilez): equals `min(a, b)` when they differ by more than `k`,
/// and rounds the crease between them otherwise (always ≤ min, so parts only grow together).
fn smooth_min(a: f64, b: f64, k: f64) -> f64 {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// The implicit body around the rest-pose skeleton: negative inside. Each part is a chain of
/// round cones joined by a plain union (they meet tangentially, so the chain is smooth without
/// help, and a smooth union along it would put a bulging ring at every joint); the parts are
/// joined by a smooth union, which rounds the creases where a limb meets the torso.
struct Body {
    parts: Vec<Vec<RoundCone>>,
    head: Ellipsoid,
    min: DVec3,
    max: DVec3,
}

impl Body {
    fn new(bvh: &Bvh, j: &Joints) -> Body {
        // Rest positions: offsets summed down the tree (nodes come parents first).
        let mut rest = vec![DVec3::ZERO; bvh.nodes.len()];
        for (i, node) in bvh.nodes.iter().enumerate() {
            rest[i] = node.offset + node.parent.map_or(DVec3::ZERO, |p| rest[p]);
        }
        let up = DVec3::Y;
        // Torso cross-sections are wider than deep.
        let torso = DVec3::new(1.0, 1.0, 0.72);
        let mut parts = vec![
            vec![
                RoundCone::new(rest[j.hips] - 0.2 * up, rest[j.spine], 1.45, 1.3).scaled(torso),
                RoundCone::new(rest[j.spine], rest[j.chest], 1.3, 1.5).scaled(torso),
                RoundCone::new(rest[j.chest], rest[j.chest] + 0.9 * up, 1.5, 1.2).scaled(torso),
            ],
            // Shoulder girdle, from one shoulder joint to the other.
            vec![RoundCone::new(rest[j.arm[1]], rest[j.arm[0]], 0.6, 0.6)],
            vec![RoundCone::new(
                rest[j.neck] - 0.4 * up,
                rest[j.head] + 0.3 * up,
                0.5,
                0.45,
            )],
            // Nose: shows which way the figure faces.
            vec![RoundCone::new(
                rest[j.head] + DVec3::new(0.0, 0.85, 1.0),
                rest[j.head] + DVec3::new(0.0, 0.75, 1.12),
                0.2,
                0.22,
            )],
        ];
        for side in 0..2 {
            let s = if side == 0 { 1.0 } else { -1.0 };
            let heel = rest[j.foot[side]] + DVec3::new(0.0, -0.3, -0.3);
            parts.extend([
                vec![
                    RoundCone::new(rest[j.up_leg[side]], rest[j.leg[side]], 0.85, 0.55),
                    RoundCone::new(rest[j.leg[side]], rest[j.foot[side]], 0.55, 0.37),
                ],
                vec![
                    RoundCone::new(heel, rest[j.toe[side]], 0.4, 0.33),
                    RoundCone::new(rest[j.toe[side]], rest[j.toe_end[side]], 0.33, 0.28),
                ],
                vec![
                    RoundCone::new(rest[j.arm[side]], rest[j.fore_arm[side]], 0.55, 0.42),
                    RoundCone::new(rest[j.fore_arm[side]], rest[j.hand[side]], 0.42, 0.32),
                ],
                // A mitten, palm down: flattened vertically.
                vec![RoundCone::new(
                    rest[j.hand[side]],
                    rest[j.hand_end[side]] - DVec3::new(0.15 * s, 0.0, 0.0),
                    0.38,
                    0.36,
                )
                .scaled(DVec3::new(1.0, 0.6, 1.0))],
            ]);
        }
        let head = Ellipsoid {
            centre: rest[j.head] + DVec3::new(0.0, 1.05, 0.1),
            radii: DVec3::new(0.95, 1.2, 1.05),
        };
        let (mut min, mut max) = (head.centre - head.radii, head.centre + head.radii);
        for cone in parts.iter().flatten() {
            let (lo, hi) = cone.bounds();
            min = min.min(lo);
            max = max.max(hi);
        }
        Body {
            parts,
            head,
            min,
            max,
        }
    }

    fn value(&self, p: DVec3) -> f64 {
        let mut value = self.head.value(p);
        for part in &self.parts {
            let part_value = part
                .iter()
                .map(|cone| cone.value(p))
                .fold(f64::INFINITY, f64::min);
            value = smooth_min(value, part_value, BLEND);
        }
        value
    }

    /// `p` moved onto the surface by Newton steps along the gradient.
    fn project(&self, mut p: DVec3) -> DVec3 {
        for _ in 0..6 {
            let value = self.value(p);
            if value.abs() < 1e-10 {
                break;
            }
            let g = self.gradient(p);
            let g2 = g.length_squared();
            if g2 < 1e-12 {
                break;
            }
            p -= g * (value / g2);
        }
        p
    }

    /// Central-difference gradient (outward: the value grows outward).
    fn gradient(&self, p: DVec3) -> DVec3 {
        const H: f64 = 1e-5;
        let dx = DVec3::new(H, 0.0, 0.0);
        let dy = DVec3::new(0.0, H, 0.0);
        let dz = DVec3::new(0.0, 0.0, H);
        DVec3::new(
            self.value(p + dx) - self.value(p - dx),
            self.value(p + dy) - self.value(p - dy),
            self.value(p + dz) - self.value(p - dz),
        ) / (2.0 * H)
    }
}

/// Surface nets (Gibson 1998) on a regular grid of [`GRID_STEP`] around the body, relaxed.
///
/// Plain surface nets leave slivers where the surface passes close to a grid point (the
/// vertices of the cells around it crowd together). So the quads are built first, then every
/// vertex is moved a few times to the mean of its neighbours and pulled back onto the surface
/// (tangential relaxation: the connectivity, hence closedness and orientation, is untouched),
/// and only then are the quads split, along the diagonal that gives the better triangles.
fn surface_nets(body: &Body) -> ObjMesh {
    let step = GRID_STEP;
    // Two empty cells of margin on every side, so no crossing touches the grid's border; the
    // origin on a multiple of the step, so the grid does not depend on rounding of the bounds.
    let origin = ((body.min / step).floor() - 2.0) * step;
    let far = ((body.max / step).ceil() + 2.0) * step;
    let n = ((far - origin) / step).round().as_uvec3() + 1;
    let size = [n.x as usize, n.y as usize, n.z as usize];
    let [nx, ny, nz] = size;
    let point = |g: [usize; 3]| origin + DVec3::new(g[0] as f64, g[1] as f64, g[2] as f64) * step;
    let index = |g: [usize; 3]| g[0] + nx * (g[1] + ny * g[2]);
    let mut values = vec![0.0; nx * ny * nz];
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                values[index([i, j, k])] = body.value(point([i, j, k]));
            }
        }
    }
    let value = |g: [usize; 3]| values[index(g)];

    // One vertex per cell with corners on both sides, first at the mean of the crossings on
    // the cell's edges.
    let cell_index = |g: [usize; 3]| g[0] + (nx - 1) * (g[1] + (ny - 1) * g[2]);
    let mut cell_vertex = vec![u32::MAX; (nx - 1) * (ny - 1) * (nz - 1)];
    let mut positions: Vec<DVec3> = Vec::new();
    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let corner = |c: usize| [i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1)];
                let inside = (0..8).filter(|&c| value(corner(c)) < 0.0).count();
                if inside == 0 || inside == 8 {
                    continue;
                }
                let mut sum = DVec3::ZERO;
                let mut crossings = 0.0;
                for c in 0..8 {
                    for bit in [1, 2, 4] {
                        if c & bit != 0 {
                            continue;
                        }
                        let (a, b) = (corner(c), corner(c | bit));
                        let (va, vb) = (value(a), value(b));
                        if (va < 0.0) != (vb < 0.0) {
                            sum += point(a).lerp(point(b), va / (va - vb));
                            crossings += 1.0;
                        }
                    }
                }
                cell_vertex[cell_index([i, j, k])] = positions.len() as u32;
                positions.push(sum / crossings);
            }
        }
    }

    // One quad per grid edge the surface crosses, joining the four cells around the edge,
    // wound counter-clockwise seen from outside.
    let mut quads: Vec<[u32; 4]> = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let g = [i, j, k];
                for axis in 0..3 {
                    let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
                    if g[axis] + 1 >= size[axis] || g[b] == 0 || g[c] == 0 {
                        continue;
                    }
                    let mut h = g;
                    h[axis] += 1;
                    let low_inside = value(g) < 0.0;
                    if low_inside == (value(h) < 0.0) {
                        continue;
                    }
                    // Cells at (b−1, c−1), (b, c−1), (b, c), (b−1, c): counter-clockwise about
                    // +axis, since axis × b = c.
                    let mut quad = [0u32; 4];
                    for (q, (db, dc)) in [(1, 1), (0, 1), (0, 0), (1, 0)].into_iter().enumerate() {
                        let mut cell = g;
                        cell[b] -= db;
                        cell[c] -= dc;
                        quad[q] = cell_vertex[cell_index(cell)];
                    }
                    if !low_inside {
                        // Inside at the far end: the outward normal is −axis.
                        quad.reverse();
                    }
                    quads.push(quad);
                }
            }
        }
    }

    // Neighbours of each vertex along quad sides, sorted, for the relaxation.
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); positions.len()];
    for quad in &quads {
        for s in 0..4 {
            let (a, b) = (quad[s], quad[(s + 1) % 4]);
            neighbours[a as usize].push(b);
            neighbours[b as usize].push(a);
        }
    }
    for list in &mut neighbours {
        list.sort_unstable();
        list.dedup();
    }
    for p in &mut positions {
        *p = body.project(*p);
    }
    for _ in 0..RELAXATION_ROUNDS {
        positions = neighbours
            .iter()
            .map(|list| {
                let mean = list
                    .iter()
                    .fold(DVec3::ZERO, |sum, &k| sum + positions[k as usize])
                    / list.len() as f64;
                body.project(mean)
            })
            .collect();
    }

    let positions: Vec<DVec3> = positions
        .iter()
        .map(|p| p.to_array().map(|x| round_to(x, 5)).into())
        .collect();
    let normals: Vec<DVec3> = positions
        .iter()
        .map(|&p| {
            let normal = body.gradient(p).normalize();
            normal.to_array().map(|x| round_to(x, 6)).into()
        })
        .collect();

    let mut corners = Vec::with_capacity(quads.len() * 6);
    let mut face_start = Vec::with_capacity(quads.len() * 2 + 1);
    face_start.push(0u32);
    for q in quads {
        let split_02 = [[q[0], q[1], q[2]], [q[0], q[2], q[3]]];
        let split_13 = [[q[1], q[2], q[3]], [q[1], q[3], q[0]]];
        let quality = |pair: &[[u32; 3]; 2]| {
            pair.iter()
                .map(|t| smallest_angle_cosine_complement(t.map(|v| positions[v as usize])))
                .fold(f64::INFINITY, f64::min)
        };
        let triangles = if quality(&split_02) >= quality(&split_13) {
            split_02
        } else {
            split_13
        };
        for triangle in triangles {
            for v in triangle {
                corners.push(Corner {
                    v,
                    vt: None,
                    vn: Some(v),
                });
            }
            face_start.push(corners.len() as u32);
        }
    }
    ObjMesh {
        positions,
        position_extras: Vec::new(),
        texcoords: Vec::new(),
        normals,
        corners,
        face_start,
        passthrough: Vec::new(),
    }
}

/// `1 − cos` of the triangle's smallest angle: larger is better, 0 for a degenerate one.
fn smallest_angle_cosine_complement(corners: [DVec3; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let (a, b, c) = (corners[k], corners[(k + 1) % 3], corners[(k + 2) % 3]);
            let (u, v) = (b - a, c - a);
            let lengths = u.length() * v.length();
            if lengths == 0.0 {
                0.0
            } else {
                1.0 - u.dot(v) / lengths
            }
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The round cone is the union of the balls along its axis with linearly varying radius
    /// (the convex hull of its end spheres), so outside it its value is the smallest
    /// `|p − c(t)| − r(t)`, and inside it is negative.
    #[test]
    fn round_cone_is_the_distance_to_the_hull_of_its_end_spheres() {
        let cones = [
            RoundCone::new(DVec3::ZERO, DVec3::new(0.0, 4.0, 0.0), 1.0, 0.5),
            RoundCone::new(
                DVec3::new(1.0, 2.0, 3.0),
                DVec3::new(-2.0, 0.5, 3.5),
                0.3,
                0.8,
            ),
            RoundCone::new(DVec3::ZERO, DVec3::X, 0.4, 0.4),
        ];
        for cone in cones {
            let brute = |p: DVec3| {
                (0..=20_000)
                    .map(|k| {
                        let t = k as f64 / 20_000.0;
                        p.distance(cone.a.lerp(cone.b, t)) - (cone.ra + (cone.rb - cone.ra) * t)
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            for i in 0..9 {
                for j in 0..9 {
                    for k in 0..9 {
                        let p = DVec3::new(i as f64, j as f64, k as f64) * 0.9
                            - DVec3::new(3.6, 1.5, 1.0);
                        let expected = brute(p);
                        let value = cone.value(p);
                        if expected > 0.0 {
                            assert!(
                                (value - expected).abs() < 1e-6,
                                "{cone:?} at {p}: expected distance {expected}, found {value}"
                            );
                        } else {
                            assert!(value <= 1e-9, "{cone:?} at {p}: inside, found {value}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn smooth_min_only_touches_values_closer_than_its_width() {
        assert_eq!(smooth_min(1.0, 2.0, 0.5), 1.0);
        assert_eq!(smooth_min(-3.0, 0.0, 0.5), -3.0);
        // Equal values: the crease is rounded by k/4.
        assert!((smooth_min(1.0, 1.0, 0.4) - 0.9).abs() < 1e-12);
    }
}
