//! The FBX reader (spec §15): binary 7.x and ASCII, as Mixamo, Blender, Maya and 3ds Max write
//! them, read with the ufbx library (the `ufbx` crate's bindings), the FBX reader that engines
//! and tools trust, not a parser of ours. ufbx converts the file's axes and units
//! (`UpAxis`, `UnitScaleFactor`) to +Y up and metres, so §13's upright assumption holds.
//!
//! Every mesh node of the scene, each of its material parts a primitive, in world space at
//! the file's pose (the bind pose the deformers were made in, as every FBX exporter writes
//! it); polygons fan-triangulated from their first corner (§4); one vertex per distinct
//! (control point, normal, UV) of a part's corners, in the order they first appear.
//! Materials become PBR metallic-roughness (ufbx's PBR reading of the FBX and Blender
//! material models), their textures the embedded image or the file beside the FBX; a texture
//! that cannot be found is one line on stderr. The skin deformers' bones, at their bind pose,
//! are the character's own skeleton.

use std::collections::HashMap;
use std::path::Path;

use glam::{DMat3, DMat4, DVec3, DVec4};

use crate::error::{Error, Result};
use crate::io::character::{unit, CharacterBuilder, PrimitiveData};
use crate::model::character::{
    AlphaMode, Character, CharacterFormat, Image, Material, OwnJoint, OwnSkeleton, Sampler,
    Texture, TextureRef, CLAMP_TO_EDGE, REPEAT,
};
use crate::model::mesh::ObjMesh;

/// Reads an FBX file.
pub fn read_fbx(path: &Path) -> Result<(ObjMesh, Character)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, &e))?;
    parse_fbx(path, &bytes)
}

/// Reads FBX from its bytes; texture files are looked for beside `path`.
pub fn parse_fbx(path: &Path, bytes: &[u8]) -> Result<(ObjMesh, Character)> {
    let binary = bytes.starts_with(b"Kaydara FBX Binary");
    let head = &bytes[..bytes.len().min(1 << 16)];
    let ascii = !binary && head.windows(18).any(|w| w == b"FBXHeaderExtension");
    if !binary && !ascii {
        return Err(Error::input(
            path,
            "expected an FBX file (binary \"Kaydara FBX Binary\", or ASCII with FBXHeaderExtension), found neither",
        ));
    }
    // The memory ufbx may take, temporary and for the result: a file's arrays can say they
    // are of any length, and a few bytes asking for gigabytes must be an error, not an
    // attempt. 64 times the file (arrays of a binary FBX are deflated, usually 3 to 10 times)
    // and at least 256 MiB.
    let limit = (64 * bytes.len()).max(256 << 20);
    let allocator = |limit| ufbx::AllocatorOpts {
        memory_limit: limit,
        ..Default::default()
    };
    let options = ufbx::LoadOpts {
        temp_allocator: allocator(limit),
        result_allocator: allocator(limit),
        target_axes: ufbx::CoordinateAxes::right_handed_y_up(),
        target_unit_meters: 1.0,
        space_conversion: ufbx::SpaceConversion::ModifyGeometry,
        ignore_animation: true,
        file_format: ufbx::FileFormat::Fbx,
        no_format_from_content: true,
        no_format_from_extension: true,
        ..Default::default()
    };
    let scene = ufbx::load_memory(bytes, options).map_err(|e| {
        Error::input(
            path,
            format!(
                "the FBX reader (ufbx) rejects the file: {}",
                describe_ufbx_error(&e)
            ),
        )
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut reader = Reader {
        base,
        builder: CharacterBuilder::new(CharacterFormat::Fbx),
        materials: HashMap::new(),
        textures: HashMap::new(),
    };
    // Every material of the file, in its order, used by a mesh or not.
    for material in scene.materials.iter() {
        reader.material(material);
    }
    let mut meshes = 0;
    for node in depth_first(&scene.root_node) {
        if let Some(mesh) = &node.mesh {
            if reader.read_mesh(node, mesh) > 0 {
                meshes += 1;
            }
        }
    }
    reader.builder.character.mesh_count = meshes;
    reader.builder.set_skeleton(own_skeleton(&scene));
    reader.builder.finish(path)
}

/// ufbx's error as one line: its description and where in the file.
fn describe_ufbx_error(error: &ufbx::Error) -> String {
    let info = error.info();
    let description = error.description.to_string();
    if info.is_empty() {
        description
    } else {
        format!("{description} ({info})").replace('\n', " ")
    }
}

/// The scene's nodes, parents before children, in the file's order of children.
fn depth_first(root: &ufbx::Node) -> Vec<&ufbx::Node> {
    let mut order = Vec::new();
    let mut stack = vec![root];
    while let Some(node) = stack.pop() {
        order.push(node);
        for child in node.children.iter().rev() {
            stack.push(child);
        }
    }
    order
}

fn matrix(m: &ufbx::Matrix) -> DMat4 {
    DMat4::from_cols(
        DVec4::new(m.m00, m.m10, m.m20, 0.0),
        DVec4::new(m.m01, m.m11, m.m21, 0.0),
        DVec4::new(m.m02, m.m12, m.m22, 0.0),
        DVec4::new(m.m03, m.m13, m.m23, 1.0),
    )
}

struct Reader<'a> {
    base: &'a Path,
    builder: CharacterBuilder,
    /// ufbx element id → the character's index.
    materials: HashMap<u32, u32>,
    textures: HashMap<u32, Option<u32>>,
}

impl Reader<'_> {
    /// A mesh node's material parts as primitives; returns how many.
    fn read_mesh(&mut self, node: &ufbx::Node, mesh: &ufbx::Mesh) -> usize {
        let to_world = matrix(&node.geometry_to_world);
        let normal_matrix = DMat3::from_mat4(to_world).inverse().transpose();
        let flip = to_world.determinant() < 0.0;
        let all_faces: Vec<u32> = (0..mesh.faces.len() as u32).collect();
        let parts: Vec<(Option<usize>, Vec<u32>)> = if mesh.material_parts.is_empty() {
            vec![(None, all_faces)]
        } else {
            mesh.material_parts
                .iter()
                .map(|part| (Some(part.index as usize), part.face_indices.to_vec()))
                .collect()
        };
        let mut pushed = 0;
        for (material_index, faces) in parts {
            let mut vertices: HashMap<(u32, [u64; 3], [u64; 2]), u32> = HashMap::new();
            let mut positions = Vec::new();
            let mut normals = Vec::new();
            let mut uvs = Vec::new();
            let mut triangles = Vec::new();
            let mut corner_vertex = |ix: usize| -> u32 {
                let control = mesh.vertex_indices[ix];
                let normal = mesh.vertex_normal.exists.then(|| {
                    let n = mesh.vertex_normal.values[mesh.vertex_normal.indices[ix] as usize];
                    DVec3::new(n.x, n.y, n.z)
                });
                let uv = mesh.vertex_uv.exists.then(|| {
                    let t = mesh.vertex_uv.values[mesh.vertex_uv.indices[ix] as usize];
                    [t.x, t.y]
                });
                let key = (
                    control,
                    normal.map_or([0; 3], |n| n.to_array().map(f64::to_bits)),
                    uv.map_or([0; 2], |t| t.map(f64::to_bits)),
                );
                *vertices.entry(key).or_insert_with(|| {
                    let p = mesh.vertices[control as usize];
                    positions.push(to_world.transform_point3(DVec3::new(p.x, p.y, p.z)));
                    if let Some(n) = normal {
                        normals.push(unit(normal_matrix * n));
                    }
                    if let Some([u, v]) = uv {
                        // FBX's UV origin is the bottom left; glTF's (the builder's) the top.
                        uvs.push([u, 1.0 - v]);
                    }
                    positions.len() as u32 - 1
                })
            };
            for &f in &faces {
                let face = mesh.faces[f as usize];
                if face.num_indices < 3 {
                    continue;
                }
                let first = face.index_begin as usize;
                let a = corner_vertex(first);
                for k in 1..face.num_indices as usize - 1 {
                    let b = corner_vertex(first + k);
                    let c = corner_vertex(first + k + 1);
                    triangles.push(if flip { [a, c, b] } else { [a, b, c] });
                }
            }
            if triangles.is_empty() {
                continue;
            }
            let material = material_index
                .and_then(|m| mesh.materials.get(m))
                .map(|m| self.material(m));
            self.builder.push(PrimitiveData {
                name: node.element.name.to_string(),
                normals: (!normals.is_empty()).then_some(normals),
                uvs: (!uvs.is_empty()).then_some(uvs),
                positions,
                triangles,
                material,
            });
            pushed += 1;
        }
        pushed
    }

    fn material(&mut self, material: &ufbx::Material) -> u32 {
        if let Some(&m) = self.materials.get(&material.element.element_id) {
            return m;
        }
        let pbr = &material.pbr;
        let value = |map: &ufbx::MaterialMap, default: f64| {
            if map.has_value {
                map.value_vec4.x
            } else {
                default
            }
        };
        let base = pbr.base_color.value_vec4;
        let factor = value(&pbr.base_factor, 1.0);
        let opacity = value(&pbr.opacity, 1.0);
        let base_colour = if pbr.base_color.has_value {
            [base.x * factor, base.y * factor, base.z * factor, opacity]
        } else {
            [factor, factor, factor, opacity]
        };
        let base_colour_texture = self.texture(pbr.base_color.texture.as_deref());
        let normal_texture = self
            .texture(pbr.normal_map.texture.as_deref())
            .map(|t| (t, 1.0));
        let emissive_texture = self.texture(pbr.emission_color.texture.as_deref());
        let emission = pbr.emission_color.value_vec4;
        let strength = value(&pbr.emission_factor, 1.0);
        let emissive = if pbr.emission_color.has_value {
            [emission.x, emission.y, emission.z].map(|c| (c * strength).clamp(0.0, 1.0))
        } else {
            [0.0; 3]
        };
        let m = Material {
            name: material.element.name.to_string(),
            base_colour,
            base_colour_texture,
            metallic: value(&pbr.metalness, 0.0).clamp(0.0, 1.0),
            roughness: value(&pbr.roughness, 0.5).clamp(0.0, 1.0),
            metallic_roughness_texture: None,
            normal_texture,
            occlusion_texture: None,
            emissive,
            emissive_texture,
            alpha_mode: if opacity < 1.0 {
                AlphaMode::Blend
            } else {
                AlphaMode::Opaque
            },
            double_sided: false,
        };
        let materials = &mut self.builder.character.materials;
        materials.push(m);
        let id = materials.len() as u32 - 1;
        self.materials.insert(material.element.element_id, id);
        id
    }

    /// A texture's image: its embedded bytes, or the file it names (its absolute path, its
    /// relative path beside the FBX, or its file name beside the FBX). One that cannot be
    /// found or is neither PNG nor JPEG is dropped, with a line.
    fn texture(&mut self, texture: Option<&ufbx::Texture>) -> Option<TextureRef> {
        let texture = texture?;
        let id = texture.element.element_id;
        if let Some(&t) = self.textures.get(&id) {
            return t.map(|texture| TextureRef { texture });
        }
        let name = texture.filename.to_string();
        let bytes = if !texture.content.is_empty() {
            Some(texture.content.to_vec())
        } else {
            let file_name = Path::new(&name).file_name().map(|f| self.base.join(f));
            [
                Some(Path::new(&*texture.absolute_filename).to_path_buf()),
                Some(self.base.join(&*texture.relative_filename)),
                file_name,
            ]
            .into_iter()
            .flatten()
            .filter(|p| !p.as_os_str().is_empty() && p.is_file())
            .find_map(|p| std::fs::read(p).ok())
        };
        let character = &mut self.builder.character;
        let result = match bytes {
            None => {
                character.dropped.push(format!(
                    "texture {name}: not embedded and not found beside the file"
                ));
                None
            }
            Some(bytes) => match Image::sniff(&bytes) {
                None => {
                    character
                        .dropped
                        .push(format!("texture {name}: neither PNG nor JPEG"));
                    None
                }
                Some(mime) => {
                    character.images.push(Image {
                        name: Path::new(&name)
                            .file_stem()
                            .map_or_else(String::new, |s| s.to_string_lossy().into_owned()),
                        mime_type: mime.to_string(),
                        bytes,
                    });
                    let wrap = |mode: ufbx::WrapMode| match mode {
                        ufbx::WrapMode::Clamp => CLAMP_TO_EDGE,
                        _ => REPEAT,
                    };
                    let sampler = Sampler {
                        mag_filter: None,
                        min_filter: None,
                        wrap_s: wrap(texture.wrap_u),
                        wrap_t: wrap(texture.wrap_v),
                    };
                    let sampler = match character.samplers.iter().position(|s| *s == sampler) {
                        Some(s) => s,
                        None => {
                            character.samplers.push(sampler);
                            character.samplers.len() - 1
                        }
                    };
                    character.textures.push(Texture {
                        image: character.images.len() as u32 - 1,
                        sampler: Some(sampler as u32),
                    });
                    Some(character.textures.len() as u32 - 1)
                }
            },
        };
        self.textures.insert(id, result);
        result.map(|texture| TextureRef { texture })
    }
}

/// The bones of the scene's skin deformers, parents before children: each bone's parent its
/// nearest ancestor among them, its position its origin at the bind pose; what is left out
/// (a bone whose bind pose is not finite, which ufbx passes on as the file has it) as an error.
fn own_skeleton(scene: &ufbx::Scene) -> std::result::Result<Option<OwnSkeleton>, String> {
    let mut bind: HashMap<u32, DVec3> = HashMap::new();
    let mut weighted: HashMap<u32, bool> = HashMap::new();
    for skin in scene.skin_deformers.iter() {
        for cluster in skin.clusters.iter() {
            if let Some(bone) = &cluster.bone_node {
                let m = &cluster.bind_to_world;
                bind.entry(bone.element.element_id)
                    .or_insert(DVec3::new(m.m03, m.m13, m.m23));
                *weighted.entry(bone.element.element_id).or_default() |=
                    cluster.weights.iter().any(|&w| w > 0.0);
            }
        }
    }
    if bind.is_empty() {
        return Ok(None);
    }
    let mut number: HashMap<u32, usize> = HashMap::new();
    let mut joints = Vec::new();
    for node in depth_first(&scene.root_node) {
        let id = node.element.element_id;
        let Some(&position) = bind.get(&id) else {
            continue;
        };
        if !position.is_finite() {
            return Err(format!(
                "its own skeleton: bone {:?}'s bind pose is not finite",
                node.element.name.to_string()
            ));
        }
        let mut ancestor = node.parent.as_deref();
        let parent = loop {
            match ancestor {
                None => break None,
                Some(a) => match number.get(&a.element.element_id) {
                    Some(&n) => break Some(n),
                    None => ancestor = a.parent.as_deref(),
                },
            }
        };
        number.insert(id, joints.len());
        joints.push(OwnJoint {
            name: node.element.name.to_string(),
            parent,
            position,
            weighted: weighted.get(&id).copied().unwrap_or(false),
        });
    }
    Ok((!joints.is_empty()).then_some(OwnSkeleton { joints }))
}
