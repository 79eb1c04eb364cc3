//! The readers: OBJ and BVH text ([`obj`], [`bvh`], both on [`text`]'s line reading and
//! number parsing), and the characters of spec §15 ([`gltf`], [`fbx`], laid out by
//! [`character`]; [`read_mesh`] picks the reader by the file's name), turned into the [`crate::model`] types with every error naming the file
//! and line (spec §8). Each reader has its writer beside it, the same model back as text with
//! floats in the shortest form that reads back to the same bits ([`numfmt`]); the files of
//! spec §5 are put together and written by the export stage (`src/export/`).

pub mod bvh;
pub mod character;
pub mod fbx;
pub mod gltf;
pub mod image;
pub mod numfmt;
pub mod obj;
pub mod text;

use std::path::Path;

use crate::error::Result;
use crate::model::character::Character;
use crate::model::mesh::ObjMesh;

/// The kind of mesh file a path names, by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshKind {
    Obj,
    Gltf,
    Fbx,
}

impl MeshKind {
    pub fn of(path: &Path) -> MeshKind {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match extension.as_deref() {
            Some("glb" | "gltf") => MeshKind::Gltf,
            Some("fbx") => MeshKind::Fbx,
            _ => MeshKind::Obj,
        }
    }
}

/// Reads any mesh file of spec §1: an OBJ as written (no character), a glTF or FBX with its
/// character.
pub fn read_mesh(path: &Path) -> Result<(ObjMesh, Option<Character>)> {
    match MeshKind::of(path) {
        MeshKind::Obj => obj::read_obj(path).map(|mesh| (mesh, None)),
        MeshKind::Gltf => gltf::read_gltf(path).map(|(m, c)| (m, Some(c))),
        MeshKind::Fbx => fbx::read_fbx(path).map(|(m, c)| (m, Some(c))),
    }
}
