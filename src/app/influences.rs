//! The joints a vertex of the glTF export, and `--influences N` (spec §12): the rig's weights
//! reduced to N joints a vertex (`skinning::influences`), written by `--gltf` and the viewer's
//! `g` with the line that says how far they are from the full weights.

use std::path::{Path, PathBuf};

use crate::app::scene::Scene;
use crate::error::Result;
use crate::export::gltf::write_gltf;
use crate::skinning::influences::Reduced;

/// What `--gltf` prints after the files: the joints a vertex and the largest difference over
/// the motion from the full weights' linear blend skinning, with its vertex (numbered as the
/// OBJ's) and frame.
pub fn difference_line(reduced: &Reduced) -> String {
    let d = &reduced.difference;
    let frame = d.frame.map_or("at rest".into(), |f| format!("frame {f}"));
    format!(
        "{} joints a vertex: largest difference from the full weights over the motion {:.2e} \
         of the figure's height (vertex {}, {frame})",
        reduced.per_vertex,
        d.of_height(),
        d.vertex + 1,
    )
}

/// Writes `scene` as glTF into `file` with `per_vertex` joints a vertex (the reduction the
/// scene plays when it has as many, else a new one); returns the lines to print: the files
/// written, then [`difference_line`].
pub fn write_figure(
    file: &Path,
    scene: &Scene,
    per_vertex: usize,
    mesh_path: &Path,
    motion_path: &Path,
) -> Result<Vec<String>> {
    let made;
    let reduced = match &scene.played_influences {
        Some(played) if played.per_vertex == per_vertex => played,
        _ => {
            made = scene.reduce_influences(per_vertex);
            &made
        }
    };
    write_reduced(file, scene, reduced, mesh_path, motion_path)
}

/// As [`write_figure`], with the weights already reduced.
pub fn write_reduced(
    file: &Path,
    scene: &Scene,
    reduced: &Reduced,
    mesh_path: &Path,
    motion_path: &Path,
) -> Result<Vec<String>> {
    let written: Vec<PathBuf> = write_gltf(file, &scene.figure(reduced), mesh_path, motion_path)?;
    let mut lines: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    lines.push(difference_line(reduced));
    Ok(lines)
}
