//! The command line (SPEC §1, §9). clap (derive) reads the arguments into [`Args`]; then
//! [`parse_args`] turns them into one validated [`Config`] in one place: the action, and the
//! options that apply to it. An option that does not apply to the chosen action is an error
//! (§9), and every error is one line ending in "(try --help)", exit status 2 (§8), never
//! clap's multi-line report.

use std::path::PathBuf;

use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::{Parser, ValueEnum};

use crate::app::colouring::{BoneChoice, Show};
use crate::error::Error;
use crate::io::gltf::GltfForm;
use crate::render::{DrawMode, SAMPLE_COUNTS};
use crate::skinning::SkinMethod;

/// What the invocation asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// The viewer window (the assignment's two-argument form).
    View,
    /// `--write`: the §5 files, no window.
    Write,
    /// `--render FILE.png`: offscreen pictures, no window.
    Render { file: PathBuf },
    /// `--pose-out FILE.obj --frame N`: the skinned mesh at frame N, no window.
    PoseOut { file: PathBuf, frame: usize },
    /// `--gltf FILE.glb|FILE.gltf`: the rigged, animated figure as glTF 2.0 (§12), no window.
    Gltf { file: PathBuf },
    /// `--help` and `--version`: `text` is what to print.
    Help { text: String },
}

impl Action {
    /// How a message names the action.
    fn describe(&self) -> &'static str {
        match self {
            Action::View => "the viewer",
            Action::Write => "--write",
            Action::Render { .. } => "--render",
            Action::PoseOut { .. } => "--pose-out",
            Action::Gltf { .. } => "--gltf",
            Action::Help { .. } => "--help",
        }
    }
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

/// The validated configuration: the action and every setting, defaults filled in.
#[derive(Clone, Debug, PartialEq)]
pub struct Config {
    pub action: Action,
    pub mesh: PathBuf,
    pub motion: PathBuf,
    pub out_dir: PathBuf,
    pub frames: FrameSelection,
    /// `--mode`, or the action's default: solid for `--render`, the wire frame in the viewer
    /// (§6: the window starts as the assignment's part 3(a) asks).
    pub mode: DrawMode,
    pub skin: SkinMethod,
    pub size: (u32, u32),
    /// `--show`: what the figure is coloured by (§11), in `--render`'s pictures and as the
    /// viewer's first view.
    pub show: Show,
    /// `--bone` (only with `--show weights`): the bone the weight view starts on, checked
    /// against the skeleton as soon as the motion is read; `None` is bone 1.
    pub bone: Option<BoneChoice>,
    pub validate: bool,
    /// `--samples`: samples per pixel asked of the renderer (§11 anti-aliasing; 1 is none),
    /// or `None` for the default of the action ([`RENDER_SAMPLES`], [`VIEWER_SAMPLES`]). The
    /// renderer draws with fewer where the device offers fewer.
    pub samples: Option<u32>,
    pub fps: f64,
    pub quiet: bool,
    /// `--fit`: the skeleton fitted into the mesh before the rig (spec §13), every action.
    pub fit: bool,
}

/// §11: `--render` draws with four samples where the device offers them.
pub const RENDER_SAMPLES: u32 = 4;
/// The viewer starts with one (no multisampling): four cost lavapipe the 120 frames per second
/// of §10 (docs/antialiasing.md has the numbers); `m` turns [`RENDER_SAMPLES`] on.
pub const VIEWER_SAMPLES: u32 = 1;

/// The keys of the viewer, after the options in `--help`.
const KEYS: &str = "\
Keys in the window: p play, P pause, s stop (rest pose, initial camera), q quit;
b/B/D linear/spherical/dual-quaternion skinning; L solid, l wire frame (the start); w write files;
g write MESH.glb into --out-dir; m multisampling (anti-aliasing) on/off; v weight view on/off,
[ ] previous/next bone, V visibility view on/off; f camera that follows the figure on/off;
arrows, i/I move the camera; t/T, a/A, c/C rotate it (see README).";

const ACTIONS: &str = "Actions without a window (each runs alone; with none, the viewer opens)";
const PICTURES: &str = "Pictures and poses";
const WINDOW: &str = "The viewer";

/// The arguments as the user typed them. Defaults are not clap's: they depend on the action,
/// and an option that was not given must be told from one given with its default value.
#[derive(Parser, Debug)]
#[command(
    name = "personviewer",
    version,
    about = "Rigs MESH to the skeleton of MOTION (skin attachment weights) and plays the motion \
             with smooth skinning in a window.",
    after_help = KEYS,
    max_term_width = 100
)]
struct Args {
    /// The mesh: a Wavefront OBJ file with `vn` normals
    #[arg(value_name = "MESH.obj")]
    mesh: PathBuf,
    /// The skeleton and its motion: a BVH file, the skeleton inside the mesh in its rest pose
    #[arg(value_name = "MOTION.bvh")]
    motion: PathBuf,
    /// Write meshout.obj motionout.bvh S.out C.out h.out L.out W.out, then exit
    #[arg(long, help_heading = ACTIONS)]
    write: bool,
    /// Render offscreen with the initial camera, then exit
    #[arg(long, value_name = "FILE.png", help_heading = ACTIONS)]
    render: Option<PathBuf>,
    /// Write the mesh skinned at --frame as an OBJ, then exit
    #[arg(long, value_name = "FILE.obj", help_heading = ACTIONS)]
    pose_out: Option<PathBuf>,
    /// Write the rigged, animated figure as glTF 2.0 (FILE.gltf: JSON with FILE.bin beside
    /// it), then exit
    #[arg(long, value_name = "FILE.glb", help_heading = ACTIONS, value_parser = parse_gltf)]
    gltf: Option<PathBuf>,
    /// Place the BVH's skeleton inside the mesh first and retarget the motion (spec §13)
    #[arg(long)]
    fit: bool,
    /// Where --write and the key w put their files [default: .]
    #[arg(long, value_name = "DIR")]
    out_dir: Option<PathBuf>,
    /// 0-based motion frame (--render: default the rest pose; --pose-out: required)
    #[arg(long, value_name = "N", help_heading = PICTURES, value_parser = parse_frame)]
    frame: Option<usize>,
    /// One picture per frame START, START+STEP, … below END; {} in FILE is the frame number
    #[arg(long, value_name = "START:END:STEP", help_heading = PICTURES, value_parser = parse_range)]
    frames: Option<FrameSelection>,
    /// Wire frame or solid [default: solid for --render, wire in the window]
    #[arg(long, value_enum, help_heading = PICTURES)]
    mode: Option<ModeArg>,
    /// Skinning [default: linear]
    #[arg(long, value_enum, help_heading = PICTURES)]
    skin: Option<SkinArg>,
    /// Picture size, and the window's initial size [default: 800x600]
    #[arg(long, value_name = "WxH", help_heading = PICTURES, value_parser = parse_size)]
    size: Option<(u32, u32)>,
    /// Anti-aliasing: samples per pixel, 1 for none; fewer where the device has fewer
    /// [default: 4 for --render, 1 in the window, where the key m turns it on and off]
    #[arg(long, value_name = "1|2|4|8", help_heading = PICTURES, value_parser = parse_samples)]
    samples: Option<u32>,
    /// Colour the figure by the weights of one bone (--bone) or by which vertices see no bone;
    /// in the window, the first view (keys v and V)
    #[arg(
        long,
        value_enum,
        value_name = "weights|visibility",
        hide_possible_values = true,
        help_heading = PICTURES
    )]
    show: Option<ShowArg>,
    /// The bone of --show weights: its number (1 to B, in the order of the BVH's nodes) or the
    /// name of the node it ends at (LeftHand: the left forearm) [default: 1]
    #[arg(long, value_name = "N|NAME", help_heading = PICTURES, value_parser = parse_bone)]
    bone: Option<BoneChoice>,
    /// Playback speed in motion frames per second [default: 120]
    #[arg(long, value_name = "N", help_heading = WINDOW, value_parser = parse_fps)]
    fps: Option<f64>,
    /// Khronos validation layer on; exit status 3 if it reported an error
    #[arg(long)]
    validate: bool,
    /// Print nothing but errors
    #[arg(long, short)]
    quiet: bool,
}

/// `--mode`, as the command line spells it.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum ModeArg {
    Wire,
    Solid,
}

/// `--show`, as the command line spells it.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum ShowArg {
    Weights,
    Visibility,
}

/// `--skin`, as the command line spells it.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum SkinArg {
    Linear,
    Spherical,
    Dq,
}

/// The options that apply to only some actions, and the actions each applies to. `--quiet`
/// applies to every action and is not listed.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    View,
    Write,
    Render,
    PoseOut,
    Gltf,
}

fn kind(action: &Action) -> Option<Kind> {
    match action {
        Action::View => Some(Kind::View),
        Action::Write => Some(Kind::Write),
        Action::Render { .. } => Some(Kind::Render),
        Action::PoseOut { .. } => Some(Kind::PoseOut),
        Action::Gltf { .. } => Some(Kind::Gltf),
        Action::Help { .. } => None,
    }
}

/// Parses the arguments after the program name.
pub fn parse_args<I: IntoIterator<Item = String>>(args: I) -> Result<Config, Error> {
    let program = std::iter::once("personviewer".to_string());
    let args = match Args::try_parse_from(program.chain(args)) {
        Ok(args) => args,
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            return Ok(help_config(e.render().to_string()));
        }
        Err(e) => return Err(usage_error(one_line(&e))),
    };
    validate(args)
}

fn usage_error(message: impl Into<String>) -> Error {
    Error::Usage(format!("{} (try --help)", message.into()))
}

/// The configuration of `--help` and `--version`: nothing is read.
fn help_config(text: String) -> Config {
    Config {
        action: Action::Help {
            text: text.trim_end().to_string(),
        },
        mesh: PathBuf::new(),
        motion: PathBuf::new(),
        out_dir: PathBuf::from("."),
        frames: FrameSelection::Rest,
        mode: DrawMode::Solid,
        skin: SkinMethod::Linear,
        size: (800, 600),
        show: Show::Figure,
        bone: None,
        validate: false,
        samples: None,
        fps: 120.0,
        quiet: false,
        fit: false,
    }
}

/// The action the arguments ask for, and the options checked against it.
fn validate(args: Args) -> Result<Config, Error> {
    let chosen = [
        args.write,
        args.render.is_some(),
        args.pose_out.is_some(),
        args.gltf.is_some(),
    ];
    if chosen.iter().filter(|&&x| x).count() > 1 {
        return Err(usage_error(
            "--write, --render, --pose-out and --gltf each run alone; give one",
        ));
    }
    if args.frame.is_some() && args.frames.is_some() {
        return Err(usage_error("give --frame or --frames, not both"));
    }
    let action = if args.write {
        Action::Write
    } else if let Some(file) = args.render.clone() {
        Action::Render { file }
    } else if let Some(file) = args.pose_out.clone() {
        let Some(frame) = args.frame else {
            return Err(usage_error("--pose-out needs --frame N"));
        };
        Action::PoseOut { file, frame }
    } else if let Some(file) = args.gltf.clone() {
        Action::Gltf { file }
    } else {
        Action::View
    };
    check_options_apply(&args, &action)?;
    if args.bone.is_some() && !matches!(args.show, Some(ShowArg::Weights)) {
        return Err(usage_error("--bone goes with --show weights"));
    }
    let frames = match (args.frame, args.frames) {
        (Some(f), _) => FrameSelection::One(f),
        (None, Some(range)) => range,
        (None, None) => FrameSelection::Rest,
    };
    let mode = match (args.mode, &action) {
        (Some(ModeArg::Wire), _) | (None, Action::View) => DrawMode::Wire,
        (Some(ModeArg::Solid), _) | (None, _) => DrawMode::Solid,
    };
    Ok(Config {
        action,
        mesh: args.mesh,
        motion: args.motion,
        out_dir: args.out_dir.unwrap_or_else(|| PathBuf::from(".")),
        frames,
        mode,
        skin: match args.skin {
            Some(SkinArg::Linear) | None => SkinMethod::Linear,
            Some(SkinArg::Spherical) => SkinMethod::Spherical,
            Some(SkinArg::Dq) => SkinMethod::DualQuaternion,
        },
        size: args.size.unwrap_or((800, 600)),
        show: match args.show {
            None => Show::Figure,
            Some(ShowArg::Weights) => Show::Weights,
            Some(ShowArg::Visibility) => Show::Visibility,
        },
        bone: args.bone,
        validate: args.validate,
        samples: args.samples,
        fps: args.fps.unwrap_or(120.0),
        quiet: args.quiet,
        fit: args.fit,
    })
}

/// §9: an option given for an action it does not apply to is an error, not silently ignored.
fn check_options_apply(args: &Args, action: &Action) -> Result<(), Error> {
    use Kind::*;
    let given: [(&str, bool, &[Kind]); 11] = [
        ("--out-dir", args.out_dir.is_some(), &[View, Write]),
        ("--frame", args.frame.is_some(), &[Render, PoseOut]),
        ("--frames", args.frames.is_some(), &[Render]),
        ("--mode", args.mode.is_some(), &[View, Render]),
        ("--skin", args.skin.is_some(), &[View, Render, PoseOut]),
        ("--size", args.size.is_some(), &[View, Render]),
        ("--samples", args.samples.is_some(), &[View, Render]),
        ("--show", args.show.is_some(), &[View, Render]),
        ("--bone", args.bone.is_some(), &[View, Render]),
        ("--fps", args.fps.is_some(), &[View]),
        ("--validate", args.validate, &[View, Render]),
    ];
    let Some(kind) = kind(action) else {
        return Ok(());
    };
    for (option, present, applies_to) in given {
        if present && !applies_to.contains(&kind) {
            let names: Vec<&str> = applies_to
                .iter()
                .map(|k| match k {
                    View => "the viewer",
                    Write => "--write",
                    Render => "--render",
                    PoseOut => "--pose-out",
                    Gltf => "--gltf",
                })
                .collect();
            return Err(usage_error(format!(
                "{option} does not apply to {}: it goes with {}",
                action.describe(),
                join_or(&names)
            )));
        }
    }
    Ok(())
}

/// "a", "a or b", "a, b or c".
fn join_or(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => one.to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// clap's error as one line in the program's words: what was expected, what was found.
fn one_line(e: &clap::Error) -> String {
    let context = |kind: ContextKind| match e.get(kind) {
        Some(ContextValue::String(s)) => Some(s.clone()),
        Some(ContextValue::Strings(v)) => Some(v.join(", ")),
        _ => None,
    };
    // The option named without its value placeholder: `--mode <MODE>` → `--mode`.
    let option = || {
        context(ContextKind::InvalidArg)
            .map(|a| a.split_whitespace().next().unwrap_or_default().to_string())
            .unwrap_or_default()
    };
    match e.kind() {
        ErrorKind::UnknownArgument => {
            let arg = context(ContextKind::InvalidArg).unwrap_or_default();
            if arg.starts_with('-') {
                let tip = context(ContextKind::SuggestedArg)
                    .map(|s| format!("; did you mean {s}?"))
                    .unwrap_or_default();
                format!("unknown option '{arg}'{tip}")
            } else {
                format!("expected two files, MESH.obj and MOTION.bvh, found more ('{arg}')")
            }
        }
        ErrorKind::MissingRequiredArgument => {
            let missing = match e.get(ContextKind::InvalidArg) {
                Some(ContextValue::Strings(v)) => v.len(),
                _ => 1,
            };
            format!(
                "expected two files, MESH.obj and MOTION.bvh, found {}",
                2usize.saturating_sub(missing)
            )
        }
        ErrorKind::InvalidValue => {
            let value = context(ContextKind::InvalidValue).unwrap_or_default();
            if value.is_empty() {
                format!("{} needs a value", option())
            } else {
                let valid = context(ContextKind::ValidValue)
                    .map(|v| v.replace(", ", " or "))
                    .unwrap_or_default();
                format!("{} is {valid}, found '{value}'", option())
            }
        }
        ErrorKind::ValueValidation => {
            // Our own value parsers' messages say it all.
            use std::error::Error as _;
            e.source()
                .map(|s| s.to_string())
                .unwrap_or_else(|| first_line(e))
        }
        ErrorKind::ArgumentConflict => {
            format!("{} is given twice", option())
        }
        _ => first_line(e),
    }
}

/// The first line of clap's own message, without its `error: `.
fn first_line(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let line = text.lines().next().unwrap_or_default();
    line.strip_prefix("error: ").unwrap_or(line).to_string()
}

fn parse_gltf(text: &str) -> Result<PathBuf, String> {
    let file = PathBuf::from(text);
    match GltfForm::of(&file) {
        Some(_) => Ok(file),
        None => Err(format!(
            "--gltf needs a file name ending in .glb or .gltf, found '{text}'"
        )),
    }
}

fn parse_frame(text: &str) -> Result<usize, String> {
    text.parse()
        .map_err(|_| format!("--frame needs a frame number (0, 1, …), found '{text}'"))
}

fn parse_range(text: &str) -> Result<FrameSelection, String> {
    let bad = || format!("--frames needs START:END:STEP (whole numbers, STEP ≥ 1), found '{text}'");
    let parts: Vec<&str> = text.split(':').collect();
    let [start, end, step] = parts.as_slice() else {
        return Err(bad());
    };
    let number = |s: &str| s.parse::<usize>().map_err(|_| bad());
    let (start, end, step) = (number(start)?, number(end)?, number(step)?);
    if step == 0 {
        return Err(bad());
    }
    Ok(FrameSelection::Range { start, end, step })
}

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let bad = || format!("--size needs WIDTHxHEIGHT, each 1 to 8192, found '{text}'");
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.parse().map_err(|_| bad())?;
    let h: u32 = h.parse().map_err(|_| bad())?;
    if !(1..=8192).contains(&w) || !(1..=8192).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

fn parse_samples(text: &str) -> Result<u32, String> {
    match text.parse::<u32>() {
        Ok(n) if SAMPLE_COUNTS.contains(&n) => Ok(n),
        _ => Err(format!("--samples is 1, 2, 4 or 8, found '{text}'")),
    }
}

/// `--bone N|NAME`: 0 is refused at once (§2 counts from 1); a number past the last bone
/// and an unknown name once the motion is read, before the rig.
fn parse_bone(text: &str) -> Result<BoneChoice, String> {
    match BoneChoice::parse(text) {
        BoneChoice::Number(0) => Err("--bone 0: bones are numbered from 1 (SPEC §2)".to_string()),
        BoneChoice::Name(name) if name.trim().is_empty() => {
            Err("--bone needs a bone number or a joint's name".to_string())
        }
        choice => Ok(choice),
    }
}

fn parse_fps(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(fps) if fps.is_finite() && fps > 0.0 && fps <= 1e6 => Ok(fps),
        _ => Err(format!(
            "--fps needs a number of frames per second > 0, found '{text}'"
        )),
    }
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
        assert_eq!(config.out_dir, PathBuf::from("."));
        assert_eq!(
            config.mode,
            DrawMode::Wire,
            "§6: the window starts in the wire frame"
        );
        assert_eq!(config.show, Show::Figure);
        let render = parse(&["a.obj", "b.bvh", "--render", "x.png"]).expect("valid --render");
        assert_eq!(
            render.mode,
            DrawMode::Solid,
            "--render draws solid unless told"
        );
    }

    /// §11: `--show weights --bone N|NAME` and `--show visibility`, for --render and as the
    /// viewer's first view; `--bone` only with `--show weights`.
    #[test]
    fn show_and_bone_are_read_and_checked() {
        let config = parse(&[
            "a.obj",
            "b.bvh",
            "--render",
            "x.png",
            "--show",
            "weights",
            "--bone",
            "LeftForeArm",
        ])
        .expect("valid weights picture");
        assert_eq!(config.show, Show::Weights);
        assert_eq!(config.bone, Some(BoneChoice::Name("LeftForeArm".into())));
        let config = parse(&["a.obj", "b.bvh", "--show", "weights", "--bone", "12"])
            .expect("the viewer may start in the weight view");
        assert_eq!(config.bone, Some(BoneChoice::Number(12)));
        let config = parse(&[
            "a.obj",
            "b.bvh",
            "--render",
            "x.png",
            "--show",
            "visibility",
        ])
        .expect("valid visibility picture");
        assert_eq!((config.show, config.bone), (Show::Visibility, None));
        for (args, reason) in [
            (
                vec!["a.obj", "b.bvh", "--render", "x.png", "--bone", "3"],
                "--bone goes with --show weights",
            ),
            (
                vec![
                    "a.obj",
                    "b.bvh",
                    "--render",
                    "x.png",
                    "--show",
                    "visibility",
                    "--bone",
                    "3",
                ],
                "--bone goes with --show weights",
            ),
            (
                vec!["a.obj", "b.bvh", "--show", "weights", "--bone", "0"],
                "--bone 0: bones are numbered from 1",
            ),
            (
                vec!["a.obj", "b.bvh", "--show", "heat"],
                "--show is weights or visibility, found 'heat'",
            ),
            (
                vec!["a.obj", "b.bvh", "--write", "--show", "weights"],
                "--show does not apply to --write",
            ),
        ] {
            let err = parse(&args).expect_err(&format!("{args:?} should be refused"));
            let message = err.to_string();
            assert!(
                message.contains(reason) && !message.contains('\n'),
                "message for {args:?} should be one line saying '{reason}', got: {message}"
            );
        }
    }

    #[test]
    fn render_options_are_read() {
        let config = parse(&[
            "a.obj",
            "--render",
            "x{}.png",
            "b.bvh",
            "--frames",
            "0:427:10",
            "--mode",
            "wire",
            "--skin",
            "dq",
            "--size",
            "320x200",
            "--samples",
            "8",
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
        assert_eq!(config.samples, Some(8));
        assert_eq!(
            parse(&["a.obj", "b.bvh"]).ok().map(|c| c.samples),
            Some(None),
            "no --samples: each action's own default"
        );
    }

    #[test]
    fn help_and_version_need_no_files() {
        for (args, expected) in [
            (vec!["--help"], "--pose-out"),
            (vec!["a.obj", "-h"], "Keys in the window"),
            (vec!["--version"], env!("CARGO_PKG_VERSION")),
        ] {
            let config = parse(&args).unwrap_or_else(|e| panic!("{args:?} is refused: {e}"));
            let Action::Help { text } = &config.action else {
                panic!(
                    "{args:?} should print help or the version, got {:?}",
                    config.action
                );
            };
            assert!(
                text.contains(expected),
                "{args:?} should print a text with '{expected}', got:\n{text}"
            );
        }
    }

    #[test]
    fn bad_options_are_refused_with_a_reason_on_one_line() {
        for (args, reason) in [
            (
                vec!["a.obj"],
                "expected two files, MESH.obj and MOTION.bvh, found 1",
            ),
            (
                vec![],
                "expected two files, MESH.obj and MOTION.bvh, found 0",
            ),
            (vec!["a.obj", "b.bvh", "c.obj"], "found more ('c.obj')"),
            (vec!["a.obj", "b.bvh", "--frames", "1:2:0"], "STEP ≥ 1"),
            (vec!["a.obj", "b.bvh", "--size", "0x10"], "1 to 8192"),
            (vec!["a.obj", "b.bvh", "--samples", "3"], "1, 2, 4 or 8"),
            (
                vec!["a.obj", "b.bvh", "--samples"],
                "--samples needs a value",
            ),
            (
                vec!["a.obj", "b.bvh", "--mode", "flat"],
                "--mode is wire or solid, found 'flat'",
            ),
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
            (
                vec!["a.obj", "b.bvh", "--write", "--write"],
                "--write is given twice",
            ),
        ] {
            let err = parse(&args).expect_err(&format!("{args:?} should be refused"));
            let message = err.to_string();
            assert!(
                message.contains(reason) && message.ends_with("(try --help)"),
                "message for {args:?} should say '{reason}' and point to --help, got: {message}"
            );
            assert!(
                !message.contains('\n'),
                "message for {args:?} should be one line, got:\n{message}"
            );
        }
    }

    /// §9: `--frame` for the viewer, `--mode` for `--write` and the like are errors.
    #[test]
    fn an_option_that_does_not_apply_to_the_action_is_refused() {
        for (args, reason) in [
            (
                vec!["a.obj", "b.bvh", "--frame", "5"],
                "--frame does not apply to the viewer: it goes with --render or --pose-out",
            ),
            (
                vec!["a.obj", "b.bvh", "--write", "--mode", "wire"],
                "--mode does not apply to --write: it goes with the viewer or --render",
            ),
            (
                vec!["a.obj", "b.bvh", "--render", "x.png", "--fps", "30"],
                "--fps does not apply to --render: it goes with the viewer",
            ),
            (
                vec![
                    "a.obj",
                    "b.bvh",
                    "--pose-out",
                    "p.obj",
                    "--frame",
                    "1",
                    "--frames",
                    "0:2:1",
                ],
                "give --frame or --frames, not both",
            ),
            (
                vec![
                    "a.obj",
                    "b.bvh",
                    "--pose-out",
                    "p.obj",
                    "--frame",
                    "1",
                    "--size",
                    "9x9",
                ],
                "--size does not apply to --pose-out",
            ),
            (
                vec!["a.obj", "b.bvh", "--write", "--validate"],
                "--validate does not apply to --write",
            ),
            (
                vec!["a.obj", "b.bvh", "--render", "x.png", "--out-dir", "d"],
                "--out-dir does not apply to --render",
            ),
            (
                vec!["a.obj", "b.bvh", "--gltf", "fig.glb", "--frames", "0:9:1"],
                "--frames does not apply to --gltf",
            ),
            (
                vec!["a.obj", "b.bvh", "--gltf", "fig.glb", "--skin", "dq"],
                "--skin does not apply to --gltf",
            ),
        ] {
            let err = parse(&args).expect_err(&format!("{args:?} should be refused"));
            assert!(
                err.to_string().contains(reason),
                "message for {args:?} should say '{reason}', got: {err}"
            );
        }
        // And what does apply is accepted.
        for args in [
            vec!["a.obj", "b.bvh", "--write", "--out-dir", "d", "--quiet"],
            vec![
                "a.obj",
                "b.bvh",
                "--pose-out",
                "p.obj",
                "--frame",
                "3",
                "--skin",
                "dq",
            ],
            vec![
                "a.obj", "b.bvh", "--fps", "30", "--mode", "wire", "--size", "640x480",
            ],
            vec![
                "a.obj",
                "b.bvh",
                "--render",
                "x.png",
                "--frame",
                "3",
                "--validate",
            ],
        ] {
            parse(&args).unwrap_or_else(|e| panic!("{args:?} should be accepted, got: {e}"));
        }
    }
}
