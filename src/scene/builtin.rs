//! Built-in scenes: the seed's world (from its scene file), a stress grid of cubes and
//! a floor under a grid of point lights.

use glam::{Quat, Vec3};

use super::{EntityDesc, SceneDesc};
use crate::game::physics::aabb::Aabb;
use crate::game::{
    Attenuation, Hitbox, Light, LightColors, LightKind, MaterialDesc, Shape, Transform,
};

/// Cube count of `--scene stress` without a number.
pub const STRESS_DEFAULT_CUBES: usize = 10_000;

const SOLID: Option<Hitbox> = Some(Hitbox {
    scale: Vec3::ONE,
    solid: true,
});

fn object(shape: Shape, material: u32, transform: Transform) -> EntityDesc {
    EntityDesc {
        casts_shadow: true,
        light_shadows: true,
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

/// Light count of `--scene lights` without a number.
pub const LIGHTS_DEFAULT: usize = 256;
/// Most lights `--scene lights:N` takes.
pub const LIGHTS_MAX: usize = 65_536;
/// Side of the lights scene's floor, metres.
pub const LIGHTS_FLOOR: f32 = 64.0;
/// Range of each light in the lights scene, metres.
pub const LIGHTS_RANGE: f32 = 4.0;

/// A colour of full saturation for hue `h` in turns (0 red, 1/3 green, 2/3 blue).
fn hue(h: f32) -> Vec3 {
    let channel = |offset: f32| {
        let x = (h + offset).rem_euclid(1.0) * 6.0;
        (2.0 - (x - 3.0).abs()).clamp(0.0, 1.0)
    };
    Vec3::new(channel(0.5), channel(1.0 / 6.0), channel(5.0 / 6.0))
}

/// The light-scaling scene (issue 9): a 64 × 64 m grey floor under `lights` point
/// lights of range 4 m in a square grid 1 m above it, in many colours, seen from a
/// 6 m platform at the floor's edge. No sun: every light is a clustered one.
pub fn lights_scene(lights: usize) -> SceneDesc {
    let grey = MaterialDesc::flat("floor", Vec3::splat(0.6)).with_specular(Vec3::splat(0.3), 32.0);
    let half = LIGHTS_FLOOR * 0.5;
    let mut entities = vec![
        boxed(
            0,
            Vec3::new(0.0, -0.1, 0.0),
            Vec3::new(LIGHTS_FLOOR, 0.2, LIGHTS_FLOOR),
            0.0,
        ),
        boxed(
            0,
            Vec3::new(0.0, 3.0, half + 2.0),
            Vec3::new(2.0, 6.0, 2.0),
            0.0,
        ),
    ];
    let side = (lights as f32).sqrt().ceil().max(1.0) as usize;
    let spacing = LIGHTS_FLOOR / side as f32;
    for i in 0..lights {
        let (gx, gz) = ((i % side) as f32 + 0.5, (i / side) as f32 + 0.5);
        // Golden-ratio hues: neighbours always differ.
        let colour = hue(i as f32 * 0.618_034) * 1.2;
        entities.push(EntityDesc {
            casts_shadow: true,
            light_shadows: true,
            transform: Transform::from_translation(Vec3::new(
                gx * spacing - half,
                1.0,
                gz * spacing - half,
            )),
            shape: None,
            material: None,
            hitbox: None,
            light: Some(Light {
                kind: LightKind::Point {
                    attenuation: Attenuation {
                        constant: 1.0,
                        linear: 0.0,
                        quadratic: 0.5,
                    },
                    range: Some(LIGHTS_RANGE),
                },
                colors: LightColors {
                    ambient: Vec3::ZERO,
                    diffuse: colour,
                    specular: colour * 0.5,
                },
            }),
        });
    }
    SceneDesc {
        materials: vec![grey],
        entities,
        spawn: Vec3::new(0.0, 6.0, half + 2.0),
        spawn_yaw: 0.0,
        spawn_pitch: -25f32.to_radians(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::input::Key;
    use crate::game::{Game, Player, Settings};
    use crate::scene::spawn_scene;
    use bevy_ecs::prelude::With;

    #[test]
    fn the_default_world_has_ground_to_the_horizon_and_walls_no_one_walks_through() {
        let scene = default_scene();
        let floor_id = scene
            .materials
            .iter()
            .position(|m| m.name == FLOOR_MATERIAL)
            .map(|i| i as u32);
        let floor = scene
            .entities
            .iter()
            .find(|e| e.material == floor_id)
            .map(|e| cube_box(&e.transform))
            .expect("a floor");
        // From 2 m up at a wall, ground 2.9 km further on is 0.04° below the horizon:
        // under a pixel at 720p, so the view ends in ground, never in an edge.
        let walls: Vec<Aabb> = scene
            .entities
            .iter()
            .filter(|e| e.shape.is_none() && e.hitbox.is_some_and(|h| h.solid))
            .map(|e| cube_box(&e.transform))
            .collect();
        assert_eq!(walls.len(), 4, "four walls");
        let reach = walls
            .iter()
            .map(|w| {
                w.min
                    .x
                    .abs()
                    .min(w.max.x.abs())
                    .max(w.min.z.abs().min(w.max.z.abs()))
            })
            .fold(0.0f32, f32::max);
        assert!(
            floor.max.x - reach >= 2900.0 && -floor.min.z - reach >= 2900.0,
            "floor {floor:?}, walls at {reach} m"
        );
        // Run at the wall as fast as the settings allow, for 20 s: the player stays in.
        let mut game = Game::new(Settings {
            walk_speed: 50.0,
            ..Settings::default()
        });
        let mut outward = scene.clone();
        outward.spawn = Vec3::new(0.0, 0.0, -990.0);
        spawn_scene(&mut game.world, &outward).expect("spawns");
        game.input_mut().press(Key::W);
        for _ in 0..1200 {
            game.frame(1.0 / 60.0);
        }
        let mut players = game.world.query_filtered::<&Transform, With<Player>>();
        let at = players.single(&game.world).expect("one player").translation;
        assert!(at.z > -1000.0 && at.z < -900.0, "held at the wall: {at}");
        assert!(at.y > -0.5, "still on the ground: {at}");
    }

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

    #[test]
    fn the_lights_scene_has_its_lights_over_the_floor() {
        for n in [0, 1, 16, 256, 1000] {
            let scene = lights_scene(n);
            scene.validate().expect("valid");
            let lights: Vec<Vec3> = scene
                .entities
                .iter()
                .filter(|e| e.light.is_some())
                .map(|e| e.transform.translation)
                .collect();
            assert_eq!(lights.len(), n);
            let half = LIGHTS_FLOOR * 0.5;
            assert!(
                lights.iter().all(|p| p.x.abs() < half && p.z.abs() < half),
                "{n}: every light above the floor"
            );
        }
        let colours = [0.0, 0.2, 0.5, 0.9].map(hue);
        assert!(
            colours.iter().all(|c| c.max_element() == 1.0),
            "{colours:?}"
        );
        assert_eq!(hue(0.0), Vec3::new(1.0, 0.0, 0.0));
    }
}
