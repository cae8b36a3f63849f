//! The depth prepass: the lit pass then shades only the nearest surface of each pixel,
//! and the frame is the one drawn without a prepass, bit for bit.

use vidda::bench::shadows::Shot;
use vidda::game::Settings;
use vidda::render::Gpu;
use vidda::scene::default_scene;

const SIZE: (u32, u32) = (160, 90);

/// The default scene (a floor behind boxes, a sphere and a wall: real overdraw), clouds
/// and bloom off so the HDR target holds the lit pass's own values.
fn settings(depth_prepass: bool) -> Settings {
    Settings {
        depth_prepass,
        clouds: false,
        bloom: false,
        ..Settings::default()
    }
}

#[test]
fn the_depth_prepass_changes_no_pixel_and_switches_while_running() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let scene = default_scene();
    let fresh = |prepass: bool| {
        let mut shot = Shot::new(&gpu, &scene, settings(prepass), SIZE).expect("renderer");
        shot.frame(&gpu, 0.0).expect("frame");
        let (hdr, depth, _) = shot.read_back(&gpu).expect("read back");
        (hdr, depth)
    };
    let (with, with_depth) = fresh(true);
    let (without, without_depth) = fresh(false);
    let covered = without_depth.iter().filter(|d| **d > 0.0).count();
    assert!(
        covered > (SIZE.0 * SIZE.1 / 3) as usize,
        "the view must show the scene: {covered} pixels"
    );
    let differ = with.iter().zip(&without).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "{differ} pixels differ with the prepass");
    assert!(
        with_depth == without_depth,
        "the prepass leaves other depths"
    );

    // Switched on a running renderer (its pipelines are rebuilt): the same frames.
    let mut shot = Shot::new(&gpu, &scene, settings(false), SIZE).expect("renderer");
    for (prepass, expected) in [(true, &with), (false, &without), (true, &with)] {
        shot.game_mut()
            .world
            .resource_mut::<Settings>()
            .depth_prepass = prepass;
        shot.frame(&gpu, 0.0).expect("frame");
        let hdr = shot.read_back(&gpu).expect("read back").0;
        assert!(
            &hdr == expected,
            "prepass {prepass}: differs from a fresh start"
        );
    }
}
