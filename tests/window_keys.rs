//! The real viewer window under Xvfb, driven by real key presses (xdotool, XTEST) with the
//! validation layer on (spec §6, §10, §11): one test per behaviour — playback, stop, draw
//! modes, multisampling (`m`), skinning keys, camera keys, the mouse, `w`, hiding and resizing
//! — each with its own X server and viewer, each waiting on what it checks (the window's title,
//! a picture that changes or comes back: ImageMagick `import` screenshots polled until a
//! deadline), and each ending with `q` (in the playback test while playing, in the resize test
//! with multisampling on): exit status 0 and not one validation message.
//!
//! Needs `Xvfb`, `xdotool` and `import` (the README's test command installs them); fails
//! with a message naming what is missing.

mod common;
mod picture;
mod xvfb;

use picture::{run_ok, scratch_dir, Picture, FIGURE_MESH, FIGURE_MOTION};
use xvfb::{wait_for, Display, Viewer};

/// Pixels of a white-on-black wire frame that 1, 2 or 3 of 4 samples cover (grey 64, 128 or
/// 191, within 1 for rounding): none with one sample per pixel.
fn partly_covered(picture: &Picture) -> usize {
    picture
        .rgb
        .chunks_exact(3)
        .filter(|p| [64u8, 128, 191].iter().any(|&g| p[0].abs_diff(g) <= 1))
        .count()
}

fn centre(picture: &Picture, what: &str) -> (f64, f64) {
    picture
        .lit_centre()
        .unwrap_or_else(|| panic!("{what}: the figure is not in the window"))
}

/// Width and height of the figure's box on screen.
fn extent(picture: &Picture, what: &str) -> (f64, f64) {
    let (x0, y0, x1, y1) = picture
        .lit_bounds()
        .unwrap_or_else(|| panic!("{what}: the figure is not in the window"));
    ((x1 - x0 + 1) as f64, (y1 - y0 + 1) as f64)
}

/// The motion frame in the title (`frame 12/480`), or `None` in the rest pose.
fn title_frame(title: &str) -> Option<usize> {
    title_frames(title).map(|(frame, _)| frame)
}

/// The motion frame and the frame count in the title (`frame 12/480`).
fn title_frames(title: &str) -> Option<(usize, usize)> {
    let after = title.split("frame ").nth(1)?;
    let (frame, rest) = after.split_once('/')?;
    let count = rest.split_whitespace().next()?;
    Some((frame.parse().ok()?, count.parse().ok()?))
}

/// The mean column of the lit pixels in the figure's top 5 rows (the top of the head).
fn top_column(picture: &Picture, what: &str) -> f64 {
    let (_, top, _, _) = picture
        .lit_bounds()
        .unwrap_or_else(|| panic!("{what}: the figure is not in the window"));
    let (mut sum, mut count) = (0.0, 0.0);
    for y in top..(top + 5).min(picture.height) {
        for x in 0..picture.width {
            if picture.is_lit(x, y) {
                sum += x as f64;
                count += 1.0;
            }
        }
    }
    sum / count
}

/// Starts an X server and the viewer on the default figure
/// with `extra` arguments, waits for the first picture, runs `check` with the viewer and that
/// picture, then quits with `q`, asserting exit status 0 and no validation message.
fn with_viewer(extra: &[&str], check: impl FnOnce(&Display, &mut Viewer, &Picture)) {
    let display = Display::start();
    let mut args = vec![FIGURE_MESH, FIGURE_MOTION];
    args.extend_from_slice(extra);
    let mut viewer = Viewer::start(&display, &args);
    let rest = viewer.settled();
    assert!(rest.lit_count() > 500, "the rest pose is drawn at start");
    check(&display, &mut viewer, &rest);
    viewer.quit_cleanly();
}

/// Presses `s` and waits for the first picture (the rest pose, the initial camera).
fn stop_and_expect_the_first_picture(viewer: &Viewer, rest: &Picture, after: &str) {
    viewer.key("s", 1);
    wait_for(
        &format!("s after {after} to bring back the first picture"),
        || (viewer.screenshot() == *rest).then_some(()),
    );
}

#[test]
fn p_plays_the_motion_by_the_clock_and_capital_p_pauses_it() {
    with_viewer(&[], |_, viewer, rest| {
        let title = viewer.title();
        for part in ["rest pose", "stopped", "linear", "wire"] {
            assert!(
                title.contains(part),
                "the first title shows {part}: {title}"
            );
        }
        viewer.key("p", 1);
        let title = viewer.title_with("playing 120 fps");
        assert!(
            title.contains("frame"),
            "playing, the title shows the frame: {title}"
        );
        let first = wait_for("p to leave the rest pose", || {
            let shot = viewer.screenshot();
            (shot != *rest).then_some(shot)
        });
        wait_for("the picture to change while playing", || {
            (viewer.screenshot() != first).then_some(())
        });
        let frame = wait_for("the title's frame to move on while playing", || {
            title_frame(&viewer.title()).filter(|&f| f > 0)
        });
        assert!(
            viewer.title().contains("ms"),
            "playing, the title shows the frame time: {}",
            viewer.title()
        );

        viewer.key("P", 1);
        let title = viewer.title_with("paused");
        let paused_at = title_frame(&title).expect("the paused title shows the frame");
        assert!(paused_at >= frame, "P pauses on a later frame: {title}");
        // Playing, two screenshots 150 ms apart differ (18 frames at 120 fps): settling is
        // the freeze.
        let paused = viewer.settled();
        assert_eq!(
            title_frame(&viewer.title()),
            Some(paused_at),
            "paused, the frame stays {paused_at}: {}",
            viewer.title()
        );

        // p goes on from the paused frame.
        viewer.key("p", 1);
        viewer.title_with("playing");
        wait_for("p to go on playing after P", || {
            (viewer.screenshot() != paused).then_some(())
        });
        let (resumed, count) = title_frames(&viewer.title()).expect("a frame in the title");
        assert!(
            (resumed + count - paused_at) % count < 120 * 2,
            "p after P goes on from frame {paused_at}: the title shows {resumed} of {count} soon after"
        );
        // `with_viewer` ends with q while playing: the frames in flight are torn down at once.
    });
}

#[test]
fn s_stops_and_shows_the_rest_pose_with_the_initial_camera() {
    with_viewer(&[], |_, viewer, rest| {
        viewer.key("p", 1);
        wait_for("p to leave the rest pose", || {
            (viewer.screenshot() != *rest).then_some(())
        });
        viewer.key("Right", 20);
        viewer.key("a", 1);
        stop_and_expect_the_first_picture(viewer, rest, "playing and moving the camera");
        let title = viewer.title_with("stopped");
        assert!(
            title.contains("rest pose"),
            "s shows the rest pose: {title}"
        );
    });
}

#[test]
fn the_viewer_starts_in_the_wire_frame_and_l_keys_switch_solid_and_wire() {
    with_viewer(&[], |_, viewer, rest| {
        // §6: white lines on black; with one sample (the viewer's default) nothing else.
        for p in rest.rgb.chunks_exact(3) {
            assert!(
                p == [0, 0, 0] || p == [255, 255, 255],
                "the viewer starts in the wire frame, white on black with 1 sample, found {p:?}"
            );
        }
        viewer.key("L", 1);
        viewer.title_with("solid");
        let solid = wait_for("L to draw the solid figure", || {
            let shot = viewer.screenshot();
            (shot != *rest && shot.grey_levels() > 8).then_some(shot)
        });
        assert!(
            solid.lit_count() > rest.lit_count(),
            "the solid figure fills its outline: {} lit pixels against the wire frame's {}",
            solid.lit_count(),
            rest.lit_count()
        );
        viewer.key("l", 1);
        viewer.title_with("wire");
        wait_for("l to bring back the wire frame", || {
            (viewer.screenshot() == *rest).then_some(())
        });
    });
}

#[test]
fn m_turns_multisampling_on_and_off() {
    with_viewer(&[], |_, viewer, rest| {
        assert_eq!(
            partly_covered(rest),
            0,
            "one sample: no partly covered pixel"
        );
        // §11: 4 samples, the lines anti-aliased (pixels partly covered: 64, 128, 191 of
        // white). The title changes at the key press, the picture once the multisampled
        // images are built and drawn: wait for both.
        viewer.key("m", 1);
        viewer.title_with("4× msaa");
        wait_for(
            "m to turn multisampling on: the wire frame showing over 200 partly covered pixels",
            || (partly_covered(&viewer.screenshot()) > 200).then_some(()),
        );
        viewer.key("m", 1);
        wait_for("m again to bring back the aliased wire frame", || {
            (viewer.screenshot() == *rest).then_some(())
        });
        assert!(
            !viewer.title().contains("msaa"),
            "the title drops msaa: {}",
            viewer.title()
        );
    });
}

#[test]
fn b_capital_b_and_capital_d_select_the_skinning_as_typed_characters() {
    with_viewer(&[], |_, viewer, _| {
        for (key, name) in [("B", "spherical"), ("D", "dq"), ("b", "linear")] {
            viewer.key(key, 1);
            viewer.title_with(name);
        }
        // Keys are typed characters: with Caps Lock on, the d key types D.
        viewer.key("Caps_Lock", 1);
        viewer.key("d", 1);
        viewer.title_with("dq");
        viewer.key("Caps_Lock", 1);
        viewer.key("b", 1);
        viewer.title_with("linear");
    });
}

/// Polls screenshots until `check` accepts one (returns `Ok`) and returns it; fails after
/// [`xvfb::PATIENCE`] with what `check` said of the last one.
fn wait_for_picture(
    viewer: &Viewer,
    what: &str,
    check: impl Fn(&Picture) -> Result<(), String>,
) -> Picture {
    let start = std::time::Instant::now();
    loop {
        let shot = viewer.screenshot();
        match check(&shot) {
            Ok(()) => return shot,
            Err(why) => assert!(
                start.elapsed() < xvfb::PATIENCE,
                "{what}: after {:?}, {why}",
                xvfb::PATIENCE
            ),
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

#[test]
fn camera_keys_move_and_turn_the_camera_in_its_own_frame() {
    with_viewer(&[], |_, viewer, rest| {
        let (x0, y0) = centre(rest, "rest");
        let (w0, h0) = extent(rest, "rest");
        // →: the camera moves +x, the figure left.
        viewer.key("Right", 20);
        wait_for_picture(viewer, "→ moves the figure left", |shot| {
            let (x, y) = centre(shot, "after →");
            (x < x0 - 3.0 && (y - y0).abs() < 2.0)
                .then_some(())
                .ok_or(format!("its centre went from ({x0},{y0}) to ({x},{y})"))
        });
        stop_and_expect_the_first_picture(viewer, rest, "→");
        // ↑: the camera moves +y, the figure down (larger row numbers).
        viewer.key("Up", 20);
        wait_for_picture(viewer, "↑ moves the figure down", |shot| {
            let (x, y) = centre(shot, "after ↑");
            (y > y0 + 3.0 && (x - x0).abs() < 2.0)
                .then_some(())
                .ok_or(format!("its centre went from ({x0},{y0}) to ({x},{y})"))
        });
        stop_and_expect_the_first_picture(viewer, rest, "↑");
        // i: forward, so larger; I: back, so smaller.
        viewer.key("i", 60);
        wait_for_picture(viewer, "i makes the figure larger", |shot| {
            (shot.lit_count() as f64 > 1.05 * rest.lit_count() as f64)
                .then_some(())
                .ok_or(format!(
                    "{} lit pixels, {} at rest",
                    shot.lit_count(),
                    rest.lit_count()
                ))
        });
        stop_and_expect_the_first_picture(viewer, rest, "i");
        viewer.key("I", 60);
        wait_for_picture(viewer, "I makes the figure smaller", |shot| {
            let (w, h) = extent(shot, "after I");
            (h < 0.97 * h0 && w < w0 + 2.0)
                .then_some(())
                .ok_or(format!("{w0}×{h0} became {w}×{h}"))
        });
        stop_and_expect_the_first_picture(viewer, rest, "I");
        // a: the camera turns 10° about its y (to the right): the figure pans left.
        viewer.key("a", 1);
        wait_for_picture(viewer, "a pans: the figure moves left", |shot| {
            let (x, y) = centre(shot, "after a");
            (x < x0 - 30.0 && (y - y0).abs() < 0.5 * (x0 - x))
                .then_some(())
                .ok_or(format!("its centre went from ({x0},{y0}) to ({x},{y})"))
        });
        stop_and_expect_the_first_picture(viewer, rest, "a");
        // c: the camera rolls −10° (clockwise) about its z, which looks out of the screen, so
        // the picture turns counter-clockwise about its middle: the top of the head, above the
        // middle, moves left by about a sixth of its height above it.
        let head = top_column(rest, "rest");
        viewer.key("c", 1);
        wait_for_picture(
            viewer,
            "c turns the picture counter-clockwise: the top of the head moves left",
            |shot| {
                let moved = head - top_column(shot, "after c");
                (moved > 0.05 * h0)
                    .then_some(())
                    .ok_or(format!("it moved {moved} pixels (the figure is {h0} tall)"))
            },
        );
        stop_and_expect_the_first_picture(viewer, rest, "c");
    });
}

#[test]
fn the_mouse_drag_orbits_and_the_wheel_zooms() {
    with_viewer(&[], |display, viewer, rest| {
        let window = viewer.window.clone();
        display.tool(
            "xdotool",
            &[
                "mousemove",
                "--window",
                &window,
                "400",
                "300",
                "mousedown",
                "1",
            ],
        );
        display.tool(
            "xdotool",
            &[
                "mousemove",
                "--window",
                &window,
                "460",
                "300",
                "mouseup",
                "1",
            ],
        );
        let orbited = wait_for("dragging with the left button to orbit the camera", || {
            let shot = viewer.screenshot();
            (shot != *rest).then_some(shot)
        });
        assert!(
            orbited.lit_count() > 500,
            "the orbited figure is still in view"
        );
        stop_and_expect_the_first_picture(viewer, rest, "the drag");
        // The pointer is over the window: three notches of the wheel towards the figure.
        display.tool("xdotool", &["click", "--repeat", "3", "4"]);
        let zoomed = wait_for("the wheel to zoom in", || {
            let shot = viewer.screenshot();
            (shot.lit_count() as f64 > 1.1 * rest.lit_count() as f64).then_some(shot)
        });
        assert!(
            zoomed.lit_bounds().is_some(),
            "the zoomed figure is in the window"
        );
    });
}

#[test]
fn w_writes_and_lists_the_files_that_write_writes() {
    let out_dir = scratch_dir("window-keys-w");
    let out_text = out_dir.to_str().expect("UTF-8 scratch path");
    with_viewer(&["--out-dir", out_text], |_, viewer, _| {
        viewer.key("w", 1);
        let mut listed = Vec::new();
        wait_for("w to list seven files", || {
            while let Ok(line) = viewer.stdout.try_recv() {
                listed.push(line);
            }
            (listed.len() >= 7).then_some(())
        });
        let expected: Vec<String> = common::SECTION5_FILES
            .iter()
            .map(|name| out_dir.join(name).display().to_string())
            .collect();
        assert_eq!(listed, expected, "w lists the §5 files in order");
    });
    // The same files, byte for byte, as --write makes of the same input.
    let reference = scratch_dir("window-keys-w-reference");
    let reference_text = reference.to_str().expect("UTF-8 scratch path");
    run_ok(&[
        FIGURE_MESH,
        FIGURE_MOTION,
        "--write",
        "--quiet",
        "--out-dir",
        reference_text,
    ]);
    for name in common::SECTION5_FILES {
        let written =
            std::fs::read(out_dir.join(name)).unwrap_or_else(|e| panic!("w wrote {name}: {e}"));
        let expected = std::fs::read(reference.join(name)).expect("--write wrote it");
        assert!(
            written == expected,
            "{name} from w differs from --write's ({} against {} bytes)",
            written.len(),
            expected.len()
        );
    }
}

#[test]
fn a_hidden_window_keeps_playing_and_draws_again_when_shown() {
    with_viewer(&[], |display, viewer, _| {
        viewer.key("p", 1);
        let playing = viewer.title_with("playing");
        display.tool("xdotool", &["windowunmap", "--sync", &viewer.window]);
        let hidden_at = title_frame(&viewer.title());
        wait_for("the motion to go on while the window is hidden", || {
            let now = title_frame(&viewer.title());
            (now.is_some() && now != hidden_at).then_some(())
        });
        assert!(
            viewer.is_running(),
            "the viewer survives being hidden ({playing})"
        );
        display.tool("xdotool", &["windowmap", "--sync", &viewer.window]);
        display.tool("xdotool", &["windowfocus", "--sync", &viewer.window]);
        let first = wait_for("the shown window to draw the figure", || {
            let shot = viewer.screenshot();
            (shot.lit_count() > 200).then_some(shot)
        });
        wait_for("the shown window to keep drawing the motion", || {
            let shot = viewer.screenshot();
            (shot.lit_count() > 200 && shot != first).then_some(())
        });
        viewer.key("P", 1);
        viewer.title_with("paused");
    });
}

#[test]
fn a_resized_window_keeps_the_whole_figure_its_shape_and_multisampling() {
    with_viewer(&[], |display, viewer, rest| {
        let (w0, h0) = extent(rest, "rest");
        // Multisampling on, so that its images are rebuilt with the swapchain.
        viewer.key("m", 1);
        viewer.title_with("msaa");
        wait_for("m to turn multisampling on before the resize", || {
            (partly_covered(&viewer.screenshot()) > 200).then_some(())
        });
        display.tool("xdotool", &["windowsize", &viewer.window, "500", "700"]);
        // X reports the new size before the viewer has drawn at it: the first screenshots may
        // still hold the old 800×600 picture, cut to 500 wide. Nothing is lost once it redraws.
        let resized = wait_for(
            "the window to redraw at 500x700, anti-aliased, with the whole figure inside",
            || {
                let shot = viewer.screenshot();
                let inside = shot
                    .lit_bounds()
                    .is_some_and(|(x0, y0, x1, y1)| x0 > 0 && y0 > 0 && x1 < 499 && y1 < 699);
                (shot.width == 500 && shot.height == 700 && inside && partly_covered(&shot) > 100)
                    .then_some(shot)
            },
        );
        // A narrower window keeps the horizontal field of view: the figure is scaled, not
        // stretched.
        let (w, h) = extent(&resized, "after the resize");
        let (before, after) = (h0 / w0, h / w);
        assert!(
            (after - before).abs() < 0.05 * before + 2.0 / w,
            "the picture keeps its aspect ratio: the figure {w0}×{h0} became {w}×{h}"
        );
        assert!(
            w < w0,
            "the narrower window shows the figure smaller: {w0} to {w} wide"
        );
    });
}
