//! `w` in the viewer when the files cannot be written (spec §5, §8): one line on stderr
//! naming the file and why, and the viewer keeps running — it still answers `q` with status 0.
//! The real window under Xvfb, driven by real key presses (xdotool), on Mesa lavapipe, with the
//! validation layer on. (As root a read-only directory does not stop writes, so the output
//! directory is missing.)

mod common;
mod picture;
mod xvfb;

use std::path::Path;

use common::CORPUS;
use xvfb::{Display, Viewer};

#[test]
fn w_into_a_missing_directory_names_the_file_and_the_viewer_keeps_running() {
    let display = Display::start();
    let mut viewer = Viewer::start_in(
        &display,
        Path::new(CORPUS),
        &["ok.obj", "ok.bvh", "--out-dir", "missing/dir"],
    );
    viewer.key("w", 1);
    viewer.wait_for_stderr(
        "personviewer: missing/dir/meshout.obj: cannot write: directory missing/dir does not exist",
    );
    // Still running, and still responsive: q ends it with status 0, no validation message.
    let stderr = viewer.keeps_running_then_quits("after a failed write");
    assert_eq!(
        stderr,
        "personviewer: missing/dir/meshout.obj: cannot write: directory missing/dir does not exist",
        "one line on stderr, for the failed write"
    );
    assert!(
        !Path::new(CORPUS).join("missing").exists(),
        "a failed write must create nothing"
    );
}
