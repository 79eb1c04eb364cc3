//! The command line (spec §1, §9). clap (derive) reads the arguments into [`Args`] and checks
//! everything it can be told: the actions are one group (at most one is given), `--frame` and
//! `--frames` exclude each other, `--pose-out` requires `--frame`, values are parsed, and the
//! defaults that do not depend on the action are declared on their options (so `--help` shows
//! them). [`APPLIES`] is the one table of which option applies to which action: an option given
//! for an action it does not apply to is refused (§9), and `--help` names, beside each option,
//! the actions it goes with. Every error is one line ending in "(try --help)", exit status 2
//! (§8), never clap's multi-line report.

use std::fmt::Display;
use std::path::PathBuf;

use clap::error::{ContextKind, ContextValue, ErrorKind};
use clap::parser::ValueSource;
use clap::{Arg, ArgGroup, ArgMatches, Command, CommandFactory, FromArgMatches, Parser, ValueEnum};

use crate::app::colouring::{BoneChoice, Show};
use crate::error::Error;
use crate::export::gltf::GltfForm;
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
}

impl Action {
    fn kind(&self) -> Kind {
        match self {
            Action::View => Kind::View,
            Action::Write => Kind::Write,
            Action::Render { .. } => Kind::Render,
            Action::PoseOut { .. } => Kind::PoseOut,
            Action::Gltf { .. } => Kind::Gltf,
        }
    }
}

/// What the command line asks for: an action to run, or a text to print (`--help`,
/// `--version`) without reading anything.
#[derive(Clone, Debug, PartialEq)]
pub enum Invocation {
    Run(Config),
    Print(String),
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
    /// `--fit`: place the BVH's skeleton inside the mesh first (§13), with every action.
    pub fit: bool,
    /// `--influences N`: joints a vertex (1 to 8) of the glTF export and of what is played
    /// (§12); `None`: every weight in the viewer, `--render` and `--pose-out`,
    /// [`GLTF_INFLUENCES`] for `--gltf`.
    pub influences: Option<u8>,
    /// `--camera`: the camera of `--render`'s pictures (§14).
    pub camera: CameraChoice,
    /// `--weights`: the attachment (§4 or §16), with every action.
    pub weights: WeightsChoice,
    /// `--look`: a character's materials and textures in the solid figure (issue 24), in
    /// `--render`'s pictures and at the viewer's start (key `M`).
    pub look: LookChoice,
}

impl Config {
    /// How the scene is made: `--fit` and `--weights`.
    pub fn making(&self) -> crate::app::scene::Making {
        crate::app::scene::Making {
            fit: self.fit,
            weights: match self.weights {
                WeightsChoice::Visible => crate::rig::Attachment::Visible,
                WeightsChoice::Robust => crate::rig::Attachment::Robust,
            },
        }
    }
}

/// `--weights visible|robust` (spec §4, §16).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum WeightsChoice {
    /// §4 exactly: the closest bones each vertex can see.
    #[default]
    Visible,
    /// §16: the bones near each vertex whatever other pieces hide them.
    Robust,
}

/// `--look textured|plain`: a character drawn with its materials and textures, or as the
/// course's figure. A mesh without materials (an OBJ) is drawn plain either way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum LookChoice {
    #[default]
    Textured,
    Plain,
}

/// `--camera motion|pose` (§14).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum CameraChoice {
    /// The initial camera of §6, framed on the rest pose and the whole motion.
    #[default]
    Motion,
    /// Framed on the poses drawn only: the frame of `--frame`, the rest pose without it, or
    /// every frame of `--frames` (one camera for all, so that a sequence does not jump).
    Pose,
}

/// §11: `--render` draws with four samples where the device offers them.
pub const RENDER_SAMPLES: u32 = 4;
/// The viewer starts with one (no multisampling): four cost lavapipe the 120 frames per second
/// of §10 (docs/antialiasing.md has the numbers); `m` turns [`RENDER_SAMPLES`] on.
pub const VIEWER_SAMPLES: u32 = 1;
/// §12: joints a vertex of `--gltf` (and the key `g`) without `--influences`: the one set of
/// four every glTF reader supports.
pub const GLTF_INFLUENCES: u8 = 4;
/// `--influences`' range (§12): one or two sets of four.
const MAX_INFLUENCES: u8 = 8;
/// `--size`'s default: the pictures' size and the window's first size.
const DEFAULT_SIZE: &str = "800x600";
/// `--fps`'s default (§6).
const DEFAULT_FPS: f64 = 120.0;

/// The keys of the viewer, after the options in `--help`.
const KEYS: &str = "\
Keys in the window: p play, P pause, s stop (rest pose, initial camera), q quit;
b/B/D linear/spherical/dual-quaternion skinning; L solid, l wire frame (the start); w write files;
g write MESH.glb into --out-dir; m multisampling (anti-aliasing) on/off; M a character's
textures on/off; v weight view on/off,
[ ] previous/next bone, V visibility view on/off; f camera that follows the figure on/off;
arrows, i/I move the camera; t/T, a/A, c/C rotate it (see README).";

const ACTIONS: &str = "Actions without a window (each runs alone; with none, the viewer opens)";
const PICTURES: &str = "Pictures and poses";
const WINDOW: &str = "The viewer";

/// The arguments as the user typed them. The defaults that depend on the action (`--mode`,
/// `--samples`) are filled in by [`Kind`]; the others are clap's.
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
    /// The mesh: a Wavefront OBJ file, or a character as .glb, .gltf or .fbx (spec §15)
    #[arg(value_name = "MESH")]
    mesh: PathBuf,
    /// The skeleton and its motion: a BVH file, the skeleton inside the mesh in its rest pose
    #[arg(value_name = "MOTION.bvh")]
    motion: PathBuf,
    /// Write meshout.obj motionout.bvh S.out C.out h.out L.out W.out, then exit
    #[arg(long, help_heading = ACTIONS)]
    write: bool,
    /// Render offscreen (the camera: --camera), then exit
    #[arg(long, value_name = "FILE.png", help_heading = ACTIONS)]
    render: Option<PathBuf>,
    /// Write the mesh skinned at --frame as an OBJ, then exit
    #[arg(long, value_name = "FILE.obj", help_heading = ACTIONS, requires = "frame")]
    pose_out: Option<PathBuf>,
    /// Write the rigged, animated figure as glTF 2.0 (FILE.gltf: JSON with FILE.bin beside
    /// it), then exit
    #[arg(long, value_name = "FILE.glb", help_heading = ACTIONS, value_parser = parse_gltf)]
    gltf: Option<PathBuf>,
    /// Where --write and the keys w and g put their files
    #[arg(long, value_name = "DIR", default_value = ".")]
    out_dir: PathBuf,
    /// 0-based motion frame (--render without it: the rest pose)
    #[arg(
        long,
        value_name = "N",
        help_heading = PICTURES,
        value_parser = parse_frame,
        conflicts_with = "frames"
    )]
    frame: Option<usize>,
    /// One picture per frame START, START+STEP, … below END; {} in FILE is the frame number
    #[arg(long, value_name = "START:END:STEP", help_heading = PICTURES, value_parser = parse_range)]
    frames: Option<FrameSelection>,
    #[arg(long, value_enum, help_heading = PICTURES, help = mode_help())]
    mode: Option<ModeArg>,
    /// Skinning
    #[arg(long, value_enum, default_value_t = SkinArg::Linear, help_heading = PICTURES)]
    skin: SkinArg,
    /// Picture size, and the window's initial size
    #[arg(
        long,
        value_name = "WxH",
        default_value = DEFAULT_SIZE,
        help_heading = PICTURES,
        value_parser = parse_size
    )]
    size: (u32, u32),
    #[arg(
        long,
        value_name = "N",
        help_heading = PICTURES,
        value_parser = parse_samples,
        help = samples_help()
    )]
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
    /// A character's materials and textures in the solid figure, or the plain figure; in the
    /// window, the look at the start (key M). A mesh without materials is always plain
    #[arg(
        long,
        value_enum,
        value_name = "textured|plain",
        hide_possible_values = true,
        default_value_t = LookChoice::Textured,
        help_heading = PICTURES
    )]
    look: LookChoice,
    /// Playback speed in motion frames per second
    #[arg(
        long,
        value_name = "N",
        default_value_t = DEFAULT_FPS,
        help_heading = WINDOW,
        value_parser = parse_fps
    )]
    fps: f64,
    /// The camera of the pictures: the initial camera, framed on the whole motion, or one
    /// framed on the pose drawn (with --frames, on all the poses drawn)
    #[arg(
        long,
        value_enum,
        value_name = "motion|pose",
        hide_possible_values = true,
        default_value_t = CameraChoice::Motion,
        help_heading = PICTURES
    )]
    camera: CameraChoice,
    #[arg(long, value_name = "N", value_parser = parse_influences, help = influences_help())]
    influences: Option<u8>,
    /// Place the BVH's skeleton inside the mesh first (spec §13)
    #[arg(long)]
    fit: bool,
    /// The attachment: spec §4 as written (visible), or §16's for characters of several pieces
    /// and layers (robust)
    #[arg(long, value_enum, value_name = "visible|robust", default_value_t = WeightsChoice::Visible)]
    weights: WeightsChoice,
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

impl From<ModeArg> for DrawMode {
    fn from(mode: ModeArg) -> DrawMode {
        match mode {
            ModeArg::Wire => DrawMode::Wire,
            ModeArg::Solid => DrawMode::Solid,
        }
    }
}

/// `--show`, as the command line spells it.
#[derive(Clone, Copy, Debug, PartialEq, ValueEnum)]
enum ShowArg {
    Weights,
    Visibility,
}

impl From<ShowArg> for Show {
    fn from(show: ShowArg) -> Show {
        match show {
            ShowArg::Weights => Show::Weights,
            ShowArg::Visibility => Show::Visibility,
        }
    }
}

/// `--skin`, as the command line spells it.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum SkinArg {
    Linear,
    Spherical,
    Dq,
}

impl From<SkinArg> for SkinMethod {
    fn from(skin: SkinArg) -> SkinMethod {
        match skin {
            SkinArg::Linear => SkinMethod::Linear,
            SkinArg::Spherical => SkinMethod::Spherical,
            SkinArg::Dq => SkinMethod::DualQuaternion,
        }
    }
}

/// The actions, as the table of options names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    View,
    Write,
    Render,
    PoseOut,
    Gltf,
}

use Kind::{Gltf, PoseOut, Render, View, Write};

const EVERY_ACTION: &[Kind] = &[View, Write, Render, PoseOut, Gltf];

impl Kind {
    /// The option that chooses the action (none for the viewer).
    fn option(self) -> Option<&'static str> {
        match self {
            View => None,
            Write => Some("write"),
            Render => Some("render"),
            PoseOut => Some("pose_out"),
            Gltf => Some("gltf"),
        }
    }

    /// How a message names the action.
    fn name(self) -> &'static str {
        match self {
            View => "the viewer",
            Write => "--write",
            Render => "--render",
            PoseOut => "--pose-out",
            Gltf => "--gltf",
        }
    }

    /// `--mode`'s default: the wire frame in the viewer (§6), solid pictures.
    fn mode(self) -> DrawMode {
        match self {
            View => DrawMode::Wire,
            _ => DrawMode::Solid,
        }
    }
}

/// §9: which option applies to which action, for every option but the actions themselves.
/// An option given for an action it does not apply to is an error, not silently ignored.
/// `--bone` comes before `--show` so that a refused `--show weights --bone N` names `--bone`.
const APPLIES: [(&str, &[Kind]); 17] = [
    ("out_dir", &[View, Write]),
    ("frame", &[Render, PoseOut]),
    ("frames", &[Render]),
    ("mode", &[View, Render]),
    ("skin", &[View, Render, PoseOut]),
    ("size", &[View, Render]),
    ("samples", &[View, Render]),
    ("bone", &[View, Render]),
    ("show", &[View, Render]),
    ("look", &[View, Render]),
    ("fps", &[View]),
    ("camera", &[Render]),
    ("influences", &[View, Render, PoseOut, Gltf]),
    ("fit", EVERY_ACTION),
    ("weights", EVERY_ACTION),
    ("validate", &[View, Render]),
    ("quiet", EVERY_ACTION),
];

fn applies_to(id: &str) -> Option<&'static [Kind]> {
    APPLIES
        .iter()
        .find(|(option, _)| *option == id)
        .map(|(_, kinds)| *kinds)
}

fn mode_help() -> String {
    format!(
        "Wire frame or solid [default: {} for --render, {} in the window]",
        Render.mode().name(),
        View.mode().name()
    )
}

fn influences_help() -> String {
    format!(
        "Joints per vertex (1 to {MAX_INFLUENCES}) of the glTF export and of what is played with \
         it (spec §12) [default: {GLTF_INFLUENCES} for --gltf, every weight for the others]"
    )
}

fn samples_help() -> String {
    format!(
        "Anti-aliasing: samples per pixel ({}), 1 for none; fewer where the device has fewer \
         [default: {RENDER_SAMPLES} for --render, {VIEWER_SAMPLES} in the window, where the key \
         m turns it on and off]",
        join_or(&SAMPLE_COUNTS)
    )
}

/// The command clap parses: [`Args`], the actions made one group, and each option's help
/// ending with the actions [`APPLIES`] says it goes with.
fn command() -> Command {
    let actions = ArgGroup::new("action").args(EVERY_ACTION.iter().filter_map(|k| k.option()));
    Args::command().group(actions).mut_args(|arg| {
        let Some(kinds) = applies_to(arg.get_id().as_str()) else {
            return arg;
        };
        if kinds == EVERY_ACTION {
            return arg;
        }
        let mut help = arg.get_help().map(ToString::to_string).unwrap_or_default();
        let names: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
        // Before a default the help states itself, as clap puts its own after.
        let at = help.find(" [default:").unwrap_or(help.len());
        help.insert_str(at, &format!(" [with {}]", join_or(&names)));
        arg.help(help)
    })
}

/// Parses the arguments after the program name.
pub fn parse_args<I: IntoIterator<Item = String>>(args: I) -> Result<Invocation, Error> {
    let program = std::iter::once("personviewer".to_string());
    let command = command();
    let matches = match command.clone().try_get_matches_from(program.chain(args)) {
        Ok(matches) => matches,
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            return Ok(Invocation::Print(
                e.render().to_string().trim_end().to_string(),
            ));
        }
        Err(e) => return Err(usage_error(one_line(&e))),
    };
    let args = Args::from_arg_matches(&matches).map_err(|e| usage_error(one_line(&e)))?;
    let action = args.action();
    check_options_apply(&command, &matches, action.kind())?;
    if args.bone.is_some() && args.show != Some(ShowArg::Weights) {
        return Err(usage_error("--bone goes with --show weights"));
    }
    Ok(Invocation::Run(args.config(action)))
}

fn usage_error(message: impl Into<String>) -> Error {
    Error::Usage(format!("{} (try --help)", message.into()))
}

impl Args {
    /// The action chosen: clap has let through at most one, and `--pose-out` only with
    /// `--frame`.
    fn action(&self) -> Action {
        if self.write {
            Action::Write
        } else if let Some(file) = self.render.clone() {
            Action::Render { file }
        } else if let Some(file) = self.pose_out.clone() {
            let frame = self.frame.expect("clap requires --frame with --pose-out");
            Action::PoseOut { file, frame }
        } else if let Some(file) = self.gltf.clone() {
            Action::Gltf { file }
        } else {
            Action::View
        }
    }

    fn config(self, action: Action) -> Config {
        let kind = action.kind();
        Config {
            frames: match (self.frame, self.frames) {
                (Some(f), _) => FrameSelection::One(f),
                (None, Some(range)) => range,
                (None, None) => FrameSelection::Rest,
            },
            mode: self.mode.map_or(kind.mode(), DrawMode::from),
            action,
            mesh: self.mesh,
            motion: self.motion,
            out_dir: self.out_dir,
            skin: self.skin.into(),
            size: self.size,
            show: self.show.map_or(Show::Figure, Show::from),
            bone: self.bone,
            validate: self.validate,
            samples: self.samples,
            fps: self.fps,
            quiet: self.quiet,
            fit: self.fit,
            weights: self.weights,
            look: self.look,
            influences: self.influences,
            camera: self.camera,
        }
    }
}

/// §9: the first option given on the command line that [`APPLIES`] says does not go with
/// `kind`, as one line naming the option, the action, and the actions it goes with.
fn check_options_apply(command: &Command, matches: &ArgMatches, kind: Kind) -> Result<(), Error> {
    for (id, kinds) in APPLIES {
        let given = matches.value_source(id) == Some(ValueSource::CommandLine);
        if given && !kinds.contains(&kind) {
            let names: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
            return Err(usage_error(format!(
                "{} does not apply to {}: it goes with {}",
                option_name(command, id),
                kind.name(),
                join_or(&names)
            )));
        }
    }
    Ok(())
}

/// `--out-dir` for `out_dir`: the option as the user types it.
fn option_name(command: &Command, id: &str) -> String {
    let long = command
        .get_arguments()
        .find(|arg| arg.get_id() == id)
        .and_then(Arg::get_long);
    format!("--{}", long.unwrap_or(id))
}

/// "a", "a or b", "a, b or c".
fn join_or<T: Display>(items: &[T]) -> String {
    let names: Vec<String> = items.iter().map(ToString::to_string).collect();
    match names.as_slice() {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// clap's error as one line in the program's words: what was expected, what was found.
fn one_line(e: &clap::Error) -> String {
    let context = |kind: ContextKind| match e.get(kind) {
        Some(ContextValue::String(s)) => vec![s.clone()],
        Some(ContextValue::Strings(v)) => v.clone(),
        _ => Vec::new(),
    };
    // An argument as clap shows it, `--mode <MODE>`, named as the user types it: `--mode`.
    let named = |kind: ContextKind| -> Vec<String> {
        let names = context(kind).into_iter();
        names
            .map(|a| a.split(' ').next().unwrap_or_default().to_string())
            .collect()
    };
    let first = |kind: ContextKind| named(kind).into_iter().next().unwrap_or_default();
    match e.kind() {
        ErrorKind::UnknownArgument => {
            let arg = context(ContextKind::InvalidArg).join(" ");
            if !arg.starts_with('-') {
                return format!("expected two files, MESH and MOTION.bvh, found more ('{arg}')");
            }
            let tip = context(ContextKind::SuggestedArg);
            let tip = tip.first().map(|s| format!("; did you mean {s}?"));
            format!("unknown option '{arg}'{}", tip.unwrap_or_default())
        }
        ErrorKind::MissingRequiredArgument => {
            let missing = context(ContextKind::InvalidArg);
            let files = missing.iter().filter(|a| !a.starts_with('-')).count();
            if files > 0 {
                return format!(
                    "expected two files, MESH and MOTION.bvh, found {}",
                    2usize.saturating_sub(files)
                );
            }
            format!("missing {}; {}", join_or(&missing), usage(e))
        }
        ErrorKind::InvalidValue => {
            let value = context(ContextKind::InvalidValue).join(" ");
            let option = first(ContextKind::InvalidArg);
            if value.is_empty() {
                return format!("{option} needs a value");
            }
            let valid = join_or(&context(ContextKind::ValidValue));
            format!("{option} is {valid}, found '{value}'")
        }
        // The program's own value parsers' messages say it all.
        ErrorKind::ValueValidation => std::error::Error::source(e)
            .map(|s| s.to_string())
            .unwrap_or_else(|| first_line(e)),
        ErrorKind::ArgumentConflict => {
            let (option, others) = (first(ContextKind::InvalidArg), named(ContextKind::PriorArg));
            if others == [option.clone()] {
                return format!("{option} is given twice");
            }
            let actions: Vec<&str> = EVERY_ACTION.iter().map(|k| k.name()).collect();
            let all_actions = others
                .iter()
                .chain([&option])
                .all(|a| actions.contains(&a.as_str()));
            let why = if all_actions {
                ": the actions each run alone"
            } else {
                ""
            };
            format!("give {option} or {}, not both{why}", join_or(&others))
        }
        _ => first_line(e),
    }
}

/// The usage line clap made for the arguments given, on one line.
fn usage(e: &clap::Error) -> String {
    match e.get(ContextKind::Usage) {
        Some(ContextValue::StyledStr(usage)) => {
            let text = usage.to_string();
            let words: Vec<&str> = text.split_whitespace().collect();
            words.join(" ").replacen("Usage:", "usage:", 1)
        }
        _ => String::new(),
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
        _ => Err(format!(
            "--samples is {}, found '{text}'",
            join_or(&SAMPLE_COUNTS)
        )),
    }
}

/// `--bone N|NAME`: 0 is refused at once (§2 counts from 1); a number past the last bone
/// and an unknown name once the motion is read, before the rig.
fn parse_bone(text: &str) -> Result<BoneChoice, String> {
    match BoneChoice::parse(text) {
        BoneChoice::Number(0) => Err("--bone 0: bones are numbered from 1 (spec §2)".to_string()),
        BoneChoice::Name(name) if name.trim().is_empty() => {
            Err("--bone needs a bone number or a joint's name".to_string())
        }
        choice => Ok(choice),
    }
}

fn parse_influences(text: &str) -> Result<u8, String> {
    match text.parse::<u8>() {
        Ok(n) if (1..=MAX_INFLUENCES).contains(&n) => Ok(n),
        _ => Err(format!(
            "--influences is a number of joints, 1 to {MAX_INFLUENCES}, found '{text}'"
        )),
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
        match parse_args(args.iter().map(|s| s.to_string()))? {
            Invocation::Run(config) => Ok(config),
            Invocation::Print(text) => panic!("{args:?} should run an action, prints:\n{text}"),
        }
    }

    fn refusal(args: &[&str]) -> String {
        let err = parse(args).expect_err(&format!("{args:?} should be refused"));
        let message = err.to_string();
        assert!(
            message.ends_with("(try --help)") && !message.contains('\n'),
            "the message for {args:?} should be one line pointing to --help, got:\n{message}"
        );
        message
    }

    #[test]
    fn two_files_open_the_viewer_with_the_defaults() {
        let config = parse(&["a.obj", "b.bvh"]).expect("two files are a valid invocation");
        assert_eq!(config.action, Action::View);
        assert_eq!(config.mesh, PathBuf::from("a.obj"));
        assert_eq!(config.motion, PathBuf::from("b.bvh"));
        assert_eq!(config.fps, 120.0);
        assert_eq!(config.size, (800, 600));
        assert_eq!(config.out_dir, PathBuf::from("."));
        assert_eq!(config.skin, SkinMethod::Linear);
        assert_eq!(
            config.mode,
            DrawMode::Wire,
            "§6: the window starts in the wire frame"
        );
        assert_eq!(config.show, Show::Figure);
        assert_eq!(
            (config.fit, config.influences, config.camera),
            (false, None, CameraChoice::Motion),
            "no fitting, every weight, the camera of §6"
        );
        assert_eq!(
            config.samples, None,
            "no --samples: each action's own default"
        );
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
        let render = ["a.obj", "b.bvh", "--render", "x.png"];
        let config =
            parse(&[&render[..], &["--show", "weights", "--bone", "LeftForeArm"]].concat())
                .expect("valid weights picture");
        assert_eq!(config.show, Show::Weights);
        assert_eq!(config.bone, Some(BoneChoice::Name("LeftForeArm".into())));
        let config = parse(&["a.obj", "b.bvh", "--show", "weights", "--bone", "12"])
            .expect("the viewer may start in the weight view");
        assert_eq!(config.bone, Some(BoneChoice::Number(12)));
        let config = parse(&[&render[..], &["--show", "visibility"]].concat())
            .expect("valid visibility picture");
        assert_eq!((config.show, config.bone), (Show::Visibility, None));
        for (extra, reason) in [
            (&["--bone", "3"][..], "--bone goes with --show weights"),
            (
                &["--show", "visibility", "--bone", "3"],
                "--bone goes with --show weights",
            ),
            (
                &["--show", "weights", "--bone", "0"],
                "--bone 0: bones are numbered from 1",
            ),
            (
                &["--show", "heat"],
                "--show is weights or visibility, found 'heat'",
            ),
        ] {
            let message = refusal(&[&render[..], extra].concat());
            assert!(
                message.contains(reason),
                "message for {extra:?} should say '{reason}', got: {message}"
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
    }

    /// §12, §13, §14: `--fit`, `--influences N` (1 to 8) and `--camera motion|pose`.
    #[test]
    fn fit_influences_and_camera_are_read_and_checked() {
        let render = ["a.obj", "b.bvh", "--render", "x.png"];
        let config = parse(
            &[
                &render[..],
                &["--fit", "--influences", "8", "--camera", "pose"],
            ]
            .concat(),
        )
        .expect("valid render invocation");
        assert!(config.fit);
        assert_eq!(config.influences, Some(8));
        assert_eq!(config.camera, CameraChoice::Pose);
        let config = parse(&[
            "a.obj",
            "b.bvh",
            "--gltf",
            "f.glb",
            "--fit",
            "--influences",
            "1",
        ])
        .expect("valid glTF invocation");
        assert_eq!((config.fit, config.influences), (true, Some(1)));
        for (extra, reason) in [
            (
                &["--influences", "0"][..],
                "--influences is a number of joints, 1 to 8, found '0'",
            ),
            (
                &["--influences", "9"],
                "--influences is a number of joints, 1 to 8, found '9'",
            ),
            (
                &["--camera", "side"],
                "--camera is motion or pose, found 'side'",
            ),
        ] {
            let message = refusal(&[&render[..], extra].concat());
            assert!(
                message.contains(reason),
                "message for {extra:?} should say '{reason}', got: {message}"
            );
        }
    }

    #[test]
    fn help_and_version_need_no_files() {
        for (args, expected) in [
            (vec!["--help"], "--pose-out"),
            (vec!["a.obj", "-h"], "Keys in the window"),
            (vec!["--version"], env!("CARGO_PKG_VERSION")),
        ] {
            let invocation = parse_args(args.iter().map(|s| s.to_string()))
                .unwrap_or_else(|e| panic!("{args:?} is refused: {e}"));
            let Invocation::Print(text) = invocation else {
                panic!("{args:?} should print help or the version, got {invocation:?}");
            };
            assert!(
                text.contains(expected),
                "{args:?} should print a text with '{expected}', got:\n{text}"
            );
        }
    }

    /// The help shows the defaults and, from the table, the actions each option goes with.
    #[test]
    fn help_shows_defaults_and_where_each_option_applies() {
        let Ok(Invocation::Print(help)) = parse_args(["--help".to_string()]) else {
            panic!("--help prints the help");
        };
        let flat = help.split_whitespace().collect::<Vec<_>>().join(" ");
        for expected in [
            "[default: 800x600]",
            "[default: 120]",
            "[default: linear]",
            "[default: solid for --render, wire in the window]",
            "[default: 4 for --render, 1 in the window",
            "[with the viewer or --write]",
            "[with --render or --pose-out]",
            "[with the viewer, --render or --pose-out]",
            "[with --render] [default: motion]",
            "[with the viewer, --render, --pose-out or --gltf] [default: 4 for --gltf",
        ] {
            assert!(
                flat.contains(expected),
                "--help should say '{expected}':\n{help}"
            );
        }
        let quiet = help
            .lines()
            .find(|l| l.contains("--quiet"))
            .expect("--quiet is in --help");
        assert!(
            !quiet.contains("[with"),
            "--quiet goes with every action: {quiet}"
        );
    }

    #[test]
    fn bad_options_are_refused_with_a_reason_on_one_line() {
        for (args, reason) in [
            (
                vec!["a.obj"],
                "expected two files, MESH and MOTION.bvh, found 1",
            ),
            (vec![], "expected two files, MESH and MOTION.bvh, found 0"),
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
                vec!["a.obj", "b.bvh", "--write", "--write"],
                "--write is given twice",
            ),
        ] {
            let message = refusal(&args);
            assert!(
                message.contains(reason),
                "message for {args:?} should say '{reason}', got: {message}"
            );
        }
    }

    /// What clap checks from the declarations: one action, `--frame` or `--frames`, and
    /// `--pose-out` with `--frame`.
    #[test]
    fn actions_run_alone_and_pose_out_needs_a_frame() {
        for (extra, reason) in [
            (&["--write", "--render", "x.png"][..], "each run alone"),
            (&["--gltf", "f.glb", "--write"], "each run alone"),
            (&["--pose-out", "p.obj"], "missing --frame"),
            (
                &["--render", "x.png", "--frame", "1", "--frames", "0:2:1"],
                "not both",
            ),
        ] {
            let message = refusal(&[&["a.obj", "b.bvh"][..], extra].concat());
            assert!(
                message.contains(reason),
                "message for {extra:?} should say '{reason}', got: {message}"
            );
        }
        let config = parse(&["a.obj", "b.bvh", "--pose-out", "p.obj", "--frame", "3"])
            .expect("--pose-out with --frame");
        assert_eq!(
            config.action,
            Action::PoseOut {
                file: PathBuf::from("p.obj"),
                frame: 3
            }
        );
    }

    /// Every option but the actions (and --help, --version) is in the table, and every
    /// entry of the table is an option.
    #[test]
    fn the_table_covers_every_option() {
        let command = command();
        let actions: Vec<&str> = EVERY_ACTION.iter().filter_map(|k| k.option()).collect();
        for arg in command.get_arguments() {
            let id = arg.get_id().as_str();
            if arg.is_positional() || actions.contains(&id) || ["help", "version"].contains(&id) {
                continue;
            }
            assert!(applies_to(id).is_some(), "{id} is missing from APPLIES");
        }
        for (id, _) in APPLIES {
            assert!(
                command.get_arguments().any(|arg| arg.get_id() == id),
                "APPLIES names {id}, which is not an option"
            );
        }
    }

    fn action_args(kind: Kind) -> Vec<&'static str> {
        match kind {
            View => vec![],
            Write => vec!["--write"],
            Render => vec!["--render", "x.png"],
            PoseOut => vec!["--pose-out", "p.obj", "--frame", "1"],
            Gltf => vec!["--gltf", "f.glb"],
        }
    }

    /// An example of each option of [`APPLIES`], as a user gives it.
    fn example(id: &str) -> Vec<&'static str> {
        match id {
            "out_dir" => vec!["--out-dir", "d"],
            "frame" => vec!["--frame", "3"],
            "frames" => vec!["--frames", "0:9:1"],
            "mode" => vec!["--mode", "wire"],
            "skin" => vec!["--skin", "dq"],
            "size" => vec!["--size", "9x9"],
            "samples" => vec!["--samples", "1"],
            "bone" => vec!["--bone", "2", "--show", "weights"],
            "show" => vec!["--show", "visibility"],
            "fps" => vec!["--fps", "30"],
            "camera" => vec!["--camera", "pose"],
            "influences" => vec!["--influences", "4"],
            "weights" => vec!["--weights", "robust"],
            "look" => vec!["--look", "plain"],
            other => vec![["--validate", "--quiet", "--fit"]
                .into_iter()
                .find(|o| o[2..] == *other)
                .unwrap_or_else(|| panic!("no example of {other}"))],
        }
    }

    /// §9: each option is accepted with the actions of the table and refused, in one line
    /// naming it and the action, with every other.
    #[test]
    fn an_option_applies_to_the_actions_of_the_table_and_no_other() {
        for (id, kinds) in APPLIES {
            for &kind in EVERY_ACTION {
                let mut args = vec!["a.obj", "b.bvh"];
                args.extend(action_args(kind));
                match (kind, id) {
                    // --pose-out's own --frame; --frames there is a conflict with it.
                    (PoseOut, "frame") => {}
                    (PoseOut, "frames") => continue,
                    _ => args.extend(example(id)),
                }
                if kinds.contains(&kind) {
                    parse(&args).unwrap_or_else(|e| panic!("{args:?} is refused: {e}"));
                    continue;
                }
                let names: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
                let expected = format!(
                    "{} does not apply to {}: it goes with {} (try --help)",
                    example(id)[0],
                    kind.name(),
                    join_or(&names)
                );
                assert_eq!(refusal(&args), expected, "for {args:?}");
            }
        }
        // The messages in full, for two options.
        assert_eq!(
            refusal(&["a.obj", "b.bvh", "--frame", "5"]),
            "--frame does not apply to the viewer: it goes with --render or --pose-out (try --help)"
        );
        assert_eq!(
            refusal(&["a.obj", "b.bvh", "--gltf", "f.glb", "--skin", "dq"]),
            "--skin does not apply to --gltf: it goes with the viewer, --render or --pose-out \
             (try --help)"
        );
    }
}
