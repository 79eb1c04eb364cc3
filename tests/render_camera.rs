//! `--render --camera motion|pose` on lavapipe (spec §14): `pose` frames the picture on what is
//! drawn, the figure as large as it fits at that frame, and with `--frames` one camera for all
//! the frames drawn; `motion`, the default, is the initial camera of §6 over the whole motion.
//! Measured on the PNGs: the box of the lit (non-black) pixels.

mod common;
mod picture;

use std::path::Path;

use picture::{run_ok, scratch_dir, Picture, FIGURE_MESH, FIGURE_MOTION};

/// The least share of the picture the figure's box spans on its longer axis with
/// `--camera pose` (the framing's margin and the perspective of the box's near corners take
/// the rest).
const POSE_FILL: f64 = 0.8;

/// Renders `mesh` + `motion` with `extra` into `dir/NAME.png` (`{}` for a sequence); returns
/// the pictures' paths as the program lists them.
fn render(dir: &Path, name: &str, mesh: &str, motion: &str, extra: &[&str]) -> Vec<String> {
    let pattern = dir.join(format!("{name}.png"));
    let mut args = vec![
        mesh,
        motion,
        "--render",
        pattern.to_str().expect("UTF-8 scratch path"),
    ];
    args.extend(extra);
    let output = run_ok(&args);
    let listed = String::from_utf8_lossy(&output.stdout);
    listed.lines().map(str::to_string).collect()
}

/// The figure's box in `picture` (inclusive pixels), checked to be inside the picture.
fn figure_box(picture: &Picture, what: &str) -> (usize, usize, usize, usize) {
    let (x0, y0, x1, y1) = picture
        .lit_bounds()
        .unwrap_or_else(|| panic!("{what}: the figure is not in the picture"));
    assert!(
        x0 > 0 && y0 > 0 && x1 < picture.width - 1 && y1 < picture.height - 1,
        "{what}: the figure touches the border, box ({x0},{y0})–({x1},{y1})"
    );
    (x0, y0, x1, y1)
}

/// The share of the picture the figure's box spans on the axis where it spans most.
fn fill(picture: &Picture, what: &str) -> f64 {
    let (x0, y0, x1, y1) = figure_box(picture, what);
    let width = (x1 - x0 + 1) as f64 / picture.width as f64;
    let height = (y1 - y0 + 1) as f64 / picture.height as f64;
    width.max(height)
}

/// The default figure with `--camera pose`: as large as it fits at the rest pose, at single
/// frames across its motion, and at every frame of a sequence drawn with one camera.
#[test]
fn the_pose_camera_fills_the_picture_with_the_default_figure() {
    let dir = scratch_dir("camera-pose-figure");
    let frames = common::frames_line(Path::new(FIGURE_MOTION));
    let mut pictures = Vec::new();
    for frame in [None, Some(0), Some(frames / 3), Some(frames - 1)] {
        let mut extra = vec!["--camera", "pose"];
        let number = frame.map(|f| f.to_string());
        if let Some(n) = &number {
            extra.extend(["--frame", n.as_str()]);
        }
        let name = format!("frame-{}", number.as_deref().unwrap_or("rest"));
        pictures.extend(render(&dir, &name, FIGURE_MESH, FIGURE_MOTION, &extra));
    }
    let range = format!("0:{frames}:40");
    let sequence = render(
        &dir,
        "sequence-{}",
        FIGURE_MESH,
        FIGURE_MOTION,
        &["--camera", "pose", "--frames", &range],
    );
    assert_eq!(sequence.len(), frames.div_ceil(40), "one picture a frame");
    pictures.extend(sequence);
    for path in pictures {
        let share = fill(&Picture::read(Path::new(&path)), &path);
        assert!(
            share >= POSE_FILL,
            "{path}: with --camera pose the figure's box spans {share:.3} of the picture on its \
             longer axis, below {POSE_FILL}"
        );
    }
}

/// The default figure's motion with the root carried `step` along x every frame: a figure
/// that walks out of the place it starts in.
fn travelling_figure(dir: &Path, step: f64) -> (String, String) {
    let text = std::fs::read_to_string(FIGURE_MOTION).expect("read the default motion");
    let (header, rows) = text
        .split_once("Frame Time:")
        .expect("the motion has a Frame Time line");
    let mut lines = rows.lines();
    let mut out = format!("{header}Frame Time:{}\n", lines.next().unwrap_or_default());
    for (k, row) in lines.filter(|l| !l.trim().is_empty()).enumerate() {
        let mut values: Vec<String> = row.split_whitespace().map(str::to_string).collect();
        let x: f64 = values[0].parse().expect("the root's Xposition");
        values[0] = (x + step * k as f64).to_string();
        out.push_str(&values.join(" "));
        out.push('\n');
    }
    let motion = dir.join("travelling.bvh");
    std::fs::write(&motion, out).expect("write the travelling motion");
    (
        FIGURE_MESH.to_string(),
        motion.to_str().expect("UTF-8 path").to_string(),
    )
}

/// A figure that travels far: the initial camera keeps the whole walk in view, so one frame
/// of it is small; `--camera pose` frames that frame alone; with `--frames` the camera stays
/// put while the figure walks across the picture.
#[test]
fn the_pose_camera_frames_the_frames_drawn_and_holds_still_over_a_sequence() {
    let dir = scratch_dir("camera-pose-travel");
    let (mesh, motion) = travelling_figure(&dir, 0.1);
    let frames = common::frames_line(Path::new(&motion));
    let middle = (frames / 2).to_string();
    let one = |name: &str, camera: &str| {
        let listed = render(
            &dir,
            name,
            &mesh,
            &motion,
            &["--camera", camera, "--frame", &middle],
        );
        let picture = Picture::read(Path::new(&listed[0]));
        fill(&picture, name)
    };
    let (whole, pose) = (one("motion", "motion"), one("pose", "pose"));
    assert!(
        whole < 0.5,
        "the initial camera keeps a walk of {frames} frames in view: one frame spans only part \
         of it, found {whole:.3}"
    );
    assert!(
        pose >= POSE_FILL,
        "--camera pose --frame {middle}: the figure spans {pose:.3}, below {POSE_FILL}"
    );
    // Three frames 40 apart (a walk of 8 units, under half the figure's height): one camera.
    let (a, b) = (frames / 2 - 40, frames / 2 + 41);
    let range = format!("{a}:{b}:40");
    let listed = render(
        &dir,
        "walk-{}",
        &mesh,
        &motion,
        &["--camera", "pose", "--frames", &range],
    );
    assert_eq!(listed.len(), 3, "frames {a}, {}, {}", a + 40, a + 80);
    let boxes: Vec<(usize, usize, usize, usize)> = listed
        .iter()
        .map(|path| figure_box(&Picture::read(Path::new(path)), path))
        .collect();
    let centres: Vec<f64> = boxes.iter().map(|b| (b.0 + b.2) as f64 / 2.0).collect();
    let moved = (centres[2] - centres[0]).abs();
    assert!(
        moved > 40.0 && (centres[1] - centres[0]) * (centres[2] - centres[1]) > 0.0,
        "one camera for the sequence: the figure walks across the picture in one direction \
         (a camera for each frame would centre it), its centres are {centres:?}"
    );
    // As large as those frames allow: their boxes together fill the picture on one axis.
    let union = boxes.iter().fold((usize::MAX, usize::MAX, 0, 0), |u, b| {
        (u.0.min(b.0), u.1.min(b.1), u.2.max(b.2), u.3.max(b.3))
    });
    let share =
        ((union.2 - union.0 + 1) as f64 / 800.0).max((union.3 - union.1 + 1) as f64 / 600.0);
    assert!(
        share >= POSE_FILL,
        "the sequence's figures together span {share:.3} of the picture, below {POSE_FILL}"
    );
}
