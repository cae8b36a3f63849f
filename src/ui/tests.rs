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
        ..OverlayState::default()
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

#[test]
fn the_light_list_is_read_only_for_a_panel_that_is_open_or_opens() {
    let hidden = Settings::default();
    let open = Settings {
        ui: true,
        ..Settings::default()
    };
    let f1 = egui::RawInput {
        events: vec![egui::Event::Key {
            key: egui::Key::F1,
            physical_key: None,
            pressed: true,
            repeat: false,
            modifiers: egui::Modifiers::NONE,
        }],
        ..egui::RawInput::default()
    };
    let none = egui::RawInput::default();
    assert!(
        !lights_wanted(&hidden, &none),
        "hidden: no walk over the lights"
    );
    assert!(lights_wanted(&hidden, &f1), "opening this frame");
    assert!(lights_wanted(&open, &none));
}
