//! Helpers shared by the integration tests that write files (each test file is its own crate;
//! not every one uses every helper).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The seven files of spec §5, in the order they are written and listed: the tests' own copy
/// of the spec's table, not the program's constant, so that it checks that too.
pub const SECTION5_FILES: [&str; 7] = [
    "meshout.obj",
    "motionout.bvh",
    "S.out",
    "C.out",
    "h.out",
    "L.out",
    "W.out",
];

/// [`SECTION5_FILES`] sorted by name, as [`sorted_entries`] lists a directory.
pub fn section5_files_sorted() -> Vec<String> {
    let mut names: Vec<String> = SECTION5_FILES.iter().map(|n| n.to_string()).collect();
    names.sort();
    names
}

/// The names in `dir`, sorted.
pub fn sorted_entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("read the directory")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A refusal as spec §8 wants it: exit status 2, nothing on stdout, exactly one line on
/// stderr, starting `personviewer: `; returns that line.
pub fn one_line_failure(output: &std::process::Output, what: &str) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(
        output.status.code(),
        Some(2),
        "{what}: exit status 2 expected, got {:?} (stderr: {stderr})",
        output.status
    );
    assert!(
        output.stdout.is_empty(),
        "{what}: nothing on stdout expected, got {}",
        String::from_utf8_lossy(&output.stdout)
    );
    assert_eq!(
        stderr.lines().count(),
        1,
        "{what}: one line on stderr expected, got:\n{stderr}"
    );
    assert!(
        stderr.starts_with("personviewer: "),
        "{what}: the line starts with 'personviewer: ', got {stderr}"
    );
    stderr.trim_end().to_string()
}

/// The bad-input corpus.
pub const CORPUS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/corpus");

/// A fresh empty directory under the target directory, removed when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(name: &str) -> TempDir {
        // Tests run in parallel threads of one process: each directory gets its own number.
        static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let number = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("{name}-{}-{number}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create a temporary directory");
        TempDir(dir)
    }

    /// The names in the directory, sorted.
    pub fn entries(&self) -> Vec<String> {
        sorted_entries(&self.0)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Writes the default figure with `variant`'s additions as `NAME.obj` (laid out as `style`
/// says) and `NAME.bvh` (CRLF when the style is) into `dir`; returns their paths.
pub fn write_figure(
    dir: &Path,
    name: &str,
    variant: personviewer::figure::variants::Variant,
    style: personviewer::figure::variants::TextStyle,
) -> (PathBuf, PathBuf) {
    use personviewer::figure::variants::{bvh_text, figure, obj_text};
    let (mesh, bvh) = figure(variant);
    let (mesh_path, motion_path) = (
        dir.join(format!("{name}.obj")),
        dir.join(format!("{name}.bvh")),
    );
    std::fs::write(&mesh_path, obj_text(&mesh, style)).expect("write the figure's mesh");
    std::fs::write(&motion_path, bvh_text(&bvh, style.crlf)).expect("write the figure's motion");
    (mesh_path, motion_path)
}

/// The number on the `Frames:` line of the BVH file `path`, read here rather than by the
/// program's reader.
pub fn frames_line(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).expect("read the BVH file");
    text.lines()
        .find_map(|l| l.trim().strip_prefix("Frames:"))
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("{}: a Frames: line", path.display()))
}

/// The largest extent of the rest figure's bounding box (its height, for a standing person).
pub fn figure_height(positions: &[glam::DVec3]) -> f64 {
    let (mut min, mut max) = (
        glam::DVec3::splat(f64::INFINITY),
        glam::DVec3::splat(f64::NEG_INFINITY),
    );
    for &p in positions {
        min = min.min(p);
        max = max.max(p);
    }
    (max - min).max_element()
}

/// The edges as the plain definition gives them: every polygon side, sorted, deduplicated.
pub fn edges_by_sorting(mesh: &personviewer::model::mesh::ObjMesh) -> Vec<[u32; 2]> {
    let mut edges: Vec<[u32; 2]> = mesh
        .faces()
        .flat_map(|face| {
            (0..face.len()).filter_map(move |k| {
                let (a, b) = (face[k].v, face[(k + 1) % face.len()].v);
                (a != b).then(|| [a.min(b), a.max(b)])
            })
        })
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges
}
