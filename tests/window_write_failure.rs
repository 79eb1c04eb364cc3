//! `w` in the viewer when the files cannot be written (SPEC §5, issue 5): one line on stderr
//! naming the file and why, and the viewer keeps running — it still answers `q` with status 0.
//! The real window under Xvfb, driven by real key presses (xdotool), on Mesa lavapipe.
//! (As root a read-only directory does not stop writes, so the output directory is missing.)

use std::io::{BufRead as _, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const CORPUS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/corpus");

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

#[test]
fn w_into_a_missing_directory_names_the_file_and_the_viewer_keeps_running() {
    require_tool("Xvfb", "xvfb");
    require_tool("xdotool", "xdotool");
    let mut number = 700 + std::process::id() % 200;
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

    let mut viewer = Killed(
        Command::new(env!("CARGO_BIN_EXE_personviewer"))
            .args(["ok.obj", "ok.bvh", "--out-dir", "missing/dir"])
            .current_dir(CORPUS)
            .env("DISPLAY", &display)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the viewer starts"),
    );
    let (sender, stderr_lines) = mpsc::channel();
    let pipe = viewer.0.stderr.take().expect("piped stderr");
    std::thread::spawn(move || {
        for line in BufReader::new(pipe).lines().map_while(Result::ok) {
            let _ = sender.send(line);
        }
    });

    let found = xdotool(&display, &["search", "--sync", "--name", "personviewer"]);
    let window = String::from_utf8_lossy(&found.stdout)
        .lines()
        .next()
        .unwrap_or_else(|| panic!("the viewer's window appears (xdotool: {found:?})"))
        .to_string();
    xdotool(&display, &["windowfocus", "--sync", &window]);

    xdotool(&display, &["key", "w"]);
    let expected =
        "personviewer: missing/dir/meshout.obj: cannot write: directory missing/dir does not exist";
    let mut seen = Vec::new();
    let started = Instant::now();
    while !seen.iter().any(|l: &String| l == expected) {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "after w, expected {expected:?} on stderr, found {seen:?}"
        );
        if let Ok(line) = stderr_lines.recv_timeout(Duration::from_millis(100)) {
            seen.push(line);
        }
    }
    std::thread::sleep(Duration::from_millis(500));
    assert!(
        viewer.0.try_wait().expect("poll the viewer").is_none(),
        "the viewer must keep running after a failed write"
    );

    // Still responsive: q ends it with status 0.
    xdotool(&display, &["key", "q"]);
    let started = Instant::now();
    let status = loop {
        if let Some(status) = viewer.0.try_wait().expect("poll the viewer") {
            break status;
        }
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the viewer should quit on q after the failed write"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(status.code(), Some(0), "q exits with status 0");
    while let Ok(line) = stderr_lines.recv_timeout(Duration::from_millis(200)) {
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
