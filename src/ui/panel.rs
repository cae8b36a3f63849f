//! The settings panel: every setting of [`SETTINGS`], in its group, plus the light
//! list.

use crate::game::Settings;
use crate::game::settings::{SETTINGS, SettingInfo, SettingKind};

use super::OverlayState;

/// Draws the panel window.
pub fn show(ctx: &egui::Context, state: &mut OverlayState) {
    egui::Window::new("Settings")
        .anchor(egui::Align2::RIGHT_TOP, [-8.0, 8.0])
        .default_width(300.0)
        .resizable(false)
        .collapsible(false)
        .show(ctx, |ui| {
            ui.label("F1 closes this panel · F3 toggles the HUD");
            super::scene::section(ui, state);
            problems(ui, &state.problems);
            egui::ScrollArea::vertical()
                .max_height(ctx.content_rect().height() - 80.0)
                .show(ui, |ui| contents(ui, state));
        });
}

/// Files that could not be used, one red line each (nothing when there are none).
pub fn problems(ui: &mut egui::Ui, problems: &[String]) {
    for problem in problems {
        ui.colored_label(egui::Color32::from_rgb(255, 110, 100), problem);
    }
}

/// Where [`setting`] keeps the rectangle of a slider's rail in egui's memory
/// (the window reports it to scripts in its state file).
pub fn control_id(name: &str) -> egui::Id {
    egui::Id::unique(("setting control", name))
}

fn contents(ui: &mut egui::Ui, state: &mut OverlayState) {
    // The sections in the order the settings list first names them.
    let mut groups: Vec<&str> = Vec::new();
    for info in SETTINGS {
        if !groups.contains(&info.group) {
            groups.push(info.group);
        }
    }
    for title in groups {
        let open = matches!(title, "Image" | "Bloom" | "Clouds");
        egui::CollapsingHeader::new(title)
            .default_open(open)
            .show(ui, |ui| {
                for info in SETTINGS.iter().filter(|i| i.group == title) {
                    setting(ui, &mut state.settings, info);
                }
            });
    }
    egui::CollapsingHeader::new("Lights")
        .default_open(true)
        .show(ui, |ui| lights(ui, state));
    ui.separator();
    if ui.button("Reset to defaults").clicked() {
        // The panel stays open: it was the panel that asked.
        state.settings = Settings {
            ui: true,
            ..Settings::default()
        };
    }
}

/// One control for one setting: a slider, a checkbox or a menu, labelled by name.
fn setting(ui: &mut egui::Ui, settings: &mut Settings, info: &SettingInfo) {
    match info.kind {
        SettingKind::Number {
            min,
            max,
            field,
            powers_of_two,
        } => {
            let value = field(settings);
            let response = if powers_of_two {
                ui.add(power_of_two_slider(value, min, max).text(info.name))
            } else {
                // Wide ranges that start at 0 (exposure, cloud range) need a log scale.
                let log = min >= 0.0 && max / min.max(1e-3) > 1000.0;
                ui.add(
                    egui::Slider::new(value, min..=max)
                        .text(info.name)
                        .logarithmic(log)
                        .clamping(egui::SliderClamping::Always),
                )
            }
            .on_hover_text(info.doc);
            if response.changed() {
                settings.keep_cloud_layer(info.name);
            }
            // The rail is the row's first `slider_width` points (number box and
            // label follow it).
            let width = ui.spacing().slider_width;
            let rail = egui::Rect::from_min_size(
                response.rect.min,
                egui::vec2(width, response.rect.height()),
            );
            ui.ctx()
                .data_mut(|d| d.insert_temp(control_id(info.name), rail));
        }
        SettingKind::Toggle { field } => {
            ui.checkbox(field(settings), info.name)
                .on_hover_text(info.doc);
        }
        SettingKind::Choice { names, get, set } => {
            let mut index = get(settings).min(names.len() - 1);
            egui::ComboBox::from_label(info.name)
                .selected_text(names[index])
                .show_ui(ui, |ui| {
                    for (i, name) in names.iter().enumerate() {
                        ui.selectable_value(&mut index, i, *name);
                    }
                });
            if index != get(settings) {
                set(settings, index);
            }
        }
    }
}

/// A slider over the powers of two in `min..=max` that writes `value`: a drag across
/// the rail passes through a handful of sizes (a shadow map is reallocated at each),
/// not through every texel count between them.
fn power_of_two_slider(value: &mut f32, min: f32, max: f32) -> egui::Slider<'_> {
    let (lo, hi) = (f64::from(min.log2()), f64::from(max.log2()));
    egui::Slider::from_get_set(lo..=hi, move |set| {
        if let Some(exponent) = set {
            *value = exponent.round().clamp(lo, hi).exp2() as f32;
        }
        f64::from(value.max(1.0).log2().round())
    })
    .step_by(1.0)
    .custom_formatter(|exponent, _| format!("{}", exponent.exp2()))
    .custom_parser(|text| {
        text.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| *v >= 1.0)
            .map(f64::log2)
    })
}

/// The light list, in a scroll area of its own that lays out only the rows in view
/// (a stress scene has thousands of lights).
fn lights(ui: &mut egui::Ui, state: &mut OverlayState) {
    if state.lights.is_empty() {
        ui.label("no lights in this scene");
        return;
    }
    let row_height = ui.spacing().interact_size.y;
    egui::ScrollArea::vertical()
        .id_salt("lights")
        .max_height(row_height * 12.0)
        .show_rows(ui, row_height, state.lights.len(), |ui, shown| {
            for row in &mut state.lights[shown] {
                ui.horizontal(|ui| {
                    ui.checkbox(&mut row.on, &row.label);
                    ui.color_edit_button_rgb(&mut row.color);
                    ui.add(
                        egui::Slider::new(&mut row.intensity, 0.0..=4.0)
                            .text("×")
                            .clamping(egui::SliderClamping::Always),
                    );
                });
            }
        });
}
