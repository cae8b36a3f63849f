//! Built-in scenes: the seed's world (from its scene file) and a stress grid of cubes.

use glam::{Quat, Vec3};

use super::{EntityDesc, SceneDesc};
use crate::game::physics::aabb::Aabb;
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

/// Name of the default scene's floor material: the stress scene finds its floor by it.
pub const FLOOR_MATERIAL: &str = "floor";

/// Free floor kept around the cubes and the spawn point, metres.
const FLOOR_MARGIN: f32 = 2.0;

/// The world box of a unit-cube entity.
fn cube_box(transform: &Transform) -> Aabb {
    let (lo, hi) = Shape::Cube.local_bounds();
    Aabb::from_local_bounds(
        lo,
        hi,
        transform.translation,
        transform.rotation,
        transform.scale,
    )
}

/// A floor and a grid of `cubes` cubes of varied sizes in a few materials (≤ 16 draws),
/// every cube standing on the floor, which is resized to hold the grid and the spawn.
pub fn stress_scene(cubes: usize) -> SceneDesc {
    let mut scene = default_scene();
    let floor_material = scene
        .materials
        .iter()
        .position(|m| m.name == FLOOR_MATERIAL)
        .map(|i| i as u32);
    // Looked up by material: after `resolve` the sun comes first, so no index is fixed.
    let is_floor = |e: &EntityDesc| floor_material.is_some() && e.material == floor_material;
    scene.entities.retain(|e| e.light.is_some() || is_floor(e));
    let floor = match scene.entities.iter().position(is_floor) {
        Some(i) => i,
        None => {
            // Only if the default scene ever loses its floor: lay one in its place.
            let material = floor_material.unwrap_or(0);
            scene.entities.push(boxed(
                material,
                Vec3::new(0.0, -0.1, 0.0),
                Vec3::new(60.0, 0.2, 60.0),
                0.0,
            ));
            scene.entities.len() - 1
        }
    };
    let floor_box = cube_box(&scene.entities[floor].transform);
    let top = floor_box.max.y;

    let side = (cubes as f32).sqrt().ceil().max(1.0) as usize;
    let spacing = 1.6;
    let half = side as f32 * spacing * 0.5;
    let spawn = Aabb::from_center_half_extents(scene.spawn, Vec3::splat(1.0));
    let mut covered = floor_box.union(&spawn);
    for i in 0..cubes {
        let (gx, gz) = ((i % side) as f32, (i / side) as f32);
        // A cheap integer hash gives each cube a stable pseudo-random size and colour.
        let h = (i as u32).wrapping_mul(2_654_435_761) >> 16;
        let size = 0.4 + (h % 7) as f32 * 0.1;
        let material = 1 + h % 5;
        // The grid lies wholly in front of the spawn point, never around it.
        let center = Vec3::new(
            gx * spacing - half,
            top + size * 0.5,
            gz * spacing - 2.0 * half - 4.0,
        );
        let cube = boxed(material, center, Vec3::splat(size), (h % 90) as f32);
        covered = covered.union(&cube_box(&cube.transform));
        scene.entities.push(cube);
    }
    let covered = covered.expanded(Vec3::new(FLOOR_MARGIN, 0.0, FLOOR_MARGIN));
    let center = covered.center();
    let size = covered.size();
    scene.entities[floor].transform =
        Transform::from_translation(Vec3::new(center.x, floor_box.center().y, center.z))
            .with_scale(Vec3::new(size.x, floor_box.size().y, size.z));
    scene
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stress_cubes_all_stand_on_the_floor() {
        for cubes in [0, 1, 10, 100, 2_500, STRESS_DEFAULT_CUBES] {
            let scene = stress_scene(cubes);
            scene.validate().expect("valid");
            let floor_id = scene
                .materials
                .iter()
                .position(|m| m.name == FLOOR_MATERIAL)
                .expect("a floor material") as u32;
            let floors: Vec<_> = scene
                .entities
                .iter()
                .filter(|e| e.material == Some(floor_id))
                .collect();
            assert_eq!(floors.len(), 1, "{cubes} cubes: one floor");
            let floor = cube_box(&floors[0].transform);
            assert!(
                floors[0].hitbox.is_some_and(|h| h.solid),
                "the floor is solid"
            );
            let on_floor = |b: &Aabb| {
                b.min.x >= floor.min.x
                    && b.max.x <= floor.max.x
                    && b.min.z >= floor.min.z
                    && b.max.z <= floor.max.z
            };
            let boxes: Vec<_> = scene
                .entities
                .iter()
                .filter(|e| e.shape == Some(Shape::Cube) && e.material != Some(floor_id))
                .map(|e| cube_box(&e.transform))
                .collect();
            assert_eq!(boxes.len(), cubes);
            for (i, b) in boxes.iter().enumerate() {
                assert!(
                    on_floor(b),
                    "{cubes} cubes: cube {i} {b:?} is not over the floor {floor:?}"
                );
                assert!(
                    (b.min.y - floor.max.y).abs() < 1e-4,
                    "{cubes} cubes: cube {i} bottom {} is not on the floor top {}",
                    b.min.y,
                    floor.max.y
                );
            }
            let spawn = Aabb::from_center_half_extents(scene.spawn, Vec3::splat(0.5));
            assert!(on_floor(&spawn), "{cubes} cubes: the spawn is on the floor");
        }
    }
}
