//! The egui overlay: a settings panel (F1) and a HUD (F3), drawn over the frame.
//!
//! The overlay reads the world into an [`OverlayState`] (plain data: a copy of the
//! settings, a row per light, the HUD's numbers), lets egui edit that, and writes back
//! only what changed — so the game code never sees an egui type, and a slider writes
//! the same `Settings` resource that `--set` and the keys write.

pub mod hud;
pub mod panel;

use bevy_ecs::prelude::*;
use glam::Vec3;

use crate::game::{Light, LightKind, LightSwitch, Settings};
use crate::render::UiFrame;

pub use hud::HudStats;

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
#[derive(Clone, Debug)]
pub struct OverlayState {
    /// The settings (written back to the world if changed).
    pub settings: Settings,
    /// Every light.
    pub lights: Vec<LightRow>,
    /// Numbers for the HUD.
    pub hud: HudStats,
}

/// Draws the overlay for this frame and handles its keys: F1 opens and closes the
/// panel, F3 the HUD.
pub fn overlay_ui(ctx: &egui::Context, state: &mut OverlayState) {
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
    if state.settings.ui {
        panel::show(ctx, state);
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
}

impl Default for Overlay {
    fn default() -> Self {
        Self::new()
    }
}

impl Overlay {
    /// A context with egui's dark style.
    pub fn new() -> Self {
        let ctx = egui::Context::default();
        ctx.set_visuals(egui::Visuals::dark());
        Self { ctx }
    }

    /// A context whose windows appear at once instead of fading in: offscreen renders
    /// of a few frames show the overlay as it settles.
    pub fn without_animations() -> Self {
        let overlay = Self::new();
        overlay.ctx.all_styles_mut(|style| style.animation_time = 0.0);
        overlay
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
        let mut state = OverlayState {
            settings: world.resource::<Settings>().clone(),
            lights: light_rows(world),
            hud,
        };
        let before = state.clone();
        let output = self
            .ctx
            .run_ui(input, |ui| overlay_ui(ui.ctx(), &mut state));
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
