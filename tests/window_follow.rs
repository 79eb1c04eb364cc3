//! The camera that follows the figure (spec §6, key `f`) in the real viewer window under Xvfb,
//! with the validation layer on. The default figure marches in place, so the test makes a
//! motion of its own: the same marching with the root carried round a circle 25 units across
//! (a figure 16.5 tall), near the fixed camera and far from it in turn. Paused at several
//! frames, the figure's height in the picture varies a lot with the fixed camera and little
//! with `f`; `f` keeps it in the middle of the picture; the camera keys still work while
//! following; `s` returns to the fixed initial camera.

mod picture;
mod xvfb;

use std::path::Path;
use std::time::Duration;

use picture::{scratch_dir, Picture, FIGURE_MESH, FIGURE_MOTION};
use xvfb::{wait_for, Display, Viewer};

/// Radius of the root's circle, in the figure's units.
const RADIUS: f64 = 25.0;

/// The default figure's motion with the root's Xposition and Zposition carried once round a
/// circle over the clip (so that it loops without a jump).
fn circling_motion(dir: &Path) -> String {
    moved_motion(dir, "circling.bvh", |t| {
        let angle = std::f64::consts::TAU * t;
        (RADIUS * angle.cos(), RADIUS * angle.sin())
    })
}

/// The default figure's motion with `path(t)` (t from 0 to 1 over the clip) added to the
/// root's Xposition and Zposition, written into `dir` as `name`.
fn moved_motion(dir: &Path, name: &str, path: impl Fn(f64) -> (f64, f64)) -> String {
    let text = std::fs::read_to_string(FIGURE_MOTION).expect("the default motion is readable");
    let (head, rows) = text
        .split_once("Frame Time:")
        .expect("a BVH with a MOTION section");
    let (frame_time, rows) = rows.split_once('\n').expect("rows after the frame time");
    let rows: Vec<&str> = rows.lines().filter(|l| !l.trim().is_empty()).collect();
    let n = rows.len();
    let mut out = format!("{head}Frame Time:{frame_time}\n");
    for (f, row) in rows.iter().enumerate() {
        let mut values: Vec<f64> = row
            .split_whitespace()
            .map(|v| v.parse().expect("a number"))
            .collect();
        let (dx, dz) = path(f as f64 / n as f64);
        // The root's channels come first: Xposition Yposition Zposition …
        values[0] += dx;
        values[2] += dz;
        let row: Vec<String> = values.iter().map(|v| v.to_string()).collect();
        out.push_str(&row.join(" "));
        out.push('\n');
    }
    let path = dir.join(name);
    std::fs::write(&path, out).expect("write the test motion");
    path.to_str().expect("UTF-8 path").to_string()
}

/// The frame number in a title like `personviewer — frame 12/480 — paused — …`.
fn frame_in(title: &str) -> usize {
    title
        .split("frame ")
        .nth(1)
        .and_then(|rest| rest.split('/').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("a frame number in the title: {title}"))
}

/// Height and horizontal centre of the lit box.
fn height_and_centre(picture: &Picture, what: &str) -> (f64, f64) {
    let (x0, y0, x1, y1) = picture
        .lit_bounds()
        .unwrap_or_else(|| panic!("{what}: the figure is in the window"));
    ((y1 - y0 + 1) as f64, (x0 + x1) as f64 * 0.5)
}

fn spread(values: &[f64]) -> (f64, f64) {
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    (min, max)
}

#[test]
fn f_keeps_the_figure_in_the_middle_at_one_size_and_s_returns_to_the_fixed_camera() {
    let dir = scratch_dir("window-follow");
    let motion = circling_motion(&dir);
    let display = Display::start();
    let viewer = Viewer::start(&display, &[FIGURE_MESH, &motion, "--fps", "60"]);
    let start = viewer.settled();

    // (frame, fixed camera's height and centre, followed camera's height and centre)
    let mut stops = Vec::new();
    viewer.key("p", 1);
    for _ in 0..7 {
        std::thread::sleep(Duration::from_millis(900));
        viewer.key("P", 1);
        let frame = frame_in(&viewer.title_with("paused"));
        let fixed = viewer.settled();
        viewer.key("f", 1);
        viewer.title_with("follow");
        let followed = viewer.settled();
        assert!(
            followed != fixed,
            "frame {frame}: f moves the camera to the figure"
        );
        viewer.key("f", 1);
        wait_for("f again to turn following off", || {
            (!viewer.title().contains("follow")).then_some(())
        });
        stops.push((
            frame,
            height_and_centre(&fixed, "fixed camera"),
            height_and_centre(&followed, "following"),
        ));
        viewer.key("p", 1);
        viewer.title_with("playing");
    }
    let mut frames: Vec<usize> = stops.iter().map(|s| s.0).collect();
    frames.sort_unstable();
    frames.dedup();
    assert!(frames.len() >= 5, "paused at several frames: {stops:?}");

    let heights = |k: usize| -> Vec<f64> {
        stops
            .iter()
            .map(|s| if k == 0 { s.1 .0 } else { s.2 .0 })
            .collect()
    };
    let centres = |k: usize| -> Vec<f64> {
        stops
            .iter()
            .map(|s| if k == 0 { s.1 .1 } else { s.2 .1 })
            .collect()
    };
    let (fixed_low, fixed_high) = spread(&heights(0));
    let (follow_low, follow_high) = spread(&heights(1));
    let fixed_ratio = fixed_high / fixed_low;
    let follow_ratio = follow_high / follow_low;
    assert!(
        fixed_ratio > 1.3,
        "the test motion carries the figure near the fixed camera and away: heights vary by {fixed_ratio:.2}× ({stops:?})"
    );
    assert!(
        follow_ratio - 1.0 < 0.25 * (fixed_ratio - 1.0),
        "following, the figure's height varies much less: {follow_ratio:.3}× against {fixed_ratio:.3}× with the fixed camera ({stops:?})"
    );
    let (fixed_left, fixed_right) = spread(&centres(0));
    let (follow_left, follow_right) = spread(&centres(1));
    assert!(
        follow_right - follow_left < 0.25 * (fixed_right - fixed_left),
        "following, the figure stays in the middle: its centre moves over {:.0} pixels, {:.0} with the fixed camera ({stops:?})",
        follow_right - follow_left,
        fixed_right - fixed_left
    );

    let middle = start.width as f64 * 0.5;
    for &(frame, _, (_, centre)) in &stops {
        assert!(
            (centre - middle).abs() < 0.1 * start.width as f64,
            "frame {frame}: following, the figure is drawn in the middle of the picture: its \
             centre at x = {centre:.0}, the middle at {middle:.0}"
        );
    }

    // While following, the camera keys act as usual (→ moves the figure left); s returns to
    // the rest pose and the fixed initial camera.
    viewer.key("P", 1);
    viewer.title_with("paused");
    viewer.key("f", 1);
    viewer.title_with("follow");
    let followed = viewer.settled();
    viewer.key("Right", 20);
    let moved = viewer.settled();
    let (_, x_before) = height_and_centre(&followed, "following");
    let (_, x_after) = height_and_centre(&moved, "following, after →");
    assert!(
        x_after < x_before - 3.0,
        "→ moves the followed figure left: centre {x_before} to {x_after}"
    );
    assert!(viewer.title().contains("follow"), "still following");
    viewer.key("s", 1);
    wait_for("s to bring back the first picture", || {
        (viewer.screenshot() == start).then_some(())
    });
    assert!(
        !viewer.title().contains("follow"),
        "s turns following off: {}",
        viewer.title()
    );

    viewer.quit_cleanly();
}

/// A figure walking diagonally away from the camera's side: the initial camera offsets its eye
/// sideways to give the poses equal margins, so the middle of the motion is not drawn in the
/// middle of the picture; following puts the figure there all the same.
#[test]
fn f_brings_a_figure_on_a_diagonal_path_into_the_middle_of_the_picture() {
    let dir = scratch_dir("window-follow-diagonal");
    let motion = moved_motion(&dir, "diagonal.bvh", |t| (60.0 * t, -30.0 * t));
    let display = Display::start();
    let viewer = Viewer::start(&display, &[FIGURE_MESH, &motion]);
    let fixed = viewer.settled();
    viewer.key("f", 1);
    viewer.title_with("follow");
    let followed = viewer.settled();
    let middle = fixed.width as f64 * 0.5;
    let (_, fixed_centre) = height_and_centre(&fixed, "fixed camera");
    let (_, followed_centre) = height_and_centre(&followed, "following");
    assert!(
        (fixed_centre - middle).abs() > 0.2 * fixed.width as f64,
        "the rest pose is at one end of the path, away from the middle with the fixed camera: \
         centre at x = {fixed_centre:.0} of {}",
        fixed.width
    );
    assert!(
        (followed_centre - middle).abs() < 0.05 * fixed.width as f64,
        "following, the figure is drawn in the middle of the picture: its centre at x = \
         {followed_centre:.0}, the middle at {middle:.0}"
    );
    viewer.quit_cleanly();
}
