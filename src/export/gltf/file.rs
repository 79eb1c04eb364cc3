//! The files: which form a name asks for, the names inside the file and of the `.bin` beside
//! a `.gltf`, and writing both atomically.

use std::path::{Path, PathBuf};

use super::document::build_gltf;
use super::RiggedFigure;
use crate::error::{Error, Result};
use crate::export::outputs::{write_atomically, write_atomically_together};

/// The two file forms of §12, told apart by the file name's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GltfForm {
    /// `.glb`: one binary file.
    Binary,
    /// `.gltf`: JSON, with its buffer in `FILE.bin` beside it.
    Json,
}

impl GltfForm {
    /// The form a file name asks for (`.glb` or `.gltf`, any case); None for any other.
    pub fn of(path: &Path) -> Option<GltfForm> {
        let extension = path.extension().map(|e| e.to_string_lossy().to_lowercase());
        match extension.as_deref() {
            Some("glb") => Some(GltfForm::Binary),
            Some("gltf") => Some(GltfForm::Json),
            _ => None,
        }
    }
}

/// A file name as a relative URI reference: every byte outside RFC 3986's unreserved set
/// percent-encoded.
fn uri_of_file_name(name: &std::ffi::OsStr) -> String {
    #[cfg(unix)]
    let bytes = std::os::unix::ffi::OsStrExt::as_bytes(name).to_vec();
    #[cfg(not(unix))]
    let bytes = name.to_string_lossy().into_owned().into_bytes();
    let mut uri = String::new();
    for &byte in &bytes {
        if byte.is_ascii_alphanumeric() || b"-._~".contains(&byte) {
            uri.push(byte as char);
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri
}

/// The stem of a file name, for the names inside the file.
fn stem(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "figure".into(), |s| s.to_string_lossy().into_owned())
}

/// `--gltf FILE`: writes the figure to `file` (`.glb`), or to `file` (`.gltf`) and the `.bin`
/// beside it, atomically (both or neither); returns the paths written. The mesh and the
/// animation are named after the stems of `mesh_path` and `motion_path`.
pub fn write_gltf(
    file: &Path,
    figure: &RiggedFigure,
    mesh_path: &Path,
    motion_path: &Path,
) -> Result<Vec<PathBuf>> {
    let form = GltfForm::of(file)
        .ok_or_else(|| Error::output(file, "a glTF file name ends in .glb or .gltf"))?;
    let mut asset = build_gltf(figure, &stem(mesh_path), &stem(motion_path))
        .map_err(|limit| Error::output(file, limit.0))?;
    match form {
        GltfForm::Binary => {
            write_atomically(file, &asset.to_glb())?;
            Ok(vec![file.to_path_buf()])
        }
        GltfForm::Json => {
            let bin_path = file.with_extension("bin");
            let bin_name = bin_path.file_name().unwrap_or_default();
            let json = asset.to_gltf_json(&uri_of_file_name(bin_name));
            write_atomically_together(&[(&bin_path, asset.bin()), (file, &json)])?;
            Ok(vec![bin_path, file.to_path_buf()])
        }
    }
}

/// Where the viewer's `g` writes: `MESH.glb` in `out_dir`, MESH the mesh file's stem; for a
/// mesh that is a `.glb` itself, `MESH-rigged.glb`, so that `g` in the character's own folder
/// never writes over the character (spec §15).
pub fn viewer_gltf_path(out_dir: &Path, mesh_path: &Path) -> PathBuf {
    let is_glb = mesh_path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let suffix = if is_glb { "-rigged" } else { "" };
    out_dir.join(format!("{}{suffix}.glb", stem(mesh_path)))
}
