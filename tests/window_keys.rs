//! The real viewer window under Xvfb, driven by real key presses (xdotool, XTEST) with the
//! validation layer on (SPEC §6, §10, §11): playback, stop, draw modes, multisampling (`m`),
//! camera keys, `w`, resize and `q`, each checked on screenshots of the window (ImageMagick
//! `import`).
//!
//! Needs `Xvfb`, `xdotool` and `import` (the README's test command installs them); fails
//! with a message naming what is missing.

mod common;
mod picture;
mod xvfb;

use picture::{scratch_dir, Picture, FIGURE_MESH, FIGURE_MOTION};
use xvfb::{wait_for, Display, Viewer};

use std::time::Duration;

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

#[test]
fn the_window_obeys_the_keys_of_section_6() {
    let display = Display::start(200);
    let out_dir = scratch_dir("window-out");
    let out_text = out_dir.to_str().expect("UTF-8 scratch path");
    let mut viewer = Viewer::start(
        &display,
        &[FIGURE_MESH, FIGURE_MOTION, "--out-dir", out_text],
    );

    let rest = viewer.settled();
    assert!(rest.lit_count() > 500, "the rest pose is drawn at start");
    assert!(
        viewer.title().contains("rest pose"),
        "title: {}",
        viewer.title()
    );

    // p: the picture changes over time; P: it freezes.
    viewer.key("p", 1);
    std::thread::sleep(Duration::from_millis(300));
    let playing_a = viewer.screenshot();
    std::thread::sleep(Duration::from_millis(300));
    let playing_b = viewer.screenshot();
    assert!(
        playing_a != rest,
        "p starts the motion: the picture leaves the rest pose"
    );
    assert!(
        playing_a != playing_b,
        "while playing the picture changes over time"
    );
    let title = viewer.title();
    for part in ["frame", "linear", "wire", "ms"] {
        assert!(title.contains(part), "the title shows {part}: {title}");
    }
    viewer.key("P", 1);
    let paused = viewer.settled();
    std::thread::sleep(Duration::from_millis(400));
    assert!(viewer.screenshot() == paused, "P freezes the picture");
    assert!(
        viewer.title().contains("paused"),
        "title: {}",
        viewer.title()
    );

    // s: the first picture again (rest pose, initial camera).
    viewer.key("s", 1);
    wait_for("s to bring back the first picture", || {
        (viewer.screenshot() == rest).then_some(())
    });

    // The start is the wire frame of §6 (white lines only, one sample: black and white);
    // L: solid, l: the wire frame again.
    for p in rest.rgb.chunks_exact(3) {
        assert!(
            p == [0, 0, 0] || p == [255, 255, 255],
            "the viewer starts in the wire frame, white on black with 1 sample (its default), found {p:?}"
        );
    }
    viewer.key("L", 1);
    let solid = viewer.settled();
    assert!(solid != rest, "L switches to the solid figure");
    assert!(
        solid.grey_levels() > 8,
        "the solid figure is shaded: {} grey levels",
        solid.grey_levels()
    );
    viewer.key("l", 1);
    wait_for("l to bring back the wire frame", || {
        (viewer.screenshot() == rest).then_some(())
    });
    let wire = rest.clone();
    // m: 4 samples (§11), the lines anti-aliased (pixels partly covered: 64, 128, 191 of
    // white), the title says so; m again: 1 sample, the first wire picture again.
    viewer.key("m", 1);
    wait_for("m to show msaa in the title", || {
        viewer.title().contains("4× msaa").then_some(())
    });
    // The title changes at the key press, the picture once the multisampled images are
    // built and drawn: wait for the picture.
    wait_for(
        "m to turn multisampling on: the wire frame showing over 200 partly covered pixels",
        || (partly_covered(&viewer.screenshot()) > 200).then_some(()),
    );
    viewer.key("m", 1);
    wait_for("m again to bring back the aliased wire frame", || {
        (viewer.screenshot() == wire).then_some(())
    });
    assert!(
        !viewer.title().contains("msaa"),
        "the title drops msaa: {}",
        viewer.title()
    );

    // b/B/D: the skin mode in the title.
    for (key, name) in [("B", "spherical"), ("D", "dq"), ("b", "linear")] {
        viewer.key(key, 1);
        wait_for(&format!("{key} to show {name} in the title"), || {
            viewer.title().contains(name).then_some(())
        });
    }
    // Keys are typed characters: with Caps Lock on, the d key types D.
    viewer.key("Caps_Lock", 1);
    viewer.key("d", 1);
    wait_for("Caps Lock + d to select dual quaternions", || {
        viewer.title().contains("dq").then_some(())
    });
    viewer.key("Caps_Lock", 1);
    viewer.key("b", 1);
    wait_for("b to select linear again", || {
        viewer.title().contains("linear").then_some(())
    });

    let (x0, y0) = centre(&rest, "rest");
    // →: the camera moves +x, the figure left.
    viewer.key("Right", 20);
    let moved = viewer.settled();
    let (x, y) = centre(&moved, "after →");
    assert!(
        x < x0 - 3.0 && (y - y0).abs() < 2.0,
        "→ moves the figure left: ({x0},{y0}) to ({x},{y})"
    );
    viewer.key("s", 1);
    wait_for("s after →", || {
        (viewer.screenshot() == rest).then_some(())
    });
    // ↑: the camera moves +y, the figure down (larger row numbers).
    viewer.key("Up", 20);
    let moved = viewer.settled();
    let (x, y) = centre(&moved, "after ↑");
    assert!(
        y > y0 + 3.0 && (x - x0).abs() < 2.0,
        "↑ moves the figure down: ({x0},{y0}) to ({x},{y})"
    );
    viewer.key("s", 1);
    wait_for("s after ↑", || {
        (viewer.screenshot() == rest).then_some(())
    });
    // i: closer, so larger.
    viewer.key("i", 60);
    let closer = viewer.settled();
    assert!(
        closer.lit_count() as f64 > 1.05 * rest.lit_count() as f64,
        "i makes the figure larger: {} lit pixels, {} before",
        closer.lit_count(),
        rest.lit_count()
    );
    viewer.key("s", 1);
    wait_for("s after i", || (viewer.screenshot() == rest).then_some(()));
    // a: the camera turns 10° about its y (to the right): the figure pans left.
    viewer.key("a", 1);
    let panned = viewer.settled();
    let (x, y) = centre(&panned, "after a");
    assert!(
        x < x0 - 30.0 && (y - y0).abs() < 0.5 * (x0 - x),
        "a pans: the figure moves sideways, ({x0},{y0}) to ({x},{y})"
    );

    viewer.key("s", 1);
    wait_for("s after a", || (viewer.screenshot() == rest).then_some(()));

    // Mouse: a drag orbits (the picture changes), the wheel zooms in (the figure grows).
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
    let orbited = viewer.settled();
    assert!(
        orbited != rest,
        "dragging with the left button orbits the camera"
    );
    viewer.key("s", 1);
    wait_for("s after the drag", || {
        (viewer.screenshot() == rest).then_some(())
    });
    display.tool("xdotool", &["click", "--repeat", "3", "4"]);
    let zoomed = viewer.settled();
    assert!(
        zoomed.lit_count() as f64 > 1.1 * rest.lit_count() as f64,
        "the wheel zooms in: {} lit pixels, {} before",
        zoomed.lit_count(),
        rest.lit_count()
    );

    // w: the seven §5 files, listed on stdout.
    viewer.key("w", 1);
    let mut listed = Vec::new();
    wait_for("w to list seven files", || {
        while let Ok(line) = viewer.stdout.try_recv() {
            listed.push(line);
        }
        (listed.len() >= 7).then_some(())
    });
    for name in common::SECTION5_FILES {
        let path = out_dir.join(name);
        assert!(
            listed.iter().any(|l| l.ends_with(name)) && path.is_file(),
            "w writes and lists {name}; listed {listed:?}"
        );
    }

    // Hidden (unmapped) while playing, then shown again: it keeps drawing, without errors.
    viewer.key("p", 1);
    display.tool("xdotool", &["windowunmap", "--sync", &viewer.window]);
    std::thread::sleep(Duration::from_millis(300));
    display.tool("xdotool", &["windowmap", "--sync", &viewer.window]);
    display.tool("xdotool", &["windowfocus", "--sync", &viewer.window]);
    let first = viewer.screenshot();
    wait_for("the window to draw again after being hidden", || {
        std::thread::sleep(Duration::from_millis(100));
        let shot = viewer.screenshot();
        (shot.lit_count() > 200 && shot != first).then_some(())
    });
    assert!(viewer.is_running(), "the viewer survives being hidden");

    // Resizing keeps drawing, at the new size; with multisampling on, so that its images are
    // rebuilt with the swapchain.
    viewer.key("s", 1);
    viewer.key("m", 1);
    wait_for("m to turn multisampling on before the resize", || {
        viewer.title().contains("msaa").then_some(())
    });
    display.tool("xdotool", &["windowsize", &viewer.window, "500", "700"]);
    // X reports the new size before the viewer has drawn at it: the first screenshots may
    // still hold the old 800×600 picture, cut to 500 wide. Nothing is lost once it redraws.
    wait_for(
        "the window to redraw at 500x700 with the whole figure inside",
        || {
            let shot = viewer.screenshot();
            let inside = shot
                .lit_bounds()
                .is_some_and(|(x0, y0, x1, y1)| x0 > 0 && y0 > 0 && x1 < 499 && y1 < 699);
            (shot.width == 500 && shot.height == 700 && shot.lit_count() > 200 && inside)
                .then_some(())
        },
    );
    viewer.key("l", 1);
    let resized_wire = wait_for("the multisampled wire frame at 500x700", || {
        let shot = viewer.screenshot();
        (shot.width == 500 && partly_covered(&shot) > 100).then_some(shot)
    });
    assert!(
        resized_wire.lit_count() > 200,
        "the wire frame is drawn after the resize"
    );

    // q: exit status 0, and no validation error all along (teardown included).
    viewer.quit_cleanly();
}
