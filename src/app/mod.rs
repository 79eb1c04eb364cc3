//! The program: the command line ([`cli`]) turned into one action, the scene loaded and rigged
//! ([`scene`]), and each action run — the viewer window ([`viewer`]), offscreen pictures
//! ([`headless`]), the posed mesh ([`pose_out`]) and the §5 files. [`pose`] turns a frame
//! into the vertices the renderer draws; [`camera`] frames the figure (§6) and [`follow`]
//! moves it with the figure; [`colouring`] makes the colours of the weight and visibility
//! views (§11) and [`colour_bar`] the bar of a weights picture. In: the user's arguments and
//! keys; out: windows, pictures and files.

pub mod camera;
pub mod cli;
pub mod colour_bar;
pub mod colouring;
pub mod follow;
pub mod headless;
pub mod influences;
pub mod looks;
pub mod pose;
pub mod pose_out;
pub mod scene;
pub mod viewer;

use std::process::ExitCode;

use crate::error::Result;
use cli::{parse_args, Action, Config, Invocation};
use scene::{load_scene_checked, write_scene_files, Reporter};

/// Runs the program on its arguments (after the program's name): parses them, reads and rigs
/// the scene, and runs the action. Exit status 0, or 3 when `--validate` saw a validation
/// error; an error is for the caller to print (§8).
pub fn run(args: impl IntoIterator<Item = String>) -> Result<ExitCode> {
    let config = match parse_args(args)? {
        Invocation::Run(config) => config,
        Invocation::Print(text) => {
            println!("{text}");
            return Ok(ExitCode::SUCCESS);
        }
    };
    let reporter = Reporter {
        quiet: config.quiet,
    };
    check_output_directory(&config)?;
    if config.action == Action::Write {
        return write_files(&config, &reporter);
    }
    // Before the rig, which takes seconds on a large mesh: the display the viewer needs, and
    // the frames and the bone asked for against the motion.
    let display = match config.action {
        Action::View => Some(viewer::open_display()?),
        _ => None,
    };
    let check = |bvh: &crate::model::motion::Bvh| {
        if let Some(bone) = &config.bone {
            colouring::resolve_bone(bone, bvh, &config.motion)?;
        }
        match &config.action {
            Action::Render { .. } => headless::selected_frames(config.frames, bvh).map(|_| ()),
            Action::PoseOut { frame, .. } => bvh.check_frame(*frame),
            _ => Ok(()),
        }
    };
    let mut scene = load_scene_checked(
        &config.mesh,
        &config.motion,
        &reporter,
        &check,
        config.making(),
    )?;
    // §12: what is played is what the export writes (`--gltf` reduces for itself).
    if let (Some(n), false) = (
        config.influences,
        matches!(config.action, Action::Gltf { .. }),
    ) {
        scene.play_influences(usize::from(n));
    }
    match &config.action {
        Action::Render { file } => headless::render_pictures(&config, &scene, file),
        Action::View => {
            let display = display.expect("opened above for the viewer");
            viewer::run_viewer(&config, &scene, display)
        }
        Action::PoseOut { file, frame } => {
            pose_out::write_pose(file, &scene, config.skin, *frame)?;
            if !config.quiet {
                println!("{}", file.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        Action::Gltf { file } => {
            let per_vertex = usize::from(config.influences.unwrap_or(cli::GLTF_INFLUENCES));
            let lines =
                influences::write_figure(file, &scene, per_vertex, &config.mesh, &config.motion)?;
            if !config.quiet {
                for line in lines {
                    println!("{line}");
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        // Run above, before anything was read.
        Action::Write => Ok(ExitCode::SUCCESS),
    }
}

/// Before anything is read: the directory that the action writes into exists. (Not the
/// viewer's `--out-dir`: it may be made while the window is open, and `w` says when it is not;
/// nor a `--render` pattern's with `{}` in it, a directory per frame, each looked at as its
/// picture is written.)
fn check_output_directory(config: &Config) -> Result<()> {
    let file = match &config.action {
        Action::View => return Ok(()),
        Action::Write => config.out_dir.join(crate::export::outputs::OUTPUT_FILES[0]),
        Action::Render { file }
            if file
                .parent()
                .is_some_and(|d| d.to_string_lossy().contains("{}")) =>
        {
            return Ok(())
        }
        Action::Render { file } | Action::PoseOut { file, .. } | Action::Gltf { file } => {
            file.clone()
        }
    };
    crate::export::outputs::check_directory_for(&file)?;
    Ok(())
}

/// `--write`: the seven §5 files, listed on stdout.
fn write_files(config: &Config, reporter: &Reporter) -> Result<ExitCode> {
    let written = write_scene_files(
        &config.mesh,
        &config.motion,
        &config.out_dir,
        reporter,
        config.making(),
    )?;
    if !config.quiet {
        for path in written {
            println!("{}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
