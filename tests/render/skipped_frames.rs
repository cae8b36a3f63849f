//! A frame that is prepared but then not drawn (the window's surface was outdated or
//! timed out) leaves no trace: the next frame shows what it would have shown had the
//! skipped one never been prepared.

use bevy_ecs::query::With;
use vidda::frame::Offscreen;
use vidda::game::{Look, Player, Settings};
use vidda::render::Gpu;
use vidda::scene::default_scene;

/// The HDR image of two frames of the default scene (temporal clouds, looking up into
/// them), with a frame looking elsewhere prepared and skipped between them if `skip`.
fn two_frames(gpu: &Gpu, skip: bool) -> Vec<[f32; 3]> {
    let mut offscreen = Offscreen::new(gpu, &default_scene(), Settings::default(), (96, 54))
        .expect("the default scene");
    let look = |o: &mut Offscreen, yaw: f32, pitch: f32| {
        let world = &mut o.game().world;
        let mut player = world.query_filtered::<&mut Look, With<Player>>();
        let mut look = player.single_mut(world).expect("one player");
        (look.yaw, look.pitch) = (yaw, pitch);
    };
    look(&mut offscreen, 0.0, 0.55);
    offscreen.frame(1.0 / 60.0);
    assert!(
        offscreen.driver.scene().clouds.temporal,
        "the default clouds are temporal"
    );
    if skip {
        // Prepared, then the surface was outdated: never encoded.
        look(&mut offscreen, 1.4, 0.3);
        offscreen.driver.prepare(None, true);
        look(&mut offscreen, 0.0, 0.55);
    }
    offscreen.frame(0.0);
    offscreen.hdr(gpu).expect("read the HDR image")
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
