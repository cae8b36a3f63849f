//! The window: winit's `ApplicationHandler`, event buffering and the frame loop.
//!
//! Callbacks only buffer events; the world is touched once per frame, in
//! [`Running::frame`]: input → `Game::frame` → extract → prepare → acquire → encode
//! → submit → present.

mod editing;
mod handler;
mod keys;
#[cfg(all(unix, not(target_os = "macos")))]
mod mapped;
mod recording;
mod reload;
mod save;
mod shutdown;
mod state;
mod watch;

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use winit::error::ExternalError;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{CursorGrabMode, Window};

use crate::config::Persisted;
use crate::frame::FrameDriver;
use crate::game::{Game, Settings};
use crate::headless::RunError;
use crate::render::gpu::{Acquired, SurfaceTarget};
use crate::render::{Gpu, GpuError, Output, UiFrame};
use crate::scene::{SceneDesc, spawn_scene};
use crate::ui::{HudStats, Overlay, Problems, Request};

use keys::{Buffered, HeldKeys};

pub use keys::key_from_winit;
pub use recording::{Recorded, recordings_folder};
pub use reload::{LiveReload, reload_scene};
pub use state::PlayState;

/// Grabs the cursor with `set`: Locked keeps it still (true relative motion), and
/// where a platform lacks it, Confined. The mode that took, or why neither did.
fn grab_cursor(
    mut set: impl FnMut(CursorGrabMode) -> Result<(), ExternalError>,
) -> Result<CursorGrabMode, ExternalError> {
    set(CursorGrabMode::Locked)
        .map(|()| CursorGrabMode::Locked)
        .or_else(|_| set(CursorGrabMode::Confined).map(|()| CursorGrabMode::Confined))
}

/// How often the window's minimized state is asked for (an X11 round trip), and how
/// long a hidden window sleeps between looks.
const STATE_CHECK: Duration = Duration::from_millis(250);

/// How long a surface that stopped working waits for the window's `Destroyed` event
/// (a window closed from outside) before it is recreated.
const LOST_GRACE: Duration = Duration::from_millis(300);

/// Surfaces recreated in a row without one frame drawn before the game gives up.
const MAX_RECREATES: u32 = 3;

/// Everything that exists while the window is open.
struct Running {
    window: Arc<Window>,
    gpu: Gpu,
    surface: SurfaceTarget,
    /// The game and the renderer, stepped and drawn together.
    driver: FrameDriver,
    overlay: Overlay,
    egui_input: egui_winit::State,
    hud: HudStats,
    /// Whether the panel was open last frame (opening frees the cursor, closing
    /// grabs it again).
    panel_open: bool,
    last_frame: Instant,
    grabbed: bool,
    /// Ctrl (or the command key) is down: key presses are commands, not moves.
    control: bool,
    /// Shift is down (a drag in edit mode moves vertically).
    shift: bool,
    /// The level editor: on or off, the cursor, clicks to pick.
    editing: editing::Editing,
    title_timer: (Instant, u32),
    keys: HeldKeys,
    /// The window system says nothing of it can be seen.
    occluded: bool,
    /// Minimized (iconified), as last asked; see [`STATE_CHECK`].
    /// Minimized, or unmapped without the hidden state (see [`mapped`]).
    minimized: bool,
    next_state_check: Instant,
    #[cfg(all(unix, not(target_os = "macos")))]
    map_state: mapped::MapState,
    /// Frames stopped while hidden; the clock restarts when they resume.
    paused: bool,
    /// When the surface stopped working, and why (see [`LOST_GRACE`]).
    surface_lost: Option<(Instant, GpuError)>,
    /// Surfaces recreated since the last frame drawn (see [`MAX_RECREATES`]).
    recreated: u32,
    /// Frames drawn so far.
    frames: u64,
    /// The scene file and shaders, watched.
    reload: reload::LiveReload,
    /// Where `--state-file` writes, while it works.
    state_file: Option<state::StateFile>,
    /// F5's recording of what the player does.
    recordings: recording::Recordings,
}

/// What [`play`] opens.
pub struct PlayOptions {
    /// The scene to play.
    pub scene: SceneDesc,
    /// The file it came from, reloaded when it changes (`None`: built in code).
    pub scene_file: Option<PathBuf>,
    /// The settings to start with.
    pub settings: Settings,
    /// The settings file and what it holds; saved when the settings change.
    pub persisted: Option<Persisted>,
    /// Problems with the settings file, shown in the panel's problem list all run.
    pub notes: Vec<(PathBuf, String)>,
    /// The window's inner size, logical pixels.
    pub size: (u32, u32),
    /// Where to write the game's state while playing (see [`PlayState`]).
    pub state_file: Option<PathBuf>,
    /// Where F5 saves recordings (see [`recordings_folder`]).
    pub recordings: PathBuf,
}

struct App {
    options: PlayOptions,
    /// The settings file and what it holds; saved when the settings change.
    persisted: Option<Persisted>,
    last_save: Instant,
    running: Option<Running>,
    events: Vec<Buffered>,
    error: Option<RunError>,
}

/// Opens the window and plays the scene until it is closed; changed settings are
/// saved to the settings file (at most twice a second, and on exit).
pub fn play(mut options: PlayOptions) -> Result<(), RunError> {
    let event_loop = EventLoop::new().map_err(|e| {
        RunError::Usage(format!(
            "cannot open a window ({e}): no display found.\n  Set DISPLAY or \
             WAYLAND_DISPLAY, or render without a window:\n    vidda render --size 1280x720 \
             --frames 60 --out shot.png"
        ))
    })?;
    let mut app = App {
        persisted: options.persisted.take(),
        options,
        last_save: Instant::now(),
        running: None,
        events: Vec::new(),
        error: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| RunError::Io(format!("event loop failed: {e}")))?;
    app.error.map_or(Ok(()), Err)
}

impl App {
    /// Saves the settings if they changed (a failure is logged, never fatal).
    fn save_settings(&mut self) {
        let (Some(persisted), Some(running)) = (self.persisted.as_mut(), self.running.as_ref())
        else {
            return;
        };
        let current = running.driver.game.world.resource::<Settings>();
        match persisted.save_if_changed(current) {
            Ok(true) => log::debug!("saved settings to {}", persisted.path().display()),
            Ok(false) => {}
            Err(e) => {
                let note = format!("{e}; settings are no longer saved this run");
                log::warn!("{note}");
                let path = persisted.path().to_path_buf();
                self.persisted = None;
                if let Some(running) = self.running.as_mut() {
                    running.reload.note(path, note, &mut running.driver.game);
                }
            }
        }
    }

    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<Running, RunError> {
        let attributes = Window::default_attributes()
            .with_title("vidda")
            .with_inner_size(winit::dpi::LogicalSize::new(
                self.options.size.0,
                self.options.size.1,
            ));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| RunError::Io(format!("cannot create a window: {e}")))?,
        );
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
                Box::new(event_loop.owned_display_handle()),
            ));
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| RunError::Gpu(crate::render::GpuError::Surface(e.to_string())))?;
        let gpu = Gpu::new(instance, Some(&surface)).map_err(RunError::Gpu)?;
        let size = window.inner_size();
        let surface =
            SurfaceTarget::new(surface, &gpu, size.width, size.height).map_err(RunError::Gpu)?;
        let (width, height) = surface.size();
        let mut game = Game::new(self.options.settings.clone());
        spawn_scene(&mut game.world, &self.options.scene).map_err(RunError::Usage)?;
        game.world.init_resource::<Problems>();
        let file = self.options.scene_file.as_deref();
        save::track_scene_file(&mut game.world, file, &self.options.scene);
        let driver = FrameDriver::new(&gpu, game, surface.format(), (width, height))
            .map_err(RunError::Gpu)?;
        let overlay = Overlay::new();
        let egui_input = egui_winit::State::new(
            overlay.context().clone(),
            egui::ViewportId::ROOT,
            event_loop,
            Some(window.scale_factor() as f32),
            window.theme(),
            Some(gpu.device.limits().max_texture_dimension_2d as usize),
        );
        let panel_open = driver.game.world.resource::<Settings>().ui;
        let (adapter, backend) = gpu.adapter_summary();
        log::info!("rendering on {adapter} ({backend}); click to grab the mouse, Esc releases");
        #[cfg(all(unix, not(target_os = "macos")))]
        let map_state = mapped::MapState::new(&window);
        let mut running = Running {
            window,
            gpu,
            surface,
            driver,
            overlay,
            egui_input,
            hud: HudStats::default(),
            panel_open,
            last_frame: Instant::now(),
            grabbed: false,
            control: false,
            shift: false,
            editing: editing::Editing::default(),
            title_timer: (Instant::now(), 0),
            keys: HeldKeys::default(),
            occluded: false,
            minimized: false,
            next_state_check: Instant::now(),
            #[cfg(all(unix, not(target_os = "macos")))]
            map_state,
            paused: false,
            surface_lost: None,
            recreated: 0,
            frames: 0,
            reload: reload::LiveReload::new(
                self.options.scene_file.clone(),
                crate::render::shaders::shaders_dir(),
            ),
            state_file: self.options.state_file.clone().map(state::StateFile::new),
            recordings: recording::Recordings::new(self.options.recordings.clone()),
        };
        for (path, note) in self.options.notes.drain(..) {
            running.reload.note(path, note, &mut running.driver.game);
        }
        running.set_grab(!panel_open);
        Ok(running)
    }
}

impl Running {
    /// Grabs or frees the cursor; it counts as grabbed (mouse look on, pointer hidden)
    /// only when a grab mode actually took.
    fn set_grab(&mut self, grab: bool) {
        self.grabbed = if grab {
            match grab_cursor(|mode| self.window.set_cursor_grab(mode)) {
                Ok(_) => true,
                Err(e) => {
                    log::warn!("cannot grab the cursor: {e}; click the window to try again");
                    false
                }
            }
        } else {
            if let Err(e) = self.window.set_cursor_grab(CursorGrabMode::None) {
                log::warn!("cannot release the cursor: {e}");
            }
            false
        };
        self.window.set_cursor_visible(!self.grabbed);
    }

    /// Whether the window is known to be unmapped (X11 only).
    fn unmapped(&self) -> bool {
        #[cfg(all(unix, not(target_os = "macos")))]
        return self.map_state.unmapped();
        #[cfg(not(all(unix, not(target_os = "macos"))))]
        false
    }

    /// Whether frames stop: nothing can be seen (0×0, occluded, minimized or unmapped).
    fn hidden(&self) -> bool {
        !self.surface.visible() || self.occluded || self.minimized
    }

    /// Gives the frame's events to the game, and to the recording under way.
    fn apply_events(&mut self, events: &mut Vec<Buffered>) {
        let mut input = self.driver.game.input_mut();
        input.cursor_grabbed = self.grabbed;
        for event in events.drain(..) {
            self.recordings.feed(event, self.grabbed);
            event.apply(&mut input);
        }
    }

    /// Runs the overlay (its keys work whether or not it is shown) and follows the
    /// panel opening or closing with the cursor.
    fn overlay(&mut self) -> Option<UiFrame> {
        self.hud.recording = self.recordings.line(Instant::now());
        // The HUD's numbers are gathered only while it is shown.
        if self.driver.game.world.resource::<Settings>().hud {
            self.hud.read_player(&mut self.driver.game.world);
            self.hud.gpu_ms = self.driver.renderer.gpu_pass_ms();
        }
        let input = self.egui_input.take_egui_input(&self.window);
        let (frame, output) =
            self.overlay
                .run(&mut self.driver.game.world, input, self.hud.clone());
        self.egui_input.handle_platform_output(&self.window, output);
        let open = self.driver.game.world.resource::<Settings>().ui;
        // Whatever the overlay drew (panel, HUD, problems, the recording line, the edit
        // banner, a save's line): nothing drawn, no ui pass.
        let shown = !frame.primitives.is_empty();
        if open != self.panel_open {
            self.panel_open = open;
            self.set_grab(!open && !self.editing.on);
        }
        // Texture changes (the font atlas) must reach the GPU even on hidden frames.
        (shown || !frame.textures.is_empty()).then_some(frame)
    }

    /// Carries out what the overlay asked and the clicks in the view (edit mode).
    fn edit(&mut self) {
        let was = self.editing.on;
        let world = &mut self.driver.game.world;
        for request in self.overlay.take_requests() {
            match request {
                Request::SaveScene => save::save_level(world),
                other => self.editing.request(world, other),
            }
        }
        let camera = self.driver.scene().camera;
        self.editing
            .follow_pointer(&mut self.driver.game.world, &camera, self.surface.size());
        if self.editing.on != was {
            // The cursor is free while editing, as while the panel is open.
            self.set_grab(!self.editing.on && !self.panel_open);
        }
    }

    /// Runs one frame; `Err` when the GPU device is gone.
    fn frame(&mut self, events: &mut Vec<Buffered>) -> Result<(), GpuError> {
        if self.hidden() || self.surface_lost.is_some() {
            // Neither drawn nor simulated: the game waits while nobody can see it.
            return Ok(());
        }
        self.reload
            .apply(&mut self.driver.game, &mut self.driver.renderer);
        // Between two steps, so a recording holds whole frames.
        if let Some((path, problem)) = self.recordings.start_frame(&mut self.driver.game.world) {
            self.reload.note(path, problem, &mut self.driver.game);
        }
        self.apply_events(events);
        let now = Instant::now();
        let dt = (now - self.last_frame).as_secs_f64();
        self.last_frame = now;
        self.driver.step(dt);
        self.recordings.end_frame(dt);
        let sim_ms = now.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let ui = self.overlay();
        self.edit();
        let ui_ms = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        // Never waits for assets: what is still loading is drawn as a stand-in.
        self.driver.prepare(ui.as_ref(), false);
        let upload_ms = t.elapsed().as_secs_f64() * 1e3;
        self.hud.push_frame((dt * 1e3) as f32);
        self.hud.cpu_ms = vec![("sim", sim_ms), ("ui", ui_ms), ("upload", upload_ms)];
        let frame = match self.surface.acquire(&self.gpu.device) {
            Acquired::Frame(frame) => {
                self.recreated = 0;
                frame
            }
            Acquired::Skip => return self.device_state(),
            Acquired::Lost(e) => {
                log::debug!("{e}; waiting to see whether the window is gone");
                self.surface_lost = Some((Instant::now(), e));
                return self.device_state();
            }
        };
        let stats = self.driver.draw(ui.as_ref(), &Output::of(&frame.texture));
        self.hud.culling = Some((stats.scene, stats.shadows));
        self.window.pre_present_notify();
        self.gpu.queue.present(frame);
        self.frames += 1;
        self.update_title(now);
        self.write_state();
        self.device_state()
    }

    /// `Err` once the device is lost (validation errors are logged as they come).
    fn device_state(&self) -> Result<(), GpuError> {
        match self.gpu.errors.is_lost() {
            true => self.gpu.errors.check(),
            false => Ok(()),
        }
    }

    /// A new surface for the same window, at the last size, after the old one was
    /// lost; `Err` when that fails or keeps failing.
    fn recreate_surface(&mut self, why: GpuError) -> Result<(), GpuError> {
        self.recreated += 1;
        if self.recreated > MAX_RECREATES {
            return Err(why);
        }
        log::warn!("{why}; recreating the window surface");
        let surface = self
            .gpu
            .instance
            .create_surface(self.window.clone())
            .map_err(|e| GpuError::Surface(e.to_string()))?;
        let (width, height) = self.surface.size();
        self.surface = SurfaceTarget::new(surface, &self.gpu, width, height)?;
        self.surface_lost = None;
        log::info!("recreated the window surface");
        Ok(())
    }

    fn update_title(&mut self, now: Instant) {
        self.title_timer.1 += 1;
        let elapsed = (now - self.title_timer.0).as_secs_f64();
        if elapsed >= 0.5 {
            let fps = self.title_timer.1 as f64 / elapsed;
            let exposure = self.driver.game.world.resource::<Settings>().exposure;
            let rec = match self.recordings.line(now) {
                Some(crate::ui::hud::RecordLine::Recording(s)) => format!(" — ● REC {s:.1} s"),
                _ => String::new(),
            };
            self.window.set_title(&format!(
                "vidda{rec} — {fps:.0} fps — exposure {exposure:.2} (Q/E)"
            ));
            self.title_timer = (now, 0);
        }
    }

    fn resize(&mut self, width: u32, height: u32) {
        if let Err(e) = self.surface.resize(&self.gpu.device, width, height) {
            self.surface_lost.get_or_insert((Instant::now(), e));
            return;
        }
        if self.surface.visible() {
            let (width, height) = self.surface.size();
            self.driver.renderer.resize(width, height);
        }
    }

    /// Decides whether the loop draws on or sleeps: hidden windows wait for events
    /// (and look again every [`STATE_CHECK`]) instead of rendering at full speed.
    fn schedule(&mut self, event_loop: &ActiveEventLoop) -> Result<(), GpuError> {
        let now = Instant::now();
        if let Some((since, why)) = &self.surface_lost {
            if now < *since + LOST_GRACE {
                event_loop.set_control_flow(ControlFlow::WaitUntil(*since + LOST_GRACE));
                return Ok(());
            }
            let why = why.clone();
            self.recreate_surface(why)?;
        }
        if now >= self.next_state_check {
            self.minimized = self.window.is_minimized().unwrap_or(false) || self.unmapped();
            self.next_state_check = now + STATE_CHECK;
        }
        if self.hidden() {
            if !self.paused {
                log::debug!("window hidden: frames paused");
                self.paused = true;
            }
            event_loop.set_control_flow(ControlFlow::WaitUntil(self.next_state_check));
            return Ok(());
        }
        if std::mem::take(&mut self.paused) {
            log::debug!("window shown: frames resume");
            // Resume where the game stopped instead of catching up on the pause.
            self.last_frame = now;
            self.title_timer = (now, 0);
        }
        event_loop.set_control_flow(ControlFlow::Wait);
        self.window.request_redraw();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cursor_is_grabbed_only_when_a_mode_took() {
        let refuse = |_: CursorGrabMode| Err(ExternalError::Ignored);
        assert!(grab_cursor(refuse).is_err(), "neither Locked nor Confined");
        let mut tried = Vec::new();
        let confined = grab_cursor(|mode| {
            tried.push(mode);
            match mode {
                CursorGrabMode::Confined => Ok(()),
                _ => refuse(mode),
            }
        });
        assert_eq!(confined.ok(), Some(CursorGrabMode::Confined));
        assert_eq!(tried, [CursorGrabMode::Locked, CursorGrabMode::Confined]);
    }
}
