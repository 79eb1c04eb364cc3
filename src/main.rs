//! `personviewer MESH.obj MOTION.bvh [options]`: see `--help` and the README.

use std::process::ExitCode;

use personviewer::cli::{parse_args, Action, Config, USAGE};
use personviewer::error::Error;
use personviewer::scene::{load_scene_checked, write_scene_files, Reporter};

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(err) => {
            eprintln!("personviewer: {err}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<ExitCode, Error> {
    let config = parse_args(std::env::args().skip(1))?;
    match &config.action {
        Action::Help => {
            println!("{USAGE}");
            return Ok(ExitCode::SUCCESS);
        }
        Action::Version => {
            println!("personviewer {}", env!("CARGO_PKG_VERSION"));
            return Ok(ExitCode::SUCCESS);
        }
        _ => {}
    }
    let reporter = Reporter {
        quiet: config.quiet,
    };
    if let Action::Write = config.action {
        return write_files(&config, &reporter);
    }
    // The frames asked for are checked against the motion before the rig runs.
    let check = |bvh: &personviewer::bvh::Bvh| match &config.action {
        Action::Render { .. } => {
            personviewer::headless::selected_frames(config.frames, bvh).map(|_| ())
        }
        Action::PoseOut { frame, .. } => bvh.check_frame(*frame),
        _ => Ok(()),
    };
    let scene = load_scene_checked(&config.mesh, &config.motion, &reporter, &check)?;
    match &config.action {
        // Answered above.
        Action::Write => Ok(ExitCode::SUCCESS),
        Action::Render { file } => personviewer::headless::render_pictures(&config, &scene, file),
        Action::View => personviewer::viewer::run_viewer(&config, &scene),
        Action::PoseOut { file, frame } => {
            personviewer::skinning::write_pose(file, &scene, config.skin, *frame)?;
            if !config.quiet {
                println!("{}", file.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        Action::Gltf { file } => {
            let written =
                personviewer::gltf::write_gltf(file, &scene, &config.mesh, &config.motion)?;
            if !config.quiet {
                for path in written {
                    println!("{}", path.display());
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        // Answered before anything was read.
        Action::Help | Action::Version => Ok(ExitCode::SUCCESS),
    }
}

/// `--write`: the seven §5 files, listed on stdout.
fn write_files(config: &Config, reporter: &Reporter) -> Result<ExitCode, Error> {
    let written = write_scene_files(&config.mesh, &config.motion, &config.out_dir, reporter)?;
    if !config.quiet {
        for path in written {
            println!("{}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
