//! Checks of `--render` pictures shared by `render_headless.rs` (the project's own figure) and
//! the course suite (person-tiny, person-small): the rest pose against its reference image and
//! what it must look like, the framing over a whole motion, and frames the motion lacks.
#![allow(dead_code)] // each test crate uses its own subset

use std::path::{Path, PathBuf};

use crate::common::one_line_failure;
use crate::picture::{run_ok, run_program, scratch_dir, Picture};

/// A pixel counts as different when a channel differs by more than this…
pub const CHANNEL_TOLERANCE: u8 = 24;
/// …and a picture as different when more than this fraction of its pixels do: rasterisers
/// may place an edge pixel or a line differently (another driver, another lavapipe), but the
/// figure must stay where it is, as large and as lit.
pub const PIXEL_FRACTION_TOLERANCE: f64 = 0.005;

/// A mesh and motion to draw, and the first word of their pictures' names.
pub struct Figure {
    pub name: &'static str,
    pub mesh: &'static str,
    pub motion: &'static str,
}

/// The rest pose drawn by `--render --validate` with `extra` options.
pub fn render_rest(figure: &Figure, mode: &str, size: &str, extra: &[&str], dir: &Path) -> Picture {
    let file = dir.join(format!(
        "{}-rest-{mode}-{size}{}.png",
        figure.name,
        extra.join("")
    ));
    let file_text = file.to_str().expect("UTF-8 scratch path");
    let mut args = vec![
        figure.mesh,
        figure.motion,
        "--render",
        file_text,
        "--mode",
        mode,
        "--size",
        size,
        "--validate",
        "--quiet",
    ];
    args.extend(extra);
    let output = run_ok(&args);
    assert!(
        output.stdout.is_empty(),
        "--quiet prints nothing, got {}",
        String::from_utf8_lossy(&output.stdout)
    );
    Picture::read(&file)
}

pub fn compare_with_reference(actual: &Picture, name: &str) {
    let reference_path =
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference")).join(name);
    if std::env::var_os("PERSONVIEWER_BLESS").is_some() {
        actual.write(&reference_path);
        return;
    }
    let reference = Picture::read(&reference_path);
    let differing = actual.differing_pixels(&reference, CHANNEL_TOLERANCE);
    let allowed = (PIXEL_FRACTION_TOLERANCE * (actual.width * actual.height) as f64) as usize;
    if differing > allowed {
        let dir = scratch_dir(&format!("failed-{name}"));
        actual.write(&dir.join(format!("actual-{name}")));
        actual
            .difference(&reference)
            .write(&dir.join(format!("difference-{name}")));
        panic!(
            "{name}: {differing} pixels differ from {} by more than {CHANNEL_TOLERANCE} \
             (allowed {allowed}); actual and difference images are in {}",
            reference_path.display(),
            dir.display()
        );
    }
}

/// Every pixel black or grey (r = g = b within rounding: multisampling averages greys into
/// greys, so anti-aliased edges keep this), and the border black.
pub fn assert_white_on_black(picture: &Picture, what: &str) {
    for y in 0..picture.height {
        for x in 0..picture.width {
            let [r, g, b] = picture.pixel(x, y);
            assert!(
                r.abs_diff(g) <= 1 && g.abs_diff(b) <= 1,
                "{what}: pixel ({x},{y}) is ({r},{g},{b}), expected black, grey or white"
            );
        }
    }
    // The figure is framed with a margin: the whole border is background, and black.
    for x in 0..picture.width {
        for y in [0, picture.height - 1] {
            assert_eq!(
                picture.pixel(x, y),
                [0, 0, 0],
                "{what}: border pixel ({x},{y}) is black"
            );
        }
    }
    for y in 0..picture.height {
        for x in [0, picture.width - 1] {
            assert_eq!(
                picture.pixel(x, y),
                [0, 0, 0],
                "{what}: border pixel ({x},{y}) is black"
            );
        }
    }
    assert!(picture.lit_count() > 500, "{what}: the figure is drawn");
}

/// The grey of a pixel that `k` of `samples` samples cover with white (unlit lines), as the
/// resolve's average rounds it: 0, 64, 128, 191, 255 for 4 samples.
pub fn coverage_grey(k: usize, samples: usize) -> u8 {
    (255.0 * k as f64 / samples as f64).round() as u8
}

/// Pixels of `picture` (white lines on black) that are not a coverage of `samples` samples
/// (within 1 for the resolve's rounding), with one example.
pub fn off_coverage_pixels(picture: &Picture, samples: usize) -> (usize, Option<[u8; 3]>) {
    let levels: Vec<u8> = (0..=samples).map(|k| coverage_grey(k, samples)).collect();
    let mut off = (0, None);
    for p in picture.rgb.chunks_exact(3) {
        if !levels.iter().any(|&l| p[0].abs_diff(l) <= 1) {
            off.0 += 1;
            off.1.get_or_insert([p[0], p[1], p[2]]);
        }
    }
    off
}

/// The solid rest pose: grey on black, smoothly shaded, as the reference.
pub fn check_rest_solid(figure: &Figure) {
    let dir = scratch_dir(&format!("{}-rest-solid", figure.name));
    let solid = render_rest(figure, "solid", "640x480", &[], &dir);
    assert_white_on_black(&solid, "solid");
    let levels = solid.grey_levels();
    assert!(
        levels > 40,
        "a smoothly shaded figure shows many grey levels, found {levels}"
    );
    compare_with_reference(&solid, &format!("{}-rest-solid.png", figure.name));
}

/// The wire rest pose: white lines (anti-aliased: each pixel the white of the samples its
/// lines cover) with holes between them, spanning the figure, as the reference.
pub fn check_rest_wire(figure: &Figure) {
    let dir = scratch_dir(&format!("{}-rest-wire", figure.name));
    let picture = render_rest(figure, "wire", "640x480", &[], &dir);
    assert_white_on_black(&picture, "wire");
    // Lines are unlit white: with 4 samples (lavapipe offers them) a pixel is white times the
    // fraction of its samples the lines cover, and nothing in between (1 or 2 samples, on a
    // device with fewer, give a subset of these levels).
    let (off, example) = off_coverage_pixels(&picture, 4);
    assert_eq!(
        off, 0,
        "wire frame pixels are white lines covering 0 to 4 of 4 samples (0, 64, 128, 191, 255), \
         found {off} others such as {example:?}"
    );
    // Lines leave holes: over the pixels the solid figure covers, the wire frame's light is
    // well below a filled figure's. Measured as the mean coverage (grey / 255), which
    // multisampling keeps: it spreads a line's light over more pixels without adding any.
    // Large pictures, so that the figure (small: the camera frames the whole motion) is many
    // pixels across its mesh's edges.
    let solid = render_rest(figure, "solid", "2000x1500", &[], &dir);
    let wire = render_rest(figure, "wire", "2000x1500", &[], &dir);
    let covered = (0..solid.height)
        .flat_map(|y| (0..solid.width).map(move |x| (x, y)))
        .filter(|&(x, y)| solid.is_lit(x, y));
    let (mut inside, mut light) = (0usize, 0.0);
    for (x, y) in covered {
        inside += 1;
        light += f64::from(wire.pixel(x, y)[0]) / 255.0;
    }
    let coverage = light / inside as f64;
    assert!(
        coverage < 0.8,
        "the wire frame shows lines, not a filled figure: over the {inside} pixels the solid \
         figure covers, its mean coverage is {coverage:.3} (a filled figure's is 1)"
    );
    assert_eq!(
        wire.lit_bounds().map(|(x0, _, x1, _)| x1 - x0 > 50),
        Some(true),
        "the wire frame spans the figure"
    );
    // The reference is the large picture: its lines are apart, so a changed line shows.
    compare_with_reference(&wire, &format!("{}-rest-wire.png", figure.name));
}

/// §6: the initial camera keeps the whole figure in view in every frame of the motion, as
/// large as that allows: `mesh` + `motion` (of `frames` frames) drawn at every `step`-th frame.
pub fn check_every_frame_is_framed(mesh: &str, motion: &str, frames: usize, step: usize) {
    let dir = scratch_dir(&format!("framing-{frames}-{step}"));
    let pattern = dir.join("frame-{}.png");
    let range = format!("0:{frames}:{step}");
    let output = run_ok(&[
        mesh,
        motion,
        "--render",
        pattern.to_str().expect("UTF-8 scratch path"),
        "--frames",
        &range,
        "--validate",
    ]);
    let listed = String::from_utf8_lossy(&output.stdout);
    assert_eq!(
        listed.lines().count(),
        frames.div_ceil(step),
        "one picture per frame 0, {step}, … below {frames}:\n{listed}"
    );
    // The union of the figure's boxes over the frames: the whole motion's extent.
    let mut motion_box = (usize::MAX, usize::MAX, 0, 0);
    for frame in (0..frames).step_by(step) {
        let path = dir.join(format!("frame-{frame}.png"));
        let picture = Picture::read(&path);
        assert_eq!(
            (picture.width, picture.height),
            (800, 600),
            "default size 800x600"
        );
        let (x0, y0, x1, y1) = picture
            .lit_bounds()
            .unwrap_or_else(|| panic!("frame {frame}: the figure is not in the picture"));
        assert!(
            x0 > 0 && y0 > 0 && x1 < picture.width - 1 && y1 < picture.height - 1,
            "frame {frame}: the figure touches the border, box ({x0},{y0})–({x1},{y1})"
        );
        let larger = (x1 - x0 + 1).max(y1 - y0 + 1) as f64;
        assert!(
            larger >= 0.15 * picture.height as f64,
            "frame {frame}: the figure is too small, its box's larger side is {larger} px of {}",
            picture.height
        );
        motion_box = (
            motion_box.0.min(x0),
            motion_box.1.min(y0),
            motion_box.2.max(x1),
            motion_box.3.max(y1),
        );
    }
    // As large as the whole motion allows: it fills the picture on one axis but for the margin.
    let (x0, y0, x1, y1) = motion_box;
    let fill = ((x1 - x0 + 1) as f64 / 800.0).max((y1 - y0 + 1) as f64 / 600.0);
    assert!(
        fill >= 0.7,
        "the motion's figures together span only {fill:.2} of the picture on their longer \
         axis, box ({x0},{y0})–({x1},{y1}): the camera is farther than the motion needs"
    );
}

/// Frames that `motion` (of `frames` frames) does not have, an empty range, and a sequence
/// without `{}` in its file name: exit 2, one line, no picture. `mesh` should have a piece
/// that sees no bone, so that the rig would print a note before a late refusal.
pub fn check_frames_beyond_the_motion_are_refused(mesh: &str, motion: &str, frames: usize) {
    let dir = scratch_dir(&format!("beyond-{frames}"));
    let file = dir.join("x.png");
    let file = file.to_str().expect("UTF-8 scratch path");
    let (past, across) = (
        frames.to_string(),
        format!("{}:{}:10", frames - 27, frames + 13),
    );
    // Frames the motion does not have are refused as soon as it is read, before the rig: so
    // without --quiet not even the note on the mesh's blind pieces, which follows the rig,
    // comes first. (The missing {} is found later, hence --quiet there.)
    for (extra, expected) in [
        (vec!["--frame", past.as_str()], "beyond the motion"),
        (vec!["--frames", across.as_str()], "beyond the motion"),
        (vec!["--frames", "10:10:1"], "selects no frame"),
        (vec!["--frames", "0:20:10", "--quiet"], "{}"),
    ] {
        let mut args = vec![mesh, motion, "--render", file];
        args.extend(&extra);
        let line = one_line_failure(&run_program(&args), &format!("{extra:?}"));
        assert!(
            line.contains(expected),
            "{extra:?}: the message should say '{expected}', got: {line}"
        );
        assert!(
            !Path::new(file).exists(),
            "{extra:?}: no picture is written"
        );
    }
}
