//! The glTF 2.0 reader (spec §15): `.glb` and `.gltf` (buffers and images beside it, or as
//! data URIs), read with the gltf crate, the reader of the Rust glTF ecosystem, which parses
//! the JSON and the GLB container and checks every index the document holds. What it does not
//! check before a read could go past the end of the data is checked here first: each
//! buffer's bytes against its `byteLength`, each view inside its buffer, each accessor inside
//! its view, every vertex index and joint inside its range.
//!
//! What comes out: every triangle primitive of every mesh node of the default scene (the
//! first when none is named), in a depth-first walk of its nodes, each in world space at rest:
//! a plain node's world transform applied, a skinned primitive skinned at the scene's rest
//! transforms with the file's own weights (`Σ w · jointWorld · inverseBind`), so the figure
//! stands where every viewer shows it; its materials, textures, samplers and images; the
//! skin's joints as the character's own skeleton.

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use ::gltf::mesh::Mode;
use base64::Engine;
use glam::{DMat3, DMat4, DQuat, DVec3, DVec4};

use crate::error::{Error, Result};
use crate::io::character::{CharacterBuilder, PrimitiveData};
use crate::model::character::{
    AlphaMode, Character, CharacterFormat, Image, Material, OwnJoint, OwnSkeleton, Sampler,
    Texture, TextureRef,
};
use crate::model::mesh::ObjMesh;

/// Reads a `.glb` or `.gltf` file.
pub fn read_gltf(path: &Path) -> Result<(ObjMesh, Character)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, &e))?;
    parse_gltf(path, &bytes)
}

/// Reads glTF from its bytes; files it names are looked for beside `path`.
pub fn parse_gltf(path: &Path, bytes: &[u8]) -> Result<(ObjMesh, Character)> {
    let bad = |message: String| Error::input(path, message);
    let looks_json = bytes
        .iter()
        .find(|b| !b.is_ascii_whitespace())
        .is_some_and(|&b| b == b'{');
    if !bytes.starts_with(b"glTF") && !looks_json {
        return Err(bad(format!(
            "expected a glTF file (a GLB starting with \"glTF\", or JSON), found {}",
            describe_start(bytes)
        )));
    }
    if bytes.starts_with(b"glTF") {
        check_glb_lengths(bytes).map_err(bad)?;
    }
    let gltf = ::gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| {
        bad(format!(
            "not a readable glTF file: {}",
            describe_gltf_error(&e)
        ))
    })?;
    let blob = gltf.blob;
    let json = gltf.document.into_json();
    if let Some(required) = json.extensions_required.first() {
        return Err(bad(format!(
            "the file requires the extension {required}, which personviewer does not read (spec §15)"
        )));
    }
    check_position_accessors(&json).map_err(bad)?;
    let document = ::gltf::Document::from_json(json)
        .map_err(|e| bad(format!("inconsistent glTF: {}", describe_gltf_error(&e))))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let buffers = load_buffers(&document, blob, base, path)?;
    check_accessors(&document, &buffers, path)?;
    let mut reader = Reader {
        path,
        base,
        document: &document,
        buffers: &buffers,
        builder: CharacterBuilder::new(CharacterFormat::Gltf),
        materials: HashMap::new(),
        textures: HashMap::new(),
        samplers: HashMap::new(),
        images: HashMap::new(),
    };
    reader.read_looks()?;
    reader.read_scene()?;
    reader.builder.finish(path)
}

/// Every primitive's POSITION names an accessor: the gltf crate's validation reads that
/// accessor's bounds before it checks the index (and would panic on one out of range).
fn check_position_accessors(json: &::gltf::json::Root) -> std::result::Result<(), String> {
    use ::gltf::json::validation::Checked;
    let count = json.accessors.len();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = primitive
                .attributes
                .get(&Checked::Valid(::gltf::json::mesh::Semantic::Positions));
            if let Some(index) = position.filter(|i| i.value() >= count) {
                return Err(format!(
                    "inconsistent glTF: meshes[{m}].primitives[{p}].attributes.POSITION: accessor {} of {count}",
                    index.value()
                ));
            }
        }
    }
    Ok(())
}

/// A GLB's header and chunk lengths against the file's (glTF 2.0 §4.4), so that a truncated
/// file is said to be one.
fn check_glb_lengths(bytes: &[u8]) -> std::result::Result<(), String> {
    let word = |at: usize| -> Option<usize> {
        bytes
            .get(at..at + 4)
            .map(|w| u32::from_le_bytes(w.try_into().expect("four bytes")) as usize)
    };
    let total = word(8).ok_or("a GLB header of 12 bytes, found fewer (truncated)")?;
    if total < 12 {
        return Err(format!(
            "the GLB header says the file has {total} bytes, fewer than the header's own 12"
        ));
    }
    if total > bytes.len() {
        return Err(format!(
            "the GLB header says {total} bytes, but the file has {} (truncated)",
            bytes.len()
        ));
    }
    let mut at = 12;
    while at < total {
        let (true, Some(length)) = (at + 8 <= total, word(at)) else {
            return Err(format!(
                "a chunk header at byte {at} runs past the end of the GLB"
            ));
        };
        if length > total - at - 8 {
            return Err(format!(
                "the GLB chunk at byte {at} says {length} bytes, but only {} follow (truncated)",
                total - at - 8
            ));
        }
        at += 8 + length;
    }
    Ok(())
}

/// The first bytes of a file, for "found …".
fn describe_start(bytes: &[u8]) -> String {
    if bytes.is_empty() {
        return "an empty file".into();
    }
    let start: String = bytes
        .iter()
        .take(8)
        .map(|&b| match b {
            b'\n' => "\\n".to_string(),
            b' ' => " ".to_string(),
            b if b.is_ascii_graphic() => (b as char).to_string(),
            b => format!("\\x{b:02x}"),
        })
        .collect();
    format!("a file starting with \"{start}\"")
}

/// The gltf crate's error in one line, its validation paths named.
fn describe_gltf_error(error: &::gltf::Error) -> String {
    match error {
        ::gltf::Error::Validation(errors) => {
            let (path, error) = &errors[0];
            let more = match errors.len() {
                1 => String::new(),
                n => format!(" (and {} more)", n - 1),
            };
            format!("{}: {error}{more}", path.as_str())
        }
        other => other.to_string().replace('\n', " "),
    }
}

/// Every buffer's bytes: the GLB's BIN chunk, a data URI or a file beside the glTF, each at
/// least as long as its `byteLength`.
fn load_buffers(
    document: &::gltf::Document,
    mut blob: Option<Vec<u8>>,
    base: &Path,
    path: &Path,
) -> Result<Vec<Vec<u8>>> {
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        let data = match buffer.source() {
            ::gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                Error::input(
                    path,
                    format!(
                        "buffer {} has no uri, so it is the GLB's BIN chunk, but the file has none",
                        buffer.index()
                    ),
                )
            })?,
            ::gltf::buffer::Source::Uri(uri) => {
                read_uri(uri, base, path, &format!("buffer {}", buffer.index()))?.0
            }
        };
        if data.len() < buffer.length() {
            return Err(Error::input(
                path,
                format!(
                    "buffer {} holds {} bytes, but its byteLength says {} (truncated?)",
                    buffer.index(),
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        buffers.push(data);
    }
    Ok(buffers)
}

/// The bytes a URI names — a `data:` URI's, or a file's beside the glTF — and the MIME type a
/// data URI states.
fn read_uri(uri: &str, base: &Path, path: &Path, what: &str) -> Result<(Vec<u8>, Option<String>)> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (header, data) = rest
            .split_once(',')
            .ok_or_else(|| Error::input(path, format!("{what}: a data URI without a comma")))?;
        let Some(mime) = header.strip_suffix(";base64") else {
            return Err(Error::input(
                path,
                format!("{what}: expected a base64 data URI, found \"data:{header},…\""),
            ));
        };
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(data.trim_end())
            .map_err(|e| Error::input(path, format!("{what}: its data URI is not base64: {e}")))?;
        return Ok((bytes, Some(mime.to_string())));
    }
    if uri.contains("://") {
        return Err(Error::input(
            path,
            format!("{what}: the URI {uri} is not a file beside the glTF"),
        ));
    }
    let file = base.join(percent_decoded(uri));
    let bytes = std::fs::read(&file).map_err(|e| {
        Error::input(
            path,
            format!(
                "{what}: cannot read {}: {}",
                file.display(),
                crate::error::describe_io(&e)
            ),
        )
    })?;
    Ok((bytes, None))
}

/// A relative URI's path with its `%XX` escapes decoded.
fn percent_decoded(uri: &str) -> PathBuf {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    PathBuf::from(String::from_utf8_lossy(&out).into_owned())
}

/// Every view inside its buffer and every accessor inside its view, so that no read of the
/// gltf crate's can go past the data; sparse accessors are refused (none of what is read here
/// uses them in the characters this reads).
fn check_accessors(document: &::gltf::Document, buffers: &[Vec<u8>], path: &Path) -> Result<()> {
    let bad = |message: String| Err(Error::input(path, message));
    for view in document.views() {
        let end = view.offset().checked_add(view.length());
        let available = buffers[view.buffer().index()].len();
        if end.is_none_or(|end| end > available) {
            return bad(format!(
                "bufferView {} runs past the end of buffer {} ({} + {} bytes of {})",
                view.index(),
                view.buffer().index(),
                view.offset(),
                view.length(),
                available
            ));
        }
    }
    for accessor in document.accessors() {
        if accessor.sparse().is_some() {
            return bad(format!(
                "accessor {} is sparse, which personviewer does not read",
                accessor.index()
            ));
        }
        if accessor.count() == 0 {
            return bad(format!("accessor {} has count 0", accessor.index()));
        }
        let Some(view) = accessor.view() else {
            return bad(format!(
                "accessor {} has no bufferView (all zeros), which personviewer does not read",
                accessor.index()
            ));
        };
        let size = accessor.size();
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            return bad(format!(
                "accessor {}: its bufferView's byteStride {stride} is below its element's {size} bytes",
                accessor.index()
            ));
        }
        let end = (accessor.count() - 1)
            .checked_mul(stride)
            .and_then(|s| s.checked_add(size))
            .and_then(|s| s.checked_add(accessor.offset()));
        if end.is_none_or(|end| end > view.length()) {
            return bad(format!(
                "accessor {} runs past the end of bufferView {} ({} elements of {} bytes from byte {}, in {})",
                accessor.index(),
                view.index(),
                accessor.count(),
                stride,
                accessor.offset(),
                view.length()
            ));
        }
    }
    Ok(())
}

/// One JOINTS_n/WEIGHTS_n pair of a primitive, as read.
type JointSet = (Vec<[u16; 4]>, Vec<[f32; 4]>);

use ::gltf::accessor::{DataType, Dimensions};

/// Each attribute the reader reads is of a type glTF allows for it (the gltf crate's readers
/// take the type for granted: a SCALAR u16 read as POSITION would be read as garbage).
fn check_attribute_types(
    primitive: &::gltf::Primitive,
    which: &str,
) -> std::result::Result<(), String> {
    use ::gltf::Semantic;
    use DataType::{F32, U16, U32, U8};
    for (semantic, accessor) in primitive.attributes() {
        let what = format!("{which}: {semantic:?}");
        match semantic {
            Semantic::Positions | Semantic::Normals => {
                expect_type(&accessor, &what, Dimensions::Vec3, &[F32], false)?
            }
            Semantic::TexCoords(_) => {
                expect_type(&accessor, &what, Dimensions::Vec2, &[F32, U8, U16], true)?
            }
            Semantic::Joints(_) => {
                expect_type(&accessor, &what, Dimensions::Vec4, &[U8, U16], false)?
            }
            Semantic::Weights(_) => {
                expect_type(&accessor, &what, Dimensions::Vec4, &[F32, U8, U16], true)?
            }
            _ => {}
        }
    }
    if let Some(indices) = primitive.indices() {
        expect_type(
            &indices,
            &format!("{which}: indices"),
            Dimensions::Scalar,
            &[U8, U16, U32],
            false,
        )?;
    }
    Ok(())
}

/// `accessor` has the dimensions and one of the component types given (integer types
/// normalised where `normalised_ints`, as glTF asks of UVs and weights stored as integers).
fn expect_type(
    accessor: &::gltf::Accessor,
    what: &str,
    dimensions: Dimensions,
    types: &[DataType],
    normalised_ints: bool,
) -> std::result::Result<(), String> {
    let data_type = accessor.data_type();
    let normalised_right = !normalised_ints || data_type == DataType::F32 || accessor.normalized();
    if accessor.dimensions() != dimensions || !types.contains(&data_type) || !normalised_right {
        return Err(format!(
            "{what} is accessor {} of {:?} {:?}{}, expected {dimensions:?} of {}",
            accessor.index(),
            accessor.dimensions(),
            data_type,
            if accessor.normalized() {
                " (normalized)"
            } else {
                ""
            },
            types
                .iter()
                .map(|t| format!("{t:?}"))
                .collect::<Vec<_>>()
                .join(" or ")
        ));
    }
    Ok(())
}

/// The walk over the scene, with what it has read so far.
struct Reader<'a> {
    path: &'a Path,
    base: &'a Path,
    document: &'a ::gltf::Document,
    buffers: &'a [Vec<u8>],
    builder: CharacterBuilder,
    /// glTF index → the character's, for each kind, as first used.
    materials: HashMap<usize, u32>,
    textures: HashMap<usize, Option<u32>>,
    samplers: HashMap<usize, u32>,
    images: HashMap<usize, Option<u32>>,
}

/// A node's local transform in f64 (`T · R · S`, or its matrix).
fn local_matrix(node: &::gltf::Node) -> DMat4 {
    match node.transform() {
        ::gltf::scene::Transform::Matrix { matrix } => {
            DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)))
        }
        ::gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let r = rotation.map(f64::from);
            let rotation = DQuat::from_xyzw(r[0], r[1], r[2], r[3]);
            let rotation = if rotation.length() > 0.0 {
                rotation.normalize()
            } else {
                DQuat::IDENTITY
            };
            DMat4::from_scale_rotation_translation(
                DVec3::from_array(scale.map(f64::from)),
                rotation,
                DVec3::from_array(translation.map(f64::from)),
            )
        }
    }
}

impl Reader<'_> {
    fn error(&self, message: String) -> Error {
        Error::input(self.path, message)
    }

    /// Every image, sampler, texture and material of the file, in its order (so a character
    /// keeps as many as the file has, used or not, each at its own index).
    fn read_looks(&mut self) -> Result<()> {
        let document = self.document;
        for image in document.images() {
            self.image(image)?;
        }
        for sampler in document.samplers() {
            if let Some(index) = sampler.index() {
                self.sampler(&sampler, index);
            }
        }
        for texture in document.textures() {
            self.texture_at(texture, 0, "texture")?;
        }
        for material in document.materials() {
            if let Some(index) = material.index() {
                self.material(index)?;
            }
        }
        Ok(())
    }

    fn read_scene(&mut self) -> Result<()> {
        let document = self.document;
        let scene = document
            .default_scene()
            .or_else(|| document.scenes().next())
            .ok_or_else(|| self.error("expected a scene, found none".into()))?;
        // World transforms of every node of the scene at rest, and the walk's order.
        let mut world: Vec<Option<DMat4>> = vec![None; document.nodes().len()];
        let mut order = Vec::new();
        let mut stack: Vec<(::gltf::Node, DMat4)> = scene
            .nodes()
            .map(|n| (n, DMat4::IDENTITY))
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        while let Some((node, parent)) = stack.pop() {
            if world[node.index()].is_some() {
                return Err(self.error(format!(
                    "node {} is reached twice in the scene's hierarchy (a node may have one parent)",
                    node.index()
                )));
            }
            let matrix = parent * local_matrix(&node);
            world[node.index()] = Some(matrix);
            order.push(node.index());
            let children: Vec<::gltf::Node> = node.children().collect();
            for child in children.into_iter().rev() {
                stack.push((child, matrix));
            }
        }
        let mut meshes = 0;
        for &n in &order {
            let node = document.nodes().nth(n).expect("indices from the walk");
            let Some(mesh) = node.mesh() else { continue };
            let before = self.builder.character.primitives.len();
            self.read_mesh(&node, &mesh, &world)?;
            if self.builder.character.primitives.len() > before {
                meshes += 1;
            }
        }
        self.builder.character.mesh_count = meshes;
        self.builder.character.skeleton = own_skeleton(document, &order, &world);
        Ok(())
    }

    fn read_mesh(
        &mut self,
        node: &::gltf::Node,
        mesh: &::gltf::Mesh,
        world: &[Option<DMat4>],
    ) -> Result<()> {
        let node_world = world[node.index()].expect("the node is in the scene");
        // A skinned mesh: each joint's jointWorld · inverseBind (its node's transform is not
        // used, as glTF says).
        let skin_matrices = match node.skin() {
            Some(skin) => Some(self.skin_matrices(&skin, world)?),
            None => None,
        };
        for primitive in mesh.primitives() {
            let triangles_mode = matches!(
                primitive.mode(),
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
            );
            if !triangles_mode {
                self.builder.character.dropped.push(format!(
                    "mesh {} primitive {}: {:?}, not triangles",
                    mesh.index(),
                    primitive.index(),
                    primitive.mode()
                ));
                continue;
            }
            let data =
                self.read_primitive(node, mesh, &primitive, node_world, skin_matrices.as_deref())?;
            self.builder.push(data);
        }
        Ok(())
    }

    fn skin_matrices(&self, skin: &::gltf::Skin, world: &[Option<DMat4>]) -> Result<Vec<DMat4>> {
        let buffers = self.buffers;
        if let Some(accessor) = skin.inverse_bind_matrices() {
            let what = format!("skin {} inverseBindMatrices", skin.index());
            expect_type(&accessor, &what, Dimensions::Mat4, &[DataType::F32], false)
                .map_err(|m| self.error(m))?;
        }
        let reader = skin.reader(|b| Some(&buffers[b.index()][..]));
        let inverse: Vec<DMat4> = match reader.read_inverse_bind_matrices() {
            Some(matrices) => matrices
                .map(|m| DMat4::from_cols_array_2d(&m.map(|c| c.map(f64::from))))
                .collect(),
            None => vec![DMat4::IDENTITY; skin.joints().len()],
        };
        if inverse.len() < skin.joints().len() {
            return Err(self.error(format!(
                "skin {}: {} inverse bind matrices for {} joints",
                skin.index(),
                inverse.len(),
                skin.joints().len()
            )));
        }
        skin.joints()
            .zip(inverse)
            .map(|(joint, inverse)| {
                let joint_world = world[joint.index()].ok_or_else(|| {
                    self.error(format!(
                        "skin {}: its joint node {} is not in the scene",
                        skin.index(),
                        joint.index()
                    ))
                })?;
                Ok(joint_world * inverse)
            })
            .collect()
    }

    fn read_primitive(
        &mut self,
        node: &::gltf::Node,
        mesh: &::gltf::Mesh,
        primitive: &::gltf::Primitive,
        node_world: DMat4,
        skin: Option<&[DMat4]>,
    ) -> Result<PrimitiveData> {
        let buffers = self.buffers;
        let which = format!("mesh {} primitive {}", mesh.index(), primitive.index());
        check_attribute_types(primitive, &which).map_err(|m| self.error(m))?;
        let reader = primitive.reader(|b| Some(&buffers[b.index()][..]));
        let positions: Vec<DVec3> = reader
            .read_positions()
            .ok_or_else(|| self.error(format!("{which} has no POSITION")))?
            .map(|p| DVec3::from_array(p.map(f64::from)))
            .collect();
        let count = positions.len();
        let same_count = |what: &str, n: usize| -> Result<()> {
            if n == count {
                Ok(())
            } else {
                Err(self.error(format!(
                    "{which}: {what} has {n} elements for {count} positions"
                )))
            }
        };
        let normals: Option<Vec<DVec3>> = reader
            .read_normals()
            .map(|n| n.map(|n| DVec3::from_array(n.map(f64::from))).collect());
        if let Some(n) = &normals {
            same_count("NORMAL", n.len())?;
        }
        let uvs: Option<Vec<[f64; 2]>> = reader
            .read_tex_coords(0)
            .map(|t| t.into_f32().map(|t| t.map(f64::from)).collect());
        if let Some(t) = &uvs {
            same_count("TEXCOORD_0", t.len())?;
        }
        let indices: Vec<u32> = match reader.read_indices() {
            Some(indices) => indices.into_u32().collect(),
            None => (0..count as u32).collect(),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= count) {
            return Err(self.error(format!(
                "{which}: index {bad} is out of range of its {count} vertices"
            )));
        }
        let mut triangles = assemble(&indices, primitive.mode());
        // The transform of each vertex at rest, and its normals' (inverse transpose).
        let (positions, normals) = match skin {
            Some(joints) => {
                let mut sets = Vec::new();
                for set in 0.. {
                    let (Some(j), Some(w)) = (reader.read_joints(set), reader.read_weights(set))
                    else {
                        break;
                    };
                    sets.push((j.into_u16().collect(), w.into_f32().collect()));
                }
                let blend = self.vertex_blends(sets, joints.len(), count, &which)?;
                skinned(positions, normals, joints, &blend, node_world)
            }
            None => {
                if node_world.determinant() < 0.0 {
                    for t in &mut triangles {
                        t.swap(1, 2);
                    }
                }
                transformed(positions, normals, node_world)
            }
        };
        if !positions.iter().all(|p| p.is_finite()) {
            return Err(self.error(format!("{which}: a position is not finite at rest")));
        }
        let material = match primitive.material().index() {
            Some(m) => Some(self.material(m)?),
            None => None,
        };
        let name = match (node.name(), mesh.name()) {
            (_, Some(name)) | (Some(name), None) => name.to_string(),
            (None, None) => format!("mesh{}", mesh.index()),
        };
        Ok(PrimitiveData {
            name,
            positions,
            normals,
            uvs,
            triangles,
            material,
        })
    }

    /// Each vertex's joints and weights from its JOINTS_n/WEIGHTS_n sets (as read), checked
    /// against the skin's joints.
    fn vertex_blends(
        &self,
        sets: Vec<JointSet>,
        joints: usize,
        count: usize,
        which: &str,
    ) -> Result<Vec<Vec<(u16, f64)>>> {
        let mut blend = vec![Vec::new(); count];
        for (set, (j, w)) in sets.iter().enumerate() {
            if j.len() != count || w.len() != count {
                return Err(self.error(format!(
                    "{which}: JOINTS_{set}/WEIGHTS_{set} have {}/{} elements for {count} positions",
                    j.len(),
                    w.len()
                )));
            }
            for (v, (j, w)) in j.iter().zip(w).enumerate() {
                for k in 0..4 {
                    if w[k] != 0.0 {
                        if usize::from(j[k]) >= joints {
                            return Err(self.error(format!(
                                "{which}: vertex {v} names joint {} of a skin of {joints}",
                                j[k]
                            )));
                        }
                        blend[v].push((j[k], f64::from(w[k])));
                    }
                }
            }
        }
        Ok(blend)
    }

    fn material(&mut self, index: usize) -> Result<u32> {
        if let Some(&m) = self.materials.get(&index) {
            return Ok(m);
        }
        let material = self
            .document
            .materials()
            .nth(index)
            .expect("validated index");
        let pbr = material.pbr_metallic_roughness();
        let base_colour_texture =
            self.texture_info(pbr.base_color_texture(), "baseColorTexture")?;
        let metallic_roughness_texture =
            self.texture_info(pbr.metallic_roughness_texture(), "metallicRoughnessTexture")?;
        let normal_texture = match material.normal_texture() {
            Some(t) => self
                .texture_at(t.texture(), t.tex_coord(), "normalTexture")?
                .map(|r| (r, f64::from(t.scale()))),
            None => None,
        };
        let occlusion_texture = match material.occlusion_texture() {
            Some(t) => self
                .texture_at(t.texture(), t.tex_coord(), "occlusionTexture")?
                .map(|r| (r, f64::from(t.strength()))),
            None => None,
        };
        let emissive_texture = self.texture_info(material.emissive_texture(), "emissiveTexture")?;
        let alpha_mode = match material.alpha_mode() {
            ::gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            ::gltf::material::AlphaMode::Mask => {
                AlphaMode::Mask(f64::from(material.alpha_cutoff().unwrap_or(0.5)))
            }
            ::gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        };
        if let Some(extensions) = material.extensions() {
            for name in extensions.keys() {
                self.builder.character.dropped.push(format!(
                    "material {index}: the extension {name} (the export carries PBR metallic-roughness only)"
                ));
            }
        }
        let m = Material {
            name: material.name().unwrap_or("").to_string(),
            base_colour: pbr.base_color_factor().map(f64::from),
            base_colour_texture,
            metallic: f64::from(pbr.metallic_factor()),
            roughness: f64::from(pbr.roughness_factor()),
            metallic_roughness_texture,
            normal_texture,
            occlusion_texture,
            emissive: material.emissive_factor().map(f64::from),
            emissive_texture,
            alpha_mode,
            double_sided: material.double_sided(),
        };
        let materials = &mut self.builder.character.materials;
        materials.push(m);
        let id = materials.len() as u32 - 1;
        self.materials.insert(index, id);
        Ok(id)
    }

    fn texture_info(
        &mut self,
        info: Option<::gltf::texture::Info>,
        slot: &str,
    ) -> Result<Option<TextureRef>> {
        match info {
            Some(info) => {
                if info.extension_value("KHR_texture_transform").is_some() {
                    self.builder.character.dropped.push(format!(
                        "{slot}: KHR_texture_transform (the texture is kept, its transform is not)"
                    ));
                }
                self.texture_at(info.texture(), info.tex_coord(), slot)
            }
            None => Ok(None),
        }
    }

    /// A texture as the character numbers it; `None` (with a line on what was dropped) when
    /// it uses another UV set than TEXCOORD_0 or its image cannot be had.
    fn texture_at(
        &mut self,
        texture: ::gltf::Texture,
        tex_coord: u32,
        slot: &str,
    ) -> Result<Option<TextureRef>> {
        if tex_coord != 0 {
            self.builder.character.dropped.push(format!(
                "{slot} of texture {}: it uses TEXCOORD_{tex_coord}; only TEXCOORD_0 is read",
                texture.index()
            ));
            return Ok(None);
        }
        if let Some(&t) = self.textures.get(&texture.index()) {
            return Ok(t.map(|texture| TextureRef { texture }));
        }
        let image = self.image(texture.source())?;
        let sampler = texture
            .sampler()
            .index()
            .map(|s| self.sampler(&texture.sampler(), s));
        let id = image.map(|image| {
            let textures = &mut self.builder.character.textures;
            textures.push(Texture { image, sampler });
            textures.len() as u32 - 1
        });
        self.textures.insert(texture.index(), id);
        Ok(id.map(|texture| TextureRef { texture }))
    }

    fn sampler(&mut self, sampler: &::gltf::texture::Sampler, index: usize) -> u32 {
        if let Some(&s) = self.samplers.get(&index) {
            return s;
        }
        let samplers = &mut self.builder.character.samplers;
        samplers.push(Sampler {
            mag_filter: sampler.mag_filter().map(|f| f.as_gl_enum()),
            min_filter: sampler.min_filter().map(|f| f.as_gl_enum()),
            wrap_s: sampler.wrap_s().as_gl_enum(),
            wrap_t: sampler.wrap_t().as_gl_enum(),
        });
        let id = samplers.len() as u32 - 1;
        self.samplers.insert(index, id);
        id
    }

    /// An image's bytes (PNG or JPEG); one that cannot be read or is of another format is
    /// dropped with a line on stderr, not an error: the mesh and the rig do not need it.
    fn image(&mut self, image: ::gltf::Image) -> Result<Option<u32>> {
        if let Some(&i) = self.images.get(&image.index()) {
            return Ok(i);
        }
        let what = format!("image {}", image.index());
        let read: std::result::Result<(Cow<[u8]>, Option<String>), String> = match image.source() {
            ::gltf::image::Source::View { view, mime_type } => {
                let buffer = &self.buffers[view.buffer().index()];
                Ok((
                    Cow::Borrowed(&buffer[view.offset()..view.offset() + view.length()]),
                    Some(mime_type.to_string()),
                ))
            }
            ::gltf::image::Source::Uri { uri, mime_type } => {
                match read_uri(uri, self.base, self.path, &what) {
                    Ok((bytes, stated)) => {
                        Ok((Cow::Owned(bytes), stated.or(mime_type.map(str::to_string))))
                    }
                    Err(e) => Err(e.to_string()),
                }
            }
        };
        let id = match read {
            Ok((bytes, _)) => match Image::sniff(&bytes) {
                Some(mime) => {
                    let images = &mut self.builder.character.images;
                    images.push(Image {
                        name: image.name().unwrap_or("").to_string(),
                        mime_type: mime.to_string(),
                        bytes: bytes.into_owned(),
                    });
                    Some(images.len() as u32 - 1)
                }
                None => {
                    self.builder
                        .character
                        .dropped
                        .push(format!("{what}: neither PNG nor JPEG"));
                    None
                }
            },
            Err(message) => {
                self.builder.character.dropped.push(message);
                None
            }
        };
        self.images.insert(image.index(), id);
        Ok(id)
    }
}

/// Triangles from a primitive's indices in its mode (lists, strips, fans).
fn assemble(indices: &[u32], mode: Mode) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (2..indices.len())
            .map(|k| {
                if k % 2 == 0 {
                    [indices[k - 2], indices[k - 1], indices[k]]
                } else {
                    [indices[k - 1], indices[k - 2], indices[k]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..indices.len())
            .map(|k| [indices[0], indices[k - 1], indices[k]])
            .collect(),
        _ => indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
    }
}

/// Positions and normals through one matrix (normals by its inverse transpose).
fn transformed(
    positions: Vec<DVec3>,
    normals: Option<Vec<DVec3>>,
    matrix: DMat4,
) -> (Vec<DVec3>, Option<Vec<DVec3>>) {
    if matrix == DMat4::IDENTITY {
        return (
            positions,
            normals.map(|n| n.into_iter().map(unit).collect()),
        );
    }
    let normal_matrix = DMat3::from_mat4(matrix).inverse().transpose();
    let positions = positions
        .into_iter()
        .map(|p| matrix.transform_point3(p))
        .collect();
    let normals = normals.map(|n| n.into_iter().map(|n| unit(normal_matrix * n)).collect());
    (positions, normals)
}

/// Positions and normals skinned at rest: each vertex through the blend of its joints'
/// matrices (weights as the file has them, divided by their sum); a vertex with no weight
/// stays under its node's transform.
fn skinned(
    positions: Vec<DVec3>,
    normals: Option<Vec<DVec3>>,
    joints: &[DMat4],
    blend: &[Vec<(u16, f64)>],
    node_world: DMat4,
) -> (Vec<DVec3>, Option<Vec<DVec3>>) {
    let matrix_of = |v: usize| -> DMat4 {
        let total: f64 = blend[v].iter().map(|&(_, w)| w).sum();
        if total.is_nan() || total <= 0.0 {
            return node_world;
        }
        let mut m = [DVec4::ZERO; 4];
        for &(j, w) in &blend[v] {
            let joint = joints[usize::from(j)];
            for (c, column) in m.iter_mut().enumerate() {
                *column += joint.col(c) * (w / total);
            }
        }
        DMat4::from_cols(m[0], m[1], m[2], m[3])
    };
    let mut out_positions = Vec::with_capacity(positions.len());
    let mut out_normals = normals.as_ref().map(|n| Vec::with_capacity(n.len()));
    for (v, p) in positions.into_iter().enumerate() {
        let m = matrix_of(v);
        out_positions.push(m.transform_point3(p));
        if let (Some(out), Some(normals)) = (&mut out_normals, &normals) {
            let normal_matrix = DMat3::from_mat4(m).inverse().transpose();
            out.push(unit(normal_matrix * normals[v]));
        }
    }
    (out_positions, out_normals)
}

fn unit(n: DVec3) -> DVec3 {
    let length = n.length();
    if length > 0.0 && length.is_finite() {
        n / length
    } else {
        DVec3::Y
    }
}

/// The joints of the skins that the scene's meshes use, as one skeleton: each joint's parent
/// its nearest ancestor among them, its position its world origin at rest.
fn own_skeleton(
    document: &::gltf::Document,
    order: &[usize],
    world: &[Option<DMat4>],
) -> Option<OwnSkeleton> {
    let mut is_joint = vec![false; document.nodes().len()];
    for &n in order {
        let node = document.nodes().nth(n)?;
        if let (Some(skin), Some(_)) = (node.skin(), node.mesh()) {
            for joint in skin.joints() {
                is_joint[joint.index()] = true;
            }
        }
    }
    let mut parent_of = vec![None; document.nodes().len()];
    for node in document.nodes() {
        for child in node.children() {
            parent_of[child.index()] = Some(node.index());
        }
    }
    let mut number = HashMap::new();
    let mut joints = Vec::new();
    for &n in order.iter().filter(|&&n| is_joint[n]) {
        let node = document.nodes().nth(n)?;
        let mut ancestor = parent_of[n];
        while let Some(a) = ancestor {
            if is_joint[a] {
                break;
            }
            ancestor = parent_of[a];
        }
        number.insert(n, joints.len());
        joints.push(OwnJoint {
            name: node
                .name()
                .map_or_else(|| format!("node{n}"), str::to_string),
            parent: ancestor.and_then(|a| number.get(&a).copied()),
            position: world[n]?.transform_point3(DVec3::ZERO),
        });
    }
    (!joints.is_empty()).then_some(OwnSkeleton { joints })
}
