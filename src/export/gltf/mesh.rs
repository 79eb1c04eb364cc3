//! The mesh: one primitive, the triangles of §4 (fans from each polygon's first corner), glTF
//! vertex k = OBJ vertex k + 1, positions and rest normals in f32, `TEXCOORD_0` (v flipped,
//! glTF's origin is the top left) only when every vertex has exactly one texture coordinate,
//! and the skin's joints and weights (`skin.rs`).

use std::collections::BTreeMap;

use rayon::prelude::*;

use super::buffer::BufferBuilder;
use super::json::{Primitive, ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, MODE_POINTS, MODE_TRIANGLES};
use super::skin::{joint_weights, push_joint_sets};
use super::RiggedFigure;

/// The mesh's one primitive: positions, normals, texture coordinates where every vertex has
/// exactly one, joints and weights, and the triangles.
pub fn mesh_primitive(
    figure: &RiggedFigure,
    joints: &[usize],
    buffer: &mut BufferBuilder,
) -> Primitive {
    let mesh = &figure.mesh;
    let mut attributes = BTreeMap::new();
    let positions: Vec<f32> = mesh
        .positions
        .par_iter()
        .flat_map_iter(|p| p.as_vec3().to_array())
        .collect();
    attributes.insert(
        "POSITION".into(),
        buffer.push(&positions, 3, Some(ARRAY_BUFFER), true),
    );
    drop(positions);
    // Unit length in f32 as stored: the f64 unit normal rounded, then normalised again.
    let normals: Vec<f32> = figure
        .rest_normals
        .par_iter()
        .flat_map_iter(|n| n.as_vec3().normalize_or(glam::Vec3::Y).to_array())
        .collect();
    attributes.insert(
        "NORMAL".into(),
        buffer.push(&normals, 3, Some(ARRAY_BUFFER), false),
    );
    drop(normals);
    if let Some(texcoords) = vertex_texcoords(figure) {
        attributes.insert(
            "TEXCOORD_0".into(),
            buffer.push(&texcoords, 2, Some(ARRAY_BUFFER), false),
        );
    }
    let weights = joint_weights(figure.influences);
    push_joint_sets(
        &weights,
        joints,
        mesh.vertex_count(),
        buffer,
        &mut attributes,
    );
    // Indices in u16 where every index fits below 65535 (the value glTF reserves for a strip
    // restart), otherwise u32. A mesh without faces is its points.
    let (indices, mode) = if figure.triangles.is_empty() {
        (None, MODE_POINTS)
    } else if mesh.vertex_count() <= usize::from(u16::MAX) {
        let indices: Vec<u16> = figure
            .triangles
            .iter()
            .flatten()
            .map(|&i| i as u16)
            .collect();
        (
            Some(buffer.push(&indices, 1, Some(ELEMENT_ARRAY_BUFFER), false)),
            MODE_TRIANGLES,
        )
    } else {
        let indices: &[u32] = figure.triangles.as_flattened();
        (
            Some(buffer.push(indices, 1, Some(ELEMENT_ARRAY_BUFFER), false)),
            MODE_TRIANGLES,
        )
    };
    Primitive {
        attributes,
        indices,
        mode,
    }
}

/// `(u, 1 − v)` per vertex when every vertex is used by face corners with one and the same
/// texture coordinate (glTF has one per vertex, and §12 allows no split); `None` otherwise.
fn vertex_texcoords(figure: &RiggedFigure) -> Option<Vec<f32>> {
    let mesh = &figure.mesh;
    if mesh.texcoords.is_empty() {
        return None;
    }
    let mut uv: Vec<Option<[f64; 2]>> = vec![None; mesh.vertex_count()];
    for corner in &mesh.corners {
        let vt = corner.vt?;
        let t = &mesh.texcoords[vt as usize];
        let value = [
            t.first().copied().unwrap_or(0.0),
            t.get(1).copied().unwrap_or(0.0),
        ];
        match &uv[corner.v as usize] {
            None => uv[corner.v as usize] = Some(value),
            Some(seen) if *seen == value => {}
            Some(_) => return None,
        }
    }
    let mut texcoords = Vec::with_capacity(2 * uv.len());
    for value in uv {
        let [u, v] = value?;
        texcoords.extend([u as f32, (1.0 - v) as f32]);
    }
    Some(texcoords)
}
