//! `--render` on lavapipe with `--validate` (spec §6, §9, §11): rest-pose pictures of the
//! project's default figure (`assets/`) against reference images, what the pictures must look
//! like (black background, grey/white figure, shading, lines, anti-aliased edges), the framing
//! over a whole motion, and the errors. (The checks: tests/render_check; person-tiny's and
//! person-small's pictures: tests/course/pictures.rs.)
//!
//! Reference images: `tests/reference/*.png`, drawn with `--render`'s default of 4 samples per
//! pixel (§11). To regenerate them after an intended change of the picture, run with
//! `PERSONVIEWER_BLESS=1` and look at them before committing.

mod common;
mod picture;
mod render_check;

use personviewer::figure::variants::{TextStyle, Variant};
use personviewer::render::figure::Geometry;
use personviewer::render::offscreen::HeadlessRenderer;
use picture::{scratch_dir, Picture, FIGURE_MESH, FIGURE_MOTION};
use render_check::{
    check_every_frame_is_framed, check_frames_beyond_the_motion_are_refused, check_rest_solid,
    check_rest_wire, coverage_grey, off_coverage_pixels, render_rest, Figure,
};

const DEFAULT_FIGURE: Figure = Figure {
    name: "figure",
    mesh: FIGURE_MESH,
    motion: FIGURE_MOTION,
};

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
        let triangle = Geometry {
            vertex_count: 3,
            bone_count: 0,
            triangles: &[[0, 1, 2]],
            edges: &[[0, 1]],
        };
        let renderer = HeadlessRenderer::new(true, (32, 32), requested, &triangle, None)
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

/// §8: a renderer that cannot be made (here: a figure whose vertex buffer no device has the
/// memory for, 24 bytes times 2^36 vertices) is an error, not a panic, and what its
/// constructor made before the failing step (instance, device, render pass, pipelines, the
/// picture's images and buffers) is destroyed again: the validation layer reports any object
/// still alive when the device is destroyed.
#[test]
fn a_renderer_that_cannot_be_made_leaves_no_vulkan_object_behind() {
    let too_large = Geometry {
        vertex_count: 1 << 36,
        bone_count: 0,
        triangles: &[[0, 1, 2]],
        edges: &[[0, 1]],
    };
    let made = HeadlessRenderer::new(true, (32, 32), 4, &too_large, None);
    let error = made
        .err()
        .expect("a vertex buffer of 1.5 TiB cannot be allocated");
    assert!(
        matches!(
            error,
            personviewer::error::Error::Allocation { .. }
                | personviewer::error::Error::Vulkan { .. }
        ),
        "an allocation or Vulkan error, not {error:?}"
    );
    assert!(
        !personviewer::render::core::validation_error_reported(),
        "the validation layer reported an error, such as an object left alive (stderr has it)"
    );
}

/// §6: the initial camera keeps the whole figure in view in every frame of the motion, as
/// large as that allows: the default figure over its 480 frames, every 20th.
#[test]
fn every_frame_of_the_motion_is_framed() {
    let frames = common::frames_line(std::path::Path::new(FIGURE_MOTION));
    check_every_frame_is_framed(FIGURE_MESH, FIGURE_MOTION, frames, 20);
}

#[test]
fn frames_beyond_the_motion_are_refused() {
    // The figure with a piece that sees no bone: the rig would note it before a late refusal.
    let input = common::TempDir::new("beyond-input");
    let blind = Variant {
        blind_piece: true,
        ..Variant::default()
    };
    let (mesh, motion) = common::write_figure(&input.0, "blind", blind, TextStyle::default());
    let frames = common::frames_line(&motion);
    let (mesh, motion) = (
        mesh.to_str().expect("UTF-8 path"),
        motion.to_str().expect("UTF-8 path"),
    );
    check_frames_beyond_the_motion_are_refused(mesh, motion, frames);
}

/// §8: no Vulkan driver at all (the loader pointed at none): one line naming the package.
#[test]
fn no_vulkan_device_is_one_line_naming_the_package() {
    let dir = scratch_dir("no-device");
    let file = dir.join("x.png");
    let output = std::process::Command::new(picture::BINARY)
        .args([FIGURE_MESH, FIGURE_MOTION, "--render"])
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
