//! The skinned normals of an OBJ file's own `vn` list, for `--pose-out` (spec §9).
//!
//! OBJ indexes `vn` separately from `v`, so a file normal has no weights of its own: each `vn`
//! is skinned with the weights of the first vertex whose face corner uses it (in file order of
//! the corners), which is the vertex it belongs to in any mesh whose normals are per vertex.
//! A `vn` that no corner uses stays as it is. Everything is f64.

use glam::{DMat4, DVec3};
use rayon::prelude::*;

use super::{SkinMethod, Skinning};
use crate::model::mesh::ObjMesh;

impl Skinning {
    /// The mesh's `vn` list skinned as the module docs say.
    pub fn skin_file_normals(
        &self,
        mesh: &ObjMesh,
        method: SkinMethod,
        bone_transforms: &[DMat4],
    ) -> Vec<DVec3> {
        let mut owner = vec![u32::MAX; mesh.normals.len()];
        for corner in &mesh.corners {
            if let Some(vn) = corner.vn {
                let slot = &mut owner[vn as usize];
                if *slot == u32::MAX {
                    *slot = corner.v;
                }
            }
        }
        let pose = self.pose_f64(method, bone_transforms);
        mesh.normals
            .par_iter()
            .zip(&owner)
            .map(|(&normal, &vertex)| {
                if vertex == u32::MAX {
                    normal
                } else {
                    let v = vertex as usize;
                    self.deform_f64(&pose, v, self.rest_positions[v], normal).1
                }
            })
            .collect()
    }
}
