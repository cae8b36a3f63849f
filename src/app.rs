//! The window: winit's `ApplicationHandler`, event buffering and the frame loop.
//!
//! Callbacks only buffer events; the world is touched once per frame, in
//! [`Running::frame`]: input → `Game::frame` → extract → prepare → acquire → encode
//! → submit → present.

use std::sync::Arc;
use std::time::Instant;

use glam::Vec2;
use winit::application::ApplicationHandler;
use winit::event::{DeviceEvent, DeviceId, ElementState, MouseButton, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{CursorGrabMode, Window, WindowId};

use crate::config::Persisted;
use crate::game::{Game, Key, Settings};
use crate::headless::RunError;
use crate::render::gpu::{Acquired, SurfaceTarget};
use crate::render::{Extractor, FrameInputs, Gpu, Output, Renderer, UiFrame};
use crate::scene::{SceneDesc, spawn_scene};
use crate::ui::{HudStats, Overlay};

/// A window event reduced to what the game needs, applied at the next frame.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Buffered {
    Press(Key),
    Release(Key),
    Mouse(Vec2),
    FocusLost,
}

/// Maps a physical key to a game key; `None` for keys the game ignores. Arrows and
/// the numeric keypad double for WASD and the digits.
pub fn key_from_winit(code: KeyCode) -> Option<Key> {
    Some(match code {
        KeyCode::KeyW | KeyCode::ArrowUp => Key::W,
        KeyCode::KeyA | KeyCode::ArrowLeft => Key::A,
        KeyCode::KeyS | KeyCode::ArrowDown => Key::S,
        KeyCode::KeyD | KeyCode::ArrowRight => Key::D,
        KeyCode::Space => Key::Space,
        KeyCode::KeyQ => Key::Q,
        KeyCode::KeyE => Key::E,
        KeyCode::Digit1 | KeyCode::Numpad1 => Key::Digit1,
        KeyCode::Digit2 | KeyCode::Numpad2 => Key::Digit2,
        KeyCode::Escape => Key::Escape,
        _ => return None,
    })
}

/// Everything that exists while the window is open.
struct Running {
    window: Arc<Window>,
    gpu: Gpu,
    surface: SurfaceTarget,
    renderer: Renderer,
    game: Game,
    extractor: Extractor,
    overlay: Overlay,
    egui_input: egui_winit::State,
    hud: HudStats,
    /// Whether the panel was open last frame (opening frees the cursor, closing
    /// grabs it again).
    panel_open: bool,
    last_frame: Instant,
    grabbed: bool,
    title_timer: (Instant, u32),
}

struct App {
    scene: SceneDesc,
    settings: Settings,
    /// The settings file and what it holds; saved when the settings change.
    persisted: Option<Persisted>,
    last_save: Instant,
    running: Option<Running>,
    events: Vec<Buffered>,
    error: Option<RunError>,
}

/// Opens the window and plays `scene` until it is closed; changed settings are saved
/// to `persisted`'s file (at most twice a second, and on exit).
pub fn play(
    scene: SceneDesc,
    settings: Settings,
    persisted: Option<Persisted>,
) -> Result<(), RunError> {
    let event_loop = EventLoop::new().map_err(|e| {
        RunError::Usage(format!(
            "cannot open a window ({e}): no display found.\n  Set DISPLAY or \
             WAYLAND_DISPLAY, or render without a window:\n    vidda render --size 1280x720 \
             --frames 60 --out shot.png"
        ))
    })?;
    let mut app = App {
        scene,
        settings,
        persisted,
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
        let current = running.game.world.resource::<Settings>();
        match persisted.save_if_changed(current) {
            Ok(true) => log::debug!("saved settings to {}", persisted.path().display()),
            Ok(false) => {}
            Err(e) => {
                log::warn!("{e}; settings are no longer saved this run");
                self.persisted = None;
            }
        }
    }

    fn start(&mut self, event_loop: &ActiveEventLoop) -> Result<Running, RunError> {
        let attributes = Window::default_attributes()
            .with_title("vidda")
            .with_inner_size(winit::dpi::LogicalSize::new(1280.0, 720.0));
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
        let renderer = gpu
            .scoped("building the passes", || {
                Renderer::new(&gpu, surface.format(), size.width, size.height)
            })
            .map_err(RunError::Gpu)?;
        let mut game = Game::new(self.settings.clone());
        spawn_scene(&mut game.world, &self.scene).map_err(RunError::Usage)?;
        let extractor = Extractor::new(&mut game.world);
        let overlay = Overlay::new();
        let egui_input = egui_winit::State::new(
            overlay.context().clone(),
            egui::ViewportId::ROOT,
            event_loop,
            Some(window.scale_factor() as f32),
            window.theme(),
            Some(gpu.device.limits().max_texture_dimension_2d as usize),
        );
        let panel_open = game.world.resource::<Settings>().ui;
        let (adapter, backend) = gpu.adapter_summary();
        log::info!("rendering on {adapter} ({backend}); click to grab the mouse, Esc releases");
        let mut running = Running {
            window,
            gpu,
            surface,
            renderer,
            game,
            extractor,
            overlay,
            egui_input,
            hud: HudStats::default(),
            panel_open,
            last_frame: Instant::now(),
            grabbed: false,
            title_timer: (Instant::now(), 0),
        };
        running.set_grab(!panel_open);
        Ok(running)
    }
}

impl Running {
    fn set_grab(&mut self, grab: bool) {
        if grab {
            // Locked keeps the cursor still (true relative motion); not every platform
            // has it, so fall back to Confined.
            let locked = self
                .window
                .set_cursor_grab(CursorGrabMode::Locked)
                .or_else(|_| self.window.set_cursor_grab(CursorGrabMode::Confined));
            if let Err(e) = locked {
                log::warn!("cannot grab the cursor: {e}");
            }
        } else if let Err(e) = self.window.set_cursor_grab(CursorGrabMode::None) {
            log::warn!("cannot release the cursor: {e}");
        }
        self.window.set_cursor_visible(!grab);
        self.grabbed = grab;
    }

    fn apply_events(&mut self, events: &mut Vec<Buffered>) {
        let mut input = self.game.input_mut();
        input.cursor_grabbed = self.grabbed;
        for event in events.drain(..) {
            match event {
                Buffered::Press(key) => input.press(key),
                Buffered::Release(key) => input.release(key),
                Buffered::Mouse(delta) => input.add_mouse_delta(delta),
                Buffered::FocusLost => input.release_all(),
            }
        }
    }

    /// Runs the overlay (its keys work whether or not it is shown) and follows the
    /// panel opening or closing with the cursor.
    fn overlay(&mut self) -> Option<UiFrame> {
        self.hud.read_player(&mut self.game.world);
        self.hud.gpu_ms = self.renderer.gpu_pass_ms();
        let input = self.egui_input.take_egui_input(&self.window);
        let (frame, output) = self
            .overlay
            .run(&mut self.game.world, input, self.hud.clone());
        self.egui_input.handle_platform_output(&self.window, output);
        let settings = self.game.world.resource::<Settings>();
        let (open, shown) = (settings.ui, settings.ui || settings.hud);
        if open != self.panel_open {
            self.panel_open = open;
            self.set_grab(!open);
        }
        // Texture changes (the font atlas) must reach the GPU even on hidden frames.
        (shown || !frame.textures.is_empty()).then_some(frame)
    }

    fn frame(&mut self, events: &mut Vec<Buffered>) {
        self.apply_events(events);
        let now = Instant::now();
        let dt = (now - self.last_frame).as_secs_f64();
        self.last_frame = now;
        self.game.frame(dt);
        let sim_ms = now.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let ui = self.overlay();
        let ui_ms = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let scene = self.extractor.extract(&self.game.world);
        let inputs = FrameInputs {
            scene,
            ui: ui.as_ref(),
        };
        self.renderer.prepare(&inputs);
        let upload_ms = t.elapsed().as_secs_f64() * 1e3;
        self.hud.push_frame((dt * 1e3) as f32);
        self.hud.cpu_ms = vec![("sim", sim_ms), ("ui", ui_ms), ("upload", upload_ms)];
        let frame = match self.surface.acquire(&self.gpu.device) {
            Acquired::Frame(frame) => frame,
            Acquired::Skip => return,
        };
        let output = Output::of(&frame.texture);
        let (commands, _stats) = self.renderer.encode(&inputs, &output);
        self.renderer.submit(commands);
        self.window.pre_present_notify();
        self.gpu.queue.present(frame);
        self.update_title(now);
    }

    fn update_title(&mut self, now: Instant) {
        self.title_timer.1 += 1;
        let elapsed = (now - self.title_timer.0).as_secs_f64();
        if elapsed >= 0.5 {
            let fps = self.title_timer.1 as f64 / elapsed;
            let exposure = self.game.world.resource::<Settings>().exposure;
            self.window.set_title(&format!(
                "vidda — {fps:.0} fps — exposure {exposure:.2} (Q/E)"
            ));
            self.title_timer = (now, 0);
        }
    }

    fn resize(&mut self, width: u32, height: u32) {
        self.surface.resize(&self.gpu.device, width, height);
        self.renderer.resize(width, height);
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_some() {
            return;
        }
        match self.start(event_loop) {
            Ok(running) => self.running = Some(running),
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(running) = self.running.as_mut() else {
            return;
        };
        // egui sees every event first; what it consumes (a click on the panel, typing
        // into a field) never reaches the game.
        let consumed = running
            .egui_input
            .on_window_event(&running.window, &event)
            .consumed;
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => running.resize(size.width, size.height),
            WindowEvent::Focused(false) => {
                self.events.push(Buffered::FocusLost);
                running.set_grab(false);
            }
            WindowEvent::MouseInput {
                state: ElementState::Pressed,
                button: MouseButton::Left,
                ..
            } if !running.grabbed && !consumed && !running.panel_open => running.set_grab(true),
            WindowEvent::KeyboardInput { .. } if consumed => {}
            WindowEvent::KeyboardInput { event, .. } => {
                let PhysicalKey::Code(code) = event.physical_key else {
                    return;
                };
                let Some(key) = key_from_winit(code) else {
                    return;
                };
                if key == Key::Escape && event.state == ElementState::Pressed {
                    running.set_grab(false);
                }
                self.events.push(match event.state {
                    ElementState::Pressed => Buffered::Press(key),
                    ElementState::Released => Buffered::Release(key),
                });
            }
            WindowEvent::RedrawRequested => {
                running.frame(&mut self.events);
                if self.last_save.elapsed().as_secs_f32() >= 0.5 {
                    self.last_save = Instant::now();
                    self.save_settings();
                }
            }
            _ => {}
        }
    }

    fn device_event(&mut self, _: &ActiveEventLoop, _: DeviceId, event: DeviceEvent) {
        if let (Some(running), DeviceEvent::MouseMotion { delta }) = (&self.running, event)
            && running.grabbed
        {
            self.events
                .push(Buffered::Mouse(Vec2::new(delta.0 as f32, delta.1 as f32)));
        }
    }

    fn exiting(&mut self, _: &ActiveEventLoop) {
        self.save_settings();
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        if let Some(running) = &self.running {
            running.window.request_redraw();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn winit_keys_map() {
        assert_eq!(key_from_winit(KeyCode::KeyW), Some(Key::W));
        assert_eq!(key_from_winit(KeyCode::ArrowUp), Some(Key::W));
        assert_eq!(key_from_winit(KeyCode::Numpad2), Some(Key::Digit2));
        assert_eq!(key_from_winit(KeyCode::KeyZ), None);
    }
}
