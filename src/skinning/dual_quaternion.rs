//! `D`: dual quaternion skinning (Kavan, Collins, Žára & O'Sullivan, "Skinning with Dual
//! Quaternions", I3D 2007; spec §7).
//!
//! Each bone's rigid transform `x ↦ R x + t` becomes the unit dual quaternion
//! `q̂ = q₀ + ε q_ε` with `q₀` the rotation and `q_ε = ½ (0, t) q₀`. A vertex blends the dual
//! quaternions of its (pruned) W row linearly, each sign-aligned with the vertex's heaviest
//! bone (`q₀` and `−q₀` are the same rotation; the blend must take the short way), divides by
//! the norm of the real part and applies the result as in the paper's Algorithm 1:
//!
//! `v' = v + 2 c₀ × (c₀ × v + c₀w v) + 2 (c₀w c_ε − c_εw c₀ + c₀ × c_ε)` (vector parts c₀, c_ε).
//!
//! Normals are rotated by the normalised real part alone.

use glam::{DMat3, DMat4, DQuat, DVec3, DVec4, Vec3A, Vec4, Vec4Swizzles};

use super::Skinning;
use crate::skinning::Vertex;

/// A bone's unit dual quaternion, (x, y, z, w) components of its real and dual parts.
#[derive(Clone, Copy, Debug)]
pub(super) struct DualQuaternion64 {
    real: DVec4,
    dual: DVec4,
}

impl DualQuaternion64 {
    /// From a rigid transform. Its rotation block is orthonormal up to rounding (a product of
    /// axis rotations), so the quaternion is renormalised after extraction.
    pub(super) fn from_rigid(m: &DMat4) -> DualQuaternion64 {
        let rotation = DQuat::from_mat3(&DMat3::from_mat4(*m)).normalize();
        let t = m.w_axis.truncate();
        let dual = DQuat::from_xyzw(t.x, t.y, t.z, 0.0) * rotation * 0.5;
        DualQuaternion64 {
            real: DVec4::from(rotation),
            dual: DVec4::from(dual),
        }
    }

    /// Real and dual parts, (x, y, z, w) each.
    pub(super) fn parts(&self) -> (DVec4, DVec4) {
        (self.real, self.dual)
    }
}

/// Rotates `v` by the unit quaternion `q` (x, y, z, w): `v + 2 q⃗ × (q⃗ × v + w v)`.
pub(super) fn rotate_f64(q: DVec4, v: DVec3) -> DVec3 {
    let axis = q.truncate();
    v + 2.0 * axis.cross(axis.cross(v) + q.w * v)
}

/// As [`rotate_f64`], f32.
#[inline]
pub(super) fn rotate_f32(q: Vec4, v: Vec3A) -> Vec3A {
    let axis = Vec3A::from(q.xyz());
    v + 2.0 * axis.cross(axis.cross(v) + q.w * v)
}

/// Per-frame dual quaternions of every bone, f64.
pub(super) struct Pose64 {
    bones: Vec<DualQuaternion64>,
}

impl Pose64 {
    pub(super) fn new(bone_transforms: &[DMat4]) -> Pose64 {
        Pose64 {
            bones: bone_transforms
                .iter()
                .map(DualQuaternion64::from_rigid)
                .collect(),
        }
    }
}

/// Per-frame dual quaternions of every bone, f32.
pub(super) struct Pose32 {
    real: Vec<Vec4>,
    dual: Vec<Vec4>,
}

impl Pose32 {
    pub(super) fn new(bone_transforms: &[DMat4]) -> Pose32 {
        let (real, dual) = bone_transforms
            .iter()
            .map(|m| {
                let q = DualQuaternion64::from_rigid(m);
                (q.real.as_vec4(), q.dual.as_vec4())
            })
            .unzip();
        Pose32 { real, dual }
    }
}

/// Skins vertices `first..first + out.len()` into `out`.
pub(super) fn skin_chunk(skinning: &Skinning, pose: &Pose32, first: usize, out: &mut [Vertex]) {
    skinning.for_each_row(first, out, |rest_vertex, bones, weights, out_vertex| {
        // Rows are stored heaviest first: align every sign with that bone's rotation.
        let heaviest = pose.real[bones[0] as usize];
        let mut real = Vec4::ZERO;
        let mut dual = Vec4::ZERO;
        for (&bone, &w) in bones.iter().zip(weights) {
            let q = pose.real[bone as usize];
            let w = if q.dot(heaviest) < 0.0 { -w } else { w };
            real += q * w;
            dual += pose.dual[bone as usize] * w;
        }
        let length = real.length();
        let (real, dual) = if length > 0.0 {
            (real / length, dual / length)
        } else {
            // Unreachable with the positive, sign-aligned weights of the rig; a safe default.
            (heaviest, pose.dual[bones[0] as usize])
        };
        let position = Vec3A::from(rest_vertex.position);
        let normal = Vec3A::from(rest_vertex.normal);
        let real_axis = Vec3A::from(real.xyz());
        let dual_axis = Vec3A::from(dual.xyz());
        let translation =
            2.0 * (real.w * dual_axis - dual.w * real_axis + real_axis.cross(dual_axis));
        *out_vertex = Vertex {
            position: (rotate_f32(real, position) + translation).into(),
            normal: rotate_f32(real, normal).into(),
        };
    });
}

/// The f64 deformation of vertex `i` applied to `position` and `normal`.
pub(super) fn deform_f64(
    skinning: &Skinning,
    pose: &Pose64,
    i: usize,
    position: DVec3,
    normal: DVec3,
) -> (DVec3, DVec3) {
    let mut influences = skinning.influences_of(i).peekable();
    let Some(&(heaviest_bone, _)) = influences.peek() else {
        return (position, normal);
    };
    let heaviest = pose.bones[heaviest_bone].real;
    let mut real = DVec4::ZERO;
    let mut dual = DVec4::ZERO;
    for (bone, w) in influences {
        let q = &pose.bones[bone];
        let w = if q.real.dot(heaviest) < 0.0 { -w } else { w };
        real += w * q.real;
        dual += w * q.dual;
    }
    let length = real.length();
    let (real, dual) = if length > 0.0 {
        (real / length, dual / length)
    } else {
        (heaviest, pose.bones[heaviest_bone].dual)
    };
    let real_axis = real.truncate();
    let dual_axis = dual.truncate();
    let translation = 2.0 * (real.w * dual_axis - dual.w * real_axis + real_axis.cross(dual_axis));
    (
        rotate_f64(real, position) + translation,
        rotate_f64(real, normal),
    )
}
