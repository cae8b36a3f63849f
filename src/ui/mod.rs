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
    /// Files that could not be used, from [`Problems`] (shown, never edited).
    pub problems: Vec<String>,
}

/// Files the game could not use while playing (a scene or shader with an error),
/// one line each, `file:line:column: message`; the overlay shows them until fixed.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct Problems(pub Vec<String>);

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
        Self { ctx }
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
        // The light list is read only for a panel that is open or opens this frame:
        // hidden, the overlay costs no walk over the lights.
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
        let lights = if settings.ui || f1 {
            light_rows(world)
        } else {
            Vec::new()
        };
        let mut state = OverlayState {
            settings,
            lights,
            hud,
            problems: world
                .get_resource::<Problems>()
                .map(|p| p.0.clone())
                .unwrap_or_default(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use egui_kittest::Harness;
    use egui_kittest::kittest::{NodeT, Queryable};

    fn open_panel() -> OverlayState {
        OverlayState {
            settings: Settings {
                ui: true,
                ..Settings::default()
            },
            lights: Vec::new(),
            hud: HudStats::default(),
            problems: Vec::new(),
        }
    }

    /// The slider of setting `name` (its number box carries the same label).
    fn slider<'h>(
        harness: &'h Harness<'static, OverlayState>,
        name: &'h str,
    ) -> egui_kittest::Node<'h> {
        harness
            .get_all_by_label(name)
            .find(|n| n.accesskit_node().role() == egui::accesskit::Role::Slider)
            .unwrap_or_else(|| panic!("a slider labelled {name}"))
    }

    fn harness(state: OverlayState) -> Harness<'static, OverlayState> {
        let mut harness = Harness::builder()
            .with_size(egui::vec2(1280.0, 900.0))
            .build_ui_state(
                |ui, state: &mut OverlayState| overlay_ui(ui.ctx(), state),
                state,
            );
        harness.run();
        harness
    }

    #[test]
    fn exposure_and_cloud_range_sliders_write_the_settings() {
        let mut harness = harness(open_panel());
        slider(&harness, "exposure").set_value_accesskit(2.5);
        harness.run();
        assert_eq!(harness.state().settings.exposure, 2.5, "the slider set it");
        slider(&harness, "cloud_range").set_value_accesskit(12_000.0);
        harness.run();
        assert_eq!(harness.state().settings.cloud_range, 12_000.0);
        // Out-of-range values are clamped to the setting's range, as `--set` rejects them.
        slider(&harness, "cloud_range").set_value_accesskit(1e9);
        harness.run();
        assert_eq!(harness.state().settings.cloud_range, 50_000.0);
    }

    #[test]
    fn sliders_work_on_a_hidpi_screen() {
        let mut harness = harness(open_panel());
        harness.set_pixels_per_point(2.0);
        harness.run();
        slider(&harness, "exposure").set_value_accesskit(0.5);
        harness.run();
        assert_eq!(harness.state().settings.exposure, 0.5);
        harness.get_by_label("dither").click();
        harness.run();
        assert!(
            !harness.state().settings.dither,
            "clicks land at scale 2 too"
        );
    }

    #[test]
    fn f1_toggles_the_panel_and_f3_the_hud() {
        let mut harness = harness(open_panel());
        assert!(
            harness.query_all_by_label("exposure").count() > 0,
            "panel shown"
        );
        harness.key_press(egui::Key::F1);
        harness.run();
        assert!(!harness.state().settings.ui);
        assert_eq!(
            harness.query_all_by_label("exposure").count(),
            0,
            "panel hidden"
        );
        harness.key_press(egui::Key::F1);
        harness.run();
        assert!(harness.state().settings.ui, "F1 opens it again");
        harness.key_press(egui::Key::F3);
        harness.run();
        assert!(harness.state().settings.hud);
    }

    #[test]
    fn a_click_on_the_panel_belongs_to_egui_not_the_game() {
        let mut harness = harness(open_panel());
        harness.get_by_label("dither").click();
        harness.run();
        assert!(
            !harness.state().settings.dither,
            "the click toggled the checkbox"
        );
        let over = harness.get_by_label("dither").rect().center();
        harness.hover_at(over);
        harness.run();
        assert!(wants_pointer(&harness.ctx), "over the panel: egui's");
        harness.hover_at(egui::pos2(300.0, 600.0));
        harness.run();
        assert!(!wants_pointer(&harness.ctx), "over the scene: the game's");
    }

    #[test]
    fn reset_restores_defaults_and_keeps_the_panel_open() {
        let mut state = open_panel();
        state.settings.exposure = 7.0;
        state.settings.bloom = false;
        let mut harness = harness(state);
        harness.get_by_label("Reset to defaults").click_accesskit();
        harness.run();
        let settings = &harness.state().settings;
        assert_eq!(settings.exposure, 1.0);
        assert!(settings.bloom && settings.ui);
    }

    #[test]
    fn a_long_light_list_lays_out_only_the_rows_in_view() {
        let mut world = World::default();
        let entity = world.spawn_empty().id();
        let mut state = open_panel();
        state.lights = (0..2000)
            .map(|i| LightRow {
                entity,
                label: format!("point {i}"),
                on: true,
                intensity: 1.0,
                color: [1.0; 3],
            })
            .collect();
        let harness = harness(state);
        let laid_out = harness.query_all_by_label_contains("point ").count();
        assert!(
            (1..=40).contains(&laid_out),
            "{laid_out} of 2000 light rows laid out"
        );
    }

    #[test]
    fn the_shadow_resolution_slider_steps_through_powers_of_two() {
        // Tall enough that the Shadows section is in view once opened.
        let mut harness = Harness::builder()
            .with_size(egui::vec2(1280.0, 4000.0))
            .build_ui_state(
                |ui, state: &mut OverlayState| overlay_ui(ui.ctx(), state),
                open_panel(),
            );
        harness.run();
        harness.get_by_label("Shadows").click_accesskit();
        harness.run();
        // The slider runs over the exponent: 10.6 is between 1024 and 2048.
        slider(&harness, "shadow_resolution").set_value_accesskit(10.6);
        harness.run();
        assert_eq!(harness.state().settings.shadow_resolution, 2048.0);
        slider(&harness, "shadow_resolution").set_value_accesskit(99.0);
        harness.run();
        assert_eq!(harness.state().settings.shadow_resolution, 4096.0);
    }

    #[test]
    fn light_rows_write_back_only_what_changed() {
        let mut world = World::default();
        world.insert_resource(Settings::default());
        let sun = world
            .spawn(Light {
                kind: LightKind::Directional {
                    direction: Vec3::NEG_Y,
                },
                colors: crate::game::LightColors {
                    ambient: Vec3::splat(0.1),
                    diffuse: Vec3::new(2.0, 1.0, 1.0),
                    specular: Vec3::new(1.0, 0.5, 0.5),
                },
            })
            .id();
        let rows = light_rows(&mut world);
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].label, "sun 1");
        assert_eq!(
            rows[0].color,
            [1.0, 0.5, 0.5],
            "normalised to the brightest channel"
        );
        let mut row = rows[0].clone();
        row.on = false;
        row.color = [0.0, 1.0, 0.0];
        write_light(&mut world, &row);
        let switch = world.get::<LightSwitch>(sun).copied().unwrap_or_default();
        assert_eq!(switch.gain(), 0.0, "switched off");
        let light = world.get::<Light>(sun).map(|l| l.colors);
        assert_eq!(
            light.map(|c| c.diffuse),
            Some(Vec3::new(0.0, 2.0, 0.0)),
            "hue changed, brightness kept"
        );
    }
}
