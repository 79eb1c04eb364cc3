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
//!
//! [`checks`] holds what is checked before the gltf crate reads, [`buffers`] finds the bytes,
//! [`scene`] walks the scene's nodes and reads their primitives, [`looks`] the materials,
//! textures, samplers and images.

mod buffers;
mod checks;
mod looks;
mod scene;

use std::collections::HashMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::io::character::CharacterBuilder;
use crate::model::character::{Character, CharacterFormat};
use crate::model::mesh::ObjMesh;
use buffers::load_buffers;
use checks::{
    check_accessors, check_glb_lengths, check_images, check_node_matrices, check_position_accessors,
};
use scene::Reader;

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
    check_images(&json).map_err(bad)?;
    check_node_matrices(&json).map_err(bad)?;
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
        weighted: vec![false; document.nodes().len()],
    };
    reader.read_looks()?;
    reader.read_scene()?;
    reader.builder.finish(path)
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
