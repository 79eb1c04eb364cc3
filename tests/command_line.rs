//! The command line as a user meets it (spec §8, §9): one line and exit status 2 for every
//! mistake, options that do not apply refused, and a missing display said in the user's words
//! before anything is rigged. Runs on the project's own default figure.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::one_line_failure;

const BINARY: &str = env!("CARGO_BIN_EXE_personviewer");
const MESH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.obj");
const MOTION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/figure.bvh");

fn run(args: &[&str], env: &[(&str, Option<&str>)]) -> Output {
    let mut command = Command::new(BINARY);
    command.args(args);
    for (name, value) in env {
        match value {
            Some(v) => command.env(name, v),
            None => command.env_remove(name),
        };
    }
    command.output().expect("run personviewer")
}

#[test]
fn without_a_display_the_viewer_says_so_in_the_users_words() {
    let no_display = [("DISPLAY", None), ("WAYLAND_DISPLAY", None)];
    let line = one_line_failure(&run(&[MESH, MOTION], &no_display), "no display");
    assert!(
        line.contains("no display")
            && line.contains("--write, --render and --pose-out need no display"),
        "the line should say there is no display and which actions need none, got: {line}"
    );
    assert!(
        !line.contains(".rs:") && !line.contains("winit"),
        "the line should not quote winit's source location, got: {line}"
    );
    // A display that does not answer is named.
    let unreachable = [("DISPLAY", Some(":97")), ("WAYLAND_DISPLAY", None)];
    let line = one_line_failure(&run(&[MESH, MOTION], &unreachable), "unreachable display");
    assert!(
        line.contains("DISPLAY=:97") && !line.contains(".rs:"),
        "the line should name the display that did not answer, got: {line}"
    );
    // The no-window actions still work there.
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-pose-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch directory");
    let pose = dir.join("pose.obj");
    let output = run(
        &[
            MESH,
            MOTION,
            "--pose-out",
            pose.to_str().expect("UTF-8 path"),
            "--frame",
            "3",
            "--quiet",
        ],
        &no_display,
    );
    assert!(
        output.status.success() && pose.is_file(),
        "--pose-out needs no display: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_display_is_said_before_the_rig() {
    // The mesh is not even read: a missing file would be the error if it were.
    let no_display = [("DISPLAY", None), ("WAYLAND_DISPLAY", None)];
    let line = one_line_failure(
        &run(&["/nonexistent/mesh.obj", MOTION], &no_display),
        "no display, missing mesh",
    );
    assert!(
        line.contains("no display"),
        "the display is checked first, got: {line}"
    );
}

#[test]
fn options_that_do_not_apply_are_one_line_errors() {
    for (args, expected) in [
        (
            vec![MESH, MOTION, "--frame", "5"],
            "--frame does not apply to the viewer",
        ),
        (
            vec![MESH, MOTION, "--write", "--mode", "wire"],
            "--mode does not apply to --write",
        ),
        (
            vec![MESH, MOTION, "--camera", "pose"],
            "--camera does not apply to the viewer: it goes with --render",
        ),
        (
            vec![MESH, MOTION, "--write", "--influences", "4"],
            "--influences does not apply to --write",
        ),
        (vec![MESH, MOTION, "--bogus"], "unknown option '--bogus'"),
        (vec![MESH], "expected two files"),
        (
            vec![MESH, MOTION, "--size", "big"],
            "--size needs WIDTHxHEIGHT",
        ),
    ] {
        let line = one_line_failure(&run(&args, &[]), &format!("{args:?}"));
        assert!(
            line.contains(expected) && line.ends_with("(try --help)"),
            "{args:?}: expected '{expected}' and a pointer to --help, got: {line}"
        );
    }
}

#[test]
fn help_and_version_print_and_exit_0() {
    let help = run(&["--help"], &[]);
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(help.status.success(), "--help exits 0");
    for option in [
        "--write",
        "--render",
        "--pose-out",
        "--out-dir",
        "--frame",
        "--frames",
        "--mode",
        "--skin",
        "--size",
        "--samples",
        "--validate",
        "--fps",
        "--fit",
        "--influences",
        "--camera",
        "--quiet",
        "Keys in the window",
    ] {
        assert!(
            text.contains(option),
            "--help should mention {option}:\n{text}"
        );
    }
    let version = run(&["--version"], &[]);
    assert!(version.status.success(), "--version exits 0");
    assert_eq!(
        String::from_utf8_lossy(&version.stdout).trim(),
        concat!("personviewer ", env!("CARGO_PKG_VERSION"))
    );
}
