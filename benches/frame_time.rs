//! Frame time of the viewer on its real per-frame path (spec §10): person-small +
//! rundive (without `../shared/data`, the default figure: benches/data) playing in a real
//! window under its own Xvfb server, at 800×600 and 1280×720, wire and solid, each with one
//! sample per pixel and with four (§11 multisampling, `--samples`), with the split of each
//! frame (GPU wait, acquire, skinning written straight into the mapped vertex slice, command
//! recording, submit + present).
//!
//! `cargo bench --bench frame_time`. Each configuration runs in a fresh process (winit allows
//! one event loop per process) RUNS times; each run draws FRAMES frames after WARM_UP. Printed:
//! the median over runs of each run's median, in milliseconds, frames per second, and the
//! median over runs of each run's 90th percentile of the frame period; then, per size and
//! mode, what four samples cost against one (the ratio of the median periods, and the median
//! of the per-round ratios, the rounds being interleaved); and what the weight view of §11
//! costs against the plain figure (800×600 solid, `--show weights --bone 1`: the same
//! per-frame path, with the static colour buffer bound and the selected bone drawn over).
//!
//! And what the textured look costs (issue 24): the same mesh written as a character of
//! three primitives (tests/character_check: an OPAQUE material with a 1024×1024 checker
//! texture and its mip chain, a MASK one, a BLEND one; 800×600 solid), drawn textured against
//! `--look plain`.
//!
//! `PERSONVIEWER_FRAME_TIME_ONLY=weights` (or `=textured`) runs only the configurations of
//! that comparison.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use personviewer::app::cli::{parse_args, Invocation};
use personviewer::app::scene::{load_scene, Reporter};
use personviewer::app::viewer::{run_viewer_benchmark, BenchPlan};
use personviewer::render::DrawMode;

const RUNS: usize = 5;
const WARM_UP: usize = 60;
const FRAMES: usize = 400;
const CHILD: &str = "PERSONVIEWER_FRAME_TIME_CHILD";
/// Samples per pixel compared: none, and §11's four.
const SAMPLES: [u32; 2] = [1, 4];

#[path = "../tests/character_check/mod.rs"]
mod character_check;
mod data;

/// The `q` quantile (0..1) by nearest rank.
fn quantile(values: &mut [f64], q: f64) -> f64 {
    values.sort_by(f64::total_cmp);
    let rank = ((values.len() as f64 * q).ceil() as usize).clamp(1, values.len());
    values[rank - 1]
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        (values[n / 2 - 1] + values[n / 2]) * 0.5
    }
}

/// The columns: what each number is.
const COLUMNS: [&str; 7] = [
    "period", "draw", "gpu wait", "acquire", "skinning", "record", "present",
];

/// What is drawn: the mesh as §6 draws it, §11's weight view, or the mesh written as a
/// textured character, drawn plain or textured.
#[derive(Clone, Copy, PartialEq)]
enum View {
    Figure,
    Weights,
    Plain,
    Textured,
}

impl View {
    fn name(self) -> &'static str {
        match self {
            View::Figure => "figure",
            View::Weights => "weights",
            View::Plain => "character-plain",
            View::Textured => "character-textured",
        }
    }

    fn of(name: &str) -> View {
        [View::Figure, View::Weights, View::Plain, View::Textured]
            .into_iter()
            .find(|v| v.name() == name)
            .expect("a view the bench knows")
    }

    /// The view this one's cost is measured against.
    fn baseline(self) -> Option<View> {
        match self {
            View::Weights => Some(View::Figure),
            View::Textured => Some(View::Plain),
            View::Figure | View::Plain => None,
        }
    }
}

/// The bench's mesh as a character of three textured primitives, written into a folder of
/// its own.
fn character_of(mesh: &std::path::Path) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("personviewer-frame-time-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a folder for the bench's character");
    let obj = personviewer::io::obj::read_obj(mesh).expect("the bench's mesh reads");
    let layout = character_check::Layout {
        checker_side: 1024,
        ..character_check::Layout::default()
    };
    character_check::write_split_mesh(&obj, &dir, "character", layout).0
}

/// In the child: run the viewer and print one line per frame, the COLUMNS in ms.
fn child(spec: &str) {
    let [size, mode, samples, view] = spec
        .split(' ')
        .collect::<Vec<_>>()
        .try_into()
        .expect("child spec is 'WxH mode samples view'");
    let input = data::main_input();
    let view = View::of(view);
    let mesh = match view {
        View::Plain | View::Textured => character_of(&input.mesh),
        View::Figure | View::Weights => input.mesh.clone(),
    };
    let mut args = vec![
        mesh.display().to_string(),
        input.motion.display().to_string(),
        "--size".into(),
        size.into(),
        "--mode".into(),
        mode.into(),
        "--samples".into(),
        samples.into(),
        "--quiet".into(),
    ];
    match view {
        View::Weights => args.extend(["--show", "weights", "--bone", "1"].map(String::from)),
        View::Plain => args.extend(["--look", "plain"].map(String::from)),
        View::Figure | View::Textured => {}
    }
    let Ok(Invocation::Run(config)) = parse_args(args) else {
        panic!("the benchmark's arguments are not a valid invocation");
    };
    let scene = load_scene(&config.mesh, &config.motion, &Reporter { quiet: true })
        .expect("the mesh and motion load");
    // CPU time of this process (all its threads: skinning, lavapipe's rasteriser, the WSI)
    // over the measured frames: unlike wall time, it hardly depends on the machine's load.
    let cpu = std::rc::Rc::new(std::cell::Cell::new((0.0, 0.0)));
    let hook_cpu = cpu.clone();
    let mut plan = BenchPlan {
        frames: WARM_UP + FRAMES,
        timings: Vec::new(),
        on_frame: Some(Box::new(move |drawn| {
            if drawn == WARM_UP {
                hook_cpu.set((cpu_seconds("self"), 0.0));
            } else if drawn == WARM_UP + FRAMES {
                hook_cpu.set((hook_cpu.get().0, cpu_seconds("self")));
            }
        })),
    };
    run_viewer_benchmark(&config, &scene, &mut plan).expect("the viewer runs");
    if mesh != input.mesh {
        let _ = std::fs::remove_dir_all(mesh.parent().expect("the character's folder"));
    }
    let (cpu_start, cpu_end) = cpu.get();
    eprintln!("cpu {}", (cpu_end - cpu_start) * 1e3 / FRAMES as f64);
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    for pair in plan.timings[WARM_UP - 1..].windows(2) {
        let ((_, before), (t, end)) = (pair[0], pair[1]);
        println!(
            "{} {} {} {} {} {} {}",
            ms(end - before),
            ms(t.total),
            ms(t.gpu_wait),
            ms(t.acquire),
            ms(t.skinning),
            ms(t.record),
            ms(t.present)
        );
    }
}

/// User + system CPU seconds of a process (`self` or a pid), all threads, from /proc.
fn cpu_seconds(process: &str) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{process}/stat")).unwrap_or_default();
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let after = stat.rsplit_once(')').map_or("", |(_, rest)| rest);
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks = |k: usize| {
        fields
            .get(k)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // Linux reports in USER_HZ, 100 on every mainstream configuration.
    (ticks(11) + ticks(12)) / 100.0
}

struct Xvfb(Child);

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn main() {
    if let Ok(spec) = std::env::var(CHILD) {
        child(&spec);
        return;
    }
    let mut number = 700 + std::process::id() % 200;
    while PathBuf::from(format!("/tmp/.X11-unix/X{number}")).exists() {
        number += 1;
    }
    let display = format!(":{number}");
    let server = Command::new("Xvfb")
        .args([&display, "-screen", "0", "1920x1080x24", "-nolisten", "tcp"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("Xvfb starts (Debian: xvfb)");
    let xvfb_pid = server.id().to_string();
    let _server = Xvfb(server);
    let socket = PathBuf::from(format!("/tmp/.X11-unix/X{number}"));
    let start = Instant::now();
    while !socket.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "Xvfb did not start"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let exe = std::env::current_exe().expect("the bench knows its own path");
    let input = data::main_input();
    println!("{}", data::describe());
    println!(
        "{} + {}, playing; median over {RUNS} runs of each run's median of {FRAMES} frames (ms)",
        input.name, input.motion_name
    );
    println!(
        "| size | mode | samples | view | {} | fps (1/period) | period p90 | viewer CPU/frame | Xvfb CPU/frame |",
        COLUMNS.join(" | ")
    );
    println!(
        "|---|---|---|---|{}---|---|---|---|",
        "---|".repeat(COLUMNS.len())
    );
    let only = std::env::var("PERSONVIEWER_FRAME_TIME_ONLY").ok();
    let mut configurations: Vec<Configuration> = if only.is_some() {
        Vec::new()
    } else {
        ["800x600", "1280x720"]
            .into_iter()
            .flat_map(|size| [(size, DrawMode::Wire), (size, DrawMode::Solid)])
            .flat_map(|(size, mode)| SAMPLES.map(|samples| (size, mode, samples, View::Figure)))
            .filter(|&(size, mode, _, _)| !(size == "800x600" && mode == DrawMode::Solid))
            .collect()
    };
    // The weight view's and the textured look's comparisons, each next to what it is
    // compared with.
    let compared: &[View] = match only.as_deref() {
        Some("weights") => &[View::Figure, View::Weights],
        Some("textured") => &[View::Plain, View::Textured],
        _ => &[View::Figure, View::Weights, View::Plain, View::Textured],
    };
    for samples in SAMPLES {
        for &view in compared {
            configurations.push(("800x600", DrawMode::Solid, samples, view));
        }
    }
    // per_run[configuration][column][run]. The runs of the configurations are interleaved,
    // so that a change in the machine's load (it is shared) falls on all of them alike.
    let mut per_run = vec![vec![Vec::new(); COLUMNS.len()]; configurations.len()];
    // Each run's 90th percentile of the period: "sustained" means the slow frames too.
    let mut slow = vec![Vec::new(); configurations.len()];
    // Each run's CPU ms per frame: the viewer's, and the X server's (which receives every
    // frame's pixels from lavapipe's software presentation).
    let mut cpu = vec![Vec::new(); configurations.len()];
    let mut server_cpu = vec![Vec::new(); configurations.len()];
    for _ in 0..RUNS {
        for (c, (size, mode, samples, view)) in configurations.iter().enumerate() {
            let server_before = cpu_seconds(&xvfb_pid);
            let output = Command::new(&exe)
                .env(
                    CHILD,
                    format!("{size} {} {samples} {}", mode.name(), view.name()),
                )
                .env("DISPLAY", &display)
                .output()
                .expect("the benchmark child runs");
            let server_ms = (cpu_seconds(&xvfb_pid) - server_before) * 1e3;
            server_cpu[c].push(server_ms / (WARM_UP + FRAMES) as f64);
            let stderr = String::from_utf8_lossy(&output.stderr);
            if let Some(ms) = stderr
                .lines()
                .find_map(|l| l.strip_prefix("cpu "))
                .and_then(|v| v.parse::<f64>().ok())
            {
                cpu[c].push(ms);
            }
            assert!(
                output.status.success(),
                "benchmark child failed: {}",
                String::from_utf8_lossy(&output.stderr)
            );
            let mut columns: Vec<Vec<f64>> = vec![Vec::new(); COLUMNS.len()];
            for line in String::from_utf8_lossy(&output.stdout).lines() {
                for (k, value) in line.split(' ').enumerate() {
                    columns[k].push(value.parse().expect("a number"));
                }
            }
            slow[c].push(quantile(&mut columns[0], 0.9));
            for (k, column) in columns.iter_mut().enumerate() {
                per_run[c][k].push(median(column));
            }
        }
    }
    // The period of every run before the medians below sort the lists.
    let periods: Vec<Vec<f64>> = per_run.iter().map(|runs| runs[0].clone()).collect();
    for (c, (((size, mode, samples, view), runs), slow)) in configurations
        .iter()
        .zip(&mut per_run)
        .zip(&mut slow)
        .enumerate()
    {
        let medians: Vec<f64> = runs.iter_mut().map(|r| median(r)).collect();
        let cells: Vec<String> = medians.iter().map(|m| format!("{m:.3}")).collect();
        println!(
            "| {size} | {} | {samples} | {} | {} | {:.0} | {:.3} | {:.2} | {:.2} |",
            mode.name(),
            view.name(),
            cells.join(" | "),
            1e3 / medians[0],
            median(slow),
            median(&mut cpu[c]),
            median(&mut server_cpu[c])
        );
    }
    print_sample_costs(&configurations, &periods);
    print_view_costs(&configurations, &periods);
}

/// A run's settings: size, draw mode, samples per pixel, view.
type Configuration = (&'static str, DrawMode, u32, View);

/// The median of `a`'s periods over `b`'s, and the median of the per-round ratios.
fn ratios(a: &[f64], b: &[f64]) -> (f64, f64) {
    let mut round_ratios: Vec<f64> = a.iter().zip(b).map(|(x, y)| x / y).collect();
    (
        median(&mut a.to_vec()) / median(&mut b.to_vec()),
        median(&mut round_ratios),
    )
}

/// The weight view against the plain figure, and the textured look against the plain one,
/// at the same size, mode and samples.
fn print_view_costs(configurations: &[Configuration], periods: &[Vec<f64>]) {
    println!();
    println!("a view's cost: its period / its baseline's (medians)");
    println!("| size | mode | samples | view | baseline | period baseline (ms) | period view (ms) | ratio of medians | median of round ratios |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (c, &(size, mode, samples, view)) in configurations.iter().enumerate() {
        let Some(baseline) = view.baseline() else {
            continue;
        };
        let Some(plain) = configurations
            .iter()
            .position(|&(s, m, n, v)| s == size && m == mode && n == samples && v == baseline)
        else {
            continue;
        };
        let (of_medians, of_rounds) = ratios(&periods[c], &periods[plain]);
        println!(
            "| {size} | {} | {samples} | {} | {} | {:.3} | {:.3} | {of_medians:.3} | {of_rounds:.3} |",
            mode.name(),
            view.name(),
            baseline.name(),
            median(&mut periods[plain].clone()),
            median(&mut periods[c].clone()),
        );
    }
}

/// Per size and mode: the median periods at each sample count against one sample, and the
/// median over rounds of the ratio within a round (runs of one round are seconds apart, so
/// that ratio is the least disturbed by the machine's load).
fn print_sample_costs(configurations: &[Configuration], periods: &[Vec<f64>]) {
    println!();
    println!("multisampling's cost: period with N samples / period with 1 (medians)");
    println!(
        "| size | mode | samples | view | period (ms) | fps | ratio of medians | median of round ratios |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (c, &(size, mode, samples, view)) in configurations.iter().enumerate() {
        let Some(one) = configurations
            .iter()
            .position(|&(s, m, n, v)| s == size && m == mode && n == 1 && v == view)
        else {
            continue;
        };
        let period = median(&mut periods[c].clone());
        let base = median(&mut periods[one].clone());
        let mut round_ratios: Vec<f64> = periods[c]
            .iter()
            .zip(&periods[one])
            .map(|(n, one)| n / one)
            .collect();
        println!(
            "| {size} | {} | {samples} | {} | {period:.3} | {:.0} | {:.3} | {:.3} |",
            mode.name(),
            view.name(),
            1e3 / period,
            period / base,
            median(&mut round_ratios)
        );
    }
}
