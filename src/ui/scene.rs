//! The level in the overlay: the panel's Scene section (which file, a Save button,
//! how the last save went, and in edit mode the inspector), the editor's keys, and a
//! brief line after each save so a save with the panel closed is seen too.

use bevy_ecs::prelude::*;

use super::{OverlayState, inspector};
use crate::editor::NewEntity;

/// What the overlay asks of the game that it cannot do itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Request {
    /// Write the scene back to its file (Ctrl+S, the panel's button).
    SaveScene,
    /// Turn edit mode on or off (F2).
    ToggleEdit,
    /// Clear the selection (Esc in edit mode).
    Deselect,
    /// Delete the selection (Delete).
    Delete,
    /// Duplicate the selection (Ctrl+D).
    Duplicate,
    /// Undo the last edit (Ctrl+Z).
    Undo,
    /// Redo the last undone edit (Ctrl+Shift+Z, Ctrl+Y).
    Redo,
    /// Add an entity in front of the player.
    Add(NewEntity),
}

/// The level's file and how the last save went, as the overlay shows them (the
/// window has one; `vidda render`, which cannot save, has none).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct SceneStatus {
    /// The file saves go to (`None`: a scene built in code, with no file).
    pub file: Option<String>,
    /// How the last save went, one line.
    pub last: Option<String>,
    /// Counts saves, so the overlay shows each outcome once.
    pub saves: u32,
    /// Edit mode is on.
    pub editing: bool,
}

/// How long the line after a save stays, seconds.
pub const TOAST_SECONDS: f32 = 3.0;

/// Ctrl+S (⌘S on a Mac) asks for a save and F2 toggles edit mode, whether or not the
/// panel is open; in edit mode Esc, Delete, Ctrl+D, Ctrl+Z and Ctrl+Y (or Ctrl+Shift+Z)
/// edit, unless a text field has the keyboard (there they edit the text).
pub fn keys(ctx: &egui::Context, state: &mut OverlayState) {
    let Some(scene) = &state.scene else {
        return;
    };
    let editing = scene.editing && !ctx.egui_wants_keyboard_input();
    // The modifiers each key went down with: a quick Ctrl+S has both keys up again
    // by the frame (as `xdotool key ctrl+s` sends it).
    let pressed = |key, command: bool, shift: bool| {
        ctx.input(|i| {
            i.events.iter().any(|e| {
                matches!(e, egui::Event::Key { key: k, pressed: true, modifiers: m, .. }
                    if *k == key && m.command == command && (!command || m.shift == shift))
            })
        })
    };
    use egui::Key;
    let mut asked = vec![
        (pressed(Key::S, true, false), Request::SaveScene),
        (pressed(Key::F2, false, false), Request::ToggleEdit),
    ];
    if editing {
        asked.extend([
            (pressed(Key::Escape, false, false), Request::Deselect),
            (pressed(Key::Delete, false, false), Request::Delete),
            (pressed(Key::D, true, false), Request::Duplicate),
            (pressed(Key::Z, true, false), Request::Undo),
            (
                pressed(Key::Z, true, true) || pressed(Key::Y, true, false),
                Request::Redo,
            ),
        ]);
    }
    state
        .requests
        .extend(asked.into_iter().filter(|a| a.0).map(|a| a.1));
}

/// While editing with the panel closed, a line at the top says so.
pub fn banner(ctx: &egui::Context) {
    egui::Area::new(egui::Id::unique("edit banner"))
        .anchor(egui::Align2::CENTER_TOP, [0.0, 8.0])
        .interactable(false)
        .show(ctx, |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.label("EDIT MODE · click selects · F1 opens the inspector · F2 leaves")
            });
        });
}

/// The panel's Scene section, one row at its top: the file and a Save button, then
/// how the last save went.
pub fn section(ui: &mut egui::Ui, state: &mut OverlayState) {
    // Without a status nothing can save (`vidda render`): no row.
    let Some(scene) = &state.scene else {
        return;
    };
    let scene = scene.clone();
    let file = scene.file.as_deref();
    ui.horizontal(|ui| {
        let button = ui.add_enabled(file.is_some(), egui::Button::new("Save (Ctrl+S)"));
        if button.clicked() {
            state.requests.push(Request::SaveScene);
        }
        let name = file.map(|f| {
            std::path::Path::new(f)
                .file_name()
                .map_or(f.into(), |n| n.to_string_lossy())
        });
        let label = match name {
            Some(name) => ui.label(format!("scene: {name}")),
            None => ui.label("built in: no file to save to"),
        };
        if let Some(f) = file {
            label.on_hover_text(f);
        }
    });
    if let Some(last) = &scene.last {
        ui.label(last);
    }
    match scene.editing {
        true => inspector::show(ui, &mut state.selection, &mut state.requests),
        false => {
            ui.label("F2 edits the level");
        }
    }
}

/// The last save's line at the bottom of the view, while it is fresh.
pub fn toast(ctx: &egui::Context, text: &str) {
    egui::Area::new(egui::Id::unique("save toast"))
        .anchor(egui::Align2::CENTER_BOTTOM, [0.0, -24.0])
        .interactable(false)
        .show(ctx, |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| ui.label(text));
        });
}

#[cfg(test)]
mod tests {
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;

    use super::*;
    use crate::game::Settings;

    fn harness(panel: bool, file: Option<&str>) -> Harness<'static, OverlayState> {
        let state = OverlayState {
            settings: Settings {
                ui: panel,
                ..Settings::default()
            },
            scene: Some(SceneStatus {
                file: file.map(String::from),
                ..SceneStatus::default()
            }),
            ..OverlayState::default()
        };
        let mut harness = Harness::builder()
            .with_size(egui::vec2(1280.0, 900.0))
            .build_ui_state(
                |ui, s: &mut OverlayState| super::super::overlay_ui(ui.ctx(), s),
                state,
            );
        harness.run();
        harness
    }

    #[test]
    fn ctrl_s_asks_for_a_save_with_the_panel_open_or_closed() {
        for panel in [false, true] {
            let mut harness = harness(panel, Some("level.ron"));
            harness.key_press(egui::Key::S);
            harness.run();
            assert!(
                harness.state().requests.is_empty(),
                "S alone walks back, it does not save"
            );
            harness.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::S);
            harness.run();
            assert_eq!(
                harness.state().requests,
                [Request::SaveScene],
                "panel open: {panel}"
            );
        }
    }

    #[test]
    fn the_save_button_asks_for_a_save_and_is_off_without_a_file() {
        let mut harness = harness(true, Some("level.ron"));
        harness.get_by_label("scene: level.ron");
        harness.get_by_label("Save (Ctrl+S)").click_accesskit();
        harness.run();
        assert_eq!(harness.state().requests, [Request::SaveScene]);
        let mut harness = harness_without_file();
        harness.get_by_label("built in: no file to save to");
        harness.get_by_label("Save (Ctrl+S)").click_accesskit();
        harness.run();
        assert!(harness.state().requests.is_empty(), "nothing to save to");
    }

    fn harness_without_file() -> Harness<'static, OverlayState> {
        harness(true, None)
    }

    #[test]
    fn the_last_save_shows_in_the_panel_and_briefly_when_it_is_closed() {
        let mut harness = harness(false, Some("level.ron"));
        assert!(harness.query_by_label("saved level.ron").is_none());
        harness.state_mut().toast = Some("saved level.ron".into());
        harness.run();
        harness.get_by_label("saved level.ron");
        let mut overlay = super::super::Overlay::new();
        let mut status = SceneStatus {
            last: Some("saved level.ron".into()),
            ..SceneStatus::default()
        };
        assert_eq!(overlay.toast(&status), None, "no save yet");
        status.saves = 1;
        assert_eq!(
            overlay.toast(&status).as_deref(),
            Some("saved level.ron"),
            "a new save"
        );
        overlay.toast.1 = std::time::Instant::now().checked_sub(std::time::Duration::from_secs(4));
        assert_eq!(overlay.toast(&status), None, "gone after a few seconds");
    }
}
