use super::*;
use crate::game::Game;
use crate::render::lights::derived_range;
use crate::scene::{default_scene, spawn_scene};

fn game() -> Game {
    let mut game = Game::new(Settings::default());
    spawn_scene(&mut game.world, &default_scene()).expect("default scene");
    game.frame(1.0 / 60.0);
    game
}

#[test]
fn shadow_markers_split_batches_and_switch_lights_both_ways() {
    use crate::game::{NotShadowCaster, ShadowlessLight};
    let mut game = game();
    let mut extractor = Extractor::new(&mut game.world);
    let scene = extractor.extract(&game.world);
    // The default floor and bulbs cast none; everything else does.
    let casters: u32 = scene
        .batches
        .iter()
        .filter(|b| b.casts_shadow)
        .map(|b| b.count)
        .sum();
    let all: u32 = scene.batches.iter().map(|b| b.count).sum();
    assert_eq!(all - casters, 3, "the floor and two bulbs");
    assert!(scene.lights.iter().all(|l| l.shadows));
    // Mark one crate and the sun; then take the marks off again.
    let crate_id = {
        let mut q = game.world.query::<(Entity, &Material)>();
        q.iter(&game.world)
            .find(|(_, m)| m.0 == MaterialId(1))
            .map(|(e, _)| e)
            .expect("a crate")
    };
    let sun = {
        let mut q = game.world.query::<(Entity, &crate::game::Light)>();
        q.iter(&game.world)
            .find(|(_, l)| matches!(l.kind, crate::game::LightKind::Directional { .. }))
            .map(|(e, _)| e)
            .expect("the sun")
    };
    game.world.entity_mut(crate_id).insert(NotShadowCaster);
    game.world.entity_mut(sun).insert(ShadowlessLight);
    game.frame(1.0 / 60.0);
    let scene = extractor.extract(&game.world);
    assert!(scene.instances_changed && scene.lights_changed);
    let crates: Vec<_> = scene
        .batches
        .iter()
        .filter(|b| b.material == MaterialId(1))
        .collect();
    assert_eq!(crates.len(), 2, "casting and non-casting crates draw apart");
    assert_eq!(
        crates
            .iter()
            .filter(|b| !b.casts_shadow)
            .map(|b| b.count)
            .sum::<u32>(),
        1
    );
    assert_eq!(scene.lights.iter().filter(|l| !l.shadows).count(), 1);
    game.world.entity_mut(crate_id).remove::<NotShadowCaster>();
    game.world.entity_mut(sun).remove::<ShadowlessLight>();
    game.frame(1.0 / 60.0);
    let scene = extractor.extract(&game.world);
    assert!(
        scene.instances_changed && scene.lights_changed,
        "removals are seen"
    );
    let casters_again: u32 = scene
        .batches
        .iter()
        .filter(|b| b.casts_shadow)
        .map(|b| b.count)
        .sum();
    assert_eq!(casters_again, casters);
    assert!(scene.lights.iter().all(|l| l.shadows));
}

#[test]
fn lights_are_marked_changed_only_when_they_change() {
    let mut game = game();
    let mut extractor = Extractor::new(&mut game.world);
    let first = extractor.extract(&game.world);
    assert!(first.lights_changed, "the first extract uploads lights");
    let n = first.lights.len();
    assert_eq!(n, 4, "the sun, two bulbs and a spot");
    game.frame(1.0 / 60.0);
    assert!(
        !extractor.extract(&game.world).lights_changed,
        "nothing changed: no upload"
    );
    let mut q = game.world.query::<&mut crate::game::Light>();
    if let Some(mut light) = q.iter_mut(&mut game.world).next() {
        light.colors.diffuse = Vec3::ONE;
    }
    game.frame(1.0 / 60.0);
    assert!(
        extractor.extract(&game.world).lights_changed,
        "a changed light uploads"
    );
    game.frame(1.0 / 60.0);
    assert!(!extractor.extract(&game.world).lights_changed);
    let e = game
        .world
        .query_filtered::<Entity, With<crate::game::Light>>()
        .iter(&game.world)
        .next()
        .unwrap();
    game.world.entity_mut(e).remove::<crate::game::Light>();
    game.frame(1.0 / 60.0);
    let scene = extractor.extract(&game.world);
    assert!(scene.lights_changed, "a removed light uploads");
    assert_eq!(scene.lights.len(), n - 1);
}

#[test]
fn instances_are_batched_by_mesh_and_material() {
    let mut game = game();
    let mut extractor = Extractor::new(&mut game.world);
    let scene = extractor.extract(&game.world).clone();
    let total: u32 = scene.batches.iter().map(|b| b.count).sum();
    assert_eq!(total as usize, scene.instances.len());
    let mut seen = std::collections::HashSet::new();
    for b in &scene.batches {
        assert!(
            seen.insert((b.shape, b.material)),
            "one batch per pair: {b:?}"
        );
    }
    let crates = scene
        .batches
        .iter()
        .find(|b| b.material == MaterialId(1))
        .unwrap();
    assert_eq!(crates.count, 3, "three crates share one draw");
    game.frame(1.0 / 60.0);
    assert!(!extractor.extract(&game.world).instances_changed);
}

#[test]
fn light_packing_normalizes_and_handles_zero_direction() {
    use crate::game::{Attenuation, LightColors, LightKind};
    let light = crate::game::Light {
        kind: LightKind::Spot {
            direction: Vec3::ZERO,
            attenuation: Attenuation {
                constant: 1.0,
                linear: 0.1,
                quadratic: 0.01,
            },
            inner_angle: 0.2,
            outer_angle: 0.3,
            range: None,
        },
        colors: LightColors {
            ambient: Vec3::ZERO,
            diffuse: Vec3::ONE,
            specular: Vec3::ONE,
        },
    };
    let g = render_light(&light, Vec3::ONE).pack();
    assert_eq!(g.position_kind, [1.0, 1.0, 1.0, 2.0]);
    assert_eq!(&g.direction_cos_inner[..3], &[0.0, -1.0, 0.0]);
    assert!(
        g.direction_cos_inner[3] > g.ambient_cos_outer[3],
        "cos inner > cos outer"
    );
    let derived = render_light(&light, Vec3::ONE).range;
    let want = derived_range(Vec3::new(1.0, 0.1, 0.01), 2.0);
    assert!(
        derived.is_finite() && derived == want,
        "{derived} vs {want}"
    );
    let mut given = light;
    if let crate::game::LightKind::Spot { range, .. } = &mut given.kind {
        *range = Some(4.0);
    }
    assert_eq!(
        render_light(&given, Vec3::ONE).range,
        4.0,
        "a given range is kept"
    );
    let dimmed = render_light(&light.scaled(0.25), Vec3::ONE).range;
    assert!(dimmed < derived, "a dimmed light reaches less far");
}

#[test]
fn projection_is_reversed_z_and_survives_degenerate_views() {
    let cam = CameraView::default();
    let vp = view_projection(&cam, 16.0 / 9.0);
    let near = vp.project_point3(cam.position + cam.forward * cam.near);
    let far = vp.project_point3(cam.position + cam.forward * 1e7);
    assert!(
        (near.z - 1.0).abs() < 1e-4,
        "near plane maps to depth 1, got {}",
        near.z
    );
    assert!(
        far.z >= 0.0 && far.z < 1e-6,
        "far away tends to 0, got {}",
        far.z
    );
    let up = CameraView {
        forward: Vec3::Y,
        ..cam
    };
    assert!(
        view_projection(&up, 0.0).is_finite(),
        "straight up and zero aspect"
    );
}

#[test]
fn shadow_settings_clamp_out_of_range_and_nan_values() {
    let wild = Settings {
        shadow_cascades: 9.0,
        shadow_resolution: f32::NAN,
        shadow_pcf: 100.0,
        shadow_distance: f32::INFINITY,
        ..Settings::default()
    };
    let s = shadow_settings(&wild);
    assert_eq!((s.cascades, s.resolution, s.pcf_grid), (4, 256, 4));
    assert_eq!(s.distance, 1000.0);
    for (taps, grid) in [(1.0, 1), (4.0, 2), (9.0, 3), (16.0, 4), (5.0, 2)] {
        let s = Settings {
            shadow_pcf: taps,
            ..Settings::default()
        };
        assert_eq!(shadow_settings(&s).pcf_grid, grid, "{taps}");
    }
}
