//! `w` in the viewer when the files cannot be written (SPEC §5, issue 5): one line on stderr
//! naming the file and why, and the viewer keeps running — it still answers `q` with status 0.
//! The real window under Xvfb, driven by real key presses (xdotool), on Mesa lavapipe, with the
//! validation layer on. (As root a read-only directory does not stop writes, so the output
//! directory is missing.)

mod picture;
mod xvfb;

use std::path::Path;
use std::time::Duration;

use xvfb::{Display, Viewer};

const CORPUS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/corpus");

#[test]
fn w_into_a_missing_directory_names_the_file_and_the_viewer_keeps_running() {
    let display = Display::start(700);
    let mut viewer = Viewer::start_in(
        &display,
        Path::new(CORPUS),
        &["ok.obj", "ok.bvh", "--out-dir", "missing/dir"],
    );
    viewer.key("w", 1);
    viewer.wait_for_stderr(
        "personviewer: missing/dir/meshout.obj: cannot write: directory missing/dir does not exist",
    );
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        viewer.is_running(),
        "the viewer must keep running after a failed write"
    );

    // Still responsive: q ends it with status 0, and no validation error.
    let (status, stderr) = viewer.quit();
    assert_eq!(
        status.code(),
        Some(0),
        "q exits with status 0; stderr:\n{stderr}"
    );
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("cannot write"))
        .collect();
    assert_eq!(
        errors.len(),
        1,
        "one line for the failed write, found:\n{stderr}"
    );
    assert!(
        !stderr.contains("validation"),
        "validation messages:\n{stderr}"
    );
    assert!(
        !Path::new(CORPUS).join("missing").exists(),
        "a failed write must create nothing"
    );
}
