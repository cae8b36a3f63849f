//! Scenes made in code: the seed's world and a stress grid of cubes.

use glam::{Quat, Vec3};

use super::{EntityDesc, SceneDesc};
use crate::game::{
    Attenuation, Hitbox, Light, LightColors, LightKind, MaterialDesc, Shape, Transform,
};

/// Cube count of `--scene stress` without a number.
pub const STRESS_DEFAULT_CUBES: usize = 10_000;

const SOLID: Option<Hitbox> = Some(Hitbox {
    scale: Vec3::ONE,
    solid: true,
});

/// The seed's attenuation for a light reaching about 50 m (Ogre's table).
const POINT_FALLOFF: Attenuation = Attenuation {
    constant: 1.0,
    linear: 0.09,
    quadratic: 0.032,
};

fn object(shape: Shape, material: u32, transform: Transform) -> EntityDesc {
    EntityDesc {
        transform,
        shape: Some(shape),
        material: Some(material),
        hitbox: SOLID,
        light: None,
    }
}

fn boxed(material: u32, center: Vec3, size: Vec3, yaw_degrees: f32) -> EntityDesc {
    object(
        Shape::Cube,
        material,
        Transform::from_translation(center)
            .with_scale(size)
            .with_rotation(Quat::from_rotation_y(yaw_degrees.to_radians())),
    )
}

fn light(at: Vec3, kind: LightKind, colors: LightColors) -> EntityDesc {
    EntityDesc {
        transform: Transform::from_translation(at),
        shape: None,
        material: None,
        hitbox: None,
        light: Some(Light { kind, colors }),
    }
}

/// A point light with a small glowing bulb drawn where it is.
fn bulb(at: Vec3, color: Vec3, bulb_material: u32) -> EntityDesc {
    let mut glow = object(
        Shape::Sphere { subdivisions: 2 },
        bulb_material,
        Transform::from_translation(at).with_scale(Vec3::splat(0.18)),
    );
    glow.hitbox = None;
    glow.light = Some(Light {
        kind: LightKind::Point {
            attenuation: POINT_FALLOFF,
        },
        colors: LightColors {
            ambient: color * 0.02,
            diffuse: color,
            specular: color,
        },
    });
    glow
}

fn materials() -> Vec<MaterialDesc> {
    vec![
        // Tiles like the seed's floor: 2 m per texture (4 × 4 tiles of 0.5 m).
        MaterialDesc::flat("floor", Vec3::ONE)
            .with_specular(Vec3::splat(0.6), 48.0)
            .with_maps("textures/tiles", Some(2.0), 0.03),
        MaterialDesc::flat("crate", Vec3::new(0.78, 0.46, 0.2))
            .with_specular(Vec3::splat(0.25), 32.0),
        MaterialDesc::flat("blue", Vec3::new(0.18, 0.32, 0.78))
            .with_specular(Vec3::splat(0.4), 48.0),
        MaterialDesc::flat("stone", Vec3::ONE)
            .with_specular(Vec3::splat(0.3), 16.0)
            .with_maps("textures/stone", Some(2.0), 0.04),
        MaterialDesc::flat("red gloss", Vec3::new(0.75, 0.08, 0.08))
            .with_specular(Vec3::splat(0.9), 96.0),
        MaterialDesc::flat("diamond", Vec3::new(0.35, 0.85, 0.9)).with_specular(Vec3::ONE, 160.0),
        MaterialDesc::flat("rainbow", Vec3::ONE).with_vertex_colors(),
        MaterialDesc::flat("warm bulb", Vec3::ONE).with_emissive(Vec3::new(6.0, 4.2, 2.2)),
        MaterialDesc::flat("cool bulb", Vec3::ONE).with_emissive(Vec3::new(2.2, 3.6, 6.0)),
    ]
}

/// The seed's world: a tiled floor, boxes, a sphere, a diamond and a triangle under a
/// sun, two point lights and a spot light.
pub fn default_scene() -> SceneDesc {
    let mut entities = vec![
        boxed(
            0,
            Vec3::new(0.0, -0.1, 0.0),
            Vec3::new(60.0, 0.2, 60.0),
            0.0,
        ),
        boxed(1, Vec3::new(-3.0, 0.5, -2.0), Vec3::ONE, 0.0),
        boxed(1, Vec3::new(-4.3, 0.5, -2.4), Vec3::ONE, 20.0),
        boxed(1, Vec3::new(-3.5, 1.5, -2.2), Vec3::ONE, 10.0),
        boxed(
            2,
            Vec3::new(4.5, 1.0, -6.0),
            Vec3::new(3.0, 2.0, 2.0),
            -15.0,
        ),
        boxed(2, Vec3::new(2.2, 0.25, -1.0), Vec3::splat(0.5), 30.0),
        boxed(3, Vec3::new(-7.0, 2.0, -9.0), Vec3::new(1.2, 4.0, 1.2), 0.0),
        boxed(
            3,
            Vec3::new(0.0, 1.5, -14.0),
            Vec3::new(18.0, 3.0, 0.6),
            0.0,
        ),
        // A low garden wall left of the spawn: 1 m, under the 1.27 m jump apex.
        boxed(3, Vec3::new(-4.0, 0.5, 6.0), Vec3::new(0.4, 1.0, 6.0), 0.0),
        object(
            Shape::Sphere { subdivisions: 4 },
            4,
            Transform::from_translation(Vec3::new(1.2, 1.0, -4.5)).with_scale(Vec3::splat(2.0)),
        ),
        object(
            Shape::Diamond,
            5,
            Transform::from_translation(Vec3::new(-1.6, 1.3, -7.0))
                .with_scale(Vec3::new(1.0, 1.8, 1.0))
                .with_rotation(Quat::from_rotation_y(45f32.to_radians())),
        ),
        object(
            Shape::Triangle,
            6,
            Transform::from_translation(Vec3::new(5.5, 1.6, -1.5))
                .with_scale(Vec3::splat(1.8))
                .with_rotation(Quat::from_rotation_y(-25f32.to_radians())),
        ),
    ];
    entities.push(light(
        Vec3::ZERO,
        LightKind::Directional {
            direction: Vec3::new(0.8, -0.9, -0.5),
        },
        LightColors {
            ambient: Vec3::new(0.08, 0.09, 0.12),
            diffuse: Vec3::new(1.6, 1.5, 1.3),
            specular: Vec3::new(1.6, 1.5, 1.3),
        },
    ));
    entities.push(bulb(
        Vec3::new(-2.0, 2.6, -0.6),
        Vec3::new(1.0, 0.7, 0.4),
        7,
    ));
    entities.push(bulb(Vec3::new(4.2, 2.8, -2.6), Vec3::new(0.4, 0.6, 1.0), 8));
    entities.push(light(
        Vec3::new(-1.6, 6.0, -7.0),
        LightKind::Spot {
            direction: Vec3::NEG_Y,
            attenuation: Attenuation {
                constant: 1.0,
                linear: 0.045,
                quadratic: 0.0075,
            },
            inner_angle: 14f32.to_radians(),
            outer_angle: 20f32.to_radians(),
        },
        LightColors {
            ambient: Vec3::ZERO,
            diffuse: Vec3::new(2.5, 2.3, 2.0),
            specular: Vec3::new(2.5, 2.3, 2.0),
        },
    ));
    SceneDesc {
        materials: materials(),
        entities,
        spawn: Vec3::new(0.0, 0.0, 6.0),
        spawn_yaw: 0.0,
        spawn_pitch: -0.05,
    }
}

/// A floor and a grid of `cubes` cubes of varied sizes in a few materials (≤ 16 draws).
pub fn stress_scene(cubes: usize) -> SceneDesc {
    let mut scene = default_scene();
    scene
        .entities
        .retain(|e| e.light.is_some() || e.transform.scale.x > 50.0);
    let side = (cubes as f32).sqrt().ceil().max(1.0) as usize;
    let spacing = 1.6;
    let half = side as f32 * spacing * 0.5;
    scene.entities[0].transform.scale = Vec3::new(half * 2.0 + 10.0, 0.2, half * 2.0 + 10.0);
    for i in 0..cubes {
        let (gx, gz) = ((i % side) as f32, (i / side) as f32);
        // A cheap integer hash gives each cube a stable pseudo-random size and colour.
        let h = (i as u32).wrapping_mul(2_654_435_761) >> 16;
        let size = 0.4 + (h % 7) as f32 * 0.1;
        let material = 1 + h % 5;
        let center = Vec3::new(gx * spacing - half, size * 0.5, gz * spacing - half - 8.0);
        scene
            .entities
            .push(boxed(material, center, Vec3::splat(size), (h % 90) as f32));
    }
    scene
}
