//! Characters made for the tests (spec §15): the default figure cut into primitives along
//! horizontal planes, each primitive with its own vertices (so the cut is a seam: one point of
//! the surface, several vertices, as glTF and FBX files have them), texture coordinates, a
//! material of its own (OPAQUE with an embedded PNG, MASK, BLEND) and written as a GLB or a
//! `.gltf` with its `.bin` beside it by a small writer of the tests' own (serde_json), so the
//! program's reader is checked against files it did not write.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use glam::DVec3;
use personviewer::model::mesh::ObjMesh;
use serde_json::json;

/// The default figure's mesh, as the program reads it.
pub fn figure_mesh() -> ObjMesh {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.obj");
    personviewer::io::obj::read_obj(Path::new(path)).expect("the default figure reads")
}

pub const FIGURE_BVH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.bvh");

/// One primitive of a split figure: which figure vertex each of its vertices is, and its
/// triangles over its own vertices.
pub struct Piece {
    pub vertices: Vec<u32>,
    pub triangles: Vec<[u32; 3]>,
}

/// The figure's triangles cut by the heights `cuts` (fractions of its height, ascending): a
/// triangle goes to the piece its centroid lies in; each piece numbers its vertices in the
/// order its triangles first use them.
pub fn split(mesh: &ObjMesh, cuts: &[f64]) -> Vec<Piece> {
    let (min, max) = bounds(&mesh.positions);
    let height = max.y - min.y;
    type Building = (Vec<u32>, Vec<[u32; 3]>, std::collections::HashMap<u32, u32>);
    let mut pieces: Vec<Building> = (0..=cuts.len()).map(|_| Default::default()).collect();
    for t in mesh.triangles() {
        let y = t.iter().map(|&v| mesh.positions[v as usize].y).sum::<f64>() / 3.0;
        let k = cuts.iter().filter(|&&c| y > min.y + c * height).count();
        let (vertices, triangles, number) = &mut pieces[k];
        let local = t.map(|v| {
            *number.entry(v).or_insert_with(|| {
                vertices.push(v);
                vertices.len() as u32 - 1
            })
        });
        triangles.push(local);
    }
    pieces
        .into_iter()
        .filter(|(v, _, _)| !v.is_empty())
        .map(|(vertices, triangles, _)| Piece {
            vertices,
            triangles,
        })
        .collect()
}

pub fn bounds(positions: &[DVec3]) -> (DVec3, DVec3) {
    positions.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

/// The texture coordinate the split figure gives a position: a front projection over the
/// figure's bounding box (glTF's convention, v down).
pub fn planar_uv(p: DVec3, min: DVec3, max: DVec3) -> [f32; 2] {
    let size = max - min;
    [
        ((p.x - min.x) / size.x) as f32,
        (1.0 - (p.y - min.y) / size.y) as f32,
    ]
}

/// A `side`×`side` RGBA checker of red and blue texels, as PNG bytes.
pub fn checker_png(side: u32) -> Vec<u8> {
    let mut pixels = Vec::new();
    for y in 0..side {
        for x in 0..side {
            pixels.extend(if (x + y) % 2 == 0 {
                [255u8, 0, 0, 255]
            } else {
                [0, 0, 255, 255]
            });
        }
    }
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, side, side);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().expect("png header");
        writer.write_image_data(&pixels).expect("png data");
    }
    bytes
}

/// How a test character is laid out.
#[derive(Clone, Copy)]
pub struct Layout {
    /// Write NORMAL for the first piece (the others get the program's computed normals).
    pub normals_on_first: bool,
    /// Put the pieces under a parent node translated by this (their positions moved back by
    /// it), to check that node transforms are applied.
    pub parent_translation: [f32; 3],
    /// Write `.gltf` + `.bin` instead of a GLB.
    pub separate_bin: bool,
    /// The MASK material's alphaCutoff (its factor's alpha is 0.8: above 0.8 nothing of it
    /// is drawn).
    pub mask_cutoff: f32,
    /// The checker texture's side in texels (4: each cell a quarter of the figure).
    pub checker_side: u32,
}

impl Default for Layout {
    fn default() -> Self {
        Layout {
            normals_on_first: true,
            parent_translation: [0.5, 0.0, -0.25],
            separate_bin: false,
            mask_cutoff: 0.4,
            checker_side: 4,
        }
    }
}

/// The split figure as a glTF file named `name` in `dir`: three pieces (below 45 %, to 80 %,
/// above: legs, body, head), one mesh each under one parent node; materials OPAQUE with the
/// checker PNG (nearest magnification), MASK at `layout.mask_cutoff` (double-sided), BLEND. Returns the file and the pieces.
pub fn write_split_figure(dir: &Path, name: &str, layout: Layout) -> (PathBuf, Vec<Piece>) {
    write_split_mesh(&figure_mesh(), dir, name, layout)
}

/// [`write_split_figure`] of any mesh standing upright (+Y up, facing +Z).
pub fn write_split_mesh(
    mesh: &ObjMesh,
    dir: &Path,
    name: &str,
    layout: Layout,
) -> (PathBuf, Vec<Piece>) {
    let pieces = split(mesh, &[0.45, 0.8]);
    let (min, max) = bounds(&mesh.positions);
    let normals = mesh.vertex_normals();
    let offset = DVec3::from_array(layout.parent_translation.map(f64::from));
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut push = |bin: &mut Vec<u8>, bytes: &[u8], target: Option<u32>| -> usize {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let mut view = json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        bin.extend_from_slice(bytes);
        views.push(view);
        views.len() - 1
    };
    let f32s = |values: &[f32]| {
        values
            .iter()
            .flat_map(|x| x.to_le_bytes())
            .collect::<Vec<u8>>()
    };
    let mut meshes = Vec::new();
    for (k, piece) in pieces.iter().enumerate() {
        let positions: Vec<f32> = piece
            .vertices
            .iter()
            .flat_map(|&v| (mesh.positions[v as usize] - offset).as_vec3().to_array())
            .collect();
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for p in positions.chunks_exact(3) {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let view = push(&mut bin, &f32s(&positions), Some(34962));
        accessors.push(json!({"bufferView": view, "componentType": 5126, "count": piece.vertices.len(), "type": "VEC3", "min": lo, "max": hi}));
        let mut attributes = json!({"POSITION": accessors.len() - 1});
        let uvs: Vec<f32> = piece
            .vertices
            .iter()
            .flat_map(|&v| planar_uv(mesh.positions[v as usize], min, max))
            .collect();
        let view = push(&mut bin, &f32s(&uvs), Some(34962));
        accessors.push(json!({"bufferView": view, "componentType": 5126, "count": piece.vertices.len(), "type": "VEC2"}));
        attributes["TEXCOORD_0"] = json!(accessors.len() - 1);
        if k == 0 && layout.normals_on_first {
            let n: Vec<f32> = piece
                .vertices
                .iter()
                .flat_map(|&v| normals[v as usize].as_vec3().to_array())
                .collect();
            let view = push(&mut bin, &f32s(&n), Some(34962));
            accessors.push(json!({"bufferView": view, "componentType": 5126, "count": piece.vertices.len(), "type": "VEC3"}));
            attributes["NORMAL"] = json!(accessors.len() - 1);
        }
        // u16 indices for the small pieces, u32 for the largest (both index types read).
        let (bytes, component) = if piece.vertices.len() < 3000 {
            let b: Vec<u8> = piece
                .triangles
                .iter()
                .flatten()
                .flat_map(|&i| (i as u16).to_le_bytes())
                .collect();
            (b, 5123)
        } else {
            let b: Vec<u8> = piece
                .triangles
                .iter()
                .flatten()
                .flat_map(|&i| i.to_le_bytes())
                .collect();
            (b, 5125)
        };
        let view = push(&mut bin, &bytes, Some(34963));
        accessors.push(json!({"bufferView": view, "componentType": component, "count": 3 * piece.triangles.len(), "type": "SCALAR"}));
        meshes.push(json!({"name": format!("piece{k}"), "primitives": [{"attributes": attributes, "indices": accessors.len() - 1, "material": k}]}));
    }
    let image_view = push(&mut bin, &checker_png(layout.checker_side), None);
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let children: Vec<usize> = (1..=pieces.len()).collect();
    let mut nodes = vec![
        json!({"name": "figure", "translation": layout.parent_translation, "children": children}),
    ];
    for k in 0..pieces.len() {
        nodes.push(json!({"name": format!("piece{k}"), "mesh": k}));
    }
    let mut document = json!({
        "asset": {"version": "2.0", "generator": "personviewer tests"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": [
            {"name": "skin", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.9, 0.8, 1.0], "baseColorTexture": {"index": 0}, "metallicFactor": 0.0, "roughnessFactor": 0.7}},
            {"name": "cloth", "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.6, 0.3, 0.8], "metallicFactor": 0.0}, "alphaMode": "MASK", "alphaCutoff": layout.mask_cutoff, "doubleSided": true},
            {"name": "glass", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 1.0, 0.5]}, "alphaMode": "BLEND"}
        ],
        "textures": [{"sampler": 0, "source": 0}],
        "samplers": [{"magFilter": 9728, "minFilter": 9986, "wrapS": 33071, "wrapT": 10497}],
        "images": [{"name": "checker", "bufferView": image_view, "mimeType": "image/png"}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": bin.len()}]
    });
    let path = if layout.separate_bin {
        let bin_name = format!("{name}.bin");
        std::fs::write(dir.join(&bin_name), &bin).expect("write the .bin");
        document["buffers"][0]["uri"] = json!(bin_name);
        let path = dir.join(format!("{name}.gltf"));
        std::fs::write(&path, serde_json::to_vec_pretty(&document).unwrap())
            .expect("write the .gltf");
        path
    } else {
        let path = dir.join(format!("{name}.glb"));
        std::fs::write(&path, glb(&serde_json::to_vec(&document).unwrap(), &bin))
            .expect("write the GLB");
        path
    };
    (path, pieces)
}

/// A GLB container around a JSON document and a BIN chunk.
pub fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let mut json = json.to_vec();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let length = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(length);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(length as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// A GLB's JSON chunk and BIN chunk.
pub fn glb_parts(bytes: &[u8]) -> (serde_json::Value, Vec<u8>) {
    let json_length = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json: serde_json::Value =
        serde_json::from_slice(&bytes[20..20 + json_length]).expect("the JSON chunk parses");
    let rest = &bytes[20 + json_length..];
    let bin = if rest.len() >= 8 {
        let n = u32::from_le_bytes(rest[0..4].try_into().unwrap()) as usize;
        rest[8..8 + n].to_vec()
    } else {
        Vec::new()
    };
    (json, bin)
}
