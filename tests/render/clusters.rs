//! Clustered shading against brute force on the GPU, and the range window against the
//! unwindowed light: neither may change a pixel by more than 1/256 (HDR, exposure 1).

use glam::{Quat, Vec3};
use vidda::frame::Offscreen;
use vidda::game::settings::LightCulling;
use vidda::game::{
    Attenuation, Hitbox, Light, LightColors, LightKind, MaterialDesc, Settings, Shape, Transform,
};
use vidda::render::Gpu;
use vidda::render::clusters::ClusterStats;
use vidda::scene::{EntityDesc, SceneDesc, lights_scene};

const TOLERANCE: f32 = 1.0 / 256.0;

/// SplitMix64, so a failing light set replays.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }

    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    fn vec(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
}

/// The frame driver drawing `scene` offscreen with one light culling.
struct Session(Offscreen);

impl Session {
    /// `scene` with `culling`, sky, clouds and bloom off: the HDR image is the scene
    /// pass alone.
    fn new(gpu: &Gpu, scene: &SceneDesc, culling: LightCulling, size: (u32, u32)) -> Self {
        let settings = Settings {
            light_culling: culling,
            clouds: false,
            bloom: false,
            skybox: false,
            // A spot light's map reaches its range, so changing ranges (as the window
            // test does) would change the shadows too: these tests are about lights.
            shadows: false,
            ..Settings::default()
        };
        Self(Offscreen::new(gpu, scene, settings, size).expect("valid scene"))
    }

    /// The world, to edit between frames.
    fn world(&mut self) -> &mut bevy_ecs::world::World {
        &mut self.0.game().world
    }

    /// Runs and draws one frame: its HDR image and what the clusters did.
    fn frame(&mut self, gpu: &Gpu) -> (Vec<[f32; 3]>, ClusterStats) {
        self.0.frame(1.0 / 60.0);
        let pixels = self.0.hdr(gpu).expect("read back");
        gpu.errors.check().expect("no GPU errors");
        (pixels, self.0.driver.renderer.light_cluster_stats())
    }
}

/// The HDR image of the first frame of `scene`, and what the clusters did.
fn render_hdr(
    gpu: &Gpu,
    scene: &SceneDesc,
    culling: LightCulling,
    size: (u32, u32),
) -> (Vec<[f32; 3]>, ClusterStats) {
    Session::new(gpu, scene, culling, size).frame(gpu)
}

/// The largest channel difference between two images, and where.
fn worst(a: &[[f32; 3]], b: &[[f32; 3]]) -> (f32, usize) {
    a.iter()
        .zip(b)
        .enumerate()
        .map(|(i, (p, q))| ((0..3).map(|c| (p[c] - q[c]).abs()).fold(0.0, f32::max), i))
        .fold((0.0, 0), |m, x| if x.0 > m.0 { x } else { m })
}

fn lit_pixels(image: &[[f32; 3]]) -> usize {
    image.iter().filter(|p| p.iter().any(|c| *c > 0.02)).count()
}

fn solid(shape: Shape, at: Vec3, size: Vec3) -> EntityDesc {
    EntityDesc {
        hitbox: Some(Hitbox {
            scale: Vec3::ONE,
            solid: true,
        }),
        ..EntityDesc::mesh(shape, 0, at, size)
    }
}

/// A random point or spot light: around the view, on the eye (straddling the near
/// plane), or covering the whole screen.
fn random_light(rng: &mut Rng, eye: Vec3) -> EntityDesc {
    let roll = rng.unit();
    let (position, range) = if roll < 0.1 {
        (eye + rng.vec(-0.3, 0.3), Some(rng.range(0.5, 4.0)))
    } else if roll < 0.15 {
        (rng.vec(-20.0, 20.0), Some(300.0))
    } else {
        let at = Vec3::new(
            rng.range(-25.0, 25.0),
            rng.range(0.2, 6.0),
            rng.range(-40.0, 8.0),
        );
        let given = rng.unit() < 0.5;
        (at, given.then(|| rng.range(0.5, 12.0)))
    };
    let attenuation = Attenuation {
        constant: rng.range(0.3, 1.0),
        linear: rng.range(0.0, 0.5),
        quadratic: rng.range(0.05, 1.5),
    };
    let kind = if rng.unit() < 0.5 {
        LightKind::Point { attenuation, range }
    } else {
        let outer = rng.range(5.0, 80.0).to_radians();
        LightKind::Spot {
            direction: rng.vec(-1.0, 1.0) - Vec3::Y,
            attenuation,
            inner_angle: outer * rng.unit(),
            outer_angle: outer,
            range,
        }
    };
    let colour = rng.vec(0.0, 0.6);
    EntityDesc {
        casts_shadow: true,
        light_shadows: true,
        transform: Transform::from_translation(position),
        shape: None,
        material: None,
        hitbox: None,
        light: Some(Light {
            kind,
            colors: LightColors {
                ambient: colour * 0.05,
                diffuse: colour,
                specular: colour,
            },
        }),
    }
}

/// A floor, a wall, a box and a ball under `lights` random lights, seen from a random
/// direction; no sun.
fn random_scene(rng: &mut Rng, lights: usize) -> SceneDesc {
    let material = MaterialDesc::flat("grey", Vec3::splat(0.8)).with_specular(Vec3::ONE, 24.0);
    let mut entities = vec![
        solid(
            Shape::Cube,
            Vec3::new(0.0, -0.1, -10.0),
            Vec3::new(90.0, 0.2, 90.0),
        ),
        solid(
            Shape::Cube,
            Vec3::new(0.0, 3.0, -14.0),
            Vec3::new(30.0, 6.0, 0.5),
        ),
        solid(Shape::Cube, Vec3::new(2.0, 0.5, -3.0), Vec3::ONE),
        solid(
            Shape::Sphere { subdivisions: 3 },
            Vec3::new(-2.0, 1.0, -5.0),
            Vec3::splat(2.0),
        ),
    ];
    let eye = Vec3::new(0.0, 1.7, 3.0);
    entities.extend((0..lights).map(|_| random_light(rng, eye)));
    let mut tilted = entities[2].transform;
    tilted.rotation = Quat::from_rotation_y(0.6);
    entities[2].transform = tilted;
    SceneDesc {
        materials: vec![material],
        entities,
        spawn: Vec3::new(0.0, 0.0, 3.0),
        spawn_yaw: rng.range(-0.5, 0.5),
        spawn_pitch: rng.range(-0.4, 0.2),
    }
}

#[test]
fn clustered_equals_brute_force_on_every_pixel() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let mut rng = Rng(2024);
    let mut used = 0;
    for lights in [1, 8, 40, 160] {
        for _ in 0..2 {
            let scene = random_scene(&mut rng, lights);
            let (clustered, stats) = render_hdr(&gpu, &scene, LightCulling::Clustered, (160, 90));
            let (brute, off) = render_hdr(&gpu, &scene, LightCulling::Off, (160, 90));
            assert!(!off.in_use, "culling off uses no lists");
            used += usize::from(stats.in_use);
            let (diff, at) = worst(&clustered, &brute);
            assert!(
                diff <= TOLERANCE,
                "{lights} lights: pixel {at} differs by {diff} ({:?} vs {:?})",
                clustered[at],
                brute[at]
            );
            assert!(lit_pixels(&brute) > 100, "{lights} lights light the scene");
        }
    }
    assert_eq!(used, 8, "every clustered render used its lists");
}

/// A point light of range 1 m far below the floor: it reaches no pixel and no cluster.
fn unseen_light() -> EntityDesc {
    let mut rng = Rng(7);
    let mut light = random_light(&mut rng, Vec3::ZERO);
    light.transform = Transform::from_translation(Vec3::new(0.0, -500.0, 0.0));
    light.light = light.light.map(|mut l| {
        l.kind = LightKind::Point {
            attenuation: Attenuation {
                constant: 1.0,
                linear: 0.0,
                quadratic: 1.0,
            },
            range: Some(1.0),
        };
        l
    });
    light
}

#[test]
fn lights_past_the_uniform_copy_shade_the_same_from_the_texture() {
    use vidda::render::lights::{UNIFORM_LIGHTS, lights_fit_uniform};
    let gpu = Gpu::headless().expect("a GPU adapter");
    let mut rng = Rng(77);
    let fits = random_scene(&mut rng, UNIFORM_LIGHTS);
    let mut past = fits.clone();
    past.entities.push(unseen_light());
    assert!(lights_fit_uniform(UNIFORM_LIGHTS) && !lights_fit_uniform(UNIFORM_LIGHTS + 1));
    for culling in [LightCulling::Clustered, LightCulling::Off] {
        let (uniform, _) = render_hdr(&gpu, &fits, culling, (160, 90));
        let (texture, _) = render_hdr(&gpu, &past, culling, (160, 90));
        let (diff, at) = worst(&uniform, &texture);
        assert!(
            diff <= 1e-6,
            "{culling:?}: pixel {at} differs by {diff} ({:?} vs {:?})",
            uniform[at],
            texture[at]
        );
        assert!(
            lit_pixels(&uniform) > 1000,
            "{culling:?}: the lights light the scene"
        );
    }
    // While running: one light too many switches to the texture, and removing it
    // switches back with the uniform copy rewritten (the lights moved meanwhile).
    let size = (160, 90);
    let mut running = Session::new(&gpu, &fits, LightCulling::Clustered, size);
    running.frame(&gpu);
    let extra = unseen_light();
    let world = running.world();
    let spawned = world
        .spawn((extra.transform, extra.light.expect("a light")))
        .id();
    running.frame(&gpu);
    edit_lights(running.world(), Vec3::new(1.0, 1.0, -4.0));
    running.frame(&gpu);
    running.world().despawn(spawned);
    let (now, _) = running.frame(&gpu);
    // The edited lights from the first upload on, and as many frames: the player
    // falls alike.
    let mut fresh = Session::new(&gpu, &fits, LightCulling::Clustered, size);
    edit_lights(fresh.world(), Vec3::new(1.0, 1.0, -4.0));
    for _ in 0..3 {
        fresh.frame(&gpu);
    }
    let (expected, _) = fresh.frame(&gpu);
    let (diff, at) = worst(&now, &expected);
    // The lights' order may differ after the despawn: sums then differ in the last bit.
    assert!(
        diff <= 1e-4,
        "after the switches: pixel {at} differs by {diff}"
    );
}

#[test]
fn no_one_and_4096_lights_render_as_brute_force_does() {
    let gpu = Gpu::headless().expect("a GPU adapter");
    let size = (96, 54);
    for (lights, lit_share) in [(0usize, 0.0), (1, 0.01), (4096, 0.5)] {
        let scene = lights_scene(lights);
        let (clustered, stats) = render_hdr(&gpu, &scene, LightCulling::Clustered, size);
        let (brute, _) = render_hdr(&gpu, &scene, LightCulling::Off, size);
        let (diff, at) = worst(&clustered, &brute);
        assert!(
            diff <= TOLERANCE,
            "{lights} lights: pixel {at} off by {diff}"
        );
        assert_eq!(stats.in_use, lights > 0, "{lights} lights: lists in use");
        let lit = lit_pixels(&clustered) as f32 / clustered.len() as f32;
        if lights == 0 {
            // The bottom row is floor: without lights it is black.
            let row = &clustered[clustered.len() - size.0 as usize..];
            assert!(row.iter().all(|p| *p == [0.0; 3]), "no light, no colour");
        } else {
            assert!(lit > lit_share, "{lights} lights: {lit} of pixels lit");
        }
    }
}

#[test]
fn lights_over_the_budget_fall_back_to_every_light() {
    let gpu = Gpu::headless().expect("a GPU adapter");
    let mut scene = lights_scene(300);
    for e in &mut scene.entities {
        if let Some(Light {
            kind: LightKind::Point { range, .. },
            ..
        }) = &mut e.light
        {
            // Every light covers every cluster: 300 × all clusters is over budget.
            *range = Some(500.0);
        }
    }
    let (clustered, stats) = render_hdr(&gpu, &scene, LightCulling::Clustered, (64, 36));
    let (brute, _) = render_hdr(&gpu, &scene, LightCulling::Off, (64, 36));
    assert!(!stats.in_use, "the lists overflowed: {stats:?}");
    assert!(worst(&clustered, &brute).0 <= TOLERANCE);
}

/// The scene with every light's range set to `range` (`None`: derived).
fn with_ranges(mut scene: SceneDesc, given: Option<f32>) -> SceneDesc {
    for e in &mut scene.entities {
        if let Some(Light {
            kind: LightKind::Point { range, .. } | LightKind::Spot { range, .. },
            ..
        }) = &mut e.light
        {
            *range = given;
        }
    }
    scene
}

/// `scene` lit by its `index`-th light only (of those with a range), as given.
fn alone(scene: &SceneDesc, index: usize) -> SceneDesc {
    let mut scene = scene.clone();
    let mut seen = 0;
    scene.entities.retain(|e| match &e.light {
        Some(Light {
            kind: LightKind::Directional { .. },
            ..
        }) => false,
        Some(_) => {
            seen += 1;
            seen == index + 1
        }
        None => true,
    });
    scene
}

#[test]
fn the_window_changes_no_pixel_by_more_than_1_256_per_light() {
    // Per light: a pixel that n lights reach near their ranges may differ by up to
    // n/256, as each light's share does.
    let gpu = Gpu::headless().expect("a GPU adapter");
    let mut rng = Rng(77);
    let random = random_scene(&mut rng, 12);
    let default = vidda::scene::default_scene();
    let cases = (0..12)
        .map(|i| alone(&random, i))
        .chain((0..3).map(|i| alone(&default, i)));
    let mut largest = 0.0f32;
    for (i, scene) in cases.enumerate() {
        // A range of 1e9 m leaves the window at exactly 1 in f32: the unwindowed light.
        let unwindowed = with_ranges(scene.clone(), Some(1e9));
        let windowed = with_ranges(scene, None);
        let (a, _) = render_hdr(&gpu, &unwindowed, LightCulling::Off, (160, 90));
        let (b, stats) = render_hdr(&gpu, &windowed, LightCulling::Clustered, (160, 90));
        assert!(stats.in_use, "case {i}: the derived range is culled by");
        let (diff, at) = worst(&a, &b);
        assert!(
            diff <= TOLERANCE,
            "case {i}, pixel {at}: {:?} vs {:?}",
            a[at],
            b[at]
        );
        largest = largest.max(diff);
    }
    assert!(largest > 0.0, "the window does take something somewhere");
}

/// Moves every light towards +x, removes the first one and adds one at `at`.
fn edit_lights(world: &mut bevy_ecs::world::World, at: Vec3) {
    let mut lights = world
        .query_filtered::<(bevy_ecs::entity::Entity, &mut Transform), bevy_ecs::query::With<Light>>(
        );
    let mut first = None;
    for (e, mut t) in lights.iter_mut(world) {
        t.translation.x += 1.5;
        first.get_or_insert(e);
    }
    if let Some(e) = first {
        world.despawn(e);
    }
    let mut rng = Rng(at.x.to_bits() as u64);
    let light = random_light(&mut rng, at);
    world.spawn((
        Transform::from_translation(at),
        light.light.expect("a light"),
    ));
}

#[test]
fn lights_added_moved_and_removed_every_frame_stay_exact() {
    let gpu = Gpu::headless().expect("a GPU adapter");
    let scene = random_scene(&mut Rng(5), 30);
    let size = (96, 54);
    let mut clustered = Session::new(&gpu, &scene, LightCulling::Clustered, size);
    let mut brute = Session::new(&gpu, &scene, LightCulling::Off, size);
    let mut builds = Vec::new();
    for frame in 0..5 {
        if (1..4).contains(&frame) {
            let at = Vec3::new(frame as f32 * 3.0 - 6.0, 1.0, -4.0);
            edit_lights(clustered.world(), at);
            edit_lights(brute.world(), at);
        }
        let (a, stats) = clustered.frame(&gpu);
        let (b, _) = brute.frame(&gpu);
        let (diff, at) = worst(&a, &b);
        assert!(
            diff <= TOLERANCE,
            "frame {frame}, pixel {at}: off by {diff}"
        );
        builds.push(stats.builds);
    }
    // The view stands still once the player has landed: only edits rebuild.
    assert_eq!(
        builds[4], builds[3],
        "a still frame reuses the lists: {builds:?}"
    );
    assert!(
        builds[3] >= builds[0] + 3,
        "every edit rebuilt them: {builds:?}"
    );
}
