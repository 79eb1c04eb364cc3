//! The camera that follows the figure (SPEC §6, key `f`) in the real viewer window under Xvfb,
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
        let angle = std::f64::consts::TAU * f as f64 / n as f64;
        // The root's channels come first: Xposition Yposition Zposition …
        values[0] += RADIUS * angle.cos();
        values[2] += RADIUS * angle.sin();
        let row: Vec<String> = values.iter().map(|v| v.to_string()).collect();
        out.push_str(&row.join(" "));
        out.push('\n');
    }
    let path = dir.join("circling.bvh");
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
    let display = Display::start(500);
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

    let (status, stderr) = viewer.quit();
    assert!(
        !stderr.contains("validation"),
        "validation messages:\n{stderr}"
    );
    assert_eq!(
        status.code(),
        Some(0),
        "q exits with status 0; stderr:\n{stderr}"
    );
}
