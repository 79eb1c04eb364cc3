//! The real viewer window under Xvfb for the window tests of the weight views and the
//! following camera: an X server of its own, the viewer started with `--validate`, real key
//! presses (xdotool, XTEST), screenshots (ImageMagick `import`) and the window's title.
//!
//! Needs `Xvfb`, `xdotool` and `import` (the README's test command installs them); fails with
//! a message naming what is missing. The parent module must also hold `picture`.
#![allow(dead_code)] // each test file uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use super::picture::{Picture, BINARY};

pub const PATIENCE: Duration = Duration::from_secs(15);

pub fn require_tool(name: &str) {
    let found = std::env::var_os("PATH")
        .map(|paths| std::env::split_paths(&paths).any(|dir| dir.join(name).is_file()))
        .unwrap_or(false);
    assert!(
        found,
        "the window tests need `{name}` on PATH (Debian: xvfb, xdotool, imagemagick; the README's test command installs them)"
    );
}

/// Polls `check` every 50 ms until it gives a value or [`PATIENCE`] runs out.
pub fn wait_for<T>(what: &str, mut check: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(value) = check() {
            return value;
        }
        assert!(
            start.elapsed() < PATIENCE,
            "timed out after {PATIENCE:?} waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// An Xvfb server on a display of its own, stopped on drop.
pub struct Display {
    server: Child,
    pub name: String,
}

impl Display {
    /// `first` picks the range of display numbers (tests running at once use different ones).
    pub fn start(first: u32) -> Display {
        require_tool("Xvfb");
        let mut number = first + std::process::id() % 100;
        while Path::new(&format!("/tmp/.X{number}-lock")).exists()
            || Path::new(&format!("/tmp/.X11-unix/X{number}")).exists()
        {
            number += 1;
        }
        let name = format!(":{number}");
        let server = Command::new("Xvfb")
            .args([&name, "-screen", "0", "1280x1024x24", "-nolisten", "tcp"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb starts");
        let socket = PathBuf::from(format!("/tmp/.X11-unix/X{number}"));
        wait_for("Xvfb's socket", || socket.exists().then_some(()));
        Display { server, name }
    }

    pub fn tool(&self, program: &str, args: &[&str]) -> std::process::Output {
        Command::new(program)
            .args(args)
            .env("DISPLAY", &self.name)
            .output()
            .unwrap_or_else(|e| panic!("{program} runs: {e}"))
    }

    /// Runs the program to its end on this display (for arguments it refuses).
    pub fn run_to_end(&self, args: &[&str]) -> std::process::Output {
        Command::new(BINARY)
            .args(args)
            .env("DISPLAY", &self.name)
            .output()
            .expect("the program runs")
    }
}

impl Drop for Display {
    fn drop(&mut self) {
        let _ = self.server.kill();
        let _ = self.server.wait();
    }
}

/// The viewer process and its window.
pub struct Viewer<'a> {
    display: &'a Display,
    process: Child,
    pub window: String,
    /// Drained as it comes, so a chatty stderr cannot fill the pipe and stall the viewer.
    stderr: Option<std::thread::JoinHandle<String>>,
}

impl<'a> Viewer<'a> {
    /// Starts `personviewer ARGS --validate` and waits for its window.
    pub fn start(display: &'a Display, args: &[&str]) -> Viewer<'a> {
        require_tool("xdotool");
        require_tool("import");
        let mut process = Command::new(BINARY)
            .args(args)
            .arg("--validate")
            .env("DISPLAY", &display.name)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the viewer starts");
        let mut errors = process.stderr.take().expect("piped stderr");
        let stderr = std::thread::spawn(move || {
            let mut text = String::new();
            let _ = std::io::Read::read_to_string(&mut errors, &mut text);
            text
        });
        let output = display.tool("xdotool", &["search", "--sync", "--name", "personviewer"]);
        let window = String::from_utf8_lossy(&output.stdout)
            .lines()
            .next()
            .unwrap_or_else(|| panic!("the viewer's window appears (xdotool: {output:?})"))
            .to_string();
        // XTEST key presses go to the focused window; with no window manager, focus it.
        display.tool("xdotool", &["windowfocus", "--sync", &window]);
        Viewer {
            display,
            process,
            window,
            stderr: Some(stderr),
        }
    }

    /// Presses `key` (an X key name: `v`, `V`, `bracketright`, `Right`) `times` times.
    pub fn key(&self, key: &str, times: usize) {
        let times = times.to_string();
        let output = self
            .display
            .tool("xdotool", &["key", "--delay", "5", "--repeat", &times, key]);
        assert!(output.status.success(), "xdotool key {key}: {output:?}");
    }

    pub fn screenshot(&self) -> Picture {
        let output = self
            .display
            .tool("import", &["-window", &self.window, "png:-"]);
        assert!(
            output.status.success(),
            "import of the window works: {output:?}"
        );
        Picture::decode(&output.stdout)
    }

    /// Waits until the window shows the same picture twice 150 ms apart, and returns it.
    pub fn settled(&self) -> Picture {
        let mut last = self.screenshot();
        wait_for("the picture to settle", || {
            std::thread::sleep(Duration::from_millis(150));
            let now = self.screenshot();
            let same = now == last && now.lit_count() > 0;
            last = now;
            same.then(|| last.clone())
        })
    }

    pub fn title(&self) -> String {
        let output = self
            .display
            .tool("xdotool", &["getwindowname", &self.window]);
        String::from_utf8_lossy(&output.stdout).trim().to_string()
    }

    /// Waits for the title to contain `part`, and returns it.
    pub fn title_with(&self, part: &str) -> String {
        wait_for(&format!("the title to show '{part}'"), || {
            let title = self.title();
            title.contains(part).then_some(title)
        })
    }

    /// Presses `q` and waits for the viewer to end: its exit status and everything it wrote
    /// on stderr.
    pub fn quit(mut self) -> (ExitStatus, String) {
        self.key("q", 1);
        let status = wait_for("q to end the viewer", || {
            self.process.try_wait().ok().flatten()
        });
        let stderr = self
            .stderr
            .take()
            .map(|reader| reader.join().unwrap_or_default())
            .unwrap_or_default();
        (status, stderr)
    }
}

impl Drop for Viewer<'_> {
    fn drop(&mut self) {
        let _ = self.process.kill();
        let _ = self.process.wait();
    }
}
