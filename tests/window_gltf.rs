//! The viewer's key `g` (SPEC §12): MESH.glb written into `--out-dir` and listed on stdout (a
//! file the Khronos validator passes); into a missing folder, one line on stderr naming the
//! file and why, nothing created, and the viewer keeps running — it still answers `q` with
//! status 0. The real window under Xvfb, driven by real key presses (xdotool), on Mesa
//! lavapipe with the validation layer on.

mod common;
mod gltf_check;

use std::io::{BufRead as _, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::{TempDir, CORPUS};

fn require_tool(name: &str, package: &str) {
    let found = Command::new("sh")
        .arg("-c")
        .arg(format!("command -v {name}"))
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    assert!(found, "this test needs {name} (Debian package {package})");
}

/// Kills the child on drop, so a failed assertion leaves no Xvfb or viewer behind.
struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn xdotool(display: &str, args: &[&str]) -> std::process::Output {
    Command::new("timeout")
        .arg("60")
        .arg("xdotool")
        .args(args)
        .env("DISPLAY", display)
        .output()
        .expect("run xdotool")
}

/// Lines of a child's pipe, as they come.
fn lines_of(pipe: impl std::io::Read + Send + 'static) -> mpsc::Receiver<String> {
    let (sender, lines) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(pipe).lines().map_while(Result::ok) {
            let _ = sender.send(line);
        }
    });
    lines
}

/// Waits (up to a minute) for `expected` among the lines; returns every line seen.
fn wait_for(lines: &mpsc::Receiver<String>, expected: &str, what: &str) -> Vec<String> {
    let mut seen = Vec::new();
    let started = Instant::now();
    while !seen.iter().any(|l: &String| l == expected) {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "after g, expected {expected:?} on {what}, found {seen:?}"
        );
        if let Ok(line) = lines.recv_timeout(Duration::from_millis(100)) {
            seen.push(line);
        }
    }
    seen
}

/// Starts the viewer on ok.obj + ok.bvh (run in the corpus folder) with `--out-dir out_dir`,
/// focuses its window and presses g.
fn viewer_pressing_g(display: &str, out_dir: &str) -> Killed {
    let viewer = Killed(
        Command::new(env!("CARGO_BIN_EXE_personviewer"))
            .args(["ok.obj", "ok.bvh", "--validate", "--out-dir", out_dir])
            .current_dir(CORPUS)
            .env("DISPLAY", display)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the viewer starts"),
    );
    let found = xdotool(display, &["search", "--sync", "--name", "personviewer"]);
    let window = String::from_utf8_lossy(&found.stdout)
        .lines()
        .next()
        .unwrap_or_else(|| panic!("the viewer's window appears (xdotool: {found:?})"))
        .to_string();
    xdotool(display, &["windowfocus", "--sync", &window]);
    xdotool(display, &["key", "g"]);
    viewer
}

/// Checks the viewer is still running, then quits it with q: status 0 (3 would be a
/// validation error).
fn still_running_then_q(display: &str, viewer: &mut Killed, what: &str) {
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        viewer.0.try_wait().expect("poll the viewer").is_none(),
        "{what}: the viewer must keep running after g"
    );
    xdotool(display, &["key", "q"]);
    let started = Instant::now();
    let status = loop {
        if let Some(status) = viewer.0.try_wait().expect("poll the viewer") {
            break status;
        }
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "{what}: the viewer should quit on q after g"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(
        status.code(),
        Some(0),
        "{what}: q exits with status 0, without a validation error"
    );
}

#[test]
fn g_writes_mesh_glb_into_out_dir_and_a_failure_keeps_the_viewer_running() {
    require_tool("Xvfb", "xvfb");
    require_tool("xdotool", "xdotool");
    let mut number = 500 + std::process::id() % 200;
    while Path::new(&format!("/tmp/.X{number}-lock")).exists()
        || Path::new(&format!("/tmp/.X11-unix/X{number}")).exists()
    {
        number += 1;
    }
    let display = format!(":{number}");
    let _server = Killed(
        Command::new("Xvfb")
            .args([&display, "-screen", "0", "1024x768x24", "-nolisten", "tcp"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb starts"),
    );
    let socket = format!("/tmp/.X11-unix/X{number}");
    let started = Instant::now();
    while !Path::new(&socket).exists() {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "Xvfb's socket appears"
        );
        std::thread::sleep(Duration::from_millis(50));
    }

    // Into a folder: ok.glb, listed on stdout, valid.
    let out = TempDir::new("window-gltf");
    let out_dir = out.0.to_string_lossy().into_owned();
    let mut viewer = viewer_pressing_g(&display, &out_dir);
    let stdout = lines_of(viewer.0.stdout.take().expect("piped stdout"));
    let written = format!("{out_dir}/ok.glb");
    wait_for(&stdout, &written, "stdout");
    still_running_then_q(&display, &mut viewer, "after a written glTF");
    assert_eq!(
        out.entries(),
        ["ok.glb"],
        "g writes MESH.glb and nothing else"
    );
    gltf_check::assert_valid(Path::new(&written));

    // Into a missing folder: one line on stderr, nothing created, still running.
    let mut viewer = viewer_pressing_g(&display, "missing/dir");
    let stderr = lines_of(viewer.0.stderr.take().expect("piped stderr"));
    let expected =
        "personviewer: missing/dir/ok.glb: cannot write: directory missing/dir does not exist";
    let mut seen = wait_for(&stderr, expected, "stderr");
    still_running_then_q(&display, &mut viewer, "after a failed glTF");
    while let Ok(line) = stderr.recv_timeout(Duration::from_millis(200)) {
        seen.push(line);
    }
    let errors: Vec<&String> = seen.iter().filter(|l| l.contains("cannot write")).collect();
    assert_eq!(
        errors.len(),
        1,
        "one line for the failed write, found {seen:?}"
    );
    assert!(
        !Path::new(CORPUS).join("missing").exists(),
        "a failed write must create nothing"
    );
}
