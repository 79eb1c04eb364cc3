//! Smooth skinning (spec §7): deforms the rest-pose positions and normals for one motion frame
//! and writes them straight into the renderer's per-frame vertex slice. Free of Vulkan.
//!
//! Three deformations, each given the bone transforms `M_b(t) = G_p(t) · G_p(rest)⁻¹` of §3
//! (rigid: BVH has no scale):
//!
//! - `b` ([`SkinMethod::Linear`]): linear blend skinning, `v' = Σ_j W_ij M_j v`, normals by the
//!   blended linear part, renormalised.
//! - `B` ([`SkinMethod::Spherical`]): spherical blend skinning (Kavan & Žára, I3D 2005), see
//!   [`spherical`].
//! - `D` ([`SkinMethod::DualQuaternion`]): dual quaternion skinning (Kavan, Collins, Žára &
//!   O'Sullivan 2007), see [`dual_quaternion`].
//!
//! W arrives dense and column-major from the rig; [`Skinning::new`] converts it once into
//! sparse rows: each row drops its smallest weights while they sum to at most
//! [`WEIGHT_PRUNE_TOTAL`] and is renormalised to sum 1 (the issue allows this when the posed
//! figure stays within 1e-6 of its height of the full-W result; `tests/skinning_person.rs`
//! checks that on person-small). Each row is stored heaviest bone first, which `D` needs for
//! its sign alignment.
//!
//! Two paths per method share that data: [`Skinning::skin_into`] in f32 for the renderer
//! (per-frame bone data prepared once, vertices in parallel chunks written in place; AVX2+FMA
//! kernels where the CPU has them, see `simd`, which for `b` and `D` read the rows grouped by
//! length and quantised to integer steps of 6e-8, see `runs`), and [`Skinning::skin_f64`] in
//! f64 for tests, `--pose-out` and the camera framing.

mod dual_quaternion;
mod file_normals;
pub mod influences;
mod linear;
mod runs;
#[cfg(target_arch = "x86_64")]
mod simd;
mod spherical;
mod vertex;

use glam::{DMat4, DVec3};
use rayon::prelude::*;

use crate::rig::Rig;

pub use vertex::Vertex;

/// The three deformations of §6/§7.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkinMethod {
    /// `b`: linear blend skinning.
    Linear,
    /// `B`: combined linear and spherical (Kavan & Žára 2005).
    Spherical,
    /// `D`: dual quaternion skinning (Kavan et al. 2007).
    DualQuaternion,
}

impl SkinMethod {
    pub fn name(self) -> &'static str {
        match self {
            SkinMethod::Linear => "linear",
            SkinMethod::Spherical => "spherical",
            SkinMethod::DualQuaternion => "dq",
        }
    }

    /// All three, in the order of the keys `b`, `B`, `D`.
    pub const ALL: [SkinMethod; 3] = [
        SkinMethod::Linear,
        SkinMethod::Spherical,
        SkinMethod::DualQuaternion,
    ];
}

/// Each sparse row of W drops its smallest weights as long as together they sum to at most
/// this, then is renormalised. Heat-diffusion weights (§4) decay smoothly away from a bone and
/// never reach exactly zero, so without pruning every vertex would blend every bone. Bounding
/// the dropped *total* (rather than each weight, as a 1e-6 cut-off per weight would) bounds
/// the change of every posed vertex by 1e-7 × the largest distance between the points two of
/// its bones carry it to: on person-small + rundive about 1e-8 of the figure's height, well
/// inside the 1e-6 allowed, at 8.0 weights per vertex (a 1e-6 cut-off per weight keeps 6.5 but
/// moves vertices by 1.01e-6 of the height at frame 213: over the limit).
pub const WEIGHT_PRUNE_TOTAL: f64 = 1e-7;

/// Sorts a row of (bone or joint, weight) heaviest first by magnitude, ties by id (so the
/// order is deterministic), as every rule over W's rows reads them. The keys are integers:
/// for the non-negative magnitudes the order of the bits is [`f64::total_cmp`]'s, so this is
/// that order, at a fraction of the cost.
pub(crate) fn sort_heaviest_first(row: &mut [(u32, f64)]) {
    row.sort_unstable_by_key(|&(id, w)| (std::cmp::Reverse(w.abs().to_bits()), id));
}

/// W's row as the skinning plays it, before renormalising: heaviest first, its smallest
/// weights dropped while together they stay within [`WEIGHT_PRUNE_TOTAL`] ([`pruned_len`]).
/// A weight over that total is never dropped, so when all the others together stay well
/// within it, they all go without being sorted (the usual row of heat-diffusion weights: a
/// few heavy bones and a long tail of tiny ones); otherwise the row is sorted and pruned.
pub(crate) fn keep_heaviest(row: &mut Vec<(u32, f64)>) {
    let small = |w: f64| w.abs() <= WEIGHT_PRUNE_TOTAL;
    let small_total: f64 = row
        .iter()
        .map(|&(_, w)| w)
        .filter(|&w| small(w))
        .map(f64::abs)
        .sum();
    // In whatever order they are added, the dropping's sums differ from this one by a few
    // roundings: a margin of 1e-9 keeps every one of them under the total. (A NaN, which
    // the sorted rule drops once it reaches it, takes that path.)
    let any_nan = row.iter().any(|&(_, w)| w.is_nan());
    if small_total <= WEIGHT_PRUNE_TOTAL * (1.0 - 1e-9) && !any_nan {
        row.retain(|&(_, w)| !small(w));
        sort_heaviest_first(row);
    } else {
        sort_heaviest_first(row);
        row.truncate(pruned_len(row, 0));
    }
}

/// How many of `row` (heaviest first) stay when its smallest weights are dropped while
/// together they sum to at most [`WEIGHT_PRUNE_TOTAL`], at least `keep` of them.
pub(crate) fn pruned_len(row: &[(u32, f64)], keep: usize) -> usize {
    let mut kept = row.len();
    let mut dropped = 0.0;
    while kept > keep {
        // (Written so that a NaN, which no comparison holds for, is dropped.)
        if dropped + row[kept - 1].1.abs() > WEIGHT_PRUNE_TOTAL {
            break;
        }
        dropped += row[kept - 1].1.abs();
        kept -= 1;
    }
    kept
}

/// `B` keeps at most this many bones per vertex (§7).
pub const SPHERICAL_MAX_BONES: usize = 4;

/// `B` keeps only weights at least this large (§7).
pub const SPHERICAL_MIN_WEIGHT: f64 = 0.01;

/// Vertices per parallel task: large enough that scheduling costs nothing next to the work,
/// small enough that both cores stay busy to the end of the mesh.
const CHUNK_VERTICES: usize = 4096;

/// The implementations of the f32 render path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernels {
    /// Plain Rust on glam's vectors: any CPU, any W.
    Portable,
    /// AVX2 + FMA (x86_64), `b` and `D` over rows grouped by length.
    Avx2,
}

/// Sparse rows of W: vertex i's influences are `start[i]..start[i + 1]` of `bone`/`weight`,
/// heaviest first, summing to 1.
#[derive(Clone, Debug, Default)]
struct Influences {
    start: Vec<u32>,
    bone: Vec<u32>,
    weight: Vec<f64>,
    /// `weight` rounded to f32, for the portable render path.
    weight_f32: Vec<f32>,
}

/// The quantised weight that stands for 1 (24 bits, so every step is exact in f32).
const PACKED_WEIGHT_ONE: u32 = (1 << 24) - 1;

/// Bone ids that fit the quantised rows (one byte each).
const PACKED_MAX_BONES: usize = 256;

impl Influences {
    fn range(&self, vertex: usize) -> std::ops::Range<usize> {
        self.start[vertex] as usize..self.start[vertex + 1] as usize
    }

    /// From a dense column-major W (`weights[j * V + i]`): each row loses its smallest
    /// weights while together they stay within [`WEIGHT_PRUNE_TOTAL`], then is renormalised.
    fn from_dense(weights: &[f64], vertex_count: usize, bone_count: usize) -> Influences {
        let mut influences = Influences {
            start: Vec::with_capacity(vertex_count + 1),
            ..Influences::default()
        };
        influences.start.push(0);
        let mut row: Vec<(u32, f64)> = Vec::with_capacity(bone_count);
        for i in 0..vertex_count {
            row.clear();
            row.extend(
                (0..bone_count)
                    .map(|j| (j as u32, weights[j * vertex_count + i]))
                    .filter(|&(_, w)| w != 0.0),
            );
            keep_heaviest(&mut row);
            let total: f64 = row.iter().map(|&(_, w)| w).sum();
            // A row with no usable weight (it cannot come from the rig, whose rows sum to 1,
            // but a hand-made W can have one) stays empty: that vertex keeps its rest pose.
            if total.is_finite() && total > 0.0 {
                for &(j, w) in &row {
                    let w = w / total;
                    influences.bone.push(j);
                    influences.weight.push(w);
                    influences.weight_f32.push(w as f32);
                }
            }
            influences.start.push(influences.bone.len() as u32);
        }
        influences
    }

    /// Row `vertex` quantised for the vector kernels, into `row` as (bone, weight ×
    /// [`PACKED_WEIGHT_ONE`]), heaviest first: the quantised weights of the row sum to exactly
    /// [`PACKED_WEIGHT_ONE`], so the blended transform stays affine. Steps of 6e-8 are as fine
    /// as f32's own rounding of a weight near 1. `None` when a bone id does not fit a byte or
    /// a weight is outside [0, 1] (a hand-made W); the portable kernels serve those.
    fn quantised_row(&self, vertex: usize, row: &mut Vec<(u8, u32)>) -> Option<()> {
        row.clear();
        let range = self.range(vertex);
        let mut total: i64 = 0;
        for (&bone, &w) in self.bone[range.clone()].iter().zip(&self.weight[range]) {
            if bone as usize >= PACKED_MAX_BONES || !(0.0..=1.0).contains(&w) {
                return None;
            }
            let q = (w * PACKED_WEIGHT_ONE as f64).round() as u32;
            total += i64::from(q);
            row.push((bone as u8, q));
        }
        if let Some(first) = row.first_mut() {
            // Rounding leaves the row a few steps off 1: the heaviest weight takes them.
            let heaviest = i64::from(first.1) + i64::from(PACKED_WEIGHT_ONE) - total;
            if !(0..=i64::from(PACKED_WEIGHT_ONE)).contains(&heaviest) {
                return None;
            }
            first.1 = heaviest as u32;
        }
        Some(())
    }
}

/// Everything the three deformations need from the rest pose and W, prepared once.
pub struct Skinning {
    vertex_count: usize,
    bone_count: usize,
    rest_positions: Vec<DVec3>,
    rest_normals: Vec<DVec3>,
    /// The rest pose in f32, for the render path.
    rest: Vec<Vertex>,
    influences: Influences,
    /// The quantised rows grouped by length, for the AVX2 kernels: made only where they run
    /// (an x86_64 CPU with AVX2 and FMA, and every row quantised), so `Some` is exactly "the
    /// AVX2 kernels are available"; otherwise the portable kernels serve every method.
    runs: Option<runs::Runs>,
    spherical: spherical::SphericalBinding,
}

impl Skinning {
    /// From rest positions, rest unit normals (one per vertex) and a rig over them.
    pub fn new(positions: &[DVec3], normals: &[DVec3], rig: &Rig) -> Skinning {
        assert_eq!(
            rig.vertex_count,
            positions.len(),
            "the rig must be made for these vertices"
        );
        Skinning::from_weights(positions, normals, &rig.weights, rig.bone_count)
    }

    /// From rest positions, rest unit normals and a dense column-major W
    /// (`weights[j * V + i]`, V × `bone_count`).
    pub fn from_weights(
        positions: &[DVec3],
        normals: &[DVec3],
        weights: &[f64],
        bone_count: usize,
    ) -> Skinning {
        let vertex_count = positions.len();
        assert_eq!(normals.len(), vertex_count, "one rest normal per vertex");
        assert_eq!(
            weights.len(),
            vertex_count * bone_count,
            "W must be V × B, column-major"
        );
        let rest: Vec<Vertex> = positions
            .iter()
            .zip(normals)
            .map(|(p, n)| Vertex {
                position: p.as_vec3().into(),
                normal: n.as_vec3().into(),
            })
            .collect();
        let influences = Influences::from_dense(weights, vertex_count, bone_count);
        #[cfg(target_arch = "x86_64")]
        let runs = simd::available()
            .then(|| runs::Runs::new(&influences, &rest))
            .flatten();
        #[cfg(not(target_arch = "x86_64"))]
        let runs = None;
        Skinning {
            runs,
            vertex_count,
            bone_count,
            rest_positions: positions.to_vec(),
            rest_normals: normals.to_vec(),
            rest,
            influences,
            spherical: spherical::SphericalBinding::new(weights, positions, bone_count),
        }
    }

    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// The rest pose as the render path draws it (f32): what every method gives back there.
    pub fn rest_vertices(&self) -> &[Vertex] {
        &self.rest
    }

    /// Number of (vertex, bone) weights kept after pruning.
    pub fn influence_count(&self) -> usize {
        self.influences.bone.len()
    }

    /// Bytes one frame of `method` reads and writes on the fastest kernels (the records it
    /// streams: rest vertices, weights and their indices, output vertices; not the per-frame
    /// bone tables, which stay in cache).
    pub fn streamed_bytes(&self, method: SkinMethod) -> usize {
        let vertex = std::mem::size_of::<Vertex>();
        let v = self.vertex_count;
        match (method, &self.runs) {
            (SkinMethod::Spherical, _) => v * (2 * vertex) + self.spherical.streamed_bytes(),
            (_, Some(runs)) => v * vertex + runs.streamed_bytes(),
            (_, None) => {
                v * (2 * vertex + 4)
                    + self.influences.bone.len()
                        * (std::mem::size_of::<u32>() + std::mem::size_of::<f32>())
            }
        }
    }

    /// Number of distinct bone sets of `B` (each gets one centre of rotation per frame).
    pub fn spherical_set_count(&self) -> usize {
        self.spherical.set_count()
    }

    /// The kept weights of `vertex` as (bone, weight), heaviest first, summing to 1.
    pub fn influences_of(&self, vertex: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let range = self.influences.range(vertex);
        self.influences.bone[range.clone()]
            .iter()
            .zip(&self.influences.weight[range])
            .map(|(&b, &w)| (b as usize, w))
    }

    /// The kernel sets this CPU can run on these weights, slowest first: always
    /// [`Kernels::Portable`], then the vector ones when the CPU has them and every row packs.
    pub fn kernels_available(&self) -> Vec<Kernels> {
        let mut kernels = vec![Kernels::Portable];
        kernels.extend(self.runs.is_some().then_some(Kernels::Avx2));
        kernels
    }

    /// The last of [`Skinning::kernels_available`].
    fn fastest(&self) -> Kernels {
        if self.runs.is_some() {
            Kernels::Avx2
        } else {
            Kernels::Portable
        }
    }

    /// Writes V vertices (skinned position + unit normal, f32) for the given bone transforms
    /// M_b, with the fastest kernels available.
    pub fn skin_into(&self, method: SkinMethod, bone_transforms: &[DMat4], out: &mut [Vertex]) {
        self.skin_into_with(self.fastest(), method, bone_transforms, out);
    }

    /// [`Skinning::skin_into`] with the given kernels (tests and benches compare them; each
    /// must be one of [`Skinning::kernels_available`]).
    pub fn skin_into_with(
        &self,
        kernels: Kernels,
        method: SkinMethod,
        bone_transforms: &[DMat4],
        out: &mut [Vertex],
    ) {
        self.check_sizes(bone_transforms);
        assert_eq!(out.len(), self.vertex_count, "one output vertex per vertex");
        match (kernels, &self.runs) {
            (Kernels::Portable, _) => {}
            #[cfg(target_arch = "x86_64")]
            (Kernels::Avx2, Some(runs)) => {
                self.skin_into_simd(runs, method, bone_transforms, out);
                return;
            }
            _ => panic!("{kernels:?} kernels are not available here"),
        }
        match method {
            SkinMethod::Linear => {
                let pose = linear::Pose32::new(bone_transforms);
                self.for_chunks(out, |first, chunk| {
                    linear::skin_chunk(self, &pose, first, chunk)
                });
            }
            SkinMethod::Spherical => {
                let pose = self.spherical.pose(bone_transforms).to_f32();
                self.for_chunks(out, |first, chunk| {
                    spherical::skin_chunk(self, &pose, first, chunk)
                });
            }
            SkinMethod::DualQuaternion => {
                let pose = dual_quaternion::Pose32::new(bone_transforms);
                self.for_chunks(out, |first, chunk| {
                    dual_quaternion::skin_chunk(self, &pose, first, chunk)
                });
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    fn skin_into_simd(
        &self,
        runs: &runs::Runs,
        method: SkinMethod,
        bone_transforms: &[DMat4],
        out: &mut [Vertex],
    ) {
        // SAFETY (every call): `runs` is made only when `simd::available()` (AVX2 and FMA)
        // held, the only precondition of the `#[target_feature]` kernels.
        let chunk_of = |first: usize| first / CHUNK_VERTICES;
        match method {
            SkinMethod::Linear => {
                let bones = simd::linear_bones(bone_transforms);
                self.for_chunks(out, |first, chunk| unsafe {
                    simd::linear_chunk(runs, &bones, chunk_of(first), chunk)
                });
            }
            SkinMethod::Spherical => {
                let pose = self.spherical.pose(bone_transforms).to_f32();
                self.for_chunks(out, |first, chunk| unsafe {
                    simd::spherical_chunk(self, &pose, first, chunk)
                });
            }
            SkinMethod::DualQuaternion => {
                let pose = simd::dual_pose(bone_transforms);
                self.for_chunks(out, |first, chunk| unsafe {
                    simd::dual_quaternion_chunk(runs, &pose, chunk_of(first), chunk)
                });
            }
        }
    }

    /// The same deformation in f64: skinned positions and unit normals of every vertex.
    pub fn skin_f64(
        &self,
        method: SkinMethod,
        bone_transforms: &[DMat4],
    ) -> (Vec<DVec3>, Vec<DVec3>) {
        let pose = self.pose_f64(method, bone_transforms);
        (0..self.vertex_count)
            .into_par_iter()
            .with_min_len(CHUNK_VERTICES)
            .map(|i| self.deform_f64(&pose, i, self.rest_positions[i], self.rest_normals[i]))
            .unzip()
    }

    /// Only the skinned positions, f64 (for the camera framing of §6, which needs no normals:
    /// it skins every frame of the motion, so no list of normals is made to be dropped).
    pub fn skin_positions_f64(&self, method: SkinMethod, bone_transforms: &[DMat4]) -> Vec<DVec3> {
        let pose = self.pose_f64(method, bone_transforms);
        (0..self.vertex_count)
            .into_par_iter()
            .with_min_len(CHUNK_VERTICES)
            .map(|i| {
                self.deform_f64(&pose, i, self.rest_positions[i], self.rest_normals[i])
                    .0
            })
            .collect()
    }

    fn check_sizes(&self, bone_transforms: &[DMat4]) {
        assert_eq!(
            bone_transforms.len(),
            self.bone_count,
            "one transform per bone"
        );
    }

    /// Calls `skin(rest vertex, bones, f32 weights, output vertex)` for every vertex
    /// `first..first + out.len()` that has a row, whose output is `out`; a vertex without one
    /// gets its rest vertex. (The portable kernels of `b` and `D`.)
    fn for_each_row(
        &self,
        first: usize,
        out: &mut [Vertex],
        mut skin: impl FnMut(&Vertex, &[u32], &[f32], &mut Vertex),
    ) {
        let influences = &self.influences;
        let rest = &self.rest[first..first + out.len()];
        for (k, (out_vertex, rest_vertex)) in out.iter_mut().zip(rest).enumerate() {
            let range = influences.range(first + k);
            if range.is_empty() {
                *out_vertex = *rest_vertex;
            } else {
                let weights = &influences.weight_f32[range.clone()];
                skin(rest_vertex, &influences.bone[range], weights, out_vertex);
            }
        }
    }

    fn for_chunks(&self, out: &mut [Vertex], skin: impl Fn(usize, &mut [Vertex]) + Sync) {
        out.par_chunks_mut(CHUNK_VERTICES)
            .enumerate()
            .for_each(|(c, chunk)| skin(c * CHUNK_VERTICES, chunk));
    }

    /// Per-frame data of the f64 path for `method`.
    fn pose_f64<'a>(&self, method: SkinMethod, bone_transforms: &'a [DMat4]) -> Pose64<'a> {
        self.check_sizes(bone_transforms);
        match method {
            SkinMethod::Linear => Pose64::Linear(bone_transforms),
            SkinMethod::Spherical => Pose64::Spherical(self.spherical.pose(bone_transforms)),
            SkinMethod::DualQuaternion => {
                Pose64::DualQuaternion(dual_quaternion::Pose64::new(bone_transforms))
            }
        }
    }

    /// Vertex `i`'s deformation applied to `position` and `normal` (normally its own rest
    /// position and normal; `--pose-out` also skins a file normal `vn` with the weights of a
    /// vertex that uses it). The normal keeps its length (1 for the rest normals).
    fn deform_f64(
        &self,
        pose: &Pose64<'_>,
        i: usize,
        position: DVec3,
        normal: DVec3,
    ) -> (DVec3, DVec3) {
        match pose {
            Pose64::Linear(matrices) => linear::deform_f64(self, matrices, i, position, normal),
            Pose64::Spherical(sets) => self.spherical.deform_f64(sets, i, position, normal),
            Pose64::DualQuaternion(bones) => {
                dual_quaternion::deform_f64(self, bones, i, position, normal)
            }
        }
    }
}

/// Per-frame data of the f64 path (the linear one is the bone transforms themselves).
enum Pose64<'a> {
    Linear(&'a [DMat4]),
    Spherical(spherical::Pose64),
    DualQuaternion(dual_quaternion::Pose64),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rule as spec §4's pruning reads: sort heaviest first (ties by id), then drop the
    /// smallest while together they stay within the total.
    fn reference(row: &[(u32, f64)]) -> Vec<(u32, f64)> {
        let mut row = row.to_vec();
        row.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()).then(a.0.cmp(&b.0)));
        let mut dropped = 0.0;
        while let Some(&(_, w)) = row.last() {
            if dropped + w.abs() > WEIGHT_PRUNE_TOTAL {
                break;
            }
            dropped += w.abs();
            row.pop();
        }
        row
    }

    #[test]
    fn keep_heaviest_is_the_sorted_pruning_bit_for_bit() {
        let mut seed = 7u64;
        let mut next = move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let t = WEIGHT_PRUNE_TOTAL;
        for case in 0..4000 {
            let len = 1 + (next() * 40.0) as usize;
            let mut row: Vec<(u32, f64)> = (0..len as u32)
                .map(|id| {
                    let w = match case % 5 {
                        // Heat-diffusion-like: a few heavy bones, a tail of tiny ones.
                        0 | 1 => {
                            if next() < 0.2 {
                                next()
                            } else {
                                next() * 1e-9
                            }
                        }
                        // A tail that sums to about the total: the sorted path decides.
                        2 => t * next() * 4.0 / len as f64,
                        // Ties, and tiny weights exactly at the total.
                        3 => [t, t / 2.0, 0.25, t / 4.0][(next() * 4.0) as usize],
                        // Signed weights (a hand-made W).
                        _ => (next() - 0.5) * 10f64.powi(-(next() * 10.0) as i32),
                    };
                    (id, w)
                })
                .collect();
            if case % 97 == 0 {
                row[0].1 = f64::NAN;
            }
            let expected = reference(&row);
            keep_heaviest(&mut row);
            let bits = |r: &[(u32, f64)]| -> Vec<(u32, u64)> {
                r.iter().map(|&(id, w)| (id, w.to_bits())).collect()
            };
            assert_eq!(
                bits(&row),
                bits(&expected),
                "case {case}: the fast pruning should keep the same weights in the same order"
            );
        }
    }
}
