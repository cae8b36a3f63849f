use glam::{Mat4, Quat, Vec2, Vec3};

use super::*;
use crate::game::{Game, LightColors, Material, MaterialId, Settings};

fn world_with(entities: &[(Transform, Option<Shape>, Option<Light>)]) -> World {
    let mut game = Game::new(Settings::default());
    let world = &mut game.world;
    for (i, (t, shape, light)) in entities.iter().enumerate() {
        let mut e = world.spawn((*t, SceneEntity, SceneOrder(i as u32)));
        if let Some(shape) = shape {
            e.insert((Mesh(*shape), Material(MaterialId(0))));
        }
        if let Some(light) = light {
            e.insert(*light);
        }
    }
    std::mem::take(&mut game.world)
}

fn forward(from: Vec3) -> Ray {
    Ray {
        origin: from,
        direction: Vec3::NEG_Z,
    }
}

fn at(x: f32, y: f32, z: f32) -> Transform {
    Transform::from_translation(Vec3::new(x, y, z))
}

fn colors() -> LightColors {
    LightColors {
        ambient: Vec3::ZERO,
        diffuse: Vec3::ONE,
        specular: Vec3::ONE,
    }
}

fn point_light() -> Light {
    Light {
        kind: LightKind::Point {
            attenuation: crate::game::Attenuation {
                constant: 1.0,
                linear: 0.0,
                quadratic: 0.0,
            },
            range: None,
        },
        colors: colors(),
    }
}

#[test]
fn the_nearest_box_on_the_ray_is_picked_at_its_face() {
    let mut world = world_with(&[
        (at(0.0, 0.0, -10.0), Some(Shape::Cube), None),
        (at(0.0, 0.0, -5.0), Some(Shape::Cube), None),
        (at(3.0, 0.0, -2.0), Some(Shape::Cube), None),
    ]);
    let (order, t) = Picker::default()
        .pick(&mut world, forward(Vec3::ZERO))
        .expect("a hit");
    assert_eq!(order, SceneOrder(1), "the nearer of the two in line");
    assert!((t - 4.5).abs() < 1e-5, "the front face is 4.5 m away: {t}");
    assert_eq!(
        Picker::default().pick(&mut world, forward(Vec3::new(0.0, 2.0, 0.0))),
        None
    );
}

#[test]
fn a_ray_through_the_bounds_but_past_the_sphere_misses_it() {
    let big = at(0.0, 0.0, -5.0).with_scale(Vec3::splat(2.0));
    let mut world = world_with(&[(big, Some(Shape::Sphere { subdivisions: 3 }), None)]);
    let mut picker = Picker::default();
    // Through the box's corner region: inside the bounds, outside the ball (r = 1).
    assert_eq!(
        picker.pick(&mut world, forward(Vec3::new(0.9, 0.9, 0.0))),
        None
    );
    let (_, t) = picker
        .pick(&mut world, forward(Vec3::ZERO))
        .expect("through the centre");
    // A subdivided icosahedron's faces lie at most 1 - cos(edge angle / 2) inside.
    assert!(
        (t - 4.0).abs() < 5e-3,
        "the ball's near side is 4 m away: {t}"
    );
}

#[test]
fn a_turned_and_stretched_box_is_hit_where_it_is() {
    let slab = at(0.0, 0.0, -5.0)
        .with_scale(Vec3::new(4.0, 0.2, 0.2))
        .with_rotation(Quat::from_rotation_z(std::f32::consts::FRAC_PI_2));
    let mut world = world_with(&[(slab, Some(Shape::Cube), None)]);
    let mut picker = Picker::default();
    // Turned upright: 4 m tall, 0.2 m wide.
    assert!(
        picker
            .pick(&mut world, forward(Vec3::new(0.0, 1.9, 0.0)))
            .is_some()
    );
    assert_eq!(
        picker.pick(&mut world, forward(Vec3::new(1.0, 0.0, 0.0))),
        None
    );
}

#[test]
fn lights_are_picked_by_their_marker_and_the_sun_and_player_never() {
    let sun = Light {
        kind: LightKind::Directional {
            direction: Vec3::NEG_Y,
        },
        colors: colors(),
    };
    let mut world = world_with(&[
        (at(0.0, 0.0, 0.0), None, Some(sun)),
        (at(0.0, 1.0, -3.0), None, Some(point_light())),
    ]);
    world.spawn((
        at(0.0, 0.0, -1.0),
        Mesh(Shape::Cube),
        SceneEntity,
        Player {
            spawn: Vec3::ZERO,
            eye_height: 1.7,
        },
    ));
    let mut picker = Picker::default();
    let (order, t) = picker
        .pick(&mut world, forward(Vec3::new(0.0, 1.0, 0.0)))
        .expect("marker");
    assert_eq!(order, SceneOrder(1));
    assert!((t - (3.0 - LIGHT_MARKER_RADIUS)).abs() < 1e-5, "{t}");
    let off = Vec3::new(LIGHT_MARKER_RADIUS * 1.01, 1.0, 0.0);
    assert_eq!(
        picker.pick(&mut world, forward(off)),
        None,
        "just past the marker"
    );
    assert_eq!(
        picker.pick(&mut world, forward(Vec3::ZERO)),
        None,
        "not the player, not the sun"
    );
}

#[test]
fn the_ray_through_a_pixel_matches_the_lens() {
    let fov = 70f32.to_radians();
    let eye = Vec3::new(1.0, 1.7, 4.0);
    let view = Mat4::look_to_rh(eye, Vec3::NEG_Z, Vec3::Y);
    let proj = Mat4::perspective_infinite_reverse_rh(fov, 2.0, 0.05);
    let size = Vec2::new(320.0, 160.0);
    let centre = Ray::through_pixel(size / 2.0, size, proj * view, eye).expect("a ray");
    assert!(
        (centre.direction - Vec3::NEG_Z).length() < 1e-5,
        "{centre:?}"
    );
    // The top edge's middle is half the vertical field of view up.
    let top = Ray::through_pixel(Vec2::new(160.0, 0.0), size, proj * view, eye).expect("a ray");
    let angle = top.direction.angle_between(Vec3::NEG_Z);
    assert!(
        (angle - fov / 2.0).abs() < 1e-4,
        "{angle} against {}",
        fov / 2.0
    );
    assert!(top.direction.y > 0.0, "up is up");
    assert_eq!(Ray::through_pixel(Vec2::ZERO, size, Mat4::ZERO, eye), None);
}
