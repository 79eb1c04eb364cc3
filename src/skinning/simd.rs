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
use super::spherical;
use super::{Skinning, PACKED_WEIGHT_ONE};
use crate::frame::Vertex;

/// True when this CPU runs the kernels of this module.
pub(super) fn available() -> bool {
    is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
}

/// A bone's 3×4 transform for `b`: x, y, z axes and translation, each padded to 4 lanes, so
/// that (x, y) and (z, translation) each fill one 8-lane register.
#[repr(C, align(32))]
#[derive(Clone, Copy, Debug)]
pub(super) struct LinearBone([f32; 16]);

pub(super) fn linear_bones(bone_transforms: &[DMat4]) -> Vec<LinearBone> {
    bone_transforms
        .iter()
        .map(|m| {
            let mut lanes = [0.0; 16];
            for (c, column) in [m.x_axis, m.y_axis, m.z_axis, m.w_axis].iter().enumerate() {
                for r in 0..3 {
                    lanes[4 * c + r] = column[r] as f32;
                }
            }
            LinearBone(lanes)
        })
        .collect()
}

/// A bone's unit dual quaternion for `D`: real (x, y, z, w) then dual (x, y, z, w).
#[repr(C, align(32))]
#[derive(Clone, Copy, Debug)]
pub(super) struct DualBone([f32; 8]);

/// The per-frame data of `D`: every bone's dual quaternion, and the sign that aligns bone j
/// with bone h at `signs[h * B + j]` (±1: the sign of their real parts' dot product), so the
/// per-vertex loop looks the alignment with its heaviest bone up instead of computing it.
pub(super) struct DualPose {
    bones: Vec<DualBone>,
    signs: Vec<f32>,
}

pub(super) fn dual_pose(bone_transforms: &[DMat4]) -> DualPose {
    let parts: Vec<_> = bone_transforms
        .iter()
        .map(|m| DualQuaternion64::from_rigid(m).parts())
        .collect();
    let bones = parts
        .iter()
        .map(|(real, dual)| {
            let mut lanes = [0.0; 8];
            lanes[..4].copy_from_slice(&real.as_vec4().to_array());
            lanes[4..].copy_from_slice(&dual.as_vec4().to_array());
            DualBone(lanes)
        })
        .collect();
    let signs = parts
        .iter()
        .flat_map(|(heaviest, _)| {
            parts.iter().map(move |(real, _)| {
                // Computed in f32 as the portable kernel does, so both align alike.
                if real.as_vec4().dot(heaviest.as_vec4()) < 0.0 {
                    -1.0
                } else {
                    1.0
                }
            })
        })
        .collect();
    DualPose { bones, signs }
}

/// Bone id and weight of a packed influence word (`Influences::packed`).
#[inline(always)]
fn unpack(word: u32) -> (usize, f32) {
    (
        (word & 0xFF) as usize,
        (word >> 8) as f32 * (1.0 / PACKED_WEIGHT_ONE as f32),
    )
}

/// Vertices ahead of the current one whose input and output lines are requested.
const PREFETCH_VERTICES: usize = 48;

/// Requests the cache lines of the vertex `PREFETCH_VERTICES` ahead: its rest record, its
/// output record and its influence words. The four streams of a kernel are more than the
/// hardware prefetcher keeps up with at a million vertices.
#[target_feature(enable = "avx2,fma")]
#[inline]
fn prefetch_streams(
    influences: &super::Influences,
    rest: &[Vertex],
    out: &[Vertex],
    k: usize,
    row_start: usize,
) {
    let ahead = k + PREFETCH_VERTICES;
    if ahead < rest.len() {
        // A prefetch is only a hint: it cannot fault and changes no memory.
        _mm_prefetch::<_MM_HINT_T0>((&rest[ahead] as *const Vertex).cast());
        _mm_prefetch::<_MM_HINT_T0>((&out[ahead] as *const Vertex).cast());
    }
    if let Some(word) = influences.packed.get(row_start + 8 * PREFETCH_VERTICES) {
        _mm_prefetch::<_MM_HINT_T0>((word as *const u32).cast());
    }
}

/// The low and high halves of an 8-lane register as 4-lane vectors.
#[target_feature(enable = "avx2,fma")]
fn halves(v: __m256) -> (__m128, __m128) {
    (_mm256_castps256_ps128(v), _mm256_extractf128_ps::<1>(v))
}

/// `b` for vertices `first..first + out.len()` (see `linear::skin_chunk`).
#[target_feature(enable = "avx2,fma")]
pub(super) fn linear_chunk(
    skinning: &Skinning,
    bones: &[LinearBone],
    first: usize,
    out: &mut [Vertex],
) {
    let influences = &skinning.influences;
    let rest = &skinning.rest[first..first + out.len()];
    let starts = &influences.start[first..=first + out.len()];
    for k in 0..out.len() {
        prefetch_streams(influences, rest, out, k, starts[k] as usize);
        let (out_vertex, rest_vertex) = (&mut out[k], &rest[k]);
        let range = starts[k] as usize..starts[k + 1] as usize;
        if range.is_empty() {
            *out_vertex = *rest_vertex;
            continue;
        }
        let mut axes_xy = _mm256_setzero_ps();
        let mut axis_z_translation = _mm256_setzero_ps();
        for &word in &influences.packed[range] {
            let (bone, w) = unpack(word);
            let lanes = &bones[bone].0;
            // SAFETY: `lanes` is 16 f32 aligned to 32 bytes (`LinearBone` is align(32)), so
            // both aligned 8-lane loads read inside it.
            let (low, high) = unsafe {
                (
                    _mm256_load_ps(lanes.as_ptr()),
                    _mm256_load_ps(lanes.as_ptr().add(8)),
                )
            };
            let w = _mm256_set1_ps(w);
            axes_xy = _mm256_fmadd_ps(w, low, axes_xy);
            axis_z_translation = _mm256_fmadd_ps(w, high, axis_z_translation);
        }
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
        let position = Vec3A::from(_mm_add_ps(low, high));
        let (low, high) = halves(normal);
        let normal = Vec3A::from(_mm_add_ps(low, high))
            .try_normalize()
            .unwrap_or_else(|| Vec3A::from(rest_vertex.normal));
        *out_vertex = Vertex {
            position: position.into(),
            normal: normal.into(),
        };
    }
}

/// `D` for vertices `first..first + out.len()` (see `dual_quaternion::skin_chunk`).
#[target_feature(enable = "avx2,fma")]
pub(super) fn dual_quaternion_chunk(
    skinning: &Skinning,
    pose: &DualPose,
    first: usize,
    out: &mut [Vertex],
) {
    let influences = &skinning.influences;
    let bone_count = skinning.bone_count;
    let rest = &skinning.rest[first..first + out.len()];
    let starts = &influences.start[first..=first + out.len()];
    for k in 0..out.len() {
        prefetch_streams(influences, rest, out, k, starts[k] as usize);
        let (out_vertex, rest_vertex) = (&mut out[k], &rest[k]);
        let range = starts[k] as usize..starts[k + 1] as usize;
        if range.is_empty() {
            *out_vertex = *rest_vertex;
            continue;
        }
        let row = &influences.packed[range];
        // Rows are stored heaviest first: align every sign with that bone.
        let heaviest = unpack(row[0]).0;
        let heaviest_lanes = &pose.bones[heaviest].0;
        let signs = &pose.signs[heaviest * bone_count..(heaviest + 1) * bone_count];
        let mut blend = _mm256_setzero_ps();
        for &word in row {
            let (bone, w) = unpack(word);
            // SAFETY: a `DualBone` is 8 f32 aligned to 32 bytes: the load reads inside it.
            let q = unsafe { _mm256_load_ps(pose.bones[bone].0.as_ptr()) };
            blend = _mm256_fmadd_ps(_mm256_set1_ps(w * signs[bone]), q, blend);
        }
        let (real, dual) = halves(blend);
        let (mut real, mut dual) = (Vec4::from(real), Vec4::from(dual));
        let mut length2 = real.length_squared();
        if length2.is_nan() || length2 <= 0.0 {
            // Unreachable with the positive, sign-aligned weights of the rig; a safe default.
            real = Vec4::from_slice(&heaviest_lanes[..4]);
            dual = Vec4::from_slice(&heaviest_lanes[4..]);
            length2 = 1.0;
        }
        // Algorithm 1 of Kavan et al. with c₀ = real/|real|, c_ε = dual/|real| folded into one
        // factor 2/|real|², so neither a square root nor a normalisation is needed.
        let scale = 2.0 / length2;
        let position = Vec3A::from(rest_vertex.position);
        let normal = Vec3A::from(rest_vertex.normal);
        let real_axis = Vec3A::from(real.xyz());
        let dual_axis = Vec3A::from(dual.xyz());
        let translation =
            scale * (real.w * dual_axis - dual.w * real_axis + real_axis.cross(dual_axis));
        let rotate = |v: Vec3A| v + scale * real_axis.cross(real_axis.cross(v) + real.w * v);
        *out_vertex = Vertex {
            position: (rotate(position) + translation).into(),
            normal: rotate(normal).into(),
        };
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
