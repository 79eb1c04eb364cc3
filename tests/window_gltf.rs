//! The viewer's key `g` (spec §12): MESH.glb written into `--out-dir` and listed on stdout (a
//! file the Khronos validator passes); into a missing folder, one line on stderr naming the
//! file and why, nothing created, and the viewer keeps running — it still answers `q` with
//! status 0. The real window under Xvfb, driven by real key presses (xdotool), on Mesa
//! lavapipe with the validation layer on.

mod common;
mod gltf_check;
mod picture;
mod xvfb;

use std::path::Path;

use common::{TempDir, CORPUS};
use xvfb::{Display, Viewer};

#[test]
fn g_writes_mesh_glb_into_out_dir_and_a_failure_keeps_the_viewer_running() {
    let display = Display::start();
    let corpus = Path::new(CORPUS);

    // Into a folder: ok.glb, listed on stdout, valid.
    let out = TempDir::new("window-gltf");
    let out_dir = out.0.to_string_lossy().into_owned();
    let viewer = Viewer::start_in(
        &display,
        corpus,
        &["ok.obj", "ok.bvh", "--out-dir", &out_dir],
    );
    viewer.key("g", 1);
    let written = format!("{out_dir}/ok.glb");
    viewer.wait_for_stdout(&written);
    viewer.keeps_running_then_quits("after a written glTF");
    assert_eq!(
        out.entries(),
        ["ok.glb"],
        "g writes MESH.glb and nothing else"
    );
    gltf_check::assert_valid(Path::new(&written));

    // Into a missing folder: one line on stderr, nothing created, still running.
    let mut viewer = Viewer::start_in(
        &display,
        corpus,
        &["ok.obj", "ok.bvh", "--out-dir", "missing/dir"],
    );
    viewer.key("g", 1);
    viewer.wait_for_stderr(
        "personviewer: missing/dir/ok.glb: cannot write: directory missing/dir does not exist",
    );
    let stderr = viewer.keeps_running_then_quits("after a failed glTF");
    assert_eq!(
        stderr,
        "personviewer: missing/dir/ok.glb: cannot write: directory missing/dir does not exist",
        "one line on stderr, for the failed write"
    );
    assert!(
        !corpus.join("missing").exists(),
        "a failed write must create nothing"
    );
}

/// §12: with `--influences N` the viewer plays the weights reduced to N joints a vertex, says
/// so in its title, and `g` writes those weights (and prints how far they are from the full
/// ones), so that what the window shows is what an engine will show of the file.
#[test]
fn with_influences_the_title_says_so_and_g_writes_the_weights_played() {
    let display = Display::start();
    let corpus = Path::new(CORPUS);
    let out = TempDir::new("window-gltf-influences");
    let out_dir = out.0.to_string_lossy().into_owned();
    let viewer = Viewer::start_in(
        &display,
        corpus,
        &[
            "ok.obj",
            "ok.bvh",
            "--out-dir",
            &out_dir,
            "--influences",
            "2",
        ],
    );
    let title = viewer.title_with("2 influences");
    println!("title: {title}");
    viewer.key("g", 1);
    let written = format!("{out_dir}/ok.glb");
    viewer.wait_for_stdout(&written);
    let scene = personviewer::app::scene::load_scene(
        &corpus.join("ok.obj"),
        &corpus.join("ok.bvh"),
        &personviewer::app::scene::Reporter { quiet: true },
    )
    .expect("ok.obj rigs");
    let reduced = scene.reduce_influences(2);
    viewer.wait_for_stdout(&personviewer::app::influences::difference_line(&reduced));
    viewer.keeps_running_then_quits("after g with --influences");
    let played = gltf_check::play(&gltf_check::read_back(Path::new(&written)));
    for (i, row) in played.influences.iter().enumerate() {
        let theirs: Vec<(usize, f32)> = row
            .iter()
            .filter(|&&(_, w)| w > 0.0)
            .map(|&(j, w)| (j, w as f32))
            .collect();
        let ours: Vec<(usize, f32)> = reduced.row(i).map(|(j, w)| (j as usize, w)).collect();
        assert_eq!(
            theirs,
            ours,
            "vertex {}: the file holds the 2 joints a vertex the viewer played",
            i + 1
        );
    }
}

#[test]
fn a_character_opens_in_the_viewer_and_g_gives_it_back_beside_itself() {
    let display = Display::start();
    let corpus = Path::new(CORPUS);
    let out = TempDir::new("window-gltf-character");
    let out_dir = out.0.to_string_lossy().into_owned();
    let viewer = Viewer::start_in(
        &display,
        corpus,
        &["gltf/ok.glb", "ok.bvh", "--out-dir", &out_dir],
    );
    viewer.key("g", 1);
    // MESH-rigged.glb for a .glb: never the character's own file.
    let written = format!("{out_dir}/ok-rigged.glb");
    viewer.wait_for_stdout(&written);
    let stderr = viewer.keeps_running_then_quits("after the character's glTF");
    assert_eq!(
        stderr,
        "personviewer: gltf/ok.glb: 1 mesh, 8 vertices, 0 materials, 0 images, no skeleton of its own",
        "spec §15: the character's report, and nothing else"
    );
    gltf_check::assert_valid(Path::new(&written));
}
