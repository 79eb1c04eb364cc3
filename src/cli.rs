//! The command line (SPEC §1, §9), turned into a validated [`Config`] in one place.

use std::path::PathBuf;

use crate::error::Error;
use crate::skinning::SkinMethod;

/// How the figure is drawn (§6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrawMode {
    Wire,
    Solid,
}

impl DrawMode {
    pub fn name(self) -> &'static str {
        match self {
            DrawMode::Wire => "wire",
            DrawMode::Solid => "solid",
        }
    }
}

/// What the invocation asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// The viewer window (the assignment's two-argument form).
    View,
    /// `--write`: the §5 files, no window.
    Write,
    /// `--render FILE.png`: offscreen pictures, no window.
    Render {
        file: PathBuf,
    },
    /// `--pose-out FILE.obj --frame N`: the skinned mesh at frame N, no window.
    PoseOut {
        file: PathBuf,
        frame: usize,
    },
    /// `--gltf FILE.glb|FILE.gltf`: the rigged, animated figure as glTF 2.0 (§12), no window.
    Gltf {
        file: PathBuf,
    },
    Help,
    Version,
}

/// Which motion frames `--render` draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameSelection {
    /// The rest pose (no `--frame`).
    Rest,
    /// One 0-based motion frame.
    One(usize),
    /// START, START+STEP, … below END.
    Range {
        start: usize,
        end: usize,
        step: usize,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    pub action: Action,
    pub mesh: PathBuf,
    pub motion: PathBuf,
    pub out_dir: PathBuf,
    pub frames: FrameSelection,
    pub mode: DrawMode,
    pub skin: SkinMethod,
    pub size: (u32, u32),
    pub validate: bool,
    pub fps: f64,
    pub quiet: bool,
}

pub const USAGE: &str = "\
usage: personviewer MESH.obj MOTION.bvh [options]

Rigs MESH to the skeleton of MOTION (skin attachment weights) and plays the motion with smooth
skinning in a window. Options:
  --write               no window: write meshout.obj motionout.bvh S.out C.out h.out L.out
                        W.out, then exit
  --out-dir DIR         where --write and the key w put those files (default: .)
  --render FILE.png     no window: render offscreen with the initial camera and exit
    --frame N           0-based motion frame (default: rest pose); also for --pose-out
    --frames S:E:STEP   one picture per frame S, S+STEP, ... below E; {} in FILE -> frame
    --mode wire|solid   (default: solid)
    --skin linear|spherical|dq   (default: linear); also for --pose-out
    --size WxH          (default: 800x600)
  --pose-out FILE.obj   no window: write the mesh skinned at --frame as an OBJ, then exit
  --gltf FILE.glb       no window: write the rigged, animated figure as glTF 2.0 (FILE.gltf:
                        JSON with FILE.bin beside it), then exit
  --validate            Khronos validation layer on; exit status 3 if it reported an error
  --fps N               playback speed in motion frames per second (default: 120)
  --quiet               print nothing but errors
  --help, --version

Keys in the window: p play, P pause, s stop (rest pose, initial camera), q quit;
b/B/D linear/spherical/dual-quaternion skinning; L solid, l wire frame; w write files;
g write MESH.glb into --out-dir;
arrows, i/I move the camera; t/T, a/A, c/C rotate it (see README).";

fn usage_error(message: impl Into<String>) -> Error {
    Error::Usage(format!("{} (try --help)", message.into()))
}

/// Parses the arguments after the program name.
pub fn parse_args<I: IntoIterator<Item = String>>(args: I) -> Result<Config, Error> {
    let mut positional: Vec<String> = Vec::new();
    let mut write = false;
    let mut render: Option<PathBuf> = None;
    let mut pose_out: Option<PathBuf> = None;
    let mut gltf: Option<PathBuf> = None;
    let mut frame: Option<usize> = None;
    let mut range: Option<(usize, usize, usize)> = None;
    let mut config = Config {
        action: Action::View,
        mesh: PathBuf::new(),
        motion: PathBuf::new(),
        out_dir: PathBuf::from("."),
        frames: FrameSelection::Rest,
        mode: DrawMode::Solid,
        skin: SkinMethod::Linear,
        size: (800, 600),
        validate: false,
        fps: 120.0,
        quiet: false,
    };
    let mut args = args.into_iter();
    while let Some(arg) = args.next() {
        let mut value = |name: &str| {
            args.next()
                .ok_or_else(|| usage_error(format!("{name} needs a value")))
        };
        match arg.as_str() {
            "--help" | "-h" => {
                config.action = Action::Help;
                return Ok(config);
            }
            "--version" | "-V" => {
                config.action = Action::Version;
                return Ok(config);
            }
            "--write" => write = true,
            "--validate" => config.validate = true,
            "--quiet" | "-q" => config.quiet = true,
            "--out-dir" => config.out_dir = PathBuf::from(value("--out-dir")?),
            "--render" => render = Some(PathBuf::from(value("--render")?)),
            "--pose-out" => pose_out = Some(PathBuf::from(value("--pose-out")?)),
            "--gltf" => {
                let file = PathBuf::from(value("--gltf")?);
                crate::gltf::GltfForm::of(&file)?;
                gltf = Some(file);
            }
            "--frame" => {
                let text = value("--frame")?;
                frame = Some(text.parse().map_err(|_| {
                    usage_error(format!(
                        "--frame needs a frame number (0, 1, …), found '{text}'"
                    ))
                })?);
            }
            "--frames" => {
                let text = value("--frames")?;
                range = Some(parse_range(&text)?);
            }
            "--mode" => {
                config.mode = match value("--mode")?.as_str() {
                    "wire" => DrawMode::Wire,
                    "solid" => DrawMode::Solid,
                    other => {
                        return Err(usage_error(format!(
                            "--mode is wire or solid, found '{other}'"
                        )))
                    }
                }
            }
            "--skin" => {
                config.skin = match value("--skin")?.as_str() {
                    "linear" => SkinMethod::Linear,
                    "spherical" => SkinMethod::Spherical,
                    "dq" => SkinMethod::DualQuaternion,
                    other => {
                        return Err(usage_error(format!(
                            "--skin is linear, spherical or dq, found '{other}'"
                        )))
                    }
                }
            }
            "--size" => {
                let text = value("--size")?;
                config.size = parse_size(&text)?;
            }
            "--fps" => {
                let text = value("--fps")?;
                config.fps = match text.parse::<f64>() {
                    Ok(fps) if fps.is_finite() && fps > 0.0 && fps <= 1e6 => fps,
                    _ => {
                        return Err(usage_error(format!(
                            "--fps needs a number of frames per second > 0, found '{text}'"
                        )))
                    }
                };
            }
            _ if arg.starts_with("--") => {
                return Err(usage_error(format!("unknown option '{arg}'")));
            }
            _ => positional.push(arg),
        }
    }
    if positional.len() != 2 {
        return Err(usage_error(format!(
            "expected two files, MESH.obj and MOTION.bvh, found {}",
            positional.len()
        )));
    }
    config.motion = PathBuf::from(positional.pop().unwrap_or_default());
    config.mesh = PathBuf::from(positional.pop().unwrap_or_default());

    let no_window = [write, render.is_some(), pose_out.is_some(), gltf.is_some()]
        .iter()
        .filter(|&&x| x)
        .count();
    if no_window > 1 {
        return Err(usage_error(
            "--write, --render, --pose-out and --gltf each run alone; give one",
        ));
    }
    if gltf.is_some() && (frame.is_some() || range.is_some()) {
        return Err(usage_error(
            "--gltf writes the whole motion; --frame and --frames do not go with it",
        ));
    }
    if frame.is_some() && range.is_some() {
        return Err(usage_error("give --frame or --frames, not both"));
    }
    if range.is_some() && render.is_none() {
        return Err(usage_error("--frames goes with --render"));
    }
    config.frames = match (frame, range) {
        (Some(f), _) => FrameSelection::One(f),
        (None, Some((start, end, step))) => FrameSelection::Range { start, end, step },
        (None, None) => FrameSelection::Rest,
    };
    config.action = if write {
        Action::Write
    } else if let Some(file) = render {
        Action::Render { file }
    } else if let Some(file) = pose_out {
        let Some(frame) = frame else {
            return Err(usage_error("--pose-out needs --frame N"));
        };
        Action::PoseOut { file, frame }
    } else if let Some(file) = gltf {
        Action::Gltf { file }
    } else {
        Action::View
    };
    Ok(config)
}

fn parse_range(text: &str) -> Result<(usize, usize, usize), Error> {
    let bad = || {
        usage_error(format!(
            "--frames needs START:END:STEP (whole numbers, STEP ≥ 1), found '{text}'"
        ))
    };
    let parts: Vec<&str> = text.split(':').collect();
    if parts.len() != 3 {
        return Err(bad());
    }
    let numbers: Vec<usize> = parts
        .iter()
        .map(|p| p.parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    if numbers[2] == 0 {
        return Err(bad());
    }
    Ok((numbers[0], numbers[1], numbers[2]))
}

fn parse_size(text: &str) -> Result<(u32, u32), Error> {
    let bad = || {
        usage_error(format!(
            "--size needs WIDTHxHEIGHT, each 1 to 8192, found '{text}'"
        ))
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.parse().map_err(|_| bad())?;
    let h: u32 = h.parse().map_err(|_| bad())?;
    if !(1..=8192).contains(&w) || !(1..=8192).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Config, Error> {
        parse_args(args.iter().map(|s| s.to_string()))
    }

    #[test]
    fn two_files_open_the_viewer() {
        let config = parse(&["a.obj", "b.bvh"]).expect("two files are a valid invocation");
        assert_eq!(config.action, Action::View);
        assert_eq!(config.mesh, PathBuf::from("a.obj"));
        assert_eq!(config.motion, PathBuf::from("b.bvh"));
        assert_eq!(config.fps, 120.0);
    }

    #[test]
    fn render_options_are_read() {
        let config = parse(&[
            "a.obj", "--render", "x{}.png", "b.bvh", "--frames", "0:427:10", "--mode", "wire",
            "--skin", "dq", "--size", "320x200",
        ])
        .expect("valid render invocation");
        assert_eq!(
            config.action,
            Action::Render {
                file: PathBuf::from("x{}.png")
            }
        );
        assert_eq!(
            config.frames,
            FrameSelection::Range {
                start: 0,
                end: 427,
                step: 10
            }
        );
        assert_eq!(config.mode, DrawMode::Wire);
        assert_eq!(config.skin, SkinMethod::DualQuaternion);
        assert_eq!(config.size, (320, 200));
    }

    #[test]
    fn gltf_takes_a_glb_or_gltf_file_and_runs_alone() {
        for name in ["out/fig.glb", "fig.GLTF"] {
            let config = parse(&["a.obj", "b.bvh", "--gltf", name]).expect("a glTF file name");
            assert_eq!(
                config.action,
                Action::Gltf {
                    file: PathBuf::from(name)
                },
                "--gltf {name}"
            );
        }
        for (args, reason) in [
            (vec!["--gltf", "fig.obj"], ".glb or .gltf"),
            (
                vec!["--gltf", "fig.glb", "--render", "x.png"],
                "each run alone",
            ),
            (
                vec!["--gltf", "fig.glb", "--frames", "0:9:1"],
                "whole motion",
            ),
        ] {
            let mut all = vec!["a.obj", "b.bvh"];
            all.extend(args.iter());
            let message = parse(&all)
                .expect_err(&format!("{all:?} should be refused"))
                .to_string();
            assert!(
                message.contains(reason) && message.contains("try --help"),
                "message for {all:?} should say '{reason}' and point to --help, got: {message}"
            );
        }
    }

    #[test]
    fn bad_options_are_refused_with_a_reason() {
        for (args, reason) in [
            (vec!["a.obj"], "expected two files"),
            (vec!["a.obj", "b.bvh", "--frames", "1:2:0"], "STEP ≥ 1"),
            (vec!["a.obj", "b.bvh", "--size", "0x10"], "1 to 8192"),
            (
                vec!["a.obj", "b.bvh", "--fps", "nan"],
                "frames per second > 0",
            ),
            (
                vec!["a.obj", "b.bvh", "--bogus"],
                "unknown option '--bogus'",
            ),
            (
                vec!["a.obj", "b.bvh", "--pose-out", "p.obj"],
                "needs --frame N",
            ),
            (
                vec!["a.obj", "b.bvh", "--write", "--render", "x.png"],
                "each run alone",
            ),
        ] {
            let err = parse(&args).expect_err(&format!("{args:?} should be refused"));
            let message = err.to_string();
            assert!(
                message.contains(reason) && message.contains("try --help"),
                "message for {args:?} should say '{reason}' and point to --help, got: {message}"
            );
        }
    }
}
