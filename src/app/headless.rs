//! `--render FILE.png` (spec §9): the figure drawn offscreen, for the rest pose, one frame or
//! a range of frames, each written as a PNG atomically, with the initial camera of §6 or one
//! framed on the poses drawn (`--camera pose`, §14); with `--show` coloured by a bone's
//! weights (and a colour bar) or by visibility (§11); a character's solid figure with its
//! materials and textures unless `--look plain` (issue 24).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use glam::DVec3;
use rayon::prelude::*;

use crate::app::camera::{figure_up, Camera};
use crate::app::cli::{CameraChoice, Config, FrameSelection, LookChoice, RENDER_SAMPLES};
use crate::app::colour_bar::ColourBar;
use crate::app::colouring::{resolve_bone, vertex_colours, viridis, View};
use crate::app::looks::look_of;
use crate::app::pose::Poser;
use crate::app::scene::{Reporter, Scene};
use crate::error::{Error, Result};
use crate::export::outputs::write_atomically;
use crate::model::motion::Bvh;
use crate::render::core::validation_error_reported;
use crate::render::figure::Geometry;
use crate::render::offscreen::HeadlessRenderer;
use crate::render::pass::DrawParams;
use crate::render::shader_interface::PushConstants;
use crate::render::DrawMode;

/// Exit status when `--validate` saw a validation error (§9).
pub const VALIDATION_FAILED: u8 = 3;

/// The frames `selection` asks for (`None`: rest pose), checked against the motion.
pub fn selected_frames(selection: FrameSelection, bvh: &Bvh) -> Result<Vec<Option<usize>>> {
    match selection {
        FrameSelection::Rest => Ok(vec![None]),
        FrameSelection::One(f) => bvh.check_frame(f).map(|()| vec![Some(f)]),
        FrameSelection::Range { start, end, step } => {
            let frames: Vec<Option<usize>> = (start..end).step_by(step).map(Some).collect();
            match frames.last().copied().flatten() {
                None => Err(Error::Usage(format!(
                    "--frames {start}:{end}:{step} selects no frame (START must be below END)"
                ))),
                Some(last) => bvh.check_frame(last).map(|()| frames),
            }
        }
    }
}

/// The file for one picture: `{}` in `pattern` replaced by the frame number.
fn picture_path(pattern: &Path, frame: Option<usize>) -> PathBuf {
    let text = pattern.to_string_lossy();
    match frame {
        Some(f) if text.contains("{}") => PathBuf::from(text.replace("{}", &f.to_string())),
        _ => pattern.to_path_buf(),
    }
}

/// Push constants for the figure seen by `camera` in a picture of `size` (§6: white-grey
/// solid lit by an ambient light and a point light at the eye; white lines).
pub fn push_constants(camera: &Camera, size: (u32, u32), mode: DrawMode) -> PushConstants {
    let grey = |g: f32| [g, g, g, 1.0];
    PushConstants {
        mvp: camera.view_projection(size.0, size.1).to_cols_array_2d(),
        light_position: camera.eye.as_vec3().extend(1.0).to_array(),
        ambient: grey(0.12),
        diffuse: match mode {
            DrawMode::Solid => grey(0.88),
            DrawMode::Wire => grey(1.0),
        },
    }
}

/// What the renderer draws of `scene`: its mesh vertices and bones, its triangles and edges.
pub fn geometry(scene: &Scene) -> Geometry<'_> {
    Geometry {
        vertex_count: scene.mesh.positions.len(),
        bone_count: scene.skeleton.bones.len(),
        triangles: &scene.triangles,
        edges: &scene.edges,
    }
}

/// The initial camera of §6 for a picture of `size`.
pub fn initial_camera(scene: &Scene, poser: &Poser, size: (u32, u32)) -> Camera {
    Camera::framing(&poser.pose_bounds(), scene_up(scene), aspect(size))
}

/// The camera of `--camera` for the pictures of `frames`: the initial camera of §6, or the
/// one §6's rules give for those poses alone (§14), fitted to their points (their extreme
/// points, so that a long sequence of a large mesh keeps only a few of each), the same camera
/// for every picture.
fn pictures_camera(
    config: &Config,
    scene: &Scene,
    poser: &Poser,
    frames: &[Option<usize>],
) -> Camera {
    if config.camera == CameraChoice::Motion {
        return initial_camera(scene, poser, config.size);
    }
    let (up, aspect) = (scene_up(scene), aspect(config.size));
    let extremes: Vec<Vec<DVec3>> = frames
        .par_iter()
        .map(|&frame| Camera::extreme_points(&poser.points_at(config.skin, frame), up, aspect))
        .collect();
    Camera::framing_points(&extremes, up, aspect)
}

/// The figure's up in the rest pose (§6).
fn scene_up(scene: &Scene) -> DVec3 {
    let names: Vec<&str> = scene.bvh.nodes.iter().map(|n| n.name.as_str()).collect();
    figure_up(
        &scene.mesh.positions,
        &scene.skeleton.rest_positions(),
        &names,
    )
}

fn aspect(size: (u32, u32)) -> f64 {
    f64::from(size.0) / f64::from(size.1)
}

/// The view `--show` and `--bone` ask for (bone 1 when `--bone` is not given).
pub fn first_view(config: &Config, scene: &Scene) -> Result<View> {
    Ok(View::of(config.show, first_bone(config, scene)?))
}

/// The bone of the weight view `--bone` picks (0-based; the first when not given).
pub fn first_bone(config: &Config, scene: &Scene) -> Result<usize> {
    match &config.bone {
        Some(choice) => resolve_bone(choice, &scene.bvh, &config.motion),
        None => Ok(0),
    }
}

/// Encodes RGBA rows as an RGB PNG (the background is opaque black, alpha carries nothing)
/// for the picture file `file`, which a failure names.
pub fn encode_png(rgba: &[u8], size: (u32, u32), file: &Path) -> Result<Vec<u8>> {
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let mut bytes = Vec::new();
    let encoded = (|| -> std::result::Result<(), png::EncodingError> {
        let mut encoder = png::Encoder::new(&mut bytes, size.0, size.1);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&rgb)?;
        writer.finish()
    })();
    encoded.map_err(|e| Error::output(file, format!("encoding the PNG failed: {e}")))?;
    Ok(bytes)
}

/// `--render`: every selected frame to its PNG, listed on stdout. Exit 3 if `--validate`
/// saw an error, also one reported while tearing the renderer down.
pub fn render_pictures(config: &Config, scene: &Scene, pattern: &Path) -> Result<ExitCode> {
    let frames = selected_frames(config.frames, &scene.bvh)?;
    if frames.len() > 1 && !pattern.to_string_lossy().contains("{}") {
        return Err(Error::Usage(format!(
            "--frames makes {} pictures: put {{}} in the file name ({}) for the frame number",
            frames.len(),
            pattern.display()
        )));
    }
    let view = first_view(config, scene)?;
    let poser = Poser::new(scene);
    let camera = pictures_camera(config, scene, &poser, &frames);
    // The textured look only where it is drawn: the solid figure, not coloured by a view.
    let drawn_textured = config.look == LookChoice::Textured
        && config.mode == DrawMode::Solid
        && view == View::Figure;
    let reporter = Reporter {
        quiet: config.quiet,
    };
    let look = drawn_textured.then(|| look_of(scene, &reporter)).flatten();
    let params = DrawParams {
        mode: config.mode,
        push: push_constants(&camera, config.size, config.mode),
        highlight: view.highlight(),
        textured: look.is_some(),
    };
    let colour_bar = match view {
        View::Weights { .. } => ColourBar::layout(config.size),
        View::Figure | View::Visibility => None,
    };
    {
        let samples = config.samples.unwrap_or(RENDER_SAMPLES);
        let mut renderer = HeadlessRenderer::new(
            config.validate,
            config.size,
            samples,
            &geometry(scene),
            look.as_ref(),
        )?;
        if view != View::Figure {
            renderer.set_colours(&vertex_colours(&scene.rig, poser.skinning(), view))?;
        }
        for frame in frames {
            let mut rgba =
                renderer.render(&params, |out| poser.pose_into(config.skin, frame, out))?;
            if let Some(bar) = colour_bar {
                bar.draw(&mut rgba, config.size, viridis);
            }
            let path = picture_path(pattern, frame);
            write_atomically(&path, &encode_png(&rgba, config.size, &path)?)?;
            if !config.quiet {
                println!("{}", path.display());
            }
        }
    }
    if config.validate && validation_error_reported() {
        return Ok(ExitCode::from(VALIDATION_FAILED));
    }
    Ok(ExitCode::SUCCESS)
}
