//! `b`: linear blend skinning (spec §7): `v' = Σ_j W_ij M_j v`; the normal goes through the
//! blended linear part `Σ_j W_ij R_j` and is renormalised (the transforms are rigid, so the
//! inverse transpose of each R_j is R_j itself).

use glam::{DMat4, DVec3, Vec3A};

use super::Skinning;
use crate::skinning::Vertex;

/// The bone transforms of one frame as f32 columns (x, y, z axes and translation), made once
/// per frame so the per-vertex loop only multiplies and adds.
pub(super) struct Pose32 {
    columns: Vec<[Vec3A; 4]>,
}

impl Pose32 {
    pub(super) fn new(bone_transforms: &[DMat4]) -> Pose32 {
        let columns = bone_transforms
            .iter()
            .map(|m| {
                [
                    m.x_axis.truncate().as_vec3().into(),
                    m.y_axis.truncate().as_vec3().into(),
                    m.z_axis.truncate().as_vec3().into(),
                    m.w_axis.truncate().as_vec3().into(),
                ]
            })
            .collect();
        Pose32 { columns }
    }
}

/// Skins vertices `first..first + out.len()` into `out`.
pub(super) fn skin_chunk(skinning: &Skinning, pose: &Pose32, first: usize, out: &mut [Vertex]) {
    skinning.for_each_row(first, out, |rest_vertex, bones, weights, out_vertex| {
        // Blend the 3×4 matrices first (4 vector multiply-adds per bone), then apply the one
        // blended matrix to the position and the normal.
        let mut blended = [Vec3A::ZERO; 4];
        for (&bone, &w) in bones.iter().zip(weights) {
            let m = &pose.columns[bone as usize];
            blended[0] += m[0] * w;
            blended[1] += m[1] * w;
            blended[2] += m[2] * w;
            blended[3] += m[3] * w;
        }
        let [px, py, pz] = rest_vertex.position;
        let [nx, ny, nz] = rest_vertex.normal;
        let position = blended[0] * px + blended[1] * py + blended[2] * pz + blended[3];
        let normal = blended[0] * nx + blended[1] * ny + blended[2] * nz;
        // A blended linear part can only lose rank in a degenerate blend (opposite rotations
        // at exactly equal weights); keep the rest normal there rather than write NaN.
        let normal = normal
            .try_normalize()
            .unwrap_or_else(|| Vec3A::from(rest_vertex.normal));
        *out_vertex = Vertex {
            position: position.into(),
            normal: normal.into(),
        };
    });
}

/// The f64 deformation of vertex `i` applied to `position` and `normal`.
pub(super) fn deform_f64(
    skinning: &Skinning,
    matrices: &[DMat4],
    i: usize,
    position: DVec3,
    normal: DVec3,
) -> (DVec3, DVec3) {
    let mut influences = skinning.influences_of(i).peekable();
    if influences.peek().is_none() {
        return (position, normal);
    }
    let mut blended_position = DVec3::ZERO;
    let mut blended_normal = DVec3::ZERO;
    for (bone, w) in influences {
        let m = &matrices[bone];
        blended_position += w * m.transform_point3(position);
        blended_normal += w * m.transform_vector3(normal);
    }
    let length = normal.length();
    let blended_normal = match blended_normal.try_normalize() {
        Some(unit) => unit * length,
        None => normal,
    };
    (blended_position, blended_normal)
}
