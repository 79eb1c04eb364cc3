//! The seven files of spec §5, each written atomically: a temporary file in the same
//! directory, then renamed over the target, so a reader (or a failed write) never sees a
//! half-written file.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::io::bvh::write_bvh_text;
use crate::model::motion::Bvh;
use rayon::prelude::*;

use crate::error::Error;
use crate::io::numfmt::{push_f64, push_spaced_f64s};
use crate::io::obj::write_obj_text;
use crate::model::mesh::ObjMesh;
use crate::rig::{BeforeWeights, BoneSets, Laplacian, Rig};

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

/// The directory that `path` would be written into, or the error that writing it would meet
/// there (none such, or not a directory): the program asks before the rig, so that a mistyped
/// `--out-dir` costs no rig, and again when it writes.
pub fn check_directory_for(path: &Path) -> Result<PathBuf, Error> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if dir.is_dir() {
        return Ok(dir);
    }
    let why = if dir.exists() {
        format!("cannot write: {} is not a directory", dir.display())
    } else {
        format!("cannot write: directory {} does not exist", dir.display())
    };
    Err(Error::output(path, why))
}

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
    let pending = Pending::fill(path, fill)?;
    pending.commit()
}

/// Writes files that belong together (a `.gltf` and its `.bin`) so that all of them change or
/// none does: each is filled under a temporary name, then they are put in place in order, and
/// a failure puts back what the ones already placed replaced (on Linux, where they were
/// exchanged with the file that was there; elsewhere such a file is removed instead, so a
/// `.gltf` is never left beside a `.bin` of another export).
pub fn write_atomically_together(files: &[(&Path, &[u8])]) -> Result<(), Error> {
    let mut pending = Vec::with_capacity(files.len());
    for &(path, contents) in files {
        pending.push(Pending::fill(path, |file| file.write_all(contents))?);
    }
    for file in &mut pending {
        if let Some(e) = file.failure.take() {
            return Err(Error::output_io(&file.path, &e));
        }
    }
    let mut placed: Vec<(&Pending, Replaced)> = Vec::with_capacity(pending.len());
    for file in &pending {
        match replace_undoably(&file.temporary, &file.path) {
            Ok(how) => placed.push((file, how)),
            Err(e) => {
                for (earlier, how) in placed.into_iter().rev() {
                    // Back at the temporary name, the new file goes with the Pending's drop.
                    let _ = match how {
                        #[cfg(all(target_os = "linux", target_env = "gnu"))]
                        Replaced::Exchanged => exchange(&earlier.temporary, &earlier.path),
                        Replaced::Renamed => std::fs::rename(&earlier.path, &earlier.temporary),
                    };
                }
                return Err(Error::output_io(&file.path, &e));
            }
        }
    }
    Ok(())
}

/// How [`replace_undoably`] put a file in place.
enum Replaced {
    /// Exchanged with the file that was there, which now has the temporary name.
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    Exchanged,
    /// Renamed over the target (nothing was there, or what was there is gone).
    Renamed,
}

/// [`replace`], saying which way it went.
fn replace_undoably(temporary: &Path, target: &Path) -> std::io::Result<Replaced> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        let over_a_file = std::fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_file());
        if over_a_file && exchange(temporary, target).is_ok() {
            return Ok(Replaced::Exchanged);
        }
    }
    std::fs::rename(temporary, target).map(|()| Replaced::Renamed)
}

/// A file written in full under a temporary name beside its target, waiting to be renamed
/// over it (by [`commit_in_order`] for the §5 files). Dropped without [`Pending::commit`], it removes the temporary: the target is
/// as it was.
pub struct Pending {
    path: PathBuf,
    temporary: PathBuf,
    /// How the fill failed, kept for the commit to report: the files are filled at once but
    /// committed (or not) in order.
    failure: Option<std::io::Error>,
}

impl Pending {
    /// The temporary file's contents from `fill`. Only an unusable directory is an error here;
    /// a failed fill is reported by [`Pending::commit`].
    fn fill(
        path: &Path,
        fill: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
    ) -> Result<Pending, Error> {
        let dir = check_directory_for(path)?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "output".into());
        let temporary = dir.join(format!(".{name}.{}.tmp", std::process::id()));
        let mut pending = Pending {
            path: path.to_path_buf(),
            temporary,
            failure: None,
        };
        let result = std::fs::File::create(&pending.temporary).and_then(|mut file| fill(&mut file));
        // No fsync: atomicity against an interrupted or failed write comes from the rename
        // (readers see the old file or the new one, never part of one); surviving a power cut
        // is not asked for, and seven fsyncs would cost more than the whole rig.
        pending.failure = result.err();
        Ok(pending)
    }

    /// Renames the temporary over the target, or reports why the file could not be written.
    fn commit(mut self) -> Result<(), Error> {
        let result = match self.failure.take() {
            Some(e) => Err(e),
            None => replace(&self.temporary, &self.path),
        };
        result.map_err(|e| Error::output_io(&self.path, &e))
        // Drop removes the temporary when the rename did not happen.
    }
}

/// Puts the file at `temporary` in `target`'s place at once, as `rename` does. Over an
/// existing regular file on Linux the two are exchanged (`renameat2` with `RENAME_EXCHANGE`)
/// and the old file, now at the temporary name, is removed by [`Pending`]'s drop: ext4 treats
/// a rename over an existing file as a request to write the new file back to disk at once
/// (`auto_da_alloc`), and then frees the old one inside `rename`, waiting for its own
/// write-back if it is still in flight: 5–6 ms for a 4.4 MB W.out against 0.5 ms exchanged and
/// removed. Readers see the old file or the new one either way. Where the exchange is not
/// possible (no file there yet, a directory or link there, a file system without it), it is a
/// plain rename, with rename's errors.
fn replace(temporary: &Path, target: &Path) -> std::io::Result<()> {
    replace_undoably(temporary, target).map(|_| ())
}

/// `renameat2(a, b, RENAME_EXCHANGE)`: swaps the two names atomically.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use std::os::unix::ffi::OsStrExt as _;
    let a = std::ffi::CString::new(a.as_os_str().as_bytes())?;
    let b = std::ffi::CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: `a` and `b` are NUL-terminated and outlive the call, which only reads them and
    // keeps no pointer; AT_FDCWD makes relative paths relative to the working directory, as
    // `std::fs::rename` does.
    let status = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            a.as_ptr(),
            libc::AT_FDCWD,
            b.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if status == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        // After a successful rename there is nothing at the temporary name, and this fails
        // harmlessly; after an exchange the old file is there, and goes.
        let _ = std::fs::remove_file(&self.temporary);
    }
}

/// Appends row i of a `.out` file to the text.
type RowWriter<'a> = &'a (dyn Fn(usize, &mut String) + Sync);

/// Rows formatted per chunk on all cores, written in order: the text of a million-vertex
/// W.out (~700 MB) never has to be in memory at once. A batch of chunks is written while the
/// next one is formatted (so the writes of W.out at 137 000 vertices, 78 MB, leave no core
/// idle), and the two batches' buffers take turns, so the pages they touch are reused.
fn write_rows(file: &mut std::fs::File, count: usize, row: RowWriter) -> std::io::Result<()> {
    // Small enough that person-small's W.out (3561 rows, the longest file by far) is 14
    // pieces for the two cores to share while the other files are laid out: with 2048 rows
    // it was two unequal halves and one core waited on the other.
    const CHUNK: usize = 256;
    const BATCH: usize = 64 * CHUNK;
    let format = |start: usize, chunks: &mut Vec<String>| {
        let end = (start + BATCH).min(count);
        chunks.resize_with((end - start).div_ceil(CHUNK), String::new);
        chunks.par_iter_mut().enumerate().for_each(|(k, text)| {
            let first = start + k * CHUNK;
            let last = (first + CHUNK).min(end);
            text.clear();
            row(first, text);
            // Sized from the chunk's first row: growing by doubling copied each chunk
            // several times and touched fresh pages each time.
            text.reserve((text.len() + text.len() / 4 + 16) * (last - first - 1));
            for i in first + 1..last {
                row(i, text);
            }
        });
    };
    let mut ready = Vec::new();
    let mut spare = Vec::new();
    format(0, &mut ready);
    let mut start = 0;
    while start < count {
        let next = start + BATCH;
        let (written, ()) = rayon::join(
            || -> std::io::Result<()> {
                for chunk in &ready {
                    file.write_all(chunk.as_bytes())?;
                }
                Ok(())
            },
            || {
                if next < count {
                    format(next, &mut spare);
                }
            },
        );
        written?;
        std::mem::swap(&mut ready, &mut spare);
        start = next;
    }
    Ok(())
}

fn push_index(out: &mut String, i: usize) {
    let mut buffer = itoa::Buffer::new();
    out.push_str(buffer.format(i));
}

/// `S.out` / `C.out` row: `i b1 b2 …`, bones numbered from 1, ascending; just `i` when empty.
fn bone_row(sets: &BoneSets, i: usize, out: &mut String) {
    push_index(out, i + 1);
    for &b in sets.row(i) {
        out.push(' ');
        push_index(out, b as usize + 1);
    }
    out.push('\n');
}

/// `h.out` row: `i h_i` (`inf` for a vertex on a bone).
fn heat_row(heat: &[f64], i: usize, out: &mut String) {
    push_index(out, i + 1);
    out.push(' ');
    push_f64(out, heat[i]);
    out.push('\n');
}

/// `L.out` row: `i (k,v) (k,v) …`, the nonzeros of row i, columns from 1, ascending.
fn laplacian_row(laplacian: &Laplacian, i: usize, out: &mut String) {
    push_index(out, i + 1);
    for (k, v) in laplacian.row(i) {
        out.push_str(" (");
        push_index(out, k as usize + 1);
        out.push(',');
        push_f64(out, v);
        out.push(')');
    }
    out.push('\n');
}

/// `W.out` row: `i w_i1 … w_iB`.
fn weight_row(rig: &Rig, i: usize, out: &mut String) {
    push_index(out, i + 1);
    push_spaced_f64s(out, (0..rig.bone_count).map(|j| rig.weight(i, j)));
    out.push('\n');
}

/// Writes all seven files into `dir` and returns their paths in order. Stops at the first
/// failure (files already written stay complete; none is ever partial, and none after the
/// failing one is touched).
pub fn write_outputs(
    dir: &Path,
    mesh: &ObjMesh,
    bvh: &Bvh,
    rig: &Rig,
) -> Result<Vec<PathBuf>, Error> {
    let ((mesh_file, motion_file), rig_files) = rayon::join(
        || rayon::join(|| fill_mesh_file(dir, mesh), || fill_motion_file(dir, bvh)),
        || fill_rig_files(dir, &rig.before_weights()),
    );
    finish_files(dir, mesh_file, motion_file, rig_files, rig)
}

/// `meshout.obj` in its temporary file, waiting for [`commit_in_order`]. It depends on the
/// mesh alone, so `--write` fills it while the rig is computed.
pub fn fill_mesh_file(dir: &Path, mesh: &ObjMesh) -> Result<Pending, Error> {
    Pending::fill(&dir.join(OUTPUT_FILES[0]), |f| {
        f.write_all(write_obj_text(mesh).as_bytes())
    })
}

/// `motionout.bvh` in its temporary file (it depends on the motion alone: `--write` fills it
/// while the mesh is still being read).
pub fn fill_motion_file(dir: &Path, bvh: &Bvh) -> Result<Pending, Error> {
    Pending::fill(&dir.join(OUTPUT_FILES[1]), |f| {
        f.write_all(write_bvh_text(bvh).as_bytes())
    })
}

/// `S.out`, `C.out`, `h.out` and `L.out` in their temporary files, laid out at once on all
/// cores. They need the rig without its weights, so `--write` fills them beside the
/// factorisation ([`crate::rig::rig_beside`]).
pub fn fill_rig_files(dir: &Path, rig: &BeforeWeights<'_>) -> Vec<Result<Pending, Error>> {
    let v = rig.vertex_count;
    let rows: [RowWriter; 4] = [
        &|i, out| bone_row(rig.closest, i, out),
        &|i, out| bone_row(rig.visible, i, out),
        &|i, out| heat_row(rig.heat, i, out),
        &|i, out| laplacian_row(rig.laplacian, i, out),
    ];
    rows.par_iter()
        .enumerate()
        .map(|(k, row)| Pending::fill(&dir.join(OUTPUT_FILES[2 + k]), |f| write_rows(f, v, *row)))
        .collect()
}

/// W.out filled, and all seven files renamed over their targets in order; returns their
/// paths. The six before W.out are renamed while W.out, by far the longest, is still being
/// laid out: on ext4 a rename over an existing file writes the new one back and frees the
/// old one. The order of [`commit_in_order`] holds: W.out is renamed only after the six
/// before it, and not at all if one of them failed.
pub fn finish_files(
    dir: &Path,
    mesh_file: Result<Pending, Error>,
    motion_file: Result<Pending, Error>,
    rig_files: Vec<Result<Pending, Error>>,
    rig: &Rig,
) -> Result<Vec<PathBuf>, Error> {
    let (weights_file, earlier) = rayon::join(
        || {
            Pending::fill(&dir.join(OUTPUT_FILES[6]), |f| {
                write_rows(f, rig.vertex_count, &|i, out| weight_row(rig, i, out))
            })
        },
        || commit_in_order(mesh_file, motion_file, rig_files),
    );
    let mut paths = earlier?;
    let weights_file = weights_file?;
    paths.push(weights_file.path.clone());
    weights_file.commit()?;
    Ok(paths)
}

/// Renames the filled files over their targets in the order of [`OUTPUT_FILES`] (the first
/// ones of it that are given) and returns their paths. The first failure (of a fill or a rename) stops it: the files before it are
/// complete, and it and the ones after it are as they were (their temporaries removed).
pub fn commit_in_order(
    mesh_file: Result<Pending, Error>,
    motion_file: Result<Pending, Error>,
    rig_files: Vec<Result<Pending, Error>>,
) -> Result<Vec<PathBuf>, Error> {
    let mut paths = Vec::with_capacity(OUTPUT_FILES.len());
    for file in [mesh_file, motion_file].into_iter().chain(rig_files) {
        let file = file?;
        paths.push(file.path.clone());
        file.commit()?;
    }
    Ok(paths)
}
