//! The real viewer window under Xvfb, for every window test: an X server of its own, the
//! viewer started with `--validate`, real key presses (xdotool, XTEST), screenshots
//! (ImageMagick `import`), the window's title, and the viewer's stdout and stderr lines.
//!
//! Needs `Xvfb`, `xdotool` and `import` (the README's test command installs them); fails with
//! a message naming what is missing. The parent module must also hold `picture`.
#![allow(dead_code)] // each test file uses its own subset

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{mpsc, Mutex};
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

/// Held while a server starts: two servers of one test binary starting in the same instant
/// can race for a display number so that the loser's retreat removes the winner's socket.
static STARTING: Mutex<()> = Mutex::new(());

impl Display {
    /// Starts an X server on a display number Xvfb picks itself (`-displayfd`: it takes the
    /// number's lock file itself, tries the next number when another server holds one, and
    /// names the number once it listens), one server of this process at a time, and returns
    /// it once a client (`xdpyinfo`) has connected to it; a server that no client reaches is
    /// stopped and another one started.
    pub fn start() -> Display {
        require_tool("Xvfb");
        require_tool("xdpyinfo");
        let _one_at_a_time = STARTING.lock().unwrap_or_else(|e| e.into_inner());
        for _ in 0..5 {
            if let Some(display) = Display::try_start() {
                return display;
            }
        }
        panic!("five Xvfb servers in a row took a display that no client could connect to");
    }

    fn try_start() -> Option<Display> {
        let mut server = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "1280x1024x24"])
            // Without -noreset the server resets when its last client leaves, and a test that
            // starts a second viewer after the first quit can find it resetting. Keys repeat
            // only after 30 s held: on a loaded machine xdotool's release can come later than
            // the usual 660 ms, and one press would then act twice.
            .args(["-nolisten", "tcp", "-noreset", "-ardelay", "30000"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb starts");
        let stdout = server.stdout.take().expect("Xvfb's stdout is piped");
        let number = lines_of(stdout).recv_timeout(PATIENCE);
        let display = Display {
            server,
            name: format!(":{}", number.as_deref().unwrap_or("").trim()),
        };
        let number = number.ok()?;
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(5) {
            let reached = Command::new("xdpyinfo")
                .args(["-display", &format!(":{}", number.trim())])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|status| status.success());
            if reached {
                return Some(display);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        None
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
    /// Stops the server with SIGTERM, so that it removes its lock file and socket (SIGKILL
    /// would leave both behind), and with SIGKILL if it is still there after a second.
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-TERM", &self.server.id().to_string()])
            .status();
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(1) {
            if let Ok(Some(_)) = self.server.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.server.kill();
        let _ = self.server.wait();
    }
}

/// The viewer process and its window.
pub struct Viewer<'a> {
    display: &'a Display,
    process: Child,
    pub window: String,
    /// Its stdout, a line at a time as it comes (the files `w` and `g` list).
    pub stdout: mpsc::Receiver<String>,
    /// Its stderr, a line at a time as it comes: drained by a thread, so a chatty stderr cannot
    /// fill the pipe and stall the viewer.
    stderr: mpsc::Receiver<String>,
    /// The stderr lines taken from `stderr` so far.
    stderr_seen: Vec<String>,
}

/// The lines of a child's pipe as they come.
fn lines_of(pipe: impl std::io::Read + Send + 'static) -> mpsc::Receiver<String> {
    let (sender, lines) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(pipe).lines().map_while(Result::ok) {
            let _ = sender.send(line);
        }
    });
    lines
}

/// Waits up to [`PATIENCE`] for the line `expected` among `lines`, keeping every line seen in
/// `seen`.
fn wait_for_line(
    lines: &mpsc::Receiver<String>,
    seen: &mut Vec<String>,
    expected: &str,
    what: &str,
) {
    let start = Instant::now();
    while !seen.iter().any(|l| l == expected) {
        assert!(
            start.elapsed() < PATIENCE,
            "expected {expected:?} on {what}, found {seen:?}"
        );
        if let Ok(line) = lines.recv_timeout(Duration::from_millis(100)) {
            seen.push(line);
        }
    }
}

impl<'a> Viewer<'a> {
    /// Starts `personviewer ARGS --validate` and waits for its window.
    pub fn start(display: &'a Display, args: &[&str]) -> Viewer<'a> {
        Viewer::start_in(display, Path::new("."), args)
    }

    /// [`Viewer::start`] in the folder `dir` (the arguments' paths are relative to it).
    pub fn start_in(display: &'a Display, dir: &Path, args: &[&str]) -> Viewer<'a> {
        require_tool("xdotool");
        require_tool("import");
        let mut process = Command::new(BINARY)
            .args(args)
            .arg("--validate")
            .current_dir(dir)
            .env("DISPLAY", &display.name)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the viewer starts");
        let stdout = lines_of(process.stdout.take().expect("piped stdout"));
        let stderr = lines_of(process.stderr.take().expect("piped stderr"));
        // Polled here rather than by `xdotool search --sync`, which looks twice a second.
        let window = wait_for("the viewer's window to appear", || {
            if let Some(status) = process.try_wait().expect("poll the viewer") {
                let said: Vec<String> = stderr.try_iter().collect();
                panic!("the viewer ended ({status}) before its window appeared: {said:?}");
            }
            let output = display.tool("xdotool", &["search", "--name", "personviewer"]);
            String::from_utf8_lossy(&output.stdout)
                .lines()
                .next()
                .map(str::to_string)
        });
        // XTEST key presses go to the focused window; with no window manager, focus it.
        display.tool("xdotool", &["windowfocus", "--sync", &window]);
        Viewer {
            display,
            process,
            window,
            stdout,
            stderr,
            stderr_seen: Vec::new(),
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

    /// Whether the viewer process is still running.
    pub fn is_running(&mut self) -> bool {
        self.process.try_wait().expect("poll the viewer").is_none()
    }

    /// Waits for the line `expected` on stdout; returns the lines seen until then.
    pub fn wait_for_stdout(&self, expected: &str) -> Vec<String> {
        let mut seen = Vec::new();
        wait_for_line(&self.stdout, &mut seen, expected, "stdout");
        seen
    }

    /// Waits for the line `expected` on stderr.
    pub fn wait_for_stderr(&mut self, expected: &str) {
        wait_for_line(&self.stderr, &mut self.stderr_seen, expected, "stderr");
    }

    /// Presses `q` and waits for the viewer to end: its exit status and everything it wrote
    /// on stderr, one line after another.
    pub fn quit(mut self) -> (ExitStatus, String) {
        self.key("q", 1);
        let status = wait_for("q to end the viewer", || {
            self.process.try_wait().ok().flatten()
        });
        // The pipe closes with the process: take every line left.
        while let Ok(line) = self.stderr.recv_timeout(PATIENCE) {
            self.stderr_seen.push(line);
        }
        (status, self.stderr_seen.join("\n"))
    }

    /// After a key that wrote or failed to write: the viewer is still running half a second
    /// later, and then [`quit_cleanly`](Self::quit_cleanly). Returns stderr.
    pub fn keeps_running_then_quits(mut self, what: &str) -> String {
        std::thread::sleep(Duration::from_millis(500));
        assert!(self.is_running(), "{what}: the viewer must keep running");
        self.quit_cleanly()
    }

    /// [`quit`](Self::quit), asserting what every window test expects of the end: exit status
    /// 0 and not one validation message all along (teardown included). Returns stderr.
    pub fn quit_cleanly(self) -> String {
        let (status, stderr) = self.quit();
        assert!(
            !stderr.contains("validation"),
            "validation messages:\n{stderr}"
        );
        assert_eq!(
            status.code(),
            Some(0),
            "q exits with status 0; stderr:\n{stderr}"
        );
        stderr
    }
}

impl Drop for Viewer<'_> {
    fn drop(&mut self) {
        let _ = self.process.kill();
        let _ = self.process.wait();
    }
}
