//! Frustum culling leaves out only what no view can see: the same image with culling
//! on and off, for a view with objects across every edge of the frustum and casters
//! behind the camera whose sun and spot shadows fall into view.

use glam::Vec3;
use vidda::frame::Offscreen;
use vidda::game::Transform;
use vidda::game::{Attenuation, Light, LightColors, LightKind, MaterialDesc, Settings, Shape};
use vidda::headless::{RenderOptions, RenderReport, run};
use vidda::scene::{EntityDesc, SceneDesc};

fn solid(at: Vec3, size: Vec3) -> EntityDesc {
    EntityDesc::mesh(Shape::Cube, 0, at, size)
}

fn light(kind: LightKind, at: Vec3) -> EntityDesc {
    let colors = LightColors {
        ambient: Vec3::splat(0.05),
        diffuse: Vec3::splat(1.0),
        specular: Vec3::ZERO,
    };
    EntityDesc::lamp(Light { kind, colors }, at)
}

/// A 35° spot light at `at` pointing along `direction`, reaching 20 m.
fn spot(direction: Vec3, at: Vec3) -> EntityDesc {
    let kind = LightKind::Spot {
        direction,
        attenuation: Attenuation {
            constant: 1.0,
            linear: 0.0,
            quadratic: 0.02,
        },
        inner_angle: 25f32.to_radians(),
        outer_angle: 35f32.to_radians(),
        range: Some(20.0),
    };
    light(kind, at)
}

/// A floor; cubes across the left, right, top and bottom edges of the view and one
/// cut by the near plane; a tower behind the camera in a low sun that throws its shadow
/// forward; a spot light behind the camera with a post in its cone; a row of cubes
/// nothing sees. The camera at the origin, 1.7 m up, looks down −Z and 15° down.
fn scene(with_tower: bool) -> SceneDesc {
    let mut entities = vec![
        solid(Vec3::new(0.0, -0.1, 0.0), Vec3::new(200.0, 0.2, 200.0)),
        solid(Vec3::new(-7.0, 1.0, -8.0), Vec3::splat(2.0)),
        solid(Vec3::new(7.5, 1.0, -8.0), Vec3::splat(2.0)),
        solid(Vec3::new(0.0, 9.0, -12.0), Vec3::new(1.0, 6.0, 1.0)),
        solid(Vec3::new(1.5, 1.2, -0.3), Vec3::splat(0.6)),
        solid(Vec3::new(1.0, 1.0, -6.0), Vec3::new(0.3, 2.0, 0.3)),
        light(
            LightKind::Directional {
                direction: Vec3::new(0.3, -1.0, -1.2),
            },
            Vec3::ZERO,
        ),
        spot(Vec3::new(0.0, -0.5, -1.0), Vec3::new(-1.0, 4.0, 4.0)),
    ];
    if with_tower {
        entities.push(solid(Vec3::new(-1.0, 5.0, 3.0), Vec3::new(1.0, 10.0, 1.0)));
    }
    // Out of every view: behind the camera, beyond the shadows' reach and the spot's cone.
    for i in 0..8 {
        entities.push(solid(
            Vec3::new(-80.0 + 20.0 * i as f32, 1.0, 90.0),
            Vec3::ONE,
        ));
    }
    SceneDesc {
        materials: vec![MaterialDesc::flat("grey", Vec3::splat(0.7))],
        entities,
        spawn: Vec3::ZERO,
        spawn_yaw: 0.0,
        spawn_pitch: -15f32.to_radians(),
    }
}

fn render(scene: SceneDesc, culling: bool) -> (RenderReport, image::RgbaImage) {
    let settings = Settings {
        frustum_culling: culling,
        clouds: false,
        bloom: false,
        dither: false,
        ..Settings::default()
    };
    let options = RenderOptions {
        width: 192,
        height: 108,
        frames: 2,
        dt: 1.0 / 60.0,
        scene,
        input: None,
        settings,
    };
    run(&options).expect("render")
}

#[test]
fn culling_changes_no_pixel_and_leaves_out_what_nothing_sees() {
    let (culled, seen) = render(scene(true), true);
    let (all, everything) = render(scene(true), false);
    let differ = seen
        .pixels()
        .zip(everything.pixels())
        .filter(|(a, b)| a != b)
        .count();
    if differ > 0 {
        let dir = crate::compare::output_dir();
        let _ = seen.save(dir.join("culling-on.png"));
        let _ = everything.save(dir.join("culling-off.png"));
    }
    assert_eq!(differ, 0, "{differ} pixels differ with culling on");
    assert_eq!(all.scene_culling.instances_culled, 0, "off: nothing culled");
    assert!(
        culled.scene_culling.instances_culled >= 9,
        "the tower and the far row are behind the camera: {:?}",
        culled.scene_culling
    );
    assert!(
        culled.shadow_culling.instances_culled > 0,
        "the far row is in no shadow map: {:?}",
        culled.shadow_culling
    );
    // The tower is culled from the scene pass, yet its shadow is in the image.
    let (_, without) = render(scene(false), true);
    let shadowed = seen
        .pixels()
        .zip(without.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        shadowed > 100,
        "the tower behind the camera shadows the view: {shadowed} pixels"
    );
}

/// A spot light over a floor with a post in its cone and one far outside it, no sun.
fn spot_scene() -> SceneDesc {
    let spot = spot(Vec3::NEG_Y, Vec3::new(0.0, 6.0, -6.0));
    SceneDesc {
        materials: vec![MaterialDesc::flat("grey", Vec3::splat(0.7))],
        entities: vec![
            solid(Vec3::new(0.0, -0.1, -6.0), Vec3::new(40.0, 0.2, 40.0)),
            solid(Vec3::new(0.5, 1.0, -6.0), Vec3::new(0.4, 2.0, 0.4)),
            solid(Vec3::new(30.0, 1.0, -6.0), Vec3::ONE),
            spot,
        ],
        spawn: Vec3::ZERO,
        spawn_yaw: 0.0,
        spawn_pitch: -25f32.to_radians(),
    }
}

/// The frame driver drawing `spot_scene` offscreen.
struct SpotShots {
    gpu: vidda::render::Gpu,
    offscreen: Offscreen,
}

impl SpotShots {
    fn new() -> Self {
        let gpu = vidda::render::Gpu::headless().expect("a GPU adapter");
        let settings = Settings {
            clouds: false,
            bloom: false,
            ..Settings::default()
        };
        let offscreen = Offscreen::new(&gpu, &spot_scene(), settings, (96, 54)).expect("scene");
        Self { gpu, offscreen }
    }

    /// Draws a frame; the shadow layers' draw calls and its HDR image.
    fn frame(&mut self) -> (u64, Vec<[f32; 3]>) {
        let stats = self.offscreen.frame(1.0 / 60.0);
        let image = self.offscreen.hdr(&self.gpu).expect("read the HDR image");
        (stats.shadows.draws, image)
    }

    /// The world, to move things or change settings between frames.
    fn world(&mut self) -> &mut bevy_ecs::world::World {
        &mut self.offscreen.game().world
    }

    /// Moves the `index`th cube of the scene (0 is the floor) by `by`.
    fn shift(&mut self, index: usize, by: Vec3) {
        let world = self.world();
        let mut cubes = world.query::<(&mut Transform, &vidda::game::Mesh)>();
        let mut cube = cubes.iter_mut(world).nth(index).expect("a cube");
        cube.0.translation += by;
    }
}

#[test]
fn a_spot_map_is_drawn_again_only_when_its_light_or_a_caster_in_its_cone_changed() {
    let mut shots = SpotShots::new();
    let (first, _) = shots.frame();
    assert!(first > 0, "the first frame draws the spot map");
    let (still, kept) = shots.frame();
    assert_eq!(still, 0, "nothing changed: the map is kept");
    // The same two frames, the second drawing the map afresh: culling off changes the
    // casters the layer lists (not what lands in its cone), so it is drawn again.
    let mut fresh = SpotShots::new();
    fresh.frame();
    fresh.world().resource_mut::<Settings>().frustum_culling = false;
    let (redrawn, fresh) = fresh.frame();
    assert!(redrawn > 0, "culling switched off draws the map again");
    let differ = kept.iter().zip(&fresh).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "a kept map shades as a freshly drawn one");
    shots.shift(2, Vec3::new(0.0, 0.0, 1.0));
    assert_eq!(shots.frame().0, 0, "a caster outside the cone moved: kept");
    shots.shift(1, Vec3::new(0.3, 0.0, 0.0));
    assert!(
        shots.frame().0 > 0,
        "the post in the cone moved: drawn again"
    );
    assert_eq!(shots.frame().0, 0, "and kept after that");
}

#[test]
fn a_change_to_one_settings_group_leaves_the_others_work_alone() {
    let mut shots = SpotShots::new();
    shots.frame();
    shots.frame();
    let uploads = shots.offscreen.driver.renderer.upload_counts();
    // Image, clouds and overlay settings: none of them is about lights, instances or
    // what a spot light's map holds.
    {
        let mut settings = shots.world().resource_mut::<Settings>();
        settings.exposure *= 1.5;
        settings.cloud_range *= 0.5;
        settings.bloom_intensity *= 2.0;
        settings.hud = !settings.hud;
    }
    let (draws, _) = shots.frame();
    assert_eq!(draws, 0, "the spot map is kept");
    assert_eq!(
        shots.offscreen.driver.renderer.upload_counts(),
        uploads,
        "no light or instance upload"
    );
    // The shadow group's map size is about the maps: a new texture, drawn again.
    let size = shots.world().resource::<Settings>().shadow_resolution;
    shots.world().resource_mut::<Settings>().shadow_resolution = size / 2.0;
    assert!(shots.frame().0 > 0, "a new map size draws the map again");
}

#[test]
fn shadow_maps_shrink_with_their_setting_and_go_with_the_shadows() {
    let mut shots = SpotShots::new();
    let size = |shots: &SpotShots| {
        let t = shots.offscreen.driver.renderer.shadow_map_texture();
        (t.width(), t.height())
    };
    shots.world().resource_mut::<Settings>().shadow_resolution = 1024.0;
    shots.frame();
    assert_eq!(size(&shots), (1024, 1024));
    shots.world().resource_mut::<Settings>().shadow_resolution = 256.0;
    shots.frame();
    assert_eq!(
        size(&shots),
        (256, 256),
        "a smaller size frees the bigger maps"
    );
    shots.world().resource_mut::<Settings>().shadows = false;
    shots.frame();
    assert_eq!(size(&shots), (1, 1), "shadows off keep no maps");
    shots.world().resource_mut::<Settings>().shadows = true;
    assert!(shots.frame().0 > 0, "back on: drawn again");
    assert_eq!(size(&shots), (256, 256));
}

#[test]
fn the_default_scene_looks_the_same_culled_from_every_side_and_pitch() {
    // Turning round the default scene in 45° steps, level and looking down: every box,
    // the sphere, the diamond and the lamps pass across the frustum's edges, and casters
    // leave and enter each cascade's reach behind the camera. Culled or not, each HDR
    // frame is the same to the bit.
    let gpu = vidda::render::Gpu::headless().expect("a GPU adapter");
    let views = |culling: bool| {
        let settings = Settings {
            frustum_culling: culling,
            clouds: false,
            bloom: false,
            ..Settings::default()
        };
        let scene = vidda::scene::default_scene();
        Offscreen::new(&gpu, &scene, settings, (128, 72)).expect("scene")
    };
    let (mut culled, mut all) = (views(true), views(false));
    let (mut left_out, mut casters_left_out) = (0, 0);
    for step in 0..16 {
        let yaw = (step % 8) as f32 * std::f32::consts::FRAC_PI_4;
        let pitch = if step < 8 { 0.0 } else { -0.6 };
        let mut images = Vec::new();
        for offscreen in [&mut culled, &mut all] {
            let world = &mut offscreen.game().world;
            let mut looks = world.query::<&mut vidda::game::Look>();
            for mut look in looks.iter_mut(world) {
                (look.yaw, look.pitch) = (yaw, pitch);
            }
            let stats = offscreen.frame(1.0 / 60.0);
            left_out += stats.scene.instances_culled;
            casters_left_out += stats.shadows.instances_culled;
            images.push(offscreen.hdr(&gpu).expect("read the HDR image"));
        }
        let differ = images[0]
            .iter()
            .zip(&images[1])
            .filter(|(a, b)| a != b)
            .count();
        assert_eq!(
            differ, 0,
            "yaw {yaw:.2}, pitch {pitch}: {differ} pixels differ"
        );
    }
    assert!(
        left_out > 0,
        "the scene pass culled something on the way round"
    );
    assert!(
        casters_left_out > 0,
        "the cascades culled a caster on the way round"
    );
    assert_eq!(gpu.errors.count(), 0);
}
