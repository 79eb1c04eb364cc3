//! `--pose-out FILE.obj --frame N --skin METHOD` (spec §9): the mesh skinned at one motion
//! frame, written as an OBJ with the same vertex order and faces, skinned positions and the
//! file's own normals skinned (see [`Skinning::skin_file_normals`]). Everything is f64.

use std::path::Path;

use crate::app::scene::Scene;
use crate::error::Result;
use crate::export::outputs::write_atomically;
use crate::io::obj::write_obj_text_with;
use crate::skinning::SkinMethod;
#[cfg(doc)]
use crate::skinning::Skinning;

/// The OBJ text of `scene`'s mesh skinned with `method` at motion frame `frame` (0-based;
/// `None`: the rest pose). A frame past the end of the motion is an error that says how many
/// frames there are.
pub fn posed_obj_text(scene: &Scene, method: SkinMethod, frame: Option<usize>) -> Result<String> {
    if let Some(f) = frame {
        scene.bvh.check_frame(f)?;
    }
    let bone_transforms = scene.skeleton.bone_transforms_at(&scene.bvh, frame);
    let skinning = scene.skinning();
    let positions = skinning.skin_positions_f64(method, &bone_transforms);
    let normals = skinning.skin_file_normals(&scene.mesh, method, &bone_transforms);
    Ok(write_obj_text_with(&scene.mesh, &positions, &normals))
}

/// `--pose-out FILE --frame N`: writes the posed mesh to `file` atomically.
pub fn write_pose(file: &Path, scene: &Scene, method: SkinMethod, frame: usize) -> Result<()> {
    let text = posed_obj_text(scene, method, Some(frame))?;
    write_atomically(file, text.as_bytes())
}
