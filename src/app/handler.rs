//! winit's callbacks for the window: they buffer events and start frames; the world
//! is touched only in `Running::frame`.

use std::time::Instant;

use glam::Vec2;
use winit::application::ApplicationHandler;
use winit::event::{DeviceEvent, DeviceId, ElementState, MouseButton, WindowEvent};
use winit::event_loop::ActiveEventLoop;
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::WindowId;

use super::App;
use super::editing::{Modifiers, Pointer};
use super::keys::Buffered;
use crate::game::Key;
use crate::headless::RunError;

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
        // into a field) never reaches the game, except key releases (see HeldKeys).
        let consumed = running
            .egui_input
            .on_window_event(&running.window, &event)
            .consumed;
        match event {
            WindowEvent::CloseRequested => {
                log::debug!("close requested");
                event_loop.exit();
            }
            WindowEvent::Destroyed => {
                // Closed from outside (XDestroyWindow): nothing of it may be touched
                // again, so the settings are saved and everything is dropped now.
                log::info!("the window was closed");
                self.save_settings();
                if let Some(mut running) = self.running.take() {
                    running.stop_recording();
                    running.release();
                }
                event_loop.exit();
            }
            WindowEvent::Resized(size) => running.resize(size.width, size.height),
            WindowEvent::Occluded(occluded) => {
                running.occluded = occluded;
                // Shown again: look at the minimized state now, not in up to 250 ms.
                running.next_state_check = Instant::now();
            }
            WindowEvent::Focused(focused) => {
                running.next_state_check = Instant::now();
                if !focused {
                    running.keys.clear();
                    self.events.push(Buffered::FocusLost);
                    running.set_grab(false);
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let at = Vec2::new(position.x as f32, position.y as f32);
                running.editing.cursor = Some(at);
                if running.editing.pressed {
                    let modifiers = Modifiers {
                        shift: running.shift,
                        control: running.control,
                    };
                    running.editing.pointer.push(Pointer::Move(at, modifiers));
                }
            }
            WindowEvent::CursorLeft { .. } => running.editing.cursor = None,
            WindowEvent::MouseInput {
                state: ElementState::Pressed,
                button: MouseButton::Left,
                ..
            } if running.editing.on && !consumed => {
                // Editing: a press in the view selects what is under the cursor and
                // grabs it to drag.
                if let Some(at) = running.editing.cursor {
                    running.editing.pointer.push(Pointer::Press(at));
                    running.editing.pressed = true;
                }
            }
            WindowEvent::MouseInput {
                state: ElementState::Released,
                button: MouseButton::Left,
                ..
            } if running.editing.pressed => {
                running.editing.pressed = false;
                running.editing.pointer.push(Pointer::Release);
            }
            WindowEvent::MouseInput {
                state: ElementState::Pressed,
                button: MouseButton::Left,
                ..
            } if !running.grabbed && !consumed && !running.panel_open => running.set_grab(true),
            WindowEvent::ModifiersChanged(modifiers) => {
                let state = modifiers.state();
                running.control = state.control_key() || state.super_key();
                running.shift = state.shift_key();
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let PhysicalKey::Code(code) = event.physical_key else {
                    return;
                };
                // The window's own key, not the game's: a replay has no F5 to press.
                // Typed into a field egui has, it stays there.
                if code == KeyCode::F5 && event.state.is_pressed() && !event.repeat && !consumed {
                    running.recordings.toggle();
                    return;
                }
                // Ctrl+S and the like are commands, not moves: the game sees no press
                // while Ctrl is down (a release still reaches it).
                let command = running.control && event.state == ElementState::Pressed;
                let to_egui = consumed || command;
                let Some(buffered) = running.keys.event(code, event.state, to_egui) else {
                    return;
                };
                if buffered == Buffered::Press(Key::Escape) {
                    running.set_grab(false);
                }
                self.events.push(buffered);
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = running.frame(&mut self.events) {
                    self.error = Some(RunError::Gpu(e));
                    event_loop.exit();
                    return;
                }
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
        log::debug!("settings saved; releasing the GPU and the window");
        // Here, not after the event loop returned: the swapchain goes while the
        // window and its connection still serve it.
        if let Some(mut running) = self.running.take() {
            running.stop_recording();
            running.release();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(running) = self.running.as_mut() else {
            return;
        };
        if let Err(e) = running.schedule(event_loop) {
            self.error = Some(RunError::Gpu(e));
            event_loop.exit();
        }
    }
}
