//! `B`: the combined linear and spherical deformation of spec §7, spherical blend skinning
//! (Kavan & Žára, "Spherical Blend Skinning: A Real-time Deformation of Articulated Models",
//! I3D 2005).
//!
//! A vertex keeps at most [`SPHERICAL_MAX_BONES`] of its largest weights that are at least
//! [`SPHERICAL_MIN_WEIGHT`], renormalised; vertices with the same set of bones (sorted bone
//! ids) share one centre of rotation `r_c` per frame, the least-squares solution of
//! `(R_a − R_b) r_c = t_b − t_a` over every pair (a, b) of the set (the point that all the
//! set's bones move most nearly alike). Then
//!
//! `v' = Q (v − r_c) + Σ_j w_j M_j r_c`
//!
//! with Q the normalised weighted sum of the set's rotation quaternions, each sign-aligned with
//! the vertex's heaviest bone: the rotation is blended on the sphere (no collapse under bends
//! and twists) and only the centre is carried by the linear blend. Normals turn by Q.
//!
//! The least-squares system is singular more often than not: for two bones, `R_a − R_b` has
//! the relative rotation axis as its null space (any point of that axis through the joint is
//! a valid centre, and the result does not depend on which), and with all rotations equal it
//! vanishes (any point works). So the normal equations are solved in their eigenbasis (a
//! pseudo-inverse): determined directions to rounding, undetermined ones keeping the
//! coordinate of a reference point, the centroid of the set's rest vertices, which keeps
//! `v − r_c` small (good for the f32 path).

use std::collections::HashMap;

use glam::{DMat3, DMat4, DQuat, DVec3, DVec4, Vec3A, Vec4};

use super::dual_quaternion::{rotate_f32, rotate_f64};
use super::{Skinning, SPHERICAL_MAX_BONES, SPHERICAL_MIN_WEIGHT};
use crate::skinning::Vertex;

/// Eigenvalues of the centre's normal matrix below this fraction of the largest count as zero:
/// rounding leaves a true zero near 1e-16 of the largest, and along a direction this weakly
/// determined the deformation hardly depends on the centre.
const CENTRE_RANK_TOLERANCE: f64 = 1e-9;

/// Below this largest eigenvalue (rotations within ~1e-12 rad of each other) the set's
/// rotations are equal for all purposes and the centre is the reference point.
const CENTRE_RANK_FLOOR: f64 = 1e-24;

/// `vertex_set` entries: set index in the low bits, the slot of the heaviest bone in the top two.
const HEAVIEST_SHIFT: u32 = 30;
const SET_MASK: u32 = (1 << HEAVIEST_SHIFT) - 1;
/// A vertex without any positive weight: it keeps its rest pose.
const NO_SET: u32 = u32::MAX;

/// One distinct bone set of `B`.
#[derive(Clone, Debug)]
struct BoneSet {
    /// Ascending bone ids; only the first `len` are used.
    bones: [u32; SPHERICAL_MAX_BONES],
    len: usize,
    /// Centroid of the rest positions of the set's vertices: the point the centre is pulled
    /// towards in its undetermined directions.
    reference: DVec3,
}

/// The `B` weights: per vertex its bone set and the set's weights in slot order.
#[derive(Clone, Debug, Default)]
pub(super) struct SphericalBinding {
    sets: Vec<BoneSet>,
    vertex_set: Vec<u32>,
    weights: Vec<[f64; SPHERICAL_MAX_BONES]>,
    weights_f32: Vec<[f32; SPHERICAL_MAX_BONES]>,
}

impl SphericalBinding {
    /// From a dense column-major W and the rest positions it weights.
    pub(super) fn new(weights: &[f64], positions: &[DVec3], bone_count: usize) -> Self {
        let vertex_count = positions.len();
        let mut binding = SphericalBinding {
            vertex_set: Vec::with_capacity(vertex_count),
            weights: Vec::with_capacity(vertex_count),
            weights_f32: Vec::with_capacity(vertex_count),
            ..SphericalBinding::default()
        };
        let mut set_index: HashMap<[u32; SPHERICAL_MAX_BONES], u32> = HashMap::new();
        let mut centroid_sum: Vec<(DVec3, usize)> = Vec::new();
        let mut row: Vec<(u32, f64)> = Vec::with_capacity(bone_count);
        for (i, &position) in positions.iter().enumerate() {
            row.clear();
            row.extend(
                (0..bone_count)
                    .map(|j| (j as u32, weights[j * vertex_count + i]))
                    .filter(|&(_, w)| w > 0.0 && w.is_finite()),
            );
            row.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            // The largest ≤ 4 weights ≥ 0.01 (§7). With more than 100 bones a row may have
            // none that large; it then keeps its largest ones, so that it still moves.
            let large = row
                .iter()
                .take(SPHERICAL_MAX_BONES)
                .take_while(|&&(_, w)| w >= SPHERICAL_MIN_WEIGHT)
                .count();
            let kept = if large > 0 {
                large
            } else {
                row.len().min(SPHERICAL_MAX_BONES)
            };
            if kept == 0 {
                binding.vertex_set.push(NO_SET);
                binding.weights.push([0.0; SPHERICAL_MAX_BONES]);
                binding.weights_f32.push([0.0; SPHERICAL_MAX_BONES]);
                continue;
            }
            let heaviest_bone = row[0].0;
            let chosen = &mut row[..kept];
            chosen.sort_by_key(|&(j, _)| j);
            let total: f64 = chosen.iter().map(|&(_, w)| w).sum();
            let mut key = [u32::MAX; SPHERICAL_MAX_BONES];
            let mut set_weights = [0.0; SPHERICAL_MAX_BONES];
            let mut heaviest_slot = 0;
            for (slot, &(j, w)) in chosen.iter().enumerate() {
                key[slot] = j;
                set_weights[slot] = w / total;
                if j == heaviest_bone {
                    heaviest_slot = slot as u32;
                }
            }
            let set = *set_index.entry(key).or_insert_with(|| {
                binding.sets.push(BoneSet {
                    bones: key,
                    len: kept,
                    reference: DVec3::ZERO,
                });
                centroid_sum.push((DVec3::ZERO, 0));
                (binding.sets.len() - 1) as u32
            });
            centroid_sum[set as usize].0 += position;
            centroid_sum[set as usize].1 += 1;
            binding
                .vertex_set
                .push(set | (heaviest_slot << HEAVIEST_SHIFT));
            binding.weights.push(set_weights);
            binding.weights_f32.push(set_weights.map(|w| w as f32));
        }
        for (set, (sum, count)) in binding.sets.iter_mut().zip(centroid_sum) {
            set.reference = sum / count as f64;
        }
        binding
    }

    /// Calls `request` with an address in every cache line of the per-vertex data of
    /// `vertices` (set words and weights), for a prefetch.
    #[cfg(target_arch = "x86_64")]
    pub(super) fn prefetch(
        &self,
        vertices: std::ops::Range<usize>,
        mut request: impl FnMut(*const i8),
    ) {
        for w in self.weights_f32[vertices.clone()].iter().step_by(4) {
            request((w as *const [f32; SPHERICAL_MAX_BONES]).cast());
        }
        for s in self.vertex_set[vertices].iter().step_by(16) {
            request((s as *const u32).cast());
        }
    }

    /// Bytes the f32 kernel reads per frame from the binding (set ids and weights).
    pub(super) fn streamed_bytes(&self) -> usize {
        std::mem::size_of_val(&self.vertex_set[..]) + std::mem::size_of_val(&self.weights_f32[..])
    }

    pub(super) fn set_count(&self) -> usize {
        self.sets.len()
    }

    /// Per-frame data: each set's centre of rotation, the points its bones carry that centre
    /// to, and its bones' quaternions sign-aligned with each possible heaviest slot.
    pub(super) fn pose(&self, bone_transforms: &[DMat4]) -> Pose64 {
        let rotations: Vec<DMat3> = bone_transforms
            .iter()
            .map(|m| DMat3::from_mat4(*m))
            .collect();
        let quaternions: Vec<DVec4> = rotations
            .iter()
            .map(|r| DVec4::from(DQuat::from_mat3(r).normalize()))
            .collect();
        let sets = self
            .sets
            .iter()
            .map(|set| {
                let bones = &set.bones[..set.len];
                let centre = centre_of_rotation(bones, &rotations, bone_transforms, set.reference);
                let mut carried = [DVec3::ZERO; SPHERICAL_MAX_BONES];
                let mut aligned = [[DVec4::ZERO; SPHERICAL_MAX_BONES]; SPHERICAL_MAX_BONES];
                for (slot, &bone) in bones.iter().enumerate() {
                    carried[slot] = bone_transforms[bone as usize].transform_point3(centre);
                }
                for (heaviest, row) in aligned.iter_mut().enumerate().take(set.len) {
                    let reference = quaternions[bones[heaviest] as usize];
                    for (slot, &bone) in bones.iter().enumerate() {
                        let q = quaternions[bone as usize];
                        row[slot] = if q.dot(reference) < 0.0 { -q } else { q };
                    }
                }
                SetPose64 {
                    centre,
                    carried,
                    aligned,
                }
            })
            .collect();
        Pose64 { sets }
    }

    /// The f64 deformation of vertex `i` applied to `position` and `normal`.
    pub(super) fn deform_f64(
        &self,
        pose: &Pose64,
        i: usize,
        position: DVec3,
        normal: DVec3,
    ) -> (DVec3, DVec3) {
        let packed = self.vertex_set[i];
        if packed == NO_SET {
            return (position, normal);
        }
        let set = &pose.sets[(packed & SET_MASK) as usize];
        let aligned = &set.aligned[(packed >> HEAVIEST_SHIFT) as usize];
        let weights = &self.weights[i];
        let mut q = DVec4::ZERO;
        let mut carried = DVec3::ZERO;
        for slot in 0..SPHERICAL_MAX_BONES {
            q += weights[slot] * aligned[slot];
            carried += weights[slot] * set.carried[slot];
        }
        // Sign-aligned positive weights keep the sum away from zero (its dot with the
        // heaviest quaternion is at least that bone's weight).
        let q = q.normalize();
        (
            rotate_f64(q, position - set.centre) + carried,
            rotate_f64(q, normal),
        )
    }
}

/// Least-squares centre of rotation of a bone set (module docs): the normal equations
/// `N r = g` of `(R_a − R_b) r = t_b − t_a` over all pairs, solved in N's eigenbasis. Along
/// eigenvectors with an eigenvalue below [`CENTRE_RANK_TOLERANCE`] of the largest (the
/// undetermined directions) `r` keeps the reference's coordinate.
fn centre_of_rotation(
    bones: &[u32],
    rotations: &[DMat3],
    transforms: &[DMat4],
    reference: DVec3,
) -> DVec3 {
    let mut normal_matrix = DMat3::ZERO;
    let mut right_side = DVec3::ZERO;
    for (k, &a) in bones.iter().enumerate() {
        for &b in &bones[k + 1..] {
            let (a, b) = (a as usize, b as usize);
            let difference = rotations[a] - rotations[b];
            let offset = transforms[b].w_axis.truncate() - transforms[a].w_axis.truncate();
            normal_matrix += difference.transpose() * difference;
            right_side += difference.transpose() * offset;
        }
    }
    let (values, vectors) = symmetric_eigen(normal_matrix);
    let largest = values.iter().copied().fold(0.0, f64::max);
    if largest.is_nan() || largest <= CENTRE_RANK_FLOOR {
        return reference;
    }
    // Solve for the step from the reference, so that dropped directions leave it unchanged.
    let residual = right_side - normal_matrix * reference;
    let mut centre = reference;
    for (&value, &vector) in values.iter().zip(&vectors) {
        if value > CENTRE_RANK_TOLERANCE * largest {
            centre += vector * (vector.dot(residual) / value);
        }
    }
    if centre.is_finite() {
        centre
    } else {
        reference
    }
}

/// Eigenvalues and unit eigenvectors of a symmetric 3×3 matrix by cyclic Jacobi rotations
/// (Numerical Recipes §11.1): accurate to rounding even for (near-)repeated or zero
/// eigenvalues, which a closed-form inverse of the near-singular `N` is not.
fn symmetric_eigen(m: DMat3) -> ([f64; 3], [DVec3; 3]) {
    // Row-major copy (m is symmetric, so rows and columns agree).
    let mut a = m.to_cols_array_2d();
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..50 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        let diagonal = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if off <= 1e-40 * diagonal || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = if theta >= 0.0 { 1.0 } else { -1.0 } / (theta.abs() + theta.hypot(1.0));
            let c = 1.0 / t.hypot(1.0);
            let s = t * c;
            for row in &mut a {
                let (kp, kq) = (row[p], row[q]);
                row[p] = c * kp - s * kq;
                row[q] = s * kp + c * kq;
            }
            let (row_p, row_q) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * row_p[k] - s * row_q[k];
                a[q][k] = s * row_p[k] + c * row_q[k];
            }
            for row in &mut v {
                let (kp, kq) = (row[p], row[q]);
                row[p] = c * kp - s * kq;
                row[q] = s * kp + c * kq;
            }
        }
    }
    let values = [a[0][0], a[1][1], a[2][2]];
    let vectors = [0, 1, 2].map(|k| DVec3::new(v[0][k], v[1][k], v[2][k]));
    (values, vectors)
}

/// One set's per-frame data, f64.
#[derive(Clone, Copy, Debug)]
struct SetPose64 {
    centre: DVec3,
    carried: [DVec3; SPHERICAL_MAX_BONES],
    /// `aligned[h][k]`: quaternion of slot k, sign-aligned with that of slot h.
    aligned: [[DVec4; SPHERICAL_MAX_BONES]; SPHERICAL_MAX_BONES],
}

/// Per-frame data of every set, f64.
pub(super) struct Pose64 {
    sets: Vec<SetPose64>,
}

/// One set's per-frame data, f32.
#[derive(Clone, Copy, Debug)]
struct SetPose32 {
    centre: Vec3A,
    carried: [Vec3A; SPHERICAL_MAX_BONES],
    aligned: [[Vec4; SPHERICAL_MAX_BONES]; SPHERICAL_MAX_BONES],
}

/// Per-frame data of every set, f32.
pub(super) struct Pose32 {
    sets: Vec<SetPose32>,
}

impl Pose64 {
    pub(super) fn to_f32(&self) -> Pose32 {
        Pose32 {
            sets: self
                .sets
                .iter()
                .map(|s| SetPose32 {
                    centre: s.centre.as_vec3().into(),
                    carried: s.carried.map(|c| c.as_vec3().into()),
                    aligned: s.aligned.map(|row| row.map(|q| q.as_vec4())),
                })
                .collect(),
        }
    }
}

/// Skins vertices `first..first + out.len()` into `out`.
#[inline(always)]
pub(super) fn skin_chunk(skinning: &Skinning, pose: &Pose32, first: usize, out: &mut [Vertex]) {
    let binding = &skinning.spherical;
    let range = first..first + out.len();
    let rest = &skinning.rest[range.clone()];
    let vertex_set = &binding.vertex_set[range.clone()];
    let weights = &binding.weights_f32[range];
    for (((out_vertex, rest_vertex), &packed), w) in
        out.iter_mut().zip(rest).zip(vertex_set).zip(weights)
    {
        if packed == NO_SET {
            *out_vertex = *rest_vertex;
            continue;
        }
        let set = &pose.sets[(packed & SET_MASK) as usize];
        let aligned = &set.aligned[(packed >> HEAVIEST_SHIFT) as usize];
        let q = aligned[0] * w[0] + aligned[1] * w[1] + aligned[2] * w[2] + aligned[3] * w[3];
        let q = q * q.length_recip();
        let carried = set.carried[0] * w[0]
            + set.carried[1] * w[1]
            + set.carried[2] * w[2]
            + set.carried[3] * w[3];
        let position = Vec3A::from(rest_vertex.position);
        let normal = Vec3A::from(rest_vertex.normal);
        *out_vertex = Vertex {
            position: (rotate_f32(q, position - set.centre) + carried).into(),
            normal: rotate_f32(q, normal).into(),
        };
    }
}
