//! `--render` on lavapipe with `--validate` (SPEC §6, §9): rest-pose pictures of person-tiny
//! against reference images, what the pictures must look like (black background, grey/white
//! figure, shading, lines), the framing over a whole motion, and the errors.
//!
//! Reference images: `tests/reference/*.png`. To regenerate them after an intended change of
//! the picture, run with `PERSONVIEWER_BLESS=1` and look at them before committing.

mod picture;

use std::path::{Path, PathBuf};

use picture::{run_ok, run_program, scratch_dir, Picture, MESH_SMALL, MESH_TINY, MOTION};

/// A pixel counts as different when a channel differs by more than this…
const CHANNEL_TOLERANCE: u8 = 24;
/// …and a picture as different when more than this fraction of its pixels do: rasterisers
/// may place an edge pixel or a line differently (another driver, another lavapipe), but the
/// figure must stay where it is, as large and as lit.
const PIXEL_FRACTION_TOLERANCE: f64 = 0.005;

fn render_rest(mode: &str, dir: &Path) -> Picture {
    render_rest_at(mode, "640x480", dir)
}

fn render_rest_at(mode: &str, size: &str, dir: &Path) -> Picture {
    let file = dir.join(format!("tiny-rest-{mode}-{size}.png"));
    let file_text = file.to_str().expect("UTF-8 scratch path");
    let output = run_ok(&[
        MESH_TINY,
        MOTION,
        "--render",
        file_text,
        "--mode",
        mode,
        "--size",
        size,
        "--validate",
        "--quiet",
    ]);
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

/// Every pixel black or grey (r = g = b within rounding), and the border black.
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

#[test]
fn rest_pose_solid_matches_the_reference_and_is_shaded() {
    let dir = scratch_dir("rest-solid");
    let solid = render_rest("solid", &dir);
    assert_white_on_black(&solid, "solid");
    let levels = solid.grey_levels();
    assert!(
        levels > 40,
        "a smoothly shaded figure shows many grey levels, found {levels}"
    );
    compare_with_reference(&solid, "tiny-rest-solid.png");
}

#[test]
fn rest_pose_wire_matches_the_reference_and_is_lines() {
    let dir = scratch_dir("rest-wire");
    let wire = render_rest("wire", &dir);
    assert_white_on_black(&wire, "wire");
    for p in wire.rgb.chunks_exact(3) {
        assert!(
            p == [0, 0, 0] || p == [255, 255, 255],
            "wire frame pixels are black or white lines, found {p:?}"
        );
    }
    // Lines leave holes: of the pixels the solid figure covers, the wire frame leaves a good
    // part black (a filled figure would leave none). Large pictures, so that the figure
    // (small: the camera frames the whole run) is many pixels across its mesh's edges.
    let solid = render_rest_at("solid", "2000x1500", &dir);
    let wire = render_rest_at("wire", "2000x1500", &dir);
    let covered = (0..solid.height)
        .flat_map(|y| (0..solid.width).map(move |x| (x, y)))
        .filter(|&(x, y)| solid.is_lit(x, y));
    let (mut inside, mut holes) = (0usize, 0usize);
    for (x, y) in covered {
        inside += 1;
        holes += usize::from(!wire.is_lit(x, y));
    }
    assert!(
        holes as f64 > 0.2 * inside as f64,
        "the wire frame shows lines, not a filled figure: only {holes} of the {inside} pixels \
         the solid figure covers are black in it"
    );
    assert_eq!(
        wire.lit_bounds().map(|(x0, _, x1, _)| x1 - x0 > 50),
        Some(true),
        "the wire frame spans the figure"
    );
    compare_with_reference(&wire, "tiny-rest-wire.png");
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
