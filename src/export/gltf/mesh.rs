//! The mesh: one primitive for an OBJ, or one for each primitive a glTF or FBX was read with
//! (spec §15), all sharing the skin. glTF vertex k = the program's vertex k (each primitive's
//! accessors a run of the same bufferViews), positions and rest normals in f32, `TEXCOORD_0`
//! (v flipped back, glTF's origin is the top left) for a primitive whose every vertex has
//! exactly one texture coordinate, each primitive's material, and the skin's joints and
//! weights (`skin.rs`).

use std::collections::BTreeMap;
use std::ops::Range;

use rayon::prelude::*;

use super::buffer::BufferBuilder;
use super::json::{Primitive, ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, MODE_POINTS, MODE_TRIANGLES};
use super::skin::{joint_weights, push_joint_sets};
use super::RiggedFigure;

/// A primitive of the export: its vertices, its triangles (in the figure's list) and its
/// material (the character's index).
struct Part {
    vertices: Range<usize>,
    triangles: Range<usize>,
    material: Option<usize>,
}

/// The export's primitives: the character's, or the whole mesh as one.
fn parts(figure: &RiggedFigure) -> Vec<Part> {
    match figure.character {
        // A character's faces are triangles, so its face ranges are triangle ranges.
        Some(character) => character
            .primitives
            .iter()
            .map(|p| Part {
                vertices: p.vertices.start as usize..p.vertices.end as usize,
                triangles: p.faces.start as usize..p.faces.end as usize,
                material: p.material.map(|m| m as usize),
            })
            .collect(),
        None => vec![Part {
            vertices: 0..figure.mesh.vertex_count(),
            triangles: 0..figure.triangles.len(),
            material: None,
        }],
    }
}

/// The mesh's primitives: positions, normals, texture coordinates where every vertex of the
/// primitive has exactly one, joints and weights, the triangles and the material.
pub fn mesh_primitives(
    figure: &RiggedFigure,
    joints: &[usize],
    buffer: &mut BufferBuilder,
) -> Vec<Primitive> {
    let mesh = &figure.mesh;
    let parts = parts(figure);
    let ranges: Vec<Range<usize>> = parts.iter().map(|p| p.vertices.clone()).collect();
    let mut attributes = vec![BTreeMap::new(); parts.len()];
    let positions: Vec<f32> = mesh
        .positions
        .par_iter()
        .flat_map_iter(|p| p.as_vec3().to_array())
        .collect();
    let accessors = buffer.push_ranges(&positions, 3, Some(ARRAY_BUFFER), true, &ranges);
    name_each(&mut attributes, "POSITION", accessors);
    drop(positions);
    // Unit length in f32 as stored: the f64 unit normal rounded, then normalised again.
    let normals: Vec<f32> = figure
        .rest_normals
        .par_iter()
        .flat_map_iter(|n| n.as_vec3().normalize_or(glam::Vec3::Y).to_array())
        .collect();
    let accessors = buffer.push_ranges(&normals, 3, Some(ARRAY_BUFFER), false, &ranges);
    name_each(&mut attributes, "NORMAL", accessors);
    drop(normals);
    let uv = vertex_texcoords(figure);
    let with_uv: Vec<usize> = (0..parts.len())
        .filter(|&k| uv[parts[k].vertices.clone()].iter().all(Option::is_some))
        .collect();
    if !with_uv.is_empty() {
        let texcoords: Vec<f32> = uv
            .iter()
            .flat_map(|t| {
                let [u, v] = t.unwrap_or([0.0, 1.0]);
                [u as f32, (1.0 - v) as f32]
            })
            .collect();
        let uv_ranges: Vec<Range<usize>> = with_uv.iter().map(|&k| ranges[k].clone()).collect();
        let accessors = buffer.push_ranges(&texcoords, 2, Some(ARRAY_BUFFER), false, &uv_ranges);
        for (&k, accessor) in with_uv.iter().zip(accessors) {
            attributes[k].insert("TEXCOORD_0".into(), accessor);
        }
    }
    let weights = joint_weights(figure.influences);
    push_joint_sets(
        &weights,
        joints,
        mesh.vertex_count(),
        &ranges,
        buffer,
        &mut attributes,
    );
    parts
        .iter()
        .zip(attributes)
        .map(|(part, attributes)| {
            let (indices, mode) = push_indices(figure, part, buffer);
            Primitive {
                attributes,
                indices,
                material: part.material,
                mode,
            }
        })
        .collect()
}

fn name_each(attributes: &mut [BTreeMap<String, usize>], name: &str, accessors: Vec<usize>) {
    for (a, accessor) in attributes.iter_mut().zip(accessors) {
        a.insert(name.to_string(), accessor);
    }
}

/// A primitive's triangles, numbered from its first vertex: in u16 where every index fits
/// below 65535 (the value glTF reserves for a strip restart), otherwise u32. A primitive
/// without faces is its points.
fn push_indices(
    figure: &RiggedFigure,
    part: &Part,
    buffer: &mut BufferBuilder,
) -> (Option<usize>, u32) {
    let triangles = &figure.triangles[part.triangles.clone()];
    let first = part.vertices.start as u32;
    if triangles.is_empty() {
        (None, MODE_POINTS)
    } else if part.vertices.len() <= usize::from(u16::MAX) {
        let indices: Vec<u16> = triangles
            .iter()
            .flatten()
            .map(|&i| (i - first) as u16)
            .collect();
        (
            Some(buffer.push(&indices, 1, Some(ELEMENT_ARRAY_BUFFER), false)),
            MODE_TRIANGLES,
        )
    } else if first == 0 {
        let indices: &[u32] = triangles.as_flattened();
        (
            Some(buffer.push(indices, 1, Some(ELEMENT_ARRAY_BUFFER), false)),
            MODE_TRIANGLES,
        )
    } else {
        let indices: Vec<u32> = triangles.iter().flatten().map(|&i| i - first).collect();
        (
            Some(buffer.push(&indices, 1, Some(ELEMENT_ARRAY_BUFFER), false)),
            MODE_TRIANGLES,
        )
    }
}

/// Each vertex's `(u, v)` (OBJ's convention) when the face corners that use it all name one
/// and the same texture coordinate (glTF has one per vertex, and §12 allows no split); `None`
/// for a vertex with none or with two.
fn vertex_texcoords(figure: &RiggedFigure) -> Vec<Option<[f64; 2]>> {
    let mesh = &figure.mesh;
    let mut uv: Vec<Option<[f64; 2]>> = vec![None; mesh.vertex_count()];
    if mesh.texcoords.is_empty() {
        return uv;
    }
    let mut split = vec![false; mesh.vertex_count()];
    let mut missing = vec![false; mesh.vertex_count()];
    for corner in &mesh.corners {
        let v = corner.v as usize;
        let Some(vt) = corner.vt else {
            missing[v] = true;
            continue;
        };
        let t = &mesh.texcoords[vt as usize];
        let value = [
            t.first().copied().unwrap_or(0.0),
            t.get(1).copied().unwrap_or(0.0),
        ];
        match &uv[v] {
            None => uv[v] = Some(value),
            Some(seen) if *seen == value => {}
            Some(_) => split[v] = true,
        }
    }
    // An OBJ keeps its UVs only when all of its vertices can (as before); a character's
    // primitives each on their own.
    let whole_mesh = figure.character.is_none();
    let bad = |v: usize| split[v] || missing[v];
    if whole_mesh && (0..uv.len()).any(|v| bad(v) || uv[v].is_none()) {
        return vec![None; uv.len()];
    }
    for (v, t) in uv.iter_mut().enumerate() {
        if bad(v) {
            *t = None;
        }
    }
    uv
}
