//! Built-in scenes: the seed's world (from its scene file) and a stress grid of cubes.

use glam::{Quat, Vec3};

use super::{EntityDesc, SceneDesc};
use crate::game::{Hitbox, Shape, Transform};

/// Cube count of `--scene stress` without a number.
pub const STRESS_DEFAULT_CUBES: usize = 10_000;

const SOLID: Option<Hitbox> = Some(Hitbox {
    scale: Vec3::ONE,
    solid: true,
});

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

/// The seed's world, from `assets/scenes/default.ron` as compiled in: a tiled floor,
/// boxes, a sphere, a diamond and a triangle under a sun, two point lights and a spot.
pub fn default_scene() -> SceneDesc {
    const DEFAULT: &str = include_str!("../../assets/scenes/default.ron");
    // The text is part of the binary and checked by tests: it cannot fail at run time.
    super::file::SceneFile::parse(DEFAULT, "assets/scenes/default.ron")
        .and_then(|f| f.resolve())
        .expect("the compiled-in default scene is valid")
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
        // The grid lies wholly in front of the spawn point, never around it.
        let center = Vec3::new(
            gx * spacing - half,
            size * 0.5,
            gz * spacing - 2.0 * half - 4.0,
        );
        scene
            .entities
            .push(boxed(material, center, Vec3::splat(size), (h % 90) as f32));
    }
    scene
}
