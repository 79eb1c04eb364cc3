//! `--render` on lavapipe with `--validate` (SPEC §6, §9, §11): rest-pose pictures of
//! person-tiny and of the project's default figure (`assets/`, no course data needed) against
//! reference images, what the pictures must look like (black background, grey/white figure,
//! shading, lines, anti-aliased edges), the framing over a whole motion, and the errors.
//!
//! Reference images: `tests/reference/*.png`, drawn with `--render`'s default of 4 samples per
//! pixel (§11). To regenerate them after an intended change of the picture, run with
//! `PERSONVIEWER_BLESS=1` and look at them before committing.

mod picture;

use std::path::{Path, PathBuf};

use personviewer::render::offscreen::HeadlessRenderer;
use picture::{
    run_ok, run_program, scratch_dir, Picture, FIGURE_MESH, FIGURE_MOTION, MESH_SMALL, MESH_TINY,
    MOTION,
};

/// A pixel counts as different when a channel differs by more than this…
const CHANNEL_TOLERANCE: u8 = 24;
/// …and a picture as different when more than this fraction of its pixels do: rasterisers
/// may place an edge pixel or a line differently (another driver, another lavapipe), but the
/// figure must stay where it is, as large and as lit.
const PIXEL_FRACTION_TOLERANCE: f64 = 0.005;

/// A mesh and motion to draw, and the first word of their pictures' names.
struct Figure {
    name: &'static str,
    mesh: &'static str,
    motion: &'static str,
}

const TINY: Figure = Figure {
    name: "tiny",
    mesh: MESH_TINY,
    motion: MOTION,
};

const DEFAULT_FIGURE: Figure = Figure {
    name: "figure",
    mesh: FIGURE_MESH,
    motion: FIGURE_MOTION,
};

/// The rest pose drawn by `--render --validate` with `extra` options.
fn render_rest(figure: &Figure, mode: &str, size: &str, extra: &[&str], dir: &Path) -> Picture {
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

fn compare_with_reference(actual: &Picture, name: &str) {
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
fn assert_white_on_black(picture: &Picture, what: &str) {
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
fn coverage_grey(k: usize, samples: usize) -> u8 {
    (255.0 * k as f64 / samples as f64).round() as u8
}

/// Pixels of `picture` (white lines on black) that are not a coverage of `samples` samples
/// (within 1 for the resolve's rounding), with one example.
fn off_coverage_pixels(picture: &Picture, samples: usize) -> (usize, Option<[u8; 3]>) {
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
fn check_rest_solid(figure: &Figure) {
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
fn check_rest_wire(figure: &Figure) {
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

#[test]
fn rest_pose_solid_matches_the_reference_and_is_shaded() {
    check_rest_solid(&TINY);
}

#[test]
fn rest_pose_wire_matches_the_reference_and_is_lines() {
    check_rest_wire(&TINY);
}

#[test]
fn default_figure_rest_pose_solid_matches_the_reference_and_is_shaded() {
    check_rest_solid(&DEFAULT_FIGURE);
}

#[test]
fn default_figure_rest_pose_wire_matches_the_reference_and_is_lines() {
    check_rest_wire(&DEFAULT_FIGURE);
}

/// Pixels whose 3×3 neighbourhood holds both figure and background: the silhouette, one
/// pixel either side of it.
fn silhouette(picture: &Picture) -> Vec<bool> {
    let (w, h) = (picture.width, picture.height);
    let mut edge = vec![false; w * h];
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let lit = (y - 1..=y + 1)
                .flat_map(|v| (x - 1..=x + 1).map(move |u| (u, v)))
                .filter(|&(u, v)| picture.is_lit(u, v))
                .count();
            edge[y * w + x] = lit > 0 && lit < 9;
        }
    }
    edge
}

/// §11: 4 samples per pixel anti-alias the lines and the silhouette; 1 sample does not.
#[test]
fn multisampling_smooths_the_lines_and_the_silhouette() {
    let dir = scratch_dir("multisampling");
    let draw = |mode: &str, samples: &str| {
        render_rest(
            &DEFAULT_FIGURE,
            mode,
            "800x600",
            &["--samples", samples],
            &dir,
        )
    };
    let (wire_1, wire_4) = (draw("wire", "1"), draw("wire", "4"));
    let (off, example) = off_coverage_pixels(&wire_1, 1);
    assert_eq!(
        off, 0,
        "with 1 sample a pixel is in a line (white) or not (black), found {off} others such \
         as {example:?}"
    );
    // With 4, many pixels of the lines are partly covered, at each of the three partial
    // levels: a line crossing a pixel row at a slant covers 1, 2, then 3 of its samples. The
    // mesh is dense at this size (its lines a pixel or two apart), so most pixels inside the
    // figure are covered whole by several lines; the partial ones lie mostly along the
    // outline and in the sparser parts. Measured on lavapipe: 3%, 8% and 19% of the lit
    // pixels at 64, 128 and 191, 30% in all; the bounds are a third to a half of that.
    let histogram = wire_4.grey_histogram();
    let lit = wire_4.lit_count();
    let partial: Vec<usize> = (1..4)
        .map(|k| {
            let g = usize::from(coverage_grey(k, 4));
            histogram[g - 1..=g + 1].iter().sum()
        })
        .collect();
    for (k, &count) in (1..4).zip(&partial) {
        assert!(
            count as f64 > 0.01 * lit as f64,
            "with 4 samples, lines cover {k} of 4 samples of many pixels (grey {}): found \
             {count} of {lit} lit pixels",
            coverage_grey(k, 4)
        );
    }
    let total: usize = partial.iter().sum();
    assert!(
        total as f64 > 0.15 * lit as f64,
        "with 4 samples, much of the wire frame is partly covered pixels: {total} of {lit}"
    );
    // The same figure in the same place: anti-aliasing moves no edge by a pixel.
    let (bounds_1, bounds_4) = (wire_1.lit_bounds(), wire_4.lit_bounds());
    let (Some(b1), Some(b4)) = (bounds_1, bounds_4) else {
        panic!("both wire frames are drawn: {bounds_1:?}, {bounds_4:?}");
    };
    let moved = [b1.0.abs_diff(b4.0), b1.1.abs_diff(b4.1)]
        .into_iter()
        .chain([b1.2.abs_diff(b4.2), b1.3.abs_diff(b4.3)])
        .max()
        .unwrap_or(0);
    assert!(
        moved <= 1,
        "the figure's box is the same with 1 and 4 samples within a pixel: {b1:?}, {b4:?}"
    );

    // Solid: multisampling changes the silhouette (its pixels blend figure and background)
    // and leaves the shading inside alone (shaded once per pixel, at its centre, as with 1
    // sample). The light is at the eye, so the silhouette is dark (about 80 of 255, down to
    // the ambient 31 where the surface turns away): a pixel a quarter covered changes by a
    // quarter of that, hence the small threshold, still above the shading's rounding. Half
    // the silhouette band (3 pixels wide) lies fully inside or outside and stays as it is;
    // measured on lavapipe, 36% of it changes, and 9 pixels off it (where an arm passes in
    // front of the body, an edge against the figure, not the background).
    const CHANGE: u8 = 4;
    let (solid_1, solid_4) = (draw("solid", "1"), draw("solid", "4"));
    let edge = silhouette(&solid_1);
    let edge_count = edge.iter().filter(|&&e| e).count();
    let (mut changed_on_edge, mut changed_inside) = (0usize, 0usize);
    for (k, (a, b)) in solid_1
        .rgb
        .chunks_exact(3)
        .zip(solid_4.rgb.chunks_exact(3))
        .enumerate()
    {
        if a[0].abs_diff(b[0]) > CHANGE {
            if edge[k] {
                changed_on_edge += 1;
            } else {
                changed_inside += 1;
            }
        }
    }
    assert!(
        changed_on_edge as f64 > 0.2 * edge_count as f64,
        "with 4 samples the silhouette is smoothed: only {changed_on_edge} of its \
         {edge_count} pixels changed by more than {CHANGE}"
    );
    assert!(
        (changed_inside as f64) < 0.05 * changed_on_edge as f64,
        "multisampling changes the edges, not the shading inside: {changed_inside} pixels \
         off the silhouette changed by more than {CHANGE}, {changed_on_edge} on it"
    );
}

/// §11: the renderer draws with the most samples the device offers up to the request
/// (lavapipe offers 1 and 4), and runs clean under the validation layer with each.
#[test]
fn the_sample_count_is_the_most_the_device_offers_up_to_the_request() {
    let mut device = String::new();
    let mut chosen = Vec::new();
    for requested in [1, 2, 4, 8] {
        let renderer =
            HeadlessRenderer::new(true, (32, 32), requested, 3, 0, &[[0, 1, 2]], &[[0, 1]])
                .unwrap_or_else(|e| panic!("a renderer asking {requested} samples: {e}"));
        device = renderer.device_name().to_string();
        chosen.push((requested, renderer.samples()));
    }
    assert_eq!(chosen[0], (1, 1), "asking 1 sample gives 1");
    for &(requested, samples) in &chosen {
        assert!(
            samples <= requested && samples.is_power_of_two(),
            "asking {requested} gives a power of two no larger: {chosen:?}"
        );
    }
    assert!(
        chosen.windows(2).all(|pair| pair[0].1 <= pair[1].1),
        "asking more never gives fewer: {chosen:?}"
    );
    if device.starts_with("llvmpipe") {
        assert_eq!(
            chosen,
            vec![(1, 1), (2, 1), (4, 4), (8, 4)],
            "lavapipe offers 1 and 4 samples"
        );
    }
    assert!(
        !personviewer::render::core::validation_error_reported(),
        "the validation layer reported an error (stderr has it)"
    );
}

/// §6: the initial camera keeps the whole figure in view in every frame of the motion, as
/// large as that allows. person-small + rundive travels about 60 units while 15 tall.
#[test]
fn every_frame_of_the_motion_is_framed() {
    let dir = scratch_dir("framing");
    let pattern = dir.join("frame-{}.png");
    let output = run_ok(&[
        MESH_SMALL,
        MOTION,
        "--render",
        pattern.to_str().expect("UTF-8 scratch path"),
        "--frames",
        "0:427:10",
        "--validate",
    ]);
    let listed = String::from_utf8_lossy(&output.stdout);
    assert_eq!(
        listed.lines().count(),
        43,
        "one picture per frame 0, 10, …, 420:\n{listed}"
    );
    for frame in (0..427).step_by(10) {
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
    }
}

#[test]
fn frames_beyond_the_motion_are_refused() {
    let dir = scratch_dir("beyond");
    let file = dir.join("x.png");
    let file = file.to_str().expect("UTF-8 scratch path");
    // Frames the motion does not have are refused as soon as it is read, before the rig: so
    // without --quiet not even person-tiny's note on its blind pieces, which follows the rig,
    // comes first. (The missing {} is found later, hence --quiet there.)
    for (extra, expected) in [
        (vec!["--frame", "427"], "beyond the motion"),
        (vec!["--frames", "400:440:10"], "beyond the motion"),
        (vec!["--frames", "10:10:1"], "selects no frame"),
        (vec!["--frames", "0:20:10", "--quiet"], "{}"),
    ] {
        let mut args = vec![MESH_TINY, MOTION, "--render", file];
        args.extend(&extra);
        let output = run_program(&args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{extra:?} exits 2:\n{stderr}"
        );
        assert_eq!(
            stderr.lines().count(),
            1,
            "{extra:?}: one line on stderr:\n{stderr}"
        );
        assert!(
            stderr.starts_with("personviewer: ") && stderr.contains(expected),
            "{extra:?}: the message should say '{expected}', got: {stderr}"
        );
        assert!(
            !Path::new(file).exists(),
            "{extra:?}: no picture is written"
        );
    }
}

/// §8: no Vulkan driver at all (the loader pointed at none): one line naming the package.
#[test]
fn no_vulkan_device_is_one_line_naming_the_package() {
    let dir = scratch_dir("no-device");
    let file = dir.join("x.png");
    let output = std::process::Command::new(picture::BINARY)
        .args([MESH_TINY, MOTION, "--render"])
        .arg(&file)
        .arg("--quiet")
        .env("VK_DRIVER_FILES", dir.join("no-such-driver.json"))
        .env("VK_ICD_FILENAMES", dir.join("no-such-driver.json"))
        .output()
        .expect("the personviewer binary runs");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(
        output.status.code(),
        Some(2),
        "no device exits 2:\n{stderr}"
    );
    assert_eq!(
        stderr.trim_end(),
        "personviewer: no Vulkan device found; install a Vulkan driver (Debian: mesa-vulkan-drivers provides lavapipe)",
        "the one line of §8"
    );
    assert!(!file.exists(), "no picture is written");
}
