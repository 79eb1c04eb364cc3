//! The seven files of SPEC §5, each written atomically: a temporary file in the same
//! directory, flushed to disk, then renamed over the target, so a reader (or a crash) never
//! sees a half-written file.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::bvh::{write_bvh_text, Bvh};
use crate::error::{describe_io, Error};
use crate::obj::{write_obj_text, ObjMesh};
use crate::rig::{BoneSets, Rig};

/// The names of the §5 files, in the order they are written and listed.
pub const OUTPUT_FILES: [&str; 7] = [
    "meshout.obj",
    "motionout.bvh",
    "S.out",
    "C.out",
    "h.out",
    "L.out",
    "W.out",
];

/// Writes `contents` to `path` atomically. On failure nothing at `path` has changed and no
/// temporary file is left; the error names the file and why.
pub fn write_atomically(path: &Path, contents: &[u8]) -> Result<(), Error> {
    write_atomically_with(path, |file| file.write_all(contents))
}

/// As [`write_atomically`], with the contents produced by `fill` (which a test can make fail
/// halfway, as a full disk would).
pub fn write_atomically_with(
    path: &Path,
    fill: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<(), Error> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    if !dir.is_dir() {
        let why = if dir.exists() {
            format!("cannot write: {} is not a directory", dir.display())
        } else {
            format!("cannot write: directory {} does not exist", dir.display())
        };
        return Err(Error::io_msg(path, why));
    }
    let temporary = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut file = std::fs::File::create(&temporary)?;
        fill(&mut file)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&temporary, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&temporary);
        Error::io_msg(path, format!("cannot write: {}", describe_io(&e)))
    })
}

fn bone_rows(sets: &BoneSets) -> String {
    let mut out = String::with_capacity(8 * sets.len() + 4 * sets.bones.len());
    for i in 0..sets.len() {
        let _ = write!(out, "{}", i + 1);
        for &b in sets.row(i) {
            let _ = write!(out, " {}", b + 1);
        }
        out.push('\n');
    }
    out
}

/// `S.out`: `i b1 b2 …`, bones numbered from 1, ascending.
pub fn closest_text(rig: &Rig) -> String {
    bone_rows(&rig.closest)
}

/// `C.out`: the same for the closest visible bones; just `i` when none is visible.
pub fn visible_text(rig: &Rig) -> String {
    bone_rows(&rig.visible)
}

/// `h.out`: `i h_i` (`inf` for a vertex on a bone).
pub fn heat_text(rig: &Rig) -> String {
    let mut out = String::with_capacity(24 * rig.vertex_count);
    for (i, h) in rig.heat.iter().enumerate() {
        let _ = writeln!(out, "{} {}", i + 1, h);
    }
    out
}

/// `L.out`: `i (k,v) (k,v) …`, the nonzeros of row i, columns from 1, ascending.
pub fn laplacian_text(rig: &Rig) -> String {
    let mut out = String::with_capacity(48 * rig.vertex_count);
    for i in 0..rig.vertex_count {
        let _ = write!(out, "{}", i + 1);
        for (k, v) in rig.laplacian.row(i) {
            let _ = write!(out, " ({},{})", k + 1, v);
        }
        out.push('\n');
    }
    out
}

/// `W.out`: `i w_i1 … w_iB`.
pub fn weights_text(rig: &Rig) -> String {
    let mut out = String::with_capacity(rig.vertex_count * (8 + 20 * rig.bone_count));
    for i in 0..rig.vertex_count {
        let _ = write!(out, "{}", i + 1);
        for j in 0..rig.bone_count {
            let _ = write!(out, " {}", rig.weight(i, j));
        }
        out.push('\n');
    }
    out
}

/// Writes all seven files into `dir` and returns their paths in order. Stops at the first
/// failure (files already written stay complete; none is ever partial).
pub fn write_outputs(
    dir: &Path,
    mesh: &ObjMesh,
    bvh: &Bvh,
    rig: &Rig,
) -> Result<Vec<PathBuf>, Error> {
    let mut written = Vec::with_capacity(OUTPUT_FILES.len());
    for name in OUTPUT_FILES {
        let path = dir.join(name);
        let text = match name {
            "meshout.obj" => write_obj_text(mesh),
            "motionout.bvh" => write_bvh_text(bvh),
            "S.out" => closest_text(rig),
            "C.out" => visible_text(rig),
            "h.out" => heat_text(rig),
            "L.out" => laplacian_text(rig),
            _ => weights_text(rig),
        };
        write_atomically(&path, text.as_bytes())?;
        written.push(path);
    }
    Ok(written)
}
