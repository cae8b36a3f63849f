//! The level editor's inspector: the selected entity's parts as numbers you can drag
//! or type (position, yaw/pitch/roll in degrees, scale, shape, material, hitbox,
//! light), plus add, duplicate and delete. It edits a copy; the overlay writes what
//! changed back as one undoable step per drag.

use bevy_ecs::prelude::*;
use glam::{EulerRot, Quat, Vec3};

use super::Request;
use crate::editor::{EntityParts, NewEntity, edit};
use crate::game::{Hitbox, LightKind, MaterialId, Materials, Shape};
use crate::scene::SceneOrder;

/// The selected entity as the inspector shows and edits it.
#[derive(Clone, Debug, PartialEq)]
pub struct Inspected {
    /// Its place in the scene.
    pub order: SceneOrder,
    /// What it is, for the heading ("cube 6, crate").
    pub label: String,
    /// Its parts (edited in place).
    pub parts: EntityParts,
    /// The materials it may use, by id and name.
    pub materials: Vec<(MaterialId, String)>,
}

/// The selected entity as the inspector shows it, if anything is selected.
pub fn read(world: &mut World) -> Option<Inspected> {
    let order = edit::selected(world)?;
    let parts = EntityParts::read(world, order)?;
    let materials: Vec<(MaterialId, String)> = world
        .resource::<Materials>()
        .iter()
        .map(|(id, m)| (id, m.name.clone()))
        .collect();
    Some(Inspected {
        order,
        label: describe(order, &parts, &materials),
        parts,
        materials,
    })
}

/// "cube 6 · crate", "point light 12".
fn describe(order: SceneOrder, parts: &EntityParts, materials: &[(MaterialId, String)]) -> String {
    let kind = match (&parts.drawn, &parts.light) {
        (Some((mesh, _)), _) => shape_name(&mesh.0),
        (None, Some(light)) => match light.kind {
            LightKind::Point { .. } => "point light",
            LightKind::Spot { .. } => "spot light",
            LightKind::Directional { .. } => "sun",
        },
        (None, None) => "hitbox",
    };
    let material = parts
        .drawn
        .and_then(|(_, m)| materials.iter().find(|(id, _)| *id == m.0))
        .map(|(_, name)| format!(" · {name}"));
    format!("{kind} {}{}", order.0, material.unwrap_or_default())
}

fn shape_name(shape: &Shape) -> &'static str {
    match shape {
        Shape::Triangle => "triangle",
        Shape::Rectangle => "rectangle",
        Shape::Cube => "cube",
        Shape::Diamond => "diamond",
        Shape::Sphere { .. } => "sphere",
    }
}

/// Writes what the inspector changed into the world: the changes of one drag, or of
/// one value typed, are one undoable step.
pub fn write_back(
    world: &mut World,
    before: Option<&Inspected>,
    after: Option<&Inspected>,
    ctx: &egui::Context,
) {
    if let (Some(b), Some(a)) = (before, after)
        && a.order == b.order
        && a.parts != b.parts
    {
        // One key per entity: a drag of its position is one step, however many frames.
        let merge = Some(u64::from(a.order.0) | 1 << 40);
        edit::change(world, a.order, merge, |p| *p = a.parts.clone());
    }
    if !ctx.egui_is_using_pointer() && !ctx.egui_wants_keyboard_input() {
        edit::seal(world);
    }
}

/// The editor's part of the panel: how to use it, what to add, and the selection.
pub fn show(ui: &mut egui::Ui, selection: &mut Option<Inspected>, requests: &mut Vec<Request>) {
    ui.label("Edit mode (F2): click to select · Esc clears · Del deletes · Ctrl+D duplicates · Ctrl+Z / Ctrl+Y undo / redo");
    ui.horizontal(|ui| {
        ui.label("add");
        for (name, what) in [
            ("cube", NewEntity::Cube),
            ("sphere", NewEntity::Sphere),
            ("point light", NewEntity::PointLight),
            ("spot light", NewEntity::SpotLight),
        ] {
            if ui.button(name).clicked() {
                requests.push(Request::Add(what));
            }
        }
    });
    let Some(inspected) = selection else {
        ui.label("nothing selected");
        return;
    };
    ui.horizontal(|ui| {
        ui.strong(&inspected.label);
        if ui.button("duplicate").clicked() {
            requests.push(Request::Duplicate);
        }
        if ui.button("delete").clicked() {
            requests.push(Request::Delete);
        }
    });
    egui::Grid::new("inspector").num_columns(2).show(ui, |ui| {
        transform(ui, &mut inspected.parts);
        drawn(ui, &mut inspected.parts, &inspected.materials);
        hitbox(ui, &mut inspected.parts);
        light(ui, &mut inspected.parts);
    });
}

/// Three dragged numbers in a row.
fn vec3(ui: &mut egui::Ui, value: &mut Vec3, speed: f64, suffix: &str, min: f32) {
    ui.horizontal(|ui| {
        for (axis, v) in ["x", "y", "z"].iter().zip(value.as_mut()) {
            ui.add(
                egui::DragValue::new(v)
                    .speed(speed)
                    .prefix(format!("{axis} "))
                    .suffix(suffix)
                    .range(min..=f32::MAX),
            );
        }
    });
}

fn transform(ui: &mut egui::Ui, parts: &mut EntityParts) {
    let t = &mut parts.transform;
    ui.label("position");
    vec3(ui, &mut t.translation, 0.05, " m", f32::MIN);
    ui.end_row();
    // As the scene file writes it: yaw about Y, then pitch about X, then roll about Z.
    let (y, x, z) = t.rotation.to_euler(EulerRot::YXZ);
    let mut angles = [y, x, z].map(f32::to_degrees);
    let before = angles;
    ui.label("yaw pitch roll");
    ui.horizontal(|ui| {
        for a in &mut angles {
            ui.add(egui::DragValue::new(a).speed(1.0).suffix("°"));
        }
    });
    ui.end_row();
    if angles != before {
        let [y, x, z] = angles.map(f32::to_radians);
        t.rotation = Quat::from_euler(EulerRot::YXZ, y, x, z);
    }
    ui.label("scale");
    vec3(ui, &mut t.scale, 0.02, "", 0.001);
    ui.end_row();
}

fn drawn(ui: &mut egui::Ui, parts: &mut EntityParts, materials: &[(MaterialId, String)]) {
    let Some((mesh, material)) = &mut parts.drawn else {
        return;
    };
    // The name after the box, as the settings panel's menus have it.
    ui.label("");
    ui.horizontal(|ui| {
        let name = shape_name;
        egui::ComboBox::from_label("shape")
            .selected_text(name(&mesh.0))
            .show_ui(ui, |ui| {
                for shape in [
                    Shape::Cube,
                    Shape::Sphere { subdivisions: 4 },
                    Shape::Diamond,
                    Shape::Rectangle,
                    Shape::Triangle,
                ] {
                    let current = std::mem::discriminant(&mesh.0) == std::mem::discriminant(&shape);
                    if ui.selectable_label(current, name(&shape)).clicked() && !current {
                        mesh.0 = shape;
                    }
                }
            });
        if let Shape::Sphere { subdivisions } = &mut mesh.0 {
            let max = crate::mesh::MAX_SPHERE_SUBDIVISIONS;
            ui.add(
                egui::DragValue::new(subdivisions)
                    .range(0..=max)
                    .prefix("subdivisions "),
            );
        }
    });
    ui.end_row();
    ui.label("");
    let current = materials.iter().find(|(id, _)| *id == material.0);
    egui::ComboBox::from_label("material")
        .selected_text(current.map_or("?", |m| m.1.as_str()))
        .show_ui(ui, |ui| {
            for (id, name) in materials {
                ui.selectable_value(&mut material.0, *id, name);
            }
        });
    ui.end_row();
    ui.label("");
    ui.checkbox(&mut parts.casts_shadow, "casts shadow");
    ui.end_row();
}

fn hitbox(ui: &mut egui::Ui, parts: &mut EntityParts) {
    ui.label("");
    ui.horizontal(|ui| {
        let mut on = parts.hitbox.is_some();
        if ui.checkbox(&mut on, "hitbox").changed() {
            parts.hitbox = on.then_some(Hitbox {
                scale: Vec3::ONE,
                solid: true,
            });
        }
        if let Some(hitbox) = &mut parts.hitbox {
            ui.checkbox(&mut hitbox.solid, "solid (off: a trigger)");
        }
    });
    ui.end_row();
    if let Some(hitbox) = &mut parts.hitbox {
        ui.label("hitbox scale");
        vec3(ui, &mut hitbox.scale, 0.02, "", 0.001);
        ui.end_row();
    }
}

fn light(ui: &mut egui::Ui, parts: &mut EntityParts) {
    let Some(light) = &mut parts.light else {
        return;
    };
    ui.label("light colour");
    ui.horizontal(|ui| {
        // The picker sets the hue; the strength scales diffuse and specular alike.
        let peak = light.colors.diffuse.max_element().max(1e-6);
        let mut hue = (light.colors.diffuse / peak).to_array();
        let mut strength = peak;
        let hue_changed = ui.color_edit_button_rgb(&mut hue).changed();
        let drag = egui::DragValue::new(&mut strength)
            .speed(0.05)
            .range(0.0..=1000.0);
        if hue_changed | ui.add(drag.prefix("strength ")).changed() {
            let ratio = light.colors.specular.max_element() / peak;
            light.colors.diffuse = Vec3::from_array(hue) * strength;
            light.colors.specular = Vec3::from_array(hue) * strength * ratio;
        }
    });
    ui.end_row();
    let (range, cone) = match &mut light.kind {
        LightKind::Point { range, .. } => (Some(range), None),
        LightKind::Spot {
            range,
            inner_angle,
            outer_angle,
            ..
        } => (Some(range), Some((inner_angle, outer_angle))),
        LightKind::Directional { .. } => (None, None),
    };
    if let Some(range) = range {
        ui.label("range");
        ui.horizontal(|ui| {
            let mut given = range.is_some();
            ui.checkbox(&mut given, "set");
            let mut value = range.unwrap_or(10.0);
            ui.add_enabled(
                given,
                egui::DragValue::new(&mut value)
                    .speed(0.1)
                    .range(0.01..=100_000.0)
                    .suffix(" m"),
            );
            *range = given.then_some(value);
        });
        ui.end_row();
    }
    if let Some((inner, outer)) = cone {
        ui.label("cone inner / outer");
        ui.horizontal(|ui| {
            let mut degrees = [inner.to_degrees(), outer.to_degrees()];
            let before = degrees;
            ui.add(
                egui::DragValue::new(&mut degrees[0])
                    .range(0.0..=89.0)
                    .suffix("°"),
            );
            ui.add(
                egui::DragValue::new(&mut degrees[1])
                    .range(0.0..=89.0)
                    .suffix("°"),
            );
            if degrees != before {
                // The outer edge never inside the core (the scene file rejects it).
                degrees[1] = degrees[1].max(degrees[0]);
                (*inner, *outer) = (degrees[0].to_radians(), degrees[1].to_radians());
            }
        });
        ui.end_row();
    }
    ui.label("");
    ui.checkbox(&mut parts.light_shadows, "light casts shadows");
    ui.end_row();
}

#[cfg(test)]
mod tests {
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;

    use super::*;
    use crate::game::{Game, Material, Mesh, Settings, Transform};
    use crate::ui::{OverlayState, SceneStatus};

    fn cube() -> Inspected {
        Inspected {
            order: SceneOrder(6),
            label: "cube 6 · crate".into(),
            parts: EntityParts {
                transform: Transform::from_translation(Vec3::new(1.0, 0.5, -2.0)),
                drawn: Some((Mesh(Shape::Cube), Material(MaterialId(1)))),
                hitbox: Some(Hitbox {
                    scale: Vec3::ONE,
                    solid: true,
                }),
                light: None,
                casts_shadow: true,
                light_shadows: true,
            },
            materials: vec![
                (MaterialId(0), "floor".into()),
                (MaterialId(1), "crate".into()),
            ],
        }
    }

    fn harness(editing: bool, selection: Option<Inspected>) -> Harness<'static, OverlayState> {
        let state = OverlayState {
            settings: Settings {
                ui: true,
                ..Settings::default()
            },
            scene: Some(SceneStatus {
                editing,
                ..SceneStatus::default()
            }),
            selection,
            ..OverlayState::default()
        };
        let mut harness = Harness::builder()
            .with_size(egui::vec2(1280.0, 1400.0))
            .build_ui_state(
                |ui, s: &mut OverlayState| super::super::overlay_ui(ui.ctx(), s),
                state,
            );
        harness.run();
        harness
    }

    /// The `i`th number box of the inspector, in reading order.
    fn number<'h>(harness: &'h Harness<'static, OverlayState>, i: usize) -> egui_kittest::Node<'h> {
        let mut boxes: Vec<_> = harness
            .get_all_by_role(egui::accesskit::Role::SpinButton)
            .collect();
        boxes.sort_by(|a, b| {
            let (a, b) = (a.rect(), b.rect());
            (a.min.y, a.min.x)
                .partial_cmp(&(b.min.y, b.min.x))
                .expect("finite")
        });
        boxes.swap_remove(i)
    }

    fn parts(harness: &Harness<'static, OverlayState>) -> EntityParts {
        harness
            .state()
            .selection
            .as_ref()
            .expect("selected")
            .parts
            .clone()
    }

    #[test]
    fn typed_numbers_write_position_angles_and_scale() {
        let mut harness = harness(true, Some(cube()));
        harness.get_by_label("cube 6 · crate");
        number(&harness, 0).set_value_accesskit(2.5);
        harness.run();
        assert_eq!(
            parts(&harness).transform.translation,
            Vec3::new(2.5, 0.5, -2.0)
        );
        // Yaw, the fourth box: 90° about +Y.
        number(&harness, 3).set_value_accesskit(90.0);
        harness.run();
        let turned = parts(&harness).transform.rotation;
        assert!(turned.angle_between(Quat::from_rotation_y(90f32.to_radians())) < 1e-3);
        number(&harness, 8).set_value_accesskit(3.0);
        harness.run();
        assert_eq!(parts(&harness).transform.scale, Vec3::new(1.0, 1.0, 3.0));
    }

    #[test]
    fn the_hitbox_switch_and_the_buttons_do_what_they_say() {
        let mut harness = harness(true, Some(cube()));
        harness
            .get_by_label("solid (off: a trigger)")
            .click_accesskit();
        harness.run();
        assert_eq!(
            parts(&harness).hitbox.map(|h| h.solid),
            Some(false),
            "a trigger now"
        );
        for (button, wanted) in [
            ("delete", Request::Delete),
            ("duplicate", Request::Duplicate),
            ("point light", Request::Add(NewEntity::PointLight)),
        ] {
            harness.state_mut().requests.clear();
            harness.get_by_label(button).click_accesskit();
            harness.run();
            assert_eq!(harness.state().requests, [wanted], "{button}");
        }
    }

    #[test]
    fn editor_keys_work_in_edit_mode_only() {
        use egui::{Key, Modifiers};
        let mut editing = harness(true, Some(cube()));
        let mut playing = harness(false, None);
        for harness in [&mut editing, &mut playing] {
            harness.key_press(Key::Delete);
            harness.key_press_modifiers(Modifiers::COMMAND, Key::Z);
            harness.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
            harness.key_press_modifiers(Modifiers::COMMAND, Key::Y);
            harness.key_press_modifiers(Modifiers::COMMAND, Key::D);
            harness.key_press(Key::F2);
            harness.run();
        }
        use Request::*;
        assert_eq!(
            editing.state().requests,
            [Delete, Undo, Redo, Redo, Duplicate, ToggleEdit]
        );
        assert_eq!(
            playing.state().requests,
            [ToggleEdit],
            "playing, only F2 edits"
        );
    }

    #[test]
    fn a_change_written_back_is_an_undoable_step() {
        let mut game = Game::new(Settings::default());
        crate::scene::spawn_scene(&mut game.world, &crate::scene::default_scene())
            .expect("spawned");
        let world = &mut game.world;
        edit::select(world, Some(SceneOrder(6)));
        let before = read(world).expect("selected");
        let mut after = before.clone();
        after.parts.transform.translation.y += 1.0;
        let ctx = egui::Context::default();
        write_back(world, Some(&before), Some(&after), &ctx);
        assert_eq!(read(world).map(|i| i.parts), Some(after.parts), "written");
        assert_eq!(world.resource::<crate::editor::History>().depth(), (1, 0));
        edit::undo(world);
        assert_eq!(read(world).map(|i| i.parts), Some(before.parts), "undone");
    }
}
