//! AVX2 + FMA versions of the three f32 kernels (x86_64, chosen at run time when the CPU has
//! both; the portable kernels beside each method are the fallback and the reference).
//!
//! Per-vertex work is dominated by the blend over the W row (8 bones per vertex on average
//! for person-small): the 3×4 matrix of `b` is two 8-lane registers, a bone's dual quaternion
//! of `D` one, so each bone costs one or two fused multiply-adds instead of eight 4-lane SSE
//! operations. Bone data is laid out once per frame in 32-byte aligned records.

use std::arch::x86_64::*;

use glam::{DMat4, Vec3A, Vec4, Vec4Swizzles};

use super::dual_quaternion::DualQuaternion64;
use super::runs::Runs;
use super::spherical;
use super::{Skinning, PACKED_MAX_BONES, PACKED_WEIGHT_ONE};
use crate::skinning::Vertex;

/// True when this CPU runs the AVX2 kernels of this module.
pub(super) fn available() -> bool {
    is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
}

/// Per-bone records of one frame, one slot for every 8-bit bone id of a quantised row, so that
/// indexing with an id needs no bounds check (slots past the skeleton stay zero
/// and are never named by a word).
pub(super) type BoneTable<T> = [T; PACKED_MAX_BONES];

/// A bone's 3×4 transform for `b`: x, y, z axes and translation, each padded to 4 lanes, so
/// that (x, y) and (z, translation) each fill one 8-lane register, and all four one 16-lane
/// register.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct LinearBone([f32; 16]);

pub(super) fn linear_bones(bone_transforms: &[DMat4]) -> Box<BoneTable<LinearBone>> {
    let mut table = Box::new([LinearBone::default(); PACKED_MAX_BONES]);
    for (slot, m) in table.iter_mut().zip(bone_transforms) {
        for (c, column) in [m.x_axis, m.y_axis, m.z_axis, m.w_axis].iter().enumerate() {
            for r in 0..3 {
                slot.0[4 * c + r] = column[r] as f32;
            }
        }
    }
    table
}

/// A bone's unit dual quaternion for `D`: real (x, y, z, w) then dual (x, y, z, w).
#[repr(C, align(32))]
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct DualBone([f32; 8]);

/// The per-frame data of `D`: every bone's dual quaternion, and for each heaviest bone h the
/// sign that aligns bone j with it at `signs[h][j]` (±1: the sign of their real parts' dot
/// product), so the per-vertex loop looks the alignment up instead of computing it.
pub(super) struct DualPose {
    bones: Box<BoneTable<DualBone>>,
    signs: Vec<[f32; PACKED_MAX_BONES]>,
}

pub(super) fn dual_pose(bone_transforms: &[DMat4]) -> DualPose {
    let parts: Vec<_> = bone_transforms
        .iter()
        .map(|m| DualQuaternion64::from_rigid(m).parts())
        .collect();
    let mut bones = Box::new([DualBone::default(); PACKED_MAX_BONES]);
    for (slot, (real, dual)) in bones.iter_mut().zip(&parts) {
        slot.0[..4].copy_from_slice(&real.as_vec4().to_array());
        slot.0[4..].copy_from_slice(&dual.as_vec4().to_array());
    }
    let signs = parts
        .iter()
        .map(|(heaviest, _)| {
            let mut row = [1.0; PACKED_MAX_BONES];
            for (sign, (real, _)) in row.iter_mut().zip(&parts) {
                // Computed in f32 as the portable kernel does, so both align alike.
                if real.as_vec4().dot(heaviest.as_vec4()) < 0.0 {
                    *sign = -1.0;
                }
            }
            row
        })
        .collect();
    DualPose { bones, signs }
}

/// A row's influences folded into two sums, even and odd ones, by `add(sum, weight, bone)`:
/// two independent chains of multiply-adds instead of one, which halves the wait on each
/// add's result. `#[inline(always)]` so `add` is compiled into the caller's target features.
#[inline(always)]
fn sum_in_pairs<S: Copy>(
    weights: &[f32],
    ids: &[u8],
    zero: S,
    add: impl Fn(S, f32, u8) -> S,
) -> (S, S) {
    let (mut even, mut odd) = (zero, zero);
    for (w, id) in weights.chunks_exact(2).zip(ids.chunks_exact(2)) {
        even = add(even, w[0], id[0]);
        odd = add(odd, w[1], id[1]);
    }
    if weights.len() % 2 == 1 {
        let last = weights.len() - 1;
        even = add(even, weights[last], ids[last]);
    }
    (even, odd)
}

/// The low and high halves of an 8-lane register as 4-lane vectors.
#[target_feature(enable = "avx2,fma")]
fn halves(v: __m256) -> (__m128, __m128) {
    (_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v))
}

/// `b` for chunk `chunk` of the vertices, whose output is `out` (see `linear::skin_chunk`).
#[target_feature(enable = "avx2,fma")]
pub(super) fn linear_chunk(
    runs: &Runs,
    bones: &BoneTable<LinearBone>,
    chunk: usize,
    out: &mut [Vertex],
) {
    let unit = 1.0 / PACKED_WEIGHT_ONE as f32;
    runs.for_each(chunk, out, |rest_vertex, weights, ids, out_vertex| {
        let add = |sum: (__m256, __m256), w: f32, id: u8| {
            let lanes = &bones[id as usize].0;
            // SAFETY: `lanes` is 16 f32 aligned to 64 bytes (`LinearBone` is align(64)), so
            // both aligned 8-lane loads read inside it.
            let (low, high) = unsafe {
                (
                    _mm256_load_ps(lanes.as_ptr()),
                    _mm256_load_ps(lanes.as_ptr().add(8)),
                )
            };
            let w = _mm256_set1_ps(w);
            (
                _mm256_fmadd_ps(w, low, sum.0),
                _mm256_fmadd_ps(w, high, sum.1),
            )
        };
        let zero = (_mm256_setzero_ps(), _mm256_setzero_ps());
        let (even, odd) = sum_in_pairs(weights, ids, zero, add);
        let axes_xy = _mm256_add_ps(even.0, odd.0);
        let axis_z_translation = _mm256_add_ps(even.1, odd.1);
        let [px, py, pz] = rest_vertex.position;
        let [nx, ny, nz] = rest_vertex.normal;
        // (X·px, Y·py) + (Z·pz, T·1), then add the halves: X px + Y py + Z pz + T.
        let position = _mm256_fmadd_ps(
            axes_xy,
            _mm256_setr_ps(px, px, px, px, py, py, py, py),
            _mm256_mul_ps(
                axis_z_translation,
                _mm256_setr_ps(pz, pz, pz, pz, 1.0, 1.0, 1.0, 1.0),
            ),
        );
        let normal = _mm256_fmadd_ps(
            axes_xy,
            _mm256_setr_ps(nx, nx, nx, nx, ny, ny, ny, ny),
            _mm256_mul_ps(
                axis_z_translation,
                _mm256_setr_ps(nz, nz, nz, nz, 0.0, 0.0, 0.0, 0.0),
            ),
        );
        let (low, high) = halves(position);
        let position = Vec3A::from(_mm_add_ps(low, high)) * unit;
        let (low, high) = halves(normal);
        let normal = unit_or(_mm_add_ps(low, high), rest_vertex.normal);
        *out_vertex = Vertex {
            position: position.into(),
            normal: normal.into(),
        };
    });
}

/// `v` (lanes 0–2; lane 3 zero) divided by its length, or `fallback` where it has none (a
/// blended linear part loses rank only in a degenerate blend, which must not write NaN).
/// The length comes from the 12-bit reciprocal square root estimate and one Newton step,
/// good to about 1e-7, as close as f32 keeps a unit vector anyway: a square root and a
/// division instead were a quarter of `b`'s time.
#[target_feature(enable = "avx2,fma")]
fn unit_or(v: __m128, fallback: [f32; 3]) -> Vec3A {
    let squares = _mm_mul_ps(v, v);
    // x² + y² + z² in every lane (lane 3 adds its zero).
    let pairs = _mm_add_ps(squares, _mm_shuffle_ps::<0b10_11_00_01>(squares, squares));
    let length2 = _mm_add_ps(pairs, _mm_shuffle_ps::<0b01_00_11_10>(pairs, pairs));
    let l2 = _mm_cvtss_f32(length2);
    if !(f32::MIN_POSITIVE..f32::INFINITY).contains(&l2) {
        return Vec3A::from(fallback);
    }
    let r = _mm_rsqrt_ps(length2);
    // r (3 − l² r²) / 2
    let r = _mm_mul_ps(
        _mm_mul_ps(_mm_set1_ps(0.5), r),
        _mm_fnmadd_ps(_mm_mul_ps(length2, r), r, _mm_set1_ps(3.0)),
    );
    Vec3A::from(_mm_mul_ps(v, r))
}

/// `D` for chunk `chunk` of the vertices, whose output is `out` (see
/// `dual_quaternion::skin_chunk`).
#[target_feature(enable = "avx2,fma")]
pub(super) fn dual_quaternion_chunk(
    runs: &Runs,
    pose: &DualPose,
    chunk: usize,
    out: &mut [Vertex],
) {
    runs.for_each(chunk, out, |rest_vertex, weights, ids, out_vertex| {
        // Rows are stored heaviest first: align every sign with that bone.
        let heaviest = ids[0] as usize;
        let signs = &pose.signs[heaviest];
        // The weights are in units of 1/PACKED_WEIGHT_ONE: the finish divides by the real
        // part's squared length, which takes that scale out with the rest.
        let add = |sum: __m256, w: f32, id: u8| {
            let bone = id as usize;
            // SAFETY: a `DualBone` is 8 f32 aligned to 32 bytes: the load reads inside it.
            let q = unsafe { _mm256_load_ps(pose.bones[bone].0.as_ptr()) };
            _mm256_fmadd_ps(_mm256_set1_ps(w * signs[bone]), q, sum)
        };
        let (even, odd) = sum_in_pairs(weights, ids, _mm256_setzero_ps(), add);
        let blend = _mm256_add_ps(even, odd);
        let (real, dual) = halves(blend);
        *out_vertex = dual_quaternion_finish(
            Vec4::from(real),
            Vec4::from(dual),
            &pose.bones[heaviest],
            rest_vertex,
        );
    });
}

/// The end of `D` for one vertex from its blended, unnormalised dual quaternion (Algorithm 1
/// of Kavan et al. with c₀ = real/|real|, c_ε = dual/|real| folded into one factor
/// 2/|real|², so neither a square root nor a normalisation is needed).
#[inline(always)]
fn dual_quaternion_finish(
    mut real: Vec4,
    mut dual: Vec4,
    heaviest: &DualBone,
    rest_vertex: &Vertex,
) -> Vertex {
    let mut length2 = real.length_squared();
    if length2.is_nan() || length2 <= 0.0 {
        // Unreachable with the positive, sign-aligned weights of the rig; a safe default.
        real = Vec4::from_slice(&heaviest.0[..4]);
        dual = Vec4::from_slice(&heaviest.0[4..]);
        length2 = 1.0;
    }
    let scale = 2.0 / length2;
    let position = Vec3A::from(rest_vertex.position);
    let normal = Vec3A::from(rest_vertex.normal);
    let real_axis = Vec3A::from(real.xyz());
    let dual_axis = Vec3A::from(dual.xyz());
    let translation =
        scale * (real.w * dual_axis - dual.w * real_axis + real_axis.cross(dual_axis));
    let rotate = |v: Vec3A| v + scale * real_axis.cross(real_axis.cross(v) + real.w * v);
    Vertex {
        position: (rotate(position) + translation).into(),
        normal: rotate(normal).into(),
    }
}

/// Vertices per block of `B`, whose successor's lines are requested before it is skinned.
const SPHERICAL_BLOCK: usize = 64;

/// `B` for vertices `first..first + out.len()` (see `spherical::skin_chunk`): the same code,
/// compiled with AVX encodings, run block by block with the next block's rest records,
/// output records and set words requested ahead (as `prefetch_streams` does for `b` and `D`).
#[target_feature(enable = "avx2,fma")]
pub(super) fn spherical_chunk(
    skinning: &Skinning,
    pose: &spherical::Pose32,
    first: usize,
    out: &mut [Vertex],
) {
    let count = out.len();
    // Only an address for the prefetches below; never dereferenced.
    let out_base = out.as_ptr();
    let mut start = 0;
    for block in out.chunks_mut(SPHERICAL_BLOCK) {
        let next = start + SPHERICAL_BLOCK;
        if next < count {
            let end = (next + SPHERICAL_BLOCK).min(count);
            let rest = &skinning.rest[first + next..first + end];
            // 64-byte lines: every third 24-byte record starts a new one, or nearly.
            for (i, vertex) in rest.iter().enumerate().step_by(2) {
                // A prefetch is only a hint: it cannot fault and changes no memory.
                _mm_prefetch::<_MM_HINT_T0>((vertex as *const Vertex).cast());
                _mm_prefetch::<_MM_HINT_T0>(out_base.wrapping_add(next + i).cast());
            }
            skinning
                .spherical
                .prefetch(first + next..first + end, |line| {
                    _mm_prefetch::<_MM_HINT_T0>(line);
                });
        }
        let next_out = start + SPHERICAL_BLOCK;
        spherical::skin_chunk(skinning, pose, first + start, block);
        start = next_out;
    }
}
