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
        material: Some(MaterialDesc::flat("crate", Vec3::new(0.78, 0.46, 0.2))),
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
    crate::scene::spawn_scene(&mut game.world, &crate::scene::default_scene()).expect("spawned");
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
    assert_eq!(
        read(world).map(|i| i.parts),
        Some(before.parts.clone()),
        "undone"
    );
    // The material's shininess: its own step, undone alike.
    let mut shinier = before.clone();
    let material = shinier.material.as_mut().expect("a drawn box");
    material.shininess *= 2.0;
    write_back(world, Some(&before), Some(&shinier), &ctx);
    assert_eq!(
        read(world).and_then(|i| i.material),
        shinier.material,
        "every user changes"
    );
    edit::undo(world);
    assert_eq!(
        read(world).and_then(|i| i.material),
        before.material,
        "undone"
    );
}

#[test]
fn a_materials_shininess_and_a_lights_kind_are_edited_in_place() {
    let mut boxed = harness(true, Some(cube()));
    // After position, angles and scale: the shininess box.
    number(&boxed, 9).set_value_accesskit(64.0);
    boxed.run();
    let material = boxed
        .state()
        .selection
        .as_ref()
        .and_then(|s| s.material.clone());
    assert_eq!(material.map(|m| m.shininess), Some(64.0));
    let mut lamp = cube();
    lamp.parts.drawn = None;
    lamp.material = None;
    lamp.parts.light = Some(crate::game::Light {
        kind: LightKind::Point {
            attenuation: crate::game::Attenuation {
                constant: 1.0,
                linear: 0.1,
                quadratic: 0.0,
            },
            range: Some(6.0),
        },
        colors: crate::game::LightColors {
            ambient: Vec3::ZERO,
            diffuse: Vec3::ONE,
            specular: Vec3::ONE,
        },
    });
    let mut harness = harness(true, Some(lamp));
    harness.get_by_label("light kind").click();
    harness.run();
    harness.get_by_label("spot").click();
    harness.run();
    let kind = parts(&harness).light.map(|l| l.kind);
    assert!(
        matches!(
            kind,
            Some(LightKind::Spot {
                range: Some(6.0),
                ..
            })
        ),
        "a spot light with the point light's range: {kind:?}"
    );
}
