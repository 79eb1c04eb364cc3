//! The viewer window (spec §6, §11): winit 0.30's `ApplicationHandler` over the
//! [`WindowRenderer`], with the keys of §6, a wall-clock playback clock, mouse orbit and zoom,
//! the weight and visibility views (`v`, `[`, `]`, `V`), the camera that follows the figure
//! (`f`), a character's materials and textures on and off (`M`, issue 24), and a title that
//! shows frame, playback speed, skin mode, draw mode and look, view and frame time.

use std::cell::OnceCell;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use glam::DVec3;
use winit::application::ApplicationHandler;
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::{Window, WindowId};

use crate::app::camera::Camera;
use crate::app::cli::{Config, LookChoice, GLTF_INFLUENCES, RENDER_SAMPLES, VIEWER_SAMPLES};
use crate::app::colouring::{bone_label, vertex_colours, Show, View, VisibilityCounts};
use crate::app::follow::FollowPath;
use crate::app::headless::{
    first_bone, geometry, initial_camera, push_constants, VALIDATION_FAILED,
};
use crate::app::influences::write_reduced;
use crate::app::looks::look_of;
use crate::app::pose::Poser;
use crate::app::scene::{Reporter, Scene};
use crate::error::{Error, Result};
use crate::export::outputs::write_outputs;
use crate::render::core::validation_error_reported;
use crate::render::looks::LookDesc;
use crate::render::pass::DrawParams;
use crate::render::renderer::FrameTimings;
use crate::render::window::{DrawOutcome, WindowRenderer};
use crate::render::DrawMode;
use crate::skinning::influences::Reduced;
use crate::skinning::SkinMethod;

/// §6: camera translation per arrow or i/I press, in scene units.
const STEP: f64 = 0.1;
/// §6: camera rotation per t/T, a/A, c/C press.
const TURN_DEGREES: f64 = 10.0;
/// Mouse orbit: radians per pixel dragged.
const ORBIT_PER_PIXEL: f64 = 0.01;
/// How often the title is refreshed while playing (X servers dislike a title per frame).
const TITLE_INTERVAL: Duration = Duration::from_millis(250);

/// Which pose is shown, and how it advances (§6 `p`, `P`, `s`).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Playback {
    /// The rest pose (at start and after `s`).
    Rest,
    /// Frozen at a motion frame (after `P`).
    Paused(usize),
    /// Playing in a loop: `first` was shown at `since`, then `fps` frames a second.
    Playing { first: usize, since: Instant },
}

impl Playback {
    /// The motion frame shown now (`None`: rest pose).
    fn frame(&self, fps: f64, frame_count: usize, now: Instant) -> Option<usize> {
        match *self {
            Playback::Rest => None,
            Playback::Paused(f) => Some(f),
            Playback::Playing { first, since } => {
                let advanced = (now.duration_since(since).as_secs_f64() * fps) as usize;
                Some((first + advanced) % frame_count.max(1))
            }
        }
    }
}

/// Everything the benchmark needs to drive the real per-frame path.
pub struct BenchPlan {
    /// Frames to draw while playing; then the viewer exits.
    pub frames: usize,
    /// Each drawn frame's split, and when its draw ended (for the frame period).
    pub timings: Vec<(FrameTimings, Instant)>,
    /// Called after each drawn frame with the number drawn so far (e.g. to read CPU time).
    pub on_frame: Option<Box<dyn FnMut(usize)>>,
}

struct Viewer<'a> {
    config: &'a Config,
    scene: &'a Scene,
    poser: Poser<'a>,
    initial_camera: Camera,
    /// The user's camera; while `following`, relative to the followed figure.
    camera: Camera,
    /// `f`: the camera follows the figure, shifted by `follow_path` (§6).
    following: bool,
    follow_path: FollowPath,
    playback: Playback,
    skin: SkinMethod,
    mode: DrawMode,
    /// §11: which view colours the figure, and the bone of the weight view (0-based; `[`/`]`
    /// select it, and it is kept while the weight view is off).
    shown: Show,
    bone: usize,
    visibility: VisibilityCounts,
    /// A character's textured look, until the renderer has taken it to the GPU; `has_look`
    /// says whether there is one, `textured` whether it is shown (`M`, `--look`).
    look: Option<LookDesc>,
    has_look: bool,
    textured: bool,
    // The renderer is declared (and dropped) before the window it draws into.
    renderer: Option<WindowRenderer>,
    window: Option<Window>,
    /// The window's inner size as last reported by Resized (asking X each frame is a round
    /// trip to the server).
    size: PhysicalSize<u32>,
    failure: Option<Error>,
    frame_time: Option<Duration>,
    /// `g` without `--influences`: the weights reduced to 4 joints a vertex, made at the
    /// first press and written again at the next ones (the reduction depends only on the
    /// scene, which does not change).
    gltf_influences: OnceCell<Reduced>,
    title_shown: Instant,
    drag: Option<PhysicalPosition<f64>>,
    cursor: PhysicalPosition<f64>,
    bench: Option<&'a mut BenchPlan>,
}

/// The connection to the display, made before the scene is read and rigged, so that a
/// missing display is said at once. Fails with a message in the user's words: no display, and
/// the actions that need none.
pub fn open_display() -> Result<EventLoop<()>> {
    EventLoop::new().map_err(|e| no_display(&e.to_string()))
}

/// The error for a display that cannot be used. winit's message starts with where inside
/// winit it was raised (`os error at …/winit-0.30/src/….rs:765: neither … is set.`); that
/// part says nothing to a user and is left out.
fn no_display(winit_message: &str) -> Error {
    let what = winit_message
        .split_once(".rs:")
        .and_then(|(_, rest)| rest.split_once(": "))
        .map_or(winit_message, |(_, what)| what)
        .trim_end_matches('.');
    let set = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
    let reason = match (set("DISPLAY"), set("WAYLAND_DISPLAY")) {
        (None, None) => {
            "no display to open the viewer window on: DISPLAY and WAYLAND_DISPLAY are not set"
                .to_string()
        }
        (Some(display), _) => format!(
            "cannot open the viewer window on the display DISPLAY={} ({what})",
            display.to_string_lossy()
        ),
        (None, Some(wayland)) => format!(
            "cannot open the viewer window on the display WAYLAND_DISPLAY={} ({what})",
            wayland.to_string_lossy()
        ),
    };
    Error::Window(format!(
        "{reason}; --write, --render and --pose-out need no display"
    ))
}

/// Opens the window on `event_loop` ([`open_display`]) and runs until `q` or the window is
/// closed. Exit status 0, or 3 when `--validate` saw a validation error (§9).
pub fn run_viewer(config: &Config, scene: &Scene, event_loop: EventLoop<()>) -> Result<ExitCode> {
    run(config, scene, event_loop, None)
}

/// Runs the viewer playing from the first frame, drawing `plan.frames` frames (recording
/// their timings) and then exiting: the benchmark's use of the real per-frame path.
pub fn run_viewer_benchmark(config: &Config, scene: &Scene, plan: &mut BenchPlan) -> Result<()> {
    run(config, scene, open_display()?, Some(plan)).map(|_| ())
}

fn run(
    config: &Config,
    scene: &Scene,
    event_loop: EventLoop<()>,
    bench: Option<&mut BenchPlan>,
) -> Result<ExitCode> {
    let poser = Poser::new(scene);
    let camera = initial_camera(scene, &poser, config.size);
    let bone = first_bone(config, scene)?;
    let reporter = Reporter {
        quiet: config.quiet,
    };
    let look = look_of(scene, &reporter);
    // The initial camera's up is the figure's (§6); the root is followed into the middle of
    // the picture.
    let follow_path = FollowPath::new(&scene.bvh, camera.up, camera.view_centre());
    let playback = if bench.is_some() {
        Playback::Playing {
            first: 0,
            since: Instant::now(),
        }
    } else {
        Playback::Rest
    };
    let mut viewer = Viewer {
        config,
        scene,
        poser,
        initial_camera: camera,
        camera,
        following: false,
        follow_path,
        playback,
        skin: config.skin,
        mode: config.mode,
        shown: config.show,
        bone,
        visibility: VisibilityCounts::of(&scene.rig),
        has_look: look.is_some(),
        look,
        textured: config.look == LookChoice::Textured,
        renderer: None,
        window: None,
        size: PhysicalSize::new(config.size.0, config.size.1),
        failure: None,
        frame_time: None,
        gltf_influences: OnceCell::new(),
        title_shown: Instant::now(),
        drag: None,
        cursor: PhysicalPosition::new(0.0, 0.0),
        bench,
    };
    let ran = event_loop.run_app(&mut viewer);
    // Tear the renderer down before the window, and before reading the validation flag, so
    // that messages at teardown count too.
    viewer.renderer = None;
    viewer.window = None;
    if let Some(failure) = viewer.failure {
        return Err(failure);
    }
    ran.map_err(|e| Error::Window(format!("the window's event loop failed: {e}")))?;
    if config.validate && validation_error_reported() {
        return Ok(ExitCode::from(VALIDATION_FAILED));
    }
    Ok(ExitCode::SUCCESS)
}

impl Viewer<'_> {
    fn fail(&mut self, event_loop: &ActiveEventLoop, error: Error) {
        self.failure.get_or_insert(error);
        event_loop.exit();
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let attributes = Window::default_attributes()
            .with_title("personviewer")
            .with_inner_size(PhysicalSize::new(self.config.size.0, self.config.size.1));
        let window = event_loop
            .create_window(attributes)
            .map_err(|e| Error::Window(format!("cannot open a window: {e}")))?;
        let handle_error = |e| Error::Window(format!("the window has no usable handle: {e}"));
        let display = window.display_handle().map_err(handle_error)?.as_raw();
        let raw_window = window.window_handle().map_err(handle_error)?.as_raw();
        // SAFETY: the handles come from `window`, which `self` keeps until after the renderer
        // is dropped (run() drops the renderer first).
        let renderer = unsafe {
            WindowRenderer::new(
                self.config.validate,
                self.config.samples.unwrap_or(VIEWER_SAMPLES),
                display,
                raw_window,
                &geometry(self.scene),
                self.look.as_ref(),
            )
        }?;
        // The texels are on the GPU now.
        self.look = None;
        self.size = window.inner_size();
        self.renderer = Some(renderer);
        self.window = Some(window);
        if self.shown != Show::Figure {
            self.write_colours()?;
        }
        self.update_title(true);
        Ok(())
    }

    /// §11: the colours of the current view into the renderer's static colour buffer (once
    /// per change of view or bone; the renderer waits for the frames in flight first).
    fn write_colours(&mut self) -> Result<()> {
        let colours = vertex_colours(&self.scene.rig, self.poser.skinning(), self.view());
        match self.renderer.as_mut() {
            Some(renderer) => renderer.set_colours(&colours),
            None => Ok(()),
        }
    }

    /// How the figure is coloured now.
    fn view(&self) -> View {
        View::of(self.shown, self.bone)
    }

    /// Shows `shown` with `bone`, rewriting the colours if the view changes.
    fn set_view(&mut self, event_loop: &ActiveEventLoop, shown: Show, bone: usize) {
        let before = self.view();
        (self.shown, self.bone) = (shown, bone);
        if self.view() != before {
            if let Err(e) = self.write_colours() {
                self.fail(event_loop, e);
            }
        }
    }

    /// The camera the frame is drawn with: the user's, shifted with the figure while
    /// following.
    fn drawn_camera(&self, frame: Option<usize>) -> Camera {
        if self.following {
            self.camera.shifted(self.follow_path.offset(frame))
        } else {
            self.camera
        }
    }

    fn shown_frame(&self) -> Option<usize> {
        self.playback
            .frame(self.config.fps, self.scene.bvh.frame_count, Instant::now())
    }

    fn update_title(&mut self, now: bool) {
        if !now && self.title_shown.elapsed() < TITLE_INTERVAL {
            return;
        }
        let Some(window) = &self.window else { return };
        let count = self.scene.bvh.frame_count;
        let frame = match self.shown_frame() {
            None => "rest pose".to_string(),
            Some(f) => format!("frame {f}/{count}"),
        };
        let state = match self.playback {
            Playback::Playing { .. } => format!("playing {} fps", self.config.fps),
            Playback::Paused(_) => "paused".into(),
            Playback::Rest => "stopped".into(),
        };
        let time = self
            .frame_time
            .map_or("-".into(), |t| format!("{:.1} ms", t.as_secs_f64() * 1e3));
        let samples = self.renderer.as_ref().map_or(1, WindowRenderer::samples);
        let antialiasing = if samples > 1 {
            format!(" — {samples}× msaa")
        } else {
            String::new()
        };
        let scene = self.scene;
        let view = match self.view() {
            View::Figure => String::new(),
            View::Weights { bone } => format!(
                " — bone {}/{} {}",
                bone + 1,
                scene.skeleton.bones.len(),
                bone_label(&scene.bvh, &scene.skeleton, bone)
            ),
            View::Visibility => format!(" — {}", self.visibility.describe()),
        };
        let follow = if self.following { " — follow" } else { "" };
        // The look, for a character that has one (it shows in the solid figure).
        let look = match (self.has_look, self.textured) {
            (false, _) => "",
            (true, true) => " textured",
            (true, false) => " plain",
        };
        // §12: reduced weights are said, so that the picture is not taken for the full rig's.
        let influences = scene
            .played_influences
            .as_ref()
            .map_or(String::new(), |r| format!(" — {} influences", r.per_vertex));
        window.set_title(&format!(
            "personviewer — {frame} — {state} — {}{influences} — {}{look}{antialiasing}{view}{follow} — {time}",
            self.skin.name(),
            self.mode.name()
        ));
        self.title_shown = Instant::now();
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        // The size from the last Resized (asking X for it every frame is a round trip).
        let (size, frame) = (self.size, self.shown_frame());
        let camera = self.drawn_camera(frame);
        let highlight = self.view().highlight();
        let textured = self.textured && self.shown == Show::Figure;
        let (Some(window), Some(renderer)) = (&self.window, self.renderer.as_mut()) else {
            return;
        };
        let (poser, skin, mode) = (&self.poser, self.skin, self.mode);
        // What the slice will hold: the method and the frame (the rest pose apart).
        let pose = frame.map_or(0, |f| f as u64 + 1) * 4 + skin as u64;
        let drawn = renderer.draw(
            (size.width, size.height),
            pose,
            |out| poser.pose_into(skin, frame, out),
            |w, h| DrawParams {
                mode,
                push: push_constants(&camera, (w, h), mode),
                highlight,
                textured,
            },
        );
        match drawn {
            Ok(DrawOutcome::Drawn(timings)) => {
                // Smoothed so the title is readable.
                let t = timings.total;
                self.frame_time = Some(match self.frame_time {
                    None => t,
                    Some(old) => old.mul_f64(0.9) + t.mul_f64(0.1),
                });
                if let Some(plan) = self.bench.as_mut() {
                    plan.timings.push((timings, Instant::now()));
                    let drawn = plan.timings.len();
                    if let Some(hook) = plan.on_frame.as_mut() {
                        hook(drawn);
                    }
                    if plan.timings.len() >= plan.frames {
                        event_loop.exit();
                    }
                }
                self.update_title(false);
            }
            Ok(DrawOutcome::Retry) => window.request_redraw(),
            Ok(DrawOutcome::NoArea) => {}
            Err(e) => self.fail(event_loop, e),
        }
    }

    /// §6's keys (and §11's). Whatever changes what is shown updates the title and asks
    /// for a frame.
    fn key(&mut self, event_loop: &ActiveEventLoop, key: &Key) {
        let changed = match key {
            Key::Named(named) => self.arrow_key(*named),
            Key::Character(text) => self.character_key(event_loop, text.as_str()),
            _ => false,
        };
        if changed {
            self.update_title(true);
            if let Some(window) = &self.window {
                window.request_redraw();
            }
        }
    }

    /// §6: the arrows move the camera across its view. False for any other key.
    fn arrow_key(&mut self, key: NamedKey) -> bool {
        let step = match key {
            NamedKey::ArrowLeft => DVec3::X * -STEP,
            NamedKey::ArrowRight => DVec3::X * STEP,
            NamedKey::ArrowDown => DVec3::Y * -STEP,
            NamedKey::ArrowUp => DVec3::Y * STEP,
            _ => return false,
        };
        self.camera.translate(step);
        true
    }

    /// A typed key; false when it changes nothing shown (an unknown key, `q`).
    fn character_key(&mut self, event_loop: &ActiveEventLoop, text: &str) -> bool {
        match text {
            "p" | "P" | "s" => return self.playback_key(text),
            "f" => self.following = !self.following,
            "v" | "V" | "[" | "]" => self.view_key(event_loop, text),
            "q" => {
                event_loop.exit();
                return false;
            }
            "b" => self.skin = SkinMethod::Linear,
            "B" => self.skin = SkinMethod::Spherical,
            "D" => self.skin = SkinMethod::DualQuaternion,
            "L" => self.mode = DrawMode::Solid,
            "l" => self.mode = DrawMode::Wire,
            "w" => self.write_files(),
            "m" => self.toggle_multisampling(),
            "M" => self.textured = !self.textured,
            "g" => self.write_gltf(),
            _ => return self.camera_key(text),
        }
        true
    }

    /// §6 `p` (play from the shown frame), `P` (pause), `s` (stop: the rest pose and the
    /// initial camera). False when nothing changes (`p` while playing).
    fn playback_key(&mut self, text: &str) -> bool {
        match text {
            "p" => {
                let first = match self.playback {
                    Playback::Rest => 0,
                    Playback::Paused(f) => f,
                    Playback::Playing { .. } => return false,
                };
                self.playback = Playback::Playing {
                    first,
                    since: Instant::now(),
                };
            }
            "P" => {
                if let Some(f) = self.shown_frame() {
                    self.playback = Playback::Paused(f);
                }
            }
            _ => {
                self.playback = Playback::Rest;
                self.camera = self.initial_camera;
                self.following = false;
            }
        }
        true
    }

    /// §11 `v` (weights) and `V` (visibility) on and off; `[` and `]` the previous and next
    /// bone, wrapping over 1..B (either also turns the weight view on, showing the kept bone
    /// first).
    fn view_key(&mut self, event_loop: &ActiveEventLoop, text: &str) {
        if let "v" | "V" = text {
            let view = if text == "v" {
                Show::Weights
            } else {
                Show::Visibility
            };
            let shown = if self.shown == view {
                Show::Figure
            } else {
                view
            };
            return self.set_view(event_loop, shown, self.bone);
        }
        let count = self.scene.skeleton.bones.len();
        let step = if text == "]" { 1 } else { count - 1 };
        let bone = if self.shown == Show::Weights {
            (self.bone + step) % count
        } else {
            self.bone
        };
        self.set_view(event_loop, Show::Weights, bone);
    }

    /// §6: `i`/`I` move the camera along its view axis; `t`/`T`, `a`/`A`, `c`/`C` turn it
    /// about x, y and z. False for any other key.
    fn camera_key(&mut self, text: &str) -> bool {
        match text {
            "i" => self.camera.translate(DVec3::Z * -STEP),
            "I" => self.camera.translate(DVec3::Z * STEP),
            "t" => self.camera.rotate(DVec3::X, -TURN_DEGREES),
            "T" => self.camera.rotate(DVec3::X, TURN_DEGREES),
            "a" => self.camera.rotate(DVec3::Y, -TURN_DEGREES),
            "A" => self.camera.rotate(DVec3::Y, TURN_DEGREES),
            "c" => self.camera.rotate(DVec3::Z, -TURN_DEGREES),
            "C" => self.camera.rotate(DVec3::Z, TURN_DEGREES),
            _ => return false,
        }
        true
    }

    /// §11 via `m`: multisampling on (the `--samples` count, or [`RENDER_SAMPLES`]) or off.
    fn toggle_multisampling(&mut self) {
        let on = self
            .config
            .samples
            .filter(|&n| n > 1)
            .unwrap_or(RENDER_SAMPLES);
        if let Some(renderer) = self.renderer.as_mut() {
            let wanted = if renderer.samples() > 1 { 1 } else { on };
            renderer.set_samples(wanted);
        }
    }

    /// §12 via `g`: MESH.glb into `--out-dir`, listed on stdout; a failure is one line on
    /// stderr and the viewer keeps running.
    fn write_gltf(&self) {
        let (config, scene) = (self.config, self.scene);
        let file = crate::export::gltf::viewer_gltf_path(&config.out_dir, &config.mesh);
        let reduced = match &scene.played_influences {
            Some(played) => played,
            None => self
                .gltf_influences
                .get_or_init(|| scene.reduce_influences(usize::from(GLTF_INFLUENCES))),
        };
        match write_reduced(&file, scene, reduced, &config.mesh, &config.motion) {
            Ok(lines) => {
                for line in lines {
                    println!("{line}");
                }
            }
            Err(e) => eprintln!("personviewer: {e}"),
        }
    }

    /// §5 via `w`: the files listed on stdout; a failure is one line on stderr and the
    /// viewer keeps running.
    fn write_files(&self) {
        let scene = self.scene;
        match write_outputs(&self.config.out_dir, &scene.mesh, &scene.bvh, &scene.rig) {
            Ok(paths) => {
                for path in paths {
                    println!("{}", path.display());
                }
            }
            Err(e) => eprintln!("personviewer: {e}"),
        }
    }
}

impl ApplicationHandler for Viewer<'_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() {
            if let Err(e) = self.open(event_loop) {
                self.fail(event_loop, e);
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                self.size = size;
                if let Some(renderer) = self.renderer.as_mut() {
                    renderer.resized();
                }
                if let Some(window) = &self.window {
                    window.request_redraw();
                }
            }
            WindowEvent::RedrawRequested => self.redraw(event_loop),
            // A key already held when the window gains focus comes as a synthetic press: it
            // was not typed here. A held key repeats only the keys that step (the camera's,
            // the bones'); toggles and the writes act once a press.
            WindowEvent::KeyboardInput {
                event,
                is_synthetic: false,
                ..
            } if event.state == ElementState::Pressed
                && (!event.repeat || repeats(&event.logical_key)) =>
            {
                // logical_key is the typed character: Shift and Caps Lock are applied (§6).
                self.key(event_loop, &event.logical_key);
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                self.drag = (state == ElementState::Pressed).then_some(self.cursor);
            }
            WindowEvent::CursorMoved { position, .. } => {
                self.cursor = position;
                if let Some(from) = self.drag {
                    let (dx, dy) = (position.x - from.x, position.y - from.y);
                    self.camera
                        .orbit(-dx * ORBIT_PER_PIXEL, -dy * ORBIT_PER_PIXEL);
                    self.drag = Some(position);
                    if let Some(window) = &self.window {
                        window.request_redraw();
                    }
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => f64::from(y),
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                self.camera.zoom(steps);
                if let Some(window) = &self.window {
                    window.request_redraw();
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let has_area = self.window.is_some() && self.size.width > 0 && self.size.height > 0;
        match (self.playback, has_area) {
            // Playing: draw continuously; presentation paces the loop.
            (Playback::Playing { .. }, true) => {
                event_loop.set_control_flow(ControlFlow::Poll);
                if let Some(window) = &self.window {
                    window.request_redraw();
                }
            }
            // Still, or minimised: sleep until an event (no spinning).
            _ => event_loop.set_control_flow(ControlFlow::Wait),
        }
    }

    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        self.renderer = None;
    }
}

/// Whether holding `key` repeats it: the keys that move or turn the camera, or step through
/// the bones, do; toggles and the writes (`w`, `g`) act once a press.
fn repeats(key: &Key) -> bool {
    match key {
        Key::Named(_) => true,
        Key::Character(text) => matches!(
            text.as_str(),
            "i" | "I" | "t" | "T" | "a" | "A" | "c" | "C" | "[" | "]"
        ),
        _ => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// §6: a held key repeats the camera's steps and the bones' (`[` `]`); every toggle, the
    /// writes and quitting act once a press (the README's key list).
    #[test]
    fn only_the_keys_that_step_repeat_when_held() {
        let character = |text: &str| Key::Character(text.into());
        for text in ["i", "I", "t", "T", "a", "A", "c", "C", "[", "]"] {
            assert!(
                repeats(&character(text)),
                "{text} steps: it repeats when held"
            );
        }
        for named in [
            NamedKey::ArrowLeft,
            NamedKey::ArrowRight,
            NamedKey::ArrowUp,
            NamedKey::ArrowDown,
        ] {
            assert!(
                repeats(&Key::Named(named)),
                "{named:?} moves the camera: it repeats"
            );
        }
        for text in [
            "p", "P", "s", "q", "b", "B", "D", "L", "l", "v", "V", "f", "m", "w", "g",
        ] {
            assert!(
                !repeats(&character(text)),
                "{text} toggles or writes: once a press, not again while held"
            );
        }
    }

    /// §6: 120 motion frames per second by wall clock, looping to the first frame.
    #[test]
    fn playback_follows_the_wall_clock_and_wraps() {
        let now = Instant::now();
        let since = now
            .checked_sub(Duration::from_millis(100))
            .expect("the clock is past 100 ms");
        let playing = Playback::Playing { first: 420, since };
        assert_eq!(
            playing.frame(120.0, 427, now),
            Some(5),
            "0.1 s at 120 fps is 12 frames on from 420, wrapping past 426 to 5"
        );
        assert_eq!(
            playing.frame(30.0, 427, now),
            Some(423),
            "--fps 30: 3 frames on"
        );
        assert_eq!(
            Playback::Paused(7).frame(120.0, 427, now),
            Some(7),
            "paused stays"
        );
        assert_eq!(
            Playback::Rest.frame(120.0, 427, now),
            None,
            "stopped is the rest pose"
        );
    }
}
