//! The egui overlay: a settings panel (F1) and a HUD (F3), drawn over the frame.
//!
//! The overlay reads the world into an [`OverlayState`] (plain data: a copy of the
//! settings, a row per light, the HUD's numbers), lets egui edit that, and writes back
//! only what changed — so the game code never sees an egui type, and a slider writes
//! the same `Settings` resource that `--set` and the keys write.

pub mod hud;
pub mod inspector;
pub mod panel;
pub mod scene;

use bevy_ecs::prelude::*;
use glam::Vec3;

use crate::game::{Light, LightKind, LightSwitch, Settings};
use crate::render::UiFrame;

pub use hud::HudStats;
pub use scene::{Request, SceneStatus};

/// One light as the panel shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct LightRow {
    /// The entity, to write changes back.
    pub entity: Entity,
    /// "sun", "point 2", …
    pub label: String,
    /// Switched on.
    pub on: bool,
    /// Dimmer, ×.
    pub intensity: f32,
    /// Diffuse and specular colour, normalised so the brightest channel is 1.
    pub color: [f32; 3],
}

/// What the overlay edits and shows in one frame.
#[derive(Clone, Debug, Default)]
pub struct OverlayState {
    /// The settings (written back to the world if changed).
    pub settings: Settings,
    /// Every light.
    pub lights: Vec<LightRow>,
    /// Numbers for the HUD.
    pub hud: HudStats,
    /// Files that could not be used, from [`Problems`] (shown, never edited).
    pub problems: Vec<String>,
    /// The level's file and its last save (`None`: nothing can save).
    pub scene: Option<SceneStatus>,
    /// The last save's line while it is fresh.
    pub toast: Option<String>,
    /// What the user asked of the game this frame.
    pub requests: Vec<Request>,
    /// The entity the editor has selected, to inspect and edit (edit mode only).
    pub selection: Option<inspector::Inspected>,
}

/// Files the game could not use while playing (a scene or shader with an error),
/// one line each, `file:line:column: message`; the overlay shows them until fixed.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct Problems(pub Vec<String>);

/// Draws the overlay for this frame and handles its keys: F1 opens and closes the
/// panel, F3 the HUD, Ctrl+S saves the scene.
pub fn overlay_ui(ctx: &egui::Context, state: &mut OverlayState) {
    scene::keys(ctx, state);
    if let Some(text) = &state.toast {
        scene::toast(ctx, text);
    }
    if state.scene.as_ref().is_some_and(|s| s.editing) && !state.settings.ui {
        scene::banner(ctx);
    }
    let (f1, f3) = ctx.input(|i| (i.key_pressed(egui::Key::F1), i.key_pressed(egui::Key::F3)));
    if f1 {
        state.settings.ui = !state.settings.ui;
    }
    if f3 {
        state.settings.hud = !state.settings.hud;
    }
    if state.settings.hud {
        hud::show(ctx, &state.hud, &state.settings);
    }
    if let Some(line) = &state.hud.recording {
        hud::show_recording(ctx, line);
    }
    if state.settings.ui {
        panel::show(ctx, state);
    } else if !state.problems.is_empty() {
        // The panel shows them when open; closed, a corner still does.
        egui::Area::new(egui::Id::unique("problems"))
            .anchor(egui::Align2::LEFT_BOTTOM, [8.0, -8.0])
            // Text only: a click there still grabs the cursor for the game.
            .interactable(false)
            .show(ctx, |ui| panel::problems(ui, &state.problems));
    }
}

/// Whether the pointer is over, or dragging, something of the overlay: such clicks
/// and drags belong to egui, not to the game (no cursor grab, no look).
pub fn wants_pointer(ctx: &egui::Context) -> bool {
    ctx.egui_wants_pointer_input() || ctx.is_pointer_over_egui()
}

/// The overlay's egui context across frames.
pub struct Overlay {
    ctx: egui::Context,
    /// The last save shown ([`SceneStatus::saves`]) and since when.
    toast: (u32, Option<std::time::Instant>),
    /// What the last frame asked of the game, until taken.
    requests: Vec<Request>,
}

impl Default for Overlay {
    fn default() -> Self {
        Self::new()
    }
}

impl Overlay {
    /// A context with egui's dark style, less the windows' drop shadows: over a 3D
    /// scene they add nothing readable, and each is a blurred rectangle larger than its
    /// window that a CPU rasterizer blends pixel by pixel (the HUD and panel: ui pass
    /// 64 -> 43 ms at 1280×720 on llvmpipe).
    pub fn new() -> Self {
        let ctx = egui::Context::default();
        ctx.set_visuals(egui::Visuals {
            window_shadow: egui::Shadow::NONE,
            popup_shadow: egui::Shadow::NONE,
            ..egui::Visuals::dark()
        });
        Self {
            ctx,
            toast: (0, None),
            requests: Vec::new(),
        }
    }

    /// What the user asked of the game since the last call (a save).
    pub fn take_requests(&mut self) -> Vec<Request> {
        std::mem::take(&mut self.requests)
    }

    /// The last save's line while it is fresh ([`scene::TOAST_SECONDS`]).
    fn toast(&mut self, status: &SceneStatus) -> Option<String> {
        if status.saves != self.toast.0 {
            self.toast = (status.saves, Some(std::time::Instant::now()));
        }
        let since = self.toast.1?;
        let fresh = since.elapsed().as_secs_f32() < scene::TOAST_SECONDS;
        fresh.then(|| status.last.clone()).flatten()
    }

    /// A context whose windows appear at once instead of fading in: offscreen renders
    /// of a few frames show the overlay as it settles.
    pub fn without_animations() -> Self {
        let overlay = Self::new();
        overlay
            .ctx
            .all_styles_mut(|style| style.animation_time = 0.0);
        overlay
    }

    /// Where the panel drew the slider rail of setting `name` last frame, in physical
    /// pixels (min x, min y, max x, max y); `None` before it was drawn.
    pub fn control_rect(&self, name: &str) -> Option<[f32; 4]> {
        let rect: egui::Rect = self.ctx.data(|d| d.get_temp(panel::control_id(name)))?;
        let scale = self.ctx.pixels_per_point();
        Some([rect.min.x, rect.min.y, rect.max.x, rect.max.y].map(|v| v * scale))
    }

    /// The egui context (for the window integration's input handling).
    pub fn context(&self) -> &egui::Context {
        &self.ctx
    }

    /// Runs one frame of the overlay on `world`: edits settings and lights in place
    /// (only when they changed, so change detection stays quiet) and returns what to
    /// draw plus egui's platform output (cursor icon, clipboard).
    pub fn run(
        &mut self,
        world: &mut World,
        input: egui::RawInput,
        hud: HudStats,
    ) -> (UiFrame, egui::PlatformOutput) {
        let settings = world.resource::<Settings>().clone();
        let lights = match lights_wanted(&settings, &input) {
            true => light_rows(world),
            false => Vec::new(),
        };
        let scene = world.get_resource::<SceneStatus>().cloned();
        let mut state = OverlayState {
            settings,
            lights,
            hud,
            problems: world
                .get_resource::<Problems>()
                .map(|p| p.0.clone())
                .unwrap_or_default(),
            toast: scene.as_ref().and_then(|s| self.toast(s)),
            selection: match scene.as_ref().is_some_and(|s| s.editing) {
                true => inspector::read(world),
                false => None,
            },
            scene,
            requests: Vec::new(),
        };
        let before = state.clone();
        let output = self
            .ctx
            .run_ui(input, |ui| overlay_ui(ui.ctx(), &mut state));
        self.requests.append(&mut state.requests);
        inspector::write_back(
            world,
            before.selection.as_ref(),
            state.selection.as_ref(),
            &self.ctx,
        );
        if state.settings != before.settings {
            *world.resource_mut::<Settings>() = state.settings;
        }
        for (row, old) in state.lights.iter().zip(&before.lights) {
            if row != old {
                write_light(world, row);
            }
        }
        let pixels_per_point = output.pixels_per_point;
        let frame = UiFrame {
            primitives: self.ctx.tessellate(output.shapes, pixels_per_point),
            textures: output.textures_delta,
            pixels_per_point,
        };
        (frame, output.platform_output)
    }
}

/// Whether the light list is read: only for a panel that is open or opens this frame
/// (F1), so a hidden overlay costs no walk over the lights.
fn lights_wanted(settings: &Settings, input: &egui::RawInput) -> bool {
    let f1 = input.events.iter().any(|e| {
        matches!(
            e,
            egui::Event::Key {
                key: egui::Key::F1,
                pressed: true,
                ..
            }
        )
    });
    settings.ui || f1
}

fn light_rows(world: &mut World) -> Vec<LightRow> {
    let mut query = world.query::<(Entity, &Light, Option<&LightSwitch>)>();
    let mut counts = [0usize; 3];
    let mut rows: Vec<LightRow> = query
        .iter(world)
        .map(|(entity, light, switch)| {
            let switch = switch.copied().unwrap_or_default();
            let (kind, index) = match light.kind {
                LightKind::Directional { .. } => ("sun", 0),
                LightKind::Point { .. } => ("point", 1),
                LightKind::Spot { .. } => ("spot", 2),
            };
            counts[index] += 1;
            let d = light.colors.diffuse;
            let peak = d.max_element().max(1e-6);
            LightRow {
                entity,
                label: format!("{kind} {}", counts[index]),
                on: switch.on,
                intensity: switch.intensity,
                color: (d / peak).to_array(),
            }
        })
        .collect();
    rows.sort_by_key(|r| r.entity);
    rows
}

fn write_light(world: &mut World, row: &LightRow) {
    let Ok(mut entity) = world.get_entity_mut(row.entity) else {
        return;
    };
    entity.insert(LightSwitch {
        on: row.on,
        intensity: row.intensity,
    });
    if let Some(mut light) = entity.get_mut::<Light>() {
        // Keep each colour's brightness; take the hue from the picker.
        let hue = Vec3::from_array(row.color).max(Vec3::ZERO);
        let colors = &mut light.colors;
        let (d, s) = (colors.diffuse.max_element(), colors.specular.max_element());
        let (new_d, new_s) = (hue * d.max(0.0), hue * s.max(0.0));
        if new_d != colors.diffuse || new_s != colors.specular {
            colors.diffuse = new_d;
            colors.specular = new_s;
        }
    }
}

#[cfg(test)]
mod tests;
