//! Headless renders: the default scene against its reference, and checks of what
//! each light kind, exposure, instancing and change tracking must do to a frame.

use glam::Vec3;
use vidda::game::input::InputScript;
use vidda::game::{
    Attenuation, Light, LightColors, LightKind, MaterialDesc, Settings, Shape, Transform,
};
use vidda::headless::{RenderOptions, RenderReport, run};
use vidda::scene::{EntityDesc, SceneDesc, builtin_scene, default_scene};

use crate::compare::assert_matches_reference;

fn options(scene: SceneDesc, width: u32, height: u32, frames: u32) -> RenderOptions {
    RenderOptions {
        width,
        height,
        frames,
        dt: 1.0 / 60.0,
        scene,
        input: None,
        settings: Settings::default(),
    }
}

fn render(opts: &RenderOptions) -> (RenderReport, image::RgbaImage) {
    // A render test that gets no adapter fails: CI must have one.
    run(opts).unwrap_or_else(|e| panic!("headless render failed: {e}"))
}

fn luma(image: &image::RgbaImage, x: u32, y: u32) -> f64 {
    let p = image.get_pixel(x, y);
    (0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64) / 255.0
}

fn mean_luma(image: &image::RgbaImage) -> f64 {
    let n = (image.width() * image.height()) as f64;
    image
        .enumerate_pixels()
        .map(|(x, y, _)| luma(image, x, y))
        .sum::<f64>()
        / n
}

#[test]
fn default_scene_matches_reference() {
    let (report, image) = render(&options(default_scene(), 160, 90, 2));
    assert_matches_reference("default_scene", &image);
    assert!(!report.adapter.is_empty(), "the report names the adapter");
}

/// A floor seen from above, lit by `light` only.
fn lit_floor(light: Light, at: Vec3) -> SceneDesc {
    let mut scene = default_scene();
    scene.materials =
        vec![MaterialDesc::flat("grey", Vec3::splat(0.5)).with_specular(Vec3::ZERO, 1.0)];
    scene.entities = vec![
        EntityDesc {
            casts_shadow: true,
            light_shadows: true,
            transform: Transform::from_translation(Vec3::new(0.0, -0.1, 0.0))
                .with_scale(Vec3::new(40.0, 0.2, 40.0)),
            shape: Some(Shape::Cube),
            material: Some(0),
            hitbox: None,
            light: None,
        },
        EntityDesc {
            casts_shadow: true,
            light_shadows: true,
            transform: Transform::from_translation(at),
            shape: None,
            material: None,
            hitbox: None,
            light: Some(light),
        },
    ];
    // Eyes 6 m up, looking straight down (clamped short of 90°).
    scene.spawn = Vec3::new(0.0, 4.3, 0.0);
    scene.spawn_pitch = -std::f32::consts::FRAC_PI_2;
    scene
}

const WHITE: LightColors = LightColors {
    ambient: Vec3::ZERO,
    diffuse: Vec3::ONE,
    specular: Vec3::ZERO,
};

#[test]
fn directional_light_is_uniform_on_a_plane() {
    let sun = Light {
        kind: LightKind::Directional {
            direction: Vec3::new(0.3, -1.0, 0.2),
        },
        colors: WHITE,
    };
    let (_, image) = render(&options(lit_floor(sun, Vec3::ZERO), 64, 64, 1));
    let (c, corner) = (luma(&image, 32, 32), luma(&image, 4, 4));
    assert!(c > 0.2, "the floor is lit: {c}");
    assert!(
        (c - corner).abs() < 0.01,
        "no fall-off for a directional light: {c} vs {corner}"
    );
}

#[test]
fn point_light_falls_off_with_distance() {
    let point = Light {
        kind: LightKind::Point {
            attenuation: Attenuation {
                constant: 1.0,
                linear: 0.0,
                quadratic: 1.0,
            },
            range: None,
        },
        colors: WHITE,
    };
    let (_, image) = render(&options(
        lit_floor(point, Vec3::new(0.0, 1.0, 0.0)),
        64,
        64,
        1,
    ));
    let (c, corner) = (luma(&image, 32, 32), luma(&image, 2, 2));
    assert!(c > 0.3, "bright under the light: {c}");
    assert!(
        corner < c * 0.3,
        "dark far away: centre {c}, corner {corner}"
    );
}

#[test]
fn spot_light_lights_its_cone_only() {
    let spot = Light {
        kind: LightKind::Spot {
            direction: Vec3::NEG_Y,
            attenuation: Attenuation {
                constant: 1.0,
                linear: 0.0,
                quadratic: 0.0,
            },
            inner_angle: 10f32.to_radians(),
            outer_angle: 15f32.to_radians(),
            range: None,
        },
        colors: WHITE,
    };
    let (_, image) = render(&options(
        lit_floor(spot, Vec3::new(0.0, 4.0, 0.0)),
        64,
        64,
        1,
    ));
    let (c, corner) = (luma(&image, 32, 32), luma(&image, 2, 2));
    // The cone's radius on the floor is 4 m · tan 15° ≈ 1.07 m: well inside the view.
    assert!(c > 0.3, "inside the cone is lit: {c}");
    assert!(corner < 0.01, "outside the cone is black: {corner}");
    // The edge is smooth: some pixel between inner and outer radius is half lit.
    let row: Vec<f64> = (32..64).map(|x| luma(&image, x, 32)).collect();
    assert!(
        row.iter().any(|&v| v > 0.05 && v < c * 0.9),
        "smooth edge: {row:?}"
    );
}

#[test]
fn exposure_scales_brightness() {
    let mut means = Vec::new();
    for exposure in [0.0, 0.5, 1.0, 4.0] {
        let mut opts = options(default_scene(), 64, 36, 1);
        opts.settings.exposure = exposure;
        means.push(mean_luma(&render(&opts).1));
    }
    assert_eq!(means[0], 0.0, "exposure 0 is black");
    assert!(
        means.windows(2).all(|w| w[0] < w[1]),
        "brighter with exposure: {means:?}"
    );
    assert!(means[3] < 1.0, "1 − exp never clips to white everywhere");
}

#[test]
fn equal_mesh_and_material_draw_in_one_call() {
    let scene = default_scene();
    let mut pairs = std::collections::HashSet::new();
    for e in &scene.entities {
        if let (Some(s), Some(m)) = (e.shape, e.material) {
            pairs.insert((format!("{s:?}"), m));
        }
    }
    let (report, _) = render(&options(scene, 32, 18, 1));
    assert_eq!(
        report.draw_calls as usize,
        pairs.len(),
        "one draw per (mesh, material)"
    );

    // Batching alone: with culling on, a batch is drawn as one call per run of
    // instances the view sees (tests/render/culling.rs).
    let stress = builtin_scene("stress:3000").expect("stress scene");
    let mut opts = options(stress, 32, 18, 1);
    opts.settings.frustum_culling = false;
    let (report, _) = render(&opts);
    assert!(
        report.draw_calls <= 16,
        "3000 cubes in {} draws",
        report.draw_calls
    );
    opts.settings.frustum_culling = true;
    let (culled, _) = render(&opts);
    assert!(
        culled.scene_culling.instances_culled > 0
            && culled.scene_culling.instances + culled.scene_culling.instances_culled
                == report.scene_culling.instances,
        "culled {:?} of {:?}",
        culled.scene_culling,
        report.scene_culling
    );
}

#[test]
fn static_scene_uploads_lights_and_instances_once() {
    let (report, _) = render(&options(default_scene(), 32, 18, 6));
    assert_eq!(
        report.light_uploads, 1,
        "lights did not change after the first frame"
    );
    assert_eq!(
        report.instance_uploads, 1,
        "nothing moved after the first frame"
    );
}

#[test]
fn scripted_walk_and_turn_replay_headlessly() {
    let mut opts = options(default_scene(), 32, 18, 61);
    // W for 60 frames of 1/60 s: 1 s at 4 m/s; then a quarter turn that must not move us.
    opts.input = Some(
        InputScript::parse(
            "(events: [Hold(key: W, from: 0, to: 60), Mouse(at: 60, delta: (628.0, 0.0))])",
        )
        .expect("valid script"),
    );
    let (report, _) = render(&opts);
    let [x, y, z] = report.player.position;
    let spawn = default_scene().spawn.as_dvec3();
    // 64 Hz fixed steps over 61 frames of 1/60 s: 65 steps, the first 64 of them walking
    // (the key is released at frame 60, after 64 steps have run).
    let walked = spawn.z - z;
    assert!(
        (walked - 4.0).abs() < 1e-5,
        "walked {walked} m (expected ≈ 4)"
    );
    assert!(
        (x - spawn.x).abs() < 1e-9 && (y - spawn.y).abs() < 1e-9,
        "walking straight ahead along −Z on flat ground: {x} {y}"
    );
    assert!(report.player.grounded);
    assert_eq!(report.fixed_steps, 65);
}

/// A post under a spot light on a grey floor, seen from 6 m away: the post's spot
/// shadow in view.
fn spot_view() -> SceneDesc {
    let spot = Light {
        kind: LightKind::Spot {
            direction: Vec3::new(0.5, -1.0, 0.5),
            attenuation: Attenuation {
                constant: 1.0,
                linear: 0.0,
                quadratic: 0.02,
            },
            inner_angle: 30f32.to_radians(),
            outer_angle: 40f32.to_radians(),
            range: Some(20.0),
        },
        colors: LightColors {
            ambient: Vec3::splat(0.05),
            diffuse: Vec3::splat(1.5),
            specular: Vec3::ZERO,
        },
    };
    let mut scene = lit_floor(spot, Vec3::new(-2.0, 4.0, -8.0));
    scene.entities.push(EntityDesc {
        casts_shadow: true,
        light_shadows: true,
        transform: Transform::from_translation(Vec3::new(0.5, 1.0, -6.0))
            .with_scale(Vec3::new(0.4, 2.0, 0.4)),
        shape: Some(Shape::Cube),
        material: Some(0),
        hitbox: None,
        light: None,
    });
    scene.spawn = Vec3::ZERO;
    scene.spawn_yaw = 0.0;
    scene.spawn_pitch = -25f32.to_radians();
    scene
}

/// A reference image checks the spot light's shadow region by region: where that shadow
/// falls (the pixels a render without it changes), the render must match the reference
/// closely, and one that lost the shadow must not. The whole-image tolerance alone would
/// let it go (its pixels are a small share of the frame).
#[test]
fn a_reference_catches_a_lost_spot_shadow() {
    let (_, with) = render(&options(spot_view(), 160, 90, 2));
    assert_matches_reference("spot_shadow", &with);
    let mut lost = spot_view();
    for e in &mut lost.entities {
        if matches!(e.light.map(|l| l.kind), Some(LightKind::Spot { .. })) {
            e.light_shadows = false;
        }
    }
    let (_, without) = render(&options(lost, 160, 90, 2));
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/reference/spot_shadow.png"
    );
    let reference = image::open(path).expect("the reference").to_rgba8();
    let luma = |p: &image::Rgba<u8>| {
        (0.2126 * f64::from(p[0]) + 0.7152 * f64::from(p[1]) + 0.0722 * f64::from(p[2])) / 255.0
    };
    let region: Vec<(u32, u32)> = (0..90)
        .flat_map(|y| (0..160).map(move |x| (x, y)))
        .filter(|&(x, y)| (luma(with.get_pixel(x, y)) - luma(without.get_pixel(x, y))).abs() > 0.03)
        .collect();
    let error = |image: &image::RgbaImage| {
        let sum: f64 = region
            .iter()
            .map(|&(x, y)| (luma(image.get_pixel(x, y)) - luma(reference.get_pixel(x, y))).abs())
            .sum();
        sum / region.len().max(1) as f64
    };
    let (kept, gone) = (error(&with), error(&without));
    let share = region.len() as f64 / (160.0 * 90.0);
    eprintln!(
        "spot shadow: {} pixels ({:.1} %); error with it {kept:.4}, without {gone:.4}",
        region.len(),
        share * 100.0
    );
    assert!(
        region.len() >= 20,
        "the spot shadow is in view: {} pixels",
        region.len()
    );
    assert!(
        kept < 0.02,
        "the render matches the reference where the spot shadow falls: {kept:.4}"
    );
    assert!(
        gone > 0.05,
        "a render without the spot shadow differs there: {gone:.4}"
    );
}
