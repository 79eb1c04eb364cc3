//! `--pose-out FILE.obj --frame N --skin METHOD` (SPEC §9): the mesh skinned at one motion
//! frame, written as an OBJ with the same vertex order and faces and skinned normals.
//!
//! OBJ indexes `vn` separately from `v`, so a file normal has no weights of its own: each `vn`
//! is skinned with the weights of the first vertex whose face corner uses it (in file order of
//! the corners), which is the vertex it belongs to in any mesh whose normals are per vertex.
//! A `vn` that no corner uses stays as it is. Everything is f64.

use std::path::Path;

use glam::{DMat4, DVec3};
use rayon::prelude::*;

use super::{SkinMethod, Skinning};
use crate::error::Result;
use crate::obj::{write_obj_text_with, ObjMesh};
use crate::outputs::write_atomically;
use crate::scene::Scene;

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

/// The OBJ text of `scene`'s mesh skinned with `method` at motion frame `frame` (0-based;
/// `None`: the rest pose). A frame past the end of the motion is an error that says how many
/// frames there are.
pub fn posed_obj_text(scene: &Scene, method: SkinMethod, frame: Option<usize>) -> Result<String> {
    if let Some(f) = frame {
        scene.bvh.check_frame(f)?;
    }
    let bone_transforms = scene.skeleton.bone_transforms_at(&scene.bvh, frame);
    let skinning = Skinning::new(scene);
    let positions = skinning.skin_positions_f64(method, &bone_transforms);
    let normals = skinning.skin_file_normals(&scene.mesh, method, &bone_transforms);
    Ok(write_obj_text_with(&scene.mesh, &positions, &normals))
}

/// `--pose-out FILE --frame N`: writes the posed mesh to `file` atomically.
pub fn write_pose(file: &Path, scene: &Scene, method: SkinMethod, frame: usize) -> Result<()> {
    let text = posed_obj_text(scene, method, Some(frame))?;
    write_atomically(file, text.as_bytes())
}
