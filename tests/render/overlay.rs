//! The overlay on screen: the HUD and the panel drawn by the frame's last pass.

use bevy_ecs::prelude::World;
use vidda::game::Settings;
use vidda::render::offscreen::OFFSCREEN_FORMAT;
use vidda::render::{Gpu, UiFrame};
use vidda::ui::hud::RecordLine;
use vidda::ui::{HudStats, Overlay};

use crate::compare::assert_matches_reference;

/// The overlay of `settings` with fixed HUD numbers, as a `w × h` frame would draw it.
fn overlay_frame(settings: Settings, w: u32, h: u32) -> UiFrame {
    overlay_frame_with(settings, w, h, None)
}

/// [`overlay_frame`] with the window's F5 line `recording`.
fn overlay_frame_with(
    settings: Settings,
    w: u32,
    h: u32,
    recording: Option<RecordLine>,
) -> UiFrame {
    let mut world = World::default();
    world.insert_resource(settings);
    let mut stats = HudStats {
        cpu_ms: vec![("sim", 0.12), ("ui", 1.5)],
        gpu_ms: Some(vec![("scene", 40.0), ("bloom", 12.5)]),
        position: [1.0, 0.0, -2.5],
        velocity: [0.0, -3.25, 4.0],
        grounded: false,
        zones: vec!["trigger 7v0".into()],
        recording,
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
    ui
}

/// A frame of nothing at `w × h` through the frame driver, with `ui` drawn by its
/// last pass.
fn draw_scene(gpu: &Gpu, (w, h): (u32, u32), ui: Option<&UiFrame>) -> image::RgbaImage {
    let mut offscreen = crate::bare::bare(gpu, (w, h));
    offscreen.frame_with(1.0 / 60.0, ui);
    offscreen.image(gpu).expect("read back")
}

/// Renders an empty scene with the overlay of `settings` and fixed HUD numbers.
fn overlay_image(settings: Settings, w: u32, h: u32) -> image::RgbaImage {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    draw_scene(&gpu, (w, h), Some(&overlay_frame(settings, w, h)))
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

#[test]
fn the_recording_line_shows_at_the_top_with_the_hud_off() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let (w, h) = (480, 270);
    let image = |line: Option<RecordLine>| {
        let settings = Settings {
            dither: false,
            ..Settings::default()
        };
        draw_scene(
            &gpu,
            (w, h),
            Some(&overlay_frame_with(settings, w, h, line)),
        )
    };
    let plain = image(None);
    let recording = image(Some(RecordLine::Recording(12.3)));
    let saved = image(Some(RecordLine::Saved(
        "recordings/2026-12-23T18-40-05Z.ron".into(),
    )));
    // The top centre, where the line goes.
    let top = |img: &image::RgbaImage, ok: &dyn Fn(&image::Rgba<u8>) -> bool| {
        (120..360)
            .flat_map(|x| (0..40).map(move |y| (x, y)))
            .filter(|&(x, y)| ok(img.get_pixel(x, y)))
            .count()
    };
    let red = |p: &image::Rgba<u8>| p[0] > 180 && p[1] < 90 && p[2] < 90;
    let white = |p: &image::Rgba<u8>| p[0] > 200 && p[1] > 200 && p[2] > 200;
    let green = |p: &image::Rgba<u8>| p[1] > 180 && p[0] < 200 && p[2] < 200;
    assert!(top(&recording, &red) > 40, "the red dot");
    assert!(top(&recording, &white) > 40, "REC and the seconds");
    assert!(top(&saved, &green) > 40, "where it was saved");
    assert_eq!(top(&saved, &red), 0, "no dot once saved");
    assert_eq!(top(&plain, &red) + top(&plain, &green), 0, "no line");
    assert_eq!(gpu.errors.count(), 0);
}

#[test]
fn the_overlay_pass_draws_what_egui_wgpu_draws() {
    // The pass paints egui's triangles with its own shader (egui-wgpu's costs a CPU
    // rasterizer its unused software-filter branch): the same frame, drawn over the same
    // scene by egui-wgpu's own renderer, must match it to the byte.
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let (w, h) = (480, 270);
    let ui = overlay_frame(
        Settings {
            ui: true,
            hud: true,
            dither: false,
            ..Settings::default()
        },
        w,
        h,
    );
    let mut offscreen = crate::bare::bare(&gpu, (w, h));
    offscreen.frame_with(1.0 / 60.0, Some(&ui));
    let ours = offscreen.image(&gpu).expect("read back");

    // The same frame without the overlay, then egui-wgpu's drawing of it on top.
    offscreen.frame_with(1.0 / 60.0, None);
    let target = &offscreen.target;
    let mut egui_renderer = egui_wgpu::Renderer::new(
        &gpu.device,
        OFFSCREEN_FORMAT.remove_srgb_suffix(),
        egui_wgpu::RendererOptions::default(),
    );
    for (id, delta) in &ui.textures.set {
        for delta in delta {
            egui_renderer.update_texture(&gpu.device, &gpu.queue, *id, delta);
        }
    }
    let screen = egui_wgpu::ScreenDescriptor {
        size_in_pixels: [w, h],
        pixels_per_point: ui.pixels_per_point,
    };
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    let _ = egui_renderer.update_buffers(
        &gpu.device,
        &gpu.queue,
        &mut encoder,
        &ui.primitives,
        &screen,
    );
    {
        let mut pass = encoder
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("egui-wgpu"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target.output.view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            })
            .forget_lifetime();
        egui_renderer.render(&mut pass, &ui.primitives, &screen);
    }
    gpu.queue.submit([encoder.finish()]);
    let theirs = target.read(&gpu.device, &gpu.queue).expect("read back");

    let differing = ours
        .pixels()
        .zip(theirs.pixels())
        .filter(|(a, b)| a != b)
        .count();
    let drawn = ours.pixels().filter(|p| p[2] < 60).count();
    assert!(
        drawn > 10_000,
        "the panel and HUD are drawn: {drawn} dark pixels"
    );
    if differing > 0 {
        let dir = crate::compare::output_dir();
        let _ = ours.save(dir.join("overlay_ours.png"));
        let _ = theirs.save(dir.join("overlay_egui_wgpu.png"));
    }
    assert_eq!(
        differing,
        0,
        "pixels that differ from egui-wgpu's (saved under {:?})",
        crate::compare::output_dir()
    );
    assert_eq!(gpu.errors.count(), 0);
}
