//! The overlay on screen: the HUD and the panel drawn by the frame's last pass.

use bevy_ecs::prelude::World;
use vidda::game::Settings;
use vidda::render::extract::RenderScene;
use vidda::render::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget};
use vidda::render::{FrameInputs, Gpu, Renderer};
use vidda::ui::{HudStats, Overlay};

use crate::compare::assert_matches_reference;

/// Renders an empty scene with the overlay of `settings` and fixed HUD numbers.
fn overlay_image(settings: Settings, w: u32, h: u32) -> image::RgbaImage {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let mut renderer = Renderer::new(&gpu, OFFSCREEN_FORMAT, w, h);
    let target = OffscreenTarget::new(&gpu.device, w, h);
    let mut world = World::default();
    world.insert_resource(settings);
    let mut stats = HudStats {
        cpu_ms: vec![("sim", 0.12), ("ui", 1.5)],
        gpu_ms: Some(vec![("scene", 40.0), ("bloom", 12.5)]),
        position: [1.0, 0.0, -2.5],
        velocity: [0.0, -3.25, 4.0],
        grounded: false,
        zones: vec!["trigger 7v0".into()],
        ..Default::default()
    };
    for i in 0..120 {
        stats.push_frame(16.0 + (i % 20) as f32);
    }
    let mut overlay = Overlay::without_animations();
    let input = || egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(w as f32, h as f32),
        )),
        ..Default::default()
    };
    // egui sizes a new window on its first pass and draws it on the second.
    let (first, _) = overlay.run(&mut world, input(), stats.clone());
    let (mut ui, _) = overlay.run(&mut world, input(), stats);
    let mut textures = first.textures;
    textures.append(ui.textures);
    ui.textures = textures;
    let scene = RenderScene {
        exposure: 1.0,
        ..Default::default()
    };
    let inputs = FrameInputs {
        scene: &scene,
        ui: Some(&ui),
    };
    renderer.prepare(&inputs);
    renderer.wait_for_assets();
    let (commands, _) = renderer.encode(&inputs, &target.output);
    renderer.submit(commands);
    target.read(&gpu.device, &gpu.queue).expect("read back")
}

#[test]
fn hud_matches_reference() {
    let image = overlay_image(
        Settings {
            hud: true,
            dither: false,
            ..Settings::default()
        },
        480,
        270,
    );
    assert_matches_reference("hud", &image);
}

#[test]
fn the_panel_draws_over_the_scene_and_hides_with_ui_false() {
    let open = overlay_image(
        Settings {
            ui: true,
            dither: false,
            ..Settings::default()
        },
        480,
        270,
    );
    let closed = overlay_image(
        Settings {
            dither: false,
            ..Settings::default()
        },
        480,
        270,
    );
    // The panel sits at the top right: dark egui panel pixels there only when open.
    let dark = |img: &image::RgbaImage| {
        (300..470)
            .flat_map(|x| (20..200).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y)[2] < 60)
            .count()
    };
    assert!(
        dark(&open) > 10_000,
        "panel drawn: {} dark pixels",
        dark(&open)
    );
    assert_eq!(dark(&closed), 0, "no panel with ui=false");
}
