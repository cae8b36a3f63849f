//! A frame that is prepared but then not drawn (the window's surface was outdated or
//! timed out) leaves no trace: the next frame shows what it would have shown had the
//! skipped one never been prepared.

use glam::Vec3;
use vidda::game::{Game, Settings};
use vidda::render::extract::RenderScene;
use vidda::render::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget, read_hdr};
use vidda::render::{Extractor, FrameInputs, Gpu, Renderer};
use vidda::scene::{default_scene, spawn_scene};

/// The HDR image of two frames of `scene` (temporal clouds, looking up into them),
/// with a frame looking elsewhere prepared and skipped between them if `skip`.
fn two_frames(gpu: &Gpu, skip: bool) -> Vec<[f32; 3]> {
    let (w, h) = (96, 54);
    let mut game = Game::new(Settings::default());
    spawn_scene(&mut game.world, &default_scene()).expect("the default scene");
    let mut extractor = Extractor::new(&mut game.world);
    game.frame(1.0 / 60.0);
    let mut scene: RenderScene = extractor.extract(&game.world).clone();
    assert!(scene.clouds.temporal, "the default clouds are temporal");
    scene.camera.forward = Vec3::new(0.0, 0.6, -1.0).normalize();
    let mut elsewhere = scene.clone();
    elsewhere.camera.forward = Vec3::new(1.0, 0.3, 0.2).normalize();
    let mut renderer = Renderer::new(gpu, OFFSCREEN_FORMAT, w, h);
    let target = OffscreenTarget::new(&gpu.device, w, h);
    let inputs = |scene| FrameInputs { scene, ui: None };
    renderer.draw_loaded(&inputs(&scene), &target.output);
    if skip {
        renderer.prepare(&inputs(&elsewhere));
    }
    renderer.draw_loaded(&inputs(&scene), &target.output);
    let hdr = &renderer.frame_resources().hdr.texture;
    read_hdr(&gpu.device, &gpu.queue, hdr).expect("read the HDR image")
}

#[test]
fn a_prepared_frame_that_is_not_drawn_changes_nothing() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let drawn = two_frames(&gpu, false);
    let skipped = two_frames(&gpu, true);
    let differ = drawn.iter().zip(&skipped).filter(|(a, b)| a != b).count();
    assert_eq!(
        differ,
        0,
        "{differ} of {} pixels differ after a skipped frame",
        drawn.len()
    );
}
