use super::*;
use crate::game::{Attenuation, LightColors, Player};

fn light(kind: LightKind) -> EntityDesc {
    EntityDesc {
        casts_shadow: true,
        light_shadows: true,
        transform: Transform::default(),
        shape: None,
        material: None,
        hitbox: None,
        light: Some(Light {
            kind,
            colors: LightColors {
                ambient: Vec3::ZERO,
                diffuse: Vec3::ONE,
                specular: Vec3::ONE,
            },
        }),
    }
}

fn rejects(entity: EntityDesc, needle: &str) {
    let mut scene = default_scene();
    scene.entities.push(entity);
    let err = scene.validate().expect_err(needle);
    assert!(err.contains(needle), "'{err}' should mention '{needle}'");
    let mut world = World::default();
    world.insert_resource(Materials::default());
    // Resources are entities too: count relative to the empty world.
    let before = world.entities().count_spawned();
    assert!(spawn_scene(&mut world, &scene).is_err());
    assert_eq!(
        world.entities().count_spawned(),
        before,
        "nothing is half-spawned"
    );
}

#[test]
fn builtin_scenes_are_valid() {
    default_scene().validate().expect("default scene");
    stress_scene(100).validate().expect("stress scene");
    assert_eq!(
        builtin_scene("stress:10").unwrap().entities.len(),
        stress_scene(10).entities.len()
    );
    assert!(builtin_scene("stress:x").is_err());
    assert_eq!(builtin_scene("lights:3").unwrap(), lights_scene(3));
    assert!(builtin_scene("lights:-1").is_err());
    assert!(
        builtin_scene("lights:70000")
            .unwrap_err()
            .contains("at most")
    );
    assert!(builtin_scene("nope").unwrap_err().contains("nope"));
}

#[test]
fn bad_values_are_rejected_by_name() {
    let att = Attenuation {
        constant: 1.0,
        linear: 0.0,
        quadratic: 0.0,
    };
    let mut e = light(LightKind::Point {
        attenuation: att,
        range: None,
    });
    e.transform.scale = Vec3::new(1.0, f32::NAN, 1.0);
    rejects(e, "scale");
    let mut e = light(LightKind::Point {
        attenuation: att,
        range: None,
    });
    e.transform.scale = Vec3::new(1.0, 0.0, 1.0);
    rejects(e, "scale");
    rejects(
        light(LightKind::Spot {
            direction: Vec3::NEG_Y,
            attenuation: att,
            inner_angle: 0.5,
            outer_angle: 0.3,
            range: None,
        }),
        "outer angle",
    );
    rejects(
        light(LightKind::Point {
            attenuation: Attenuation {
                constant: 1.0,
                linear: -0.1,
                quadratic: 0.0,
            },
            range: None,
        }),
        "attenuation",
    );
    rejects(
        light(LightKind::Directional {
            direction: Vec3::ZERO,
        }),
        "direction",
    );
    let mut e = light(LightKind::Point {
        attenuation: att,
        range: None,
    });
    e.material = Some(999);
    rejects(e, "material 999");
    let mut e = light(LightKind::Point {
        attenuation: att,
        range: None,
    });
    e.hitbox = Some(Hitbox {
        scale: Vec3::new(1.0, 0.0, 1.0),
        solid: true,
    });
    rejects(e, "hitbox");
    let mut e = light(LightKind::Point {
        attenuation: att,
        range: None,
    });
    (e.shape, e.material) = (Some(Shape::Sphere { subdivisions: 200 }), Some(0));
    rejects(e, "sphere subdivisions 200");
    for bad in [-1.0, 0.0, f32::NAN, f32::INFINITY] {
        rejects(
            light(LightKind::Point {
                attenuation: att,
                range: Some(bad),
            }),
            "light range",
        );
        rejects(
            light(LightKind::Spot {
                direction: Vec3::NEG_Y,
                attenuation: att,
                inner_angle: 0.2,
                outer_angle: 0.3,
                range: Some(bad),
            }),
            "light range",
        );
    }
}

#[test]
fn spawn_creates_one_player_and_all_entities() {
    let scene = default_scene();
    let mut world = World::default();
    world.insert_resource(Materials::default());
    spawn_scene(&mut world, &scene).expect("valid");
    let players = world.query::<&Player>().iter(&world).count();
    assert_eq!(players, 1);
    // Resources are entities too: count the scene's own.
    let spawned = world.query::<&SceneEntity>().iter(&world).count();
    assert_eq!(
        spawned,
        scene.entities.len() + 1,
        "every entity and one player"
    );
    assert_eq!(world.resource::<Materials>().len(), scene.materials.len());
}
