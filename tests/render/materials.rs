//! Texture maps on screen: normal maps at a grazing light, specular masks, the skybox and
//! UV scaling. Test textures are written to a temporary folder and referenced by
//! absolute path (a path joined to the assets folder replaces it when absolute).

use glam::Vec3;
use vidda::game::{
    Light, LightColors, LightKind, MaterialDesc, MaterialMaps, Settings, Shape, Transform,
};
use vidda::headless::{RenderOptions, run};
use vidda::scene::{EntityDesc, SceneDesc, assets_dir, default_scene};

use crate::compare::{assert_matches_reference, diff};

/// A folder of the calling test's own, removed when dropped.
fn temp_dir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary folder")
}

fn render(scene: SceneDesc, settings: Settings, w: u32, h: u32) -> image::RgbaImage {
    let opts = RenderOptions {
        width: w,
        height: h,
        frames: 1,
        dt: 1.0 / 60.0,
        scene,
        input: None,
        settings,
    };
    run(&opts)
        .unwrap_or_else(|e| panic!("headless render failed: {e}"))
        .1
}

fn entity(
    shape: Option<Shape>,
    material: Option<u32>,
    transform: Transform,
    light: Option<Light>,
) -> EntityDesc {
    EntityDesc {
        casts_shadow: true,
        light_shadows: true,
        transform,
        shape,
        material,
        hitbox: None,
        light,
    }
}

fn sun(direction: Vec3, ambient: f32) -> EntityDesc {
    let colors = LightColors {
        ambient: Vec3::splat(ambient),
        diffuse: Vec3::splat(1.5),
        specular: Vec3::splat(1.5),
    };
    entity(
        None,
        None,
        Transform::default(),
        Some(Light {
            kind: LightKind::Directional { direction },
            colors,
        }),
    )
}

/// A scene of `materials` and `entities`, seen from `eye` (feet at eye − 1.7 m) looking
/// along `yaw`/`pitch`.
fn scene(
    materials: Vec<MaterialDesc>,
    entities: Vec<EntityDesc>,
    eye: Vec3,
    yaw: f32,
    pitch: f32,
) -> SceneDesc {
    SceneDesc {
        materials,
        entities,
        spawn: eye - Vec3::Y * 1.7,
        spawn_yaw: yaw,
        spawn_pitch: pitch,
    }
}

fn no_sky() -> Settings {
    Settings {
        skybox: false,
        ..Settings::default()
    }
}

#[test]
fn normal_map_changes_the_bumps_at_a_grazing_light_and_nothing_else() {
    // The tile set: flat tile tops (normal straight out) and bevelled grout.
    let tiles = MaterialDesc::flat("tiles", Vec3::ONE).with_maps("textures/tiles", Some(2.0), 0.0);
    let wall = entity(
        Some(Shape::Cube),
        Some(0),
        Transform::from_translation(Vec3::new(0.0, 1.7, -3.0)).with_scale(Vec3::new(6.0, 6.0, 0.2)),
        None,
    );
    // Light skimming the wall from the side (about 80° from its normal).
    let light = sun(Vec3::new(-1.0, -0.05, -0.18), 0.02);
    let s = scene(
        vec![tiles],
        vec![wall, light],
        Vec3::new(0.0, 1.7, 0.0),
        0.0,
        0.0,
    );
    let mut flat = no_sky();
    flat.parallax = false;
    let bumped = render(s.clone(), flat.clone(), 160, 90);
    flat.normal_maps = false;
    let smooth = render(s, flat, 160, 90);
    let d = diff(&bumped, &smooth);
    assert!(
        d.outliers > 0.05,
        "bumps change ≥ 5 % of pixels clearly: {:.3}",
        d.outliers
    );
    let same = bumped
        .pixels()
        .zip(smooth.pixels())
        .filter(|(a, b)| (0..3).all(|c| (a[c] as i32 - b[c] as i32).abs() <= 3))
        .count() as f64
        / (160.0 * 90.0);
    assert!(
        same > 0.3,
        "flat tile tops look the same either way: {same:.3} agree"
    );
}

/// Writes a 64×64 two-colour map: left half `left`, right half `right`.
fn halves(path: &std::path::Path, left: u8, right: u8) {
    image::GrayImage::from_fn(64, 64, |x, _| {
        image::Luma([if x < 32 { left } else { right }])
    })
    .save(path)
    .expect("write test map");
}

#[test]
fn specular_map_keeps_highlights_on_shiny_texels_only() {
    let scratch = temp_dir();
    let dir = scratch.path();
    let mask = dir.join("mask.png");
    halves(&mask, 255, 0);
    let mut shiny_matte =
        MaterialDesc::flat("mask", Vec3::splat(0.2)).with_specular(Vec3::ONE, 8.0);
    shiny_matte.maps = MaterialMaps {
        specular: Some(mask.display().to_string()),
        ..Default::default()
    };
    // Looking down at a plate with the light mirrored into the eye: a broad highlight.
    let plate = entity(
        Some(Shape::Cube),
        Some(0),
        Transform::from_translation(Vec3::new(0.0, 0.0, 0.0)).with_scale(Vec3::new(4.0, 0.1, 4.0)),
        None,
    );
    let light = sun(Vec3::new(0.0, -1.0, 0.0), 0.0);
    let s = scene(
        vec![shiny_matte],
        vec![plate, light],
        Vec3::new(0.0, 3.0, 0.0),
        0.0,
        -std::f32::consts::FRAC_PI_2,
    );
    let with_map = render(s.clone(), no_sky(), 64, 64);
    let luma = |img: &image::RgbaImage, x: u32| img.get_pixel(x, 32)[0] as f64;
    // One half of the plate is shiny, the other matte (which is left depends on how
    // the top face's UVs run; the test does not care).
    let (a, b) = (luma(&with_map, 24), luma(&with_map, 40));
    assert!(
        (a - b).abs() > 40.0,
        "highlight on the shiny half only: {a} vs {b}"
    );
    let mut off = no_sky();
    off.specular_maps = false;
    let without = render(s, off, 64, 64);
    assert!(
        (luma(&without, 24) - luma(&without, 40)).abs() < 6.0,
        "no map: both halves shine"
    );
}

#[test]
fn skybox_is_drawn_behind_everything_and_can_be_switched_off() {
    let s = scene(
        vec![],
        vec![sun(Vec3::NEG_Y, 0.1)],
        Vec3::new(0.0, 1.7, 0.0),
        2.13,
        0.5,
    );
    // Clouds off: this test is about the sky behind them.
    let sky = render(
        s.clone(),
        Settings {
            clouds: false,
            ..Settings::default()
        },
        96,
        54,
    );
    assert_matches_reference("skybox", &sky);
    // Without dithering or clouds, so "one colour" means every pixel alike.
    let undithered = Settings {
        dither: false,
        clouds: false,
        ..no_sky()
    };
    let plain = render(s, undithered, 96, 54);
    let first = *plain.get_pixel(0, 0);
    assert!(
        plain.pixels().all(|p| *p == first),
        "skybox=false is one clear colour"
    );
    assert!(
        diff(&sky, &plain).mean > 0.02,
        "the sky is not the clear colour"
    );
    // The default scene's sun is in the skybox where its light comes from.
    assert!(assets_dir().join("skybox/px.png").is_file());
}

/// A 2×2 black/white checker: two cells per repeat along each axis.
fn checker(path: &std::path::Path) {
    image::RgbImage::from_fn(64, 64, |x, y| {
        let v = if (x / 32 + y / 32) % 2 == 0 { 255 } else { 0 };
        image::Rgb([v, v, v])
    })
    .save(path)
    .expect("write checker");
}

fn transitions(img: &image::RgbaImage, y: u32) -> usize {
    let bright: Vec<bool> = (0..img.width())
        .map(|x| img.get_pixel(x, y)[0] > 90)
        .collect();
    bright.windows(2).filter(|w| w[0] != w[1]).count()
}

#[test]
fn uv_scaling_keeps_tiles_their_size_on_a_long_box() {
    let scratch = temp_dir();
    let dir = scratch.path();
    let path = dir.join("checker.png");
    checker(&path);
    let mut tiled = MaterialDesc::flat("tiled", Vec3::ONE).with_specular(Vec3::ZERO, 1.0);
    tiled.maps = MaterialMaps {
        diffuse: Some(path.display().to_string()),
        ..Default::default()
    };
    tiled.tile_size = Some(1.0);
    let mut stretched = tiled.clone();
    stretched.tile_size = None;
    // An 8 m long, 1 m tall box facing the camera, lit head on.
    let long_box = |m| {
        entity(
            Some(Shape::Cube),
            Some(m),
            Transform::from_translation(Vec3::new(0.0, 1.7, -5.0))
                .with_scale(Vec3::new(8.0, 1.0, 0.5)),
            None,
        )
    };
    let light = sun(Vec3::new(0.0, 0.0, -1.0), 0.3);
    let eye = Vec3::new(0.0, 1.7, 0.0);
    let tiled_img = render(
        scene(vec![tiled], vec![long_box(0), light.clone()], eye, 0.0, 0.0),
        no_sky(),
        160,
        90,
    );
    let stretched_img = render(
        scene(vec![stretched], vec![long_box(0), light], eye, 0.0, 0.0),
        no_sky(),
        160,
        90,
    );
    // A row through the box's upper half (its centre row is a cell boundary).
    let (t, s) = (transitions(&tiled_img, 41), transitions(&stretched_img, 41));
    // 1 m repeats of two cells over 8 m: 16 cells, 15 inner edges; stretched: 2 cells.
    assert!((14..=16).contains(&t), "tiled: {t} edges across the box");
    assert!(s <= 2, "stretched: one repeat, {s} edge(s)");
}

#[test]
fn default_scene_textures_all_load() {
    let opts = RenderOptions {
        width: 16,
        height: 9,
        frames: 1,
        dt: 1.0 / 60.0,
        scene: default_scene(),
        input: None,
        settings: Settings::default(),
    };
    let (report, _) = run(&opts).expect("render");
    assert!(
        report.textures.len() >= 16,
        "10 material maps and 6 sky faces"
    );
    let fallbacks: Vec<_> = report
        .textures
        .iter()
        .filter_map(|t| t.fallback.clone())
        .collect();
    assert!(
        fallbacks.is_empty(),
        "every shipped texture loads: {fallbacks:?}"
    );
    assert!(report.texture_load_ms > 0.0);
}

/// Brightness at the centre of a rectangle facing the camera, textured with a uniform
/// normal map of colour `rgb`, lit from `from` (the light travels towards −from).
fn tilted(rgb: [u8; 3], from: Vec3, normal_maps: bool) -> f64 {
    let scratch = temp_dir();
    let dir = scratch.path();
    let path = dir.join(format!("n{}_{}_{}.png", rgb[0], rgb[1], rgb[2]));
    image::RgbImage::from_pixel(4, 4, image::Rgb(rgb))
        .save(&path)
        .expect("write map");
    let mut m = MaterialDesc::flat("tilt", Vec3::splat(0.5)).with_specular(Vec3::ZERO, 1.0);
    m.maps = MaterialMaps {
        normal: Some(path.display().to_string()),
        ..Default::default()
    };
    let wall = entity(
        Some(Shape::Rectangle),
        Some(0),
        Transform::from_translation(Vec3::new(0.0, 1.7, -2.0)).with_scale(Vec3::splat(3.0)),
        None,
    );
    let s = scene(
        vec![m],
        vec![wall, sun(-from, 0.0)],
        Vec3::new(0.0, 1.7, 0.0),
        0.0,
        0.0,
    );
    let mut settings = no_sky();
    settings.normal_maps = normal_maps;
    let img = render(s, settings, 32, 18);
    img.get_pixel(16, 9)[1] as f64
}

#[test]
fn normal_map_axes_follow_the_tangent_frame() {
    // Red tilts the normal 45° towards +u (world +X on this face), green towards the
    // top of the image (world +Y). A light 45° off to that side then meets the surface
    // head on (brighter than unmapped); from the other side it grazes it (darker).
    for (rgb, side) in [([218, 128, 218], Vec3::X), ([128, 218, 218], Vec3::Y)] {
        let flat = tilted(rgb, side + Vec3::Z, false);
        let toward = tilted(rgb, side + Vec3::Z, true);
        let away = tilted(rgb, -side + Vec3::Z, true);
        assert!(
            toward > flat + 10.0,
            "{rgb:?}: lit from {side}: {toward} vs flat {flat}"
        );
        assert!(
            away + 10.0 < flat,
            "{rgb:?}: lit from {}: {away} vs flat {flat}",
            -side
        );
    }
}
