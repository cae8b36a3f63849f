//! The level editor's inspector: the selected entity's parts as numbers you can drag
//! or type (position, yaw/pitch/roll in degrees, scale, shape, material, hitbox,
//! light), plus add, duplicate and delete. It edits a copy; the overlay writes what
//! changed back as one undoable step per drag.

use bevy_ecs::prelude::*;
use glam::{EulerRot, Quat, Vec3};

use super::Request;
use crate::editor::{EntityParts, NewEntity, edit};
use crate::game::{Hitbox, LightKind, MaterialDesc, MaterialId, Materials, Shape};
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
    /// The material it is drawn with (edited in place; every entity using it changes).
    pub material: Option<MaterialDesc>,
}

/// The selected entity as the inspector shows it, if anything is selected.
pub fn read(world: &mut World) -> Option<Inspected> {
    let order = edit::selected(world)?;
    let parts = EntityParts::read(world, order)?;
    let all = world.resource::<Materials>();
    let materials: Vec<(MaterialId, String)> =
        all.iter().map(|(id, m)| (id, m.name.clone())).collect();
    let material = parts.drawn.and_then(|(_, m)| all.get(m.0).cloned());
    Some(Inspected {
        order,
        label: describe(order, &parts, &materials),
        parts,
        materials,
        material,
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
        let merge = edit::Merge::Inspector(a.order).key();
        edit::change(world, a.order, merge, |p| *p = a.parts.clone());
    }
    if let (Some(b), Some(a)) = (before, after)
        && let (Some(was), Some(now), Some((_, material))) =
            (&b.material, &a.material, a.parts.drawn)
        && was != now
        && b.parts.drawn.map(|d| d.1) == Some(material)
    {
        let merge = edit::Merge::Material(material.0).key();
        edit::change_material(world, material.0, merge, |m| *m = now.clone());
    }
    // Nothing inspected (play, or nothing selected): no history to touch.
    if after.is_some() && !ctx.egui_is_using_pointer() && !ctx.egui_wants_keyboard_input() {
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
        if let Some(material) = &mut inspected.material {
            material_factors(ui, material);
        }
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

/// Point or spot: a switch keeps the fall-off and range; a new cone points down.
fn light_kind(ui: &mut egui::Ui, kind: &mut LightKind) {
    let (attenuation, range) = match *kind {
        LightKind::Point { attenuation, range } => (attenuation, range),
        LightKind::Spot {
            attenuation, range, ..
        } => (attenuation, range),
        LightKind::Directional { .. } => return,
    };
    let spot = matches!(kind, LightKind::Spot { .. });
    ui.label("");
    let mut chosen = spot;
    egui::ComboBox::from_label("light kind")
        .selected_text(if spot { "spot" } else { "point" })
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut chosen, false, "point");
            ui.selectable_value(&mut chosen, true, "spot");
        });
    ui.end_row();
    if chosen != spot {
        *kind = match chosen {
            true => edit::spot_down(attenuation, range),
            false => LightKind::Point { attenuation, range },
        };
    }
}

/// The material's factors: every entity drawn with it changes, as in the scene file.
fn material_factors(ui: &mut egui::Ui, material: &mut MaterialDesc) {
    ui.label("base colour");
    let mut base = material.base_color.truncate().to_array();
    if ui.color_edit_button_rgb(&mut base).changed() {
        material.base_color = Vec3::from_array(base).extend(material.base_color.w);
    }
    ui.end_row();
    ui.label("specular");
    ui.horizontal(|ui| {
        let mut specular = material.specular.to_array();
        if ui.color_edit_button_rgb(&mut specular).changed() {
            material.specular = Vec3::from_array(specular);
        }
        let shininess = egui::DragValue::new(&mut material.shininess)
            .speed(1.0)
            .range(1.0..=1024.0);
        ui.add(shininess.prefix("shininess "));
    });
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
    light_kind(ui, &mut light.kind);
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
mod tests;
