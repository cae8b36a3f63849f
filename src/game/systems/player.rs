//! Player systems: spawn placement, mouse look, walking.

use bevy_ecs::prelude::*;
use glam::Vec3;

use crate::game::components::{Grounded, Look, Player, Transform, Velocity};
use crate::game::input::{Input, Key};
use crate::game::settings::Settings;
use crate::game::time::Time;

/// Puts every player at its spawn point, at rest.
pub fn place_players_at_spawn(
    mut players: Query<(&Player, &mut Transform, &mut Velocity, &mut Grounded)>,
) {
    for (player, mut transform, mut velocity, mut grounded) in &mut players {
        transform.translation = player.spawn;
        velocity.0 = Vec3::ZERO;
        grounded.0 = true;
    }
}

/// Turns mouse motion into yaw and pitch while the cursor is grabbed.
pub fn look_player(
    input: Res<Input>,
    settings: Res<Settings>,
    mut players: Query<&mut Look, With<Player>>,
) {
    if !input.cursor_grabbed || input.mouse_delta == glam::Vec2::ZERO {
        return;
    }
    let delta = input.mouse_delta * settings.mouse_sensitivity;
    for mut look in &mut players {
        // Wrap yaw so precision does not decay over a long session of turning.
        look.yaw = (look.yaw - delta.x + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
            - std::f32::consts::PI;
        look.pitch = (look.pitch - delta.y).clamp(-Look::MAX_PITCH, Look::MAX_PITCH);
    }
}

/// The unit walking direction WASD asks for, relative to the view's yaw.
pub fn walk_direction(input: &Input, look: &Look) -> Vec3 {
    let (forward, right) = look.walk_axes();
    let axis = |pos: Key, neg: Key| input.held(pos) as i32 as f32 - input.held(neg) as i32 as f32;
    // Normalized so walking diagonally is not √2 faster.
    (forward * axis(Key::W, Key::S) + right * axis(Key::D, Key::A)).normalize_or_zero()
}

/// Moves players horizontally at the walking speed in the direction WASD asks for.
pub fn move_player(
    time: Res<Time>,
    input: Res<Input>,
    settings: Res<Settings>,
    mut players: Query<(&mut Transform, &mut Velocity, &Look), With<Player>>,
) {
    for (mut transform, mut velocity, look) in &mut players {
        let walk = walk_direction(&input, look) * settings.walk_speed;
        velocity.0 = Vec3::new(walk.x, velocity.0.y, walk.z);
        transform.translation += velocity.0 * time.delta;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy_ecs::system::RunSystemOnce;

    fn world_with_player() -> (World, Entity) {
        let mut world = World::default();
        world.insert_resource(Input::default());
        world.insert_resource(Settings::default());
        world.insert_resource(Time {
            delta: 0.5,
            elapsed: 0.0,
        });
        let player = world
            .spawn((
                Player {
                    spawn: Vec3::new(1.0, 0.0, 2.0),
                    eye_height: 1.7,
                },
                Transform::default(),
                Velocity(Vec3::new(1.0, 0.0, 1.0)),
                Grounded(false),
                Look::default(),
            ))
            .id();
        (world, player)
    }

    #[test]
    fn spawn_places_player_at_rest() {
        let (mut world, player) = world_with_player();
        let mut schedule = Schedule::default();
        schedule.add_systems(place_players_at_spawn);
        schedule.run(&mut world);
        assert_eq!(
            world.get::<Transform>(player).unwrap().translation,
            Vec3::new(1.0, 0.0, 2.0),
            "the player starts at its spawn point"
        );
        assert_eq!(world.get::<Velocity>(player).unwrap().0, Vec3::ZERO);
    }

    #[test]
    fn walking_follows_yaw_at_settings_speed() {
        let (mut world, player) = world_with_player();
        world.get_mut::<Look>(player).unwrap().yaw = std::f32::consts::FRAC_PI_2;
        world.resource_mut::<Input>().press(Key::W);
        world.run_system_once(move_player).unwrap();
        let t = world.get::<Transform>(player).unwrap().translation;
        // Yaw +90° faces −X; 4 m/s for 0.5 s is 2 m.
        assert!((t - Vec3::new(-2.0, 0.0, 0.0)).length() < 1e-5, "got {t}");
    }

    #[test]
    fn diagonal_is_not_faster_and_opposites_cancel() {
        let (mut world, player) = world_with_player();
        {
            let mut input = world.resource_mut::<Input>();
            input.press(Key::W);
            input.press(Key::D);
        }
        world.run_system_once(move_player).unwrap();
        let v = world.get::<Velocity>(player).unwrap().0;
        assert!((Vec3::new(v.x, 0.0, v.z).length() - 4.0).abs() < 1e-5);
        {
            let mut input = world.resource_mut::<Input>();
            input.press(Key::S);
            input.press(Key::A);
        }
        world.run_system_once(move_player).unwrap();
        let v = world.get::<Velocity>(player).unwrap().0;
        assert_eq!((v.x, v.z), (0.0, 0.0), "all four keys cancel");
    }

    #[test]
    fn pitch_is_clamped_and_look_needs_grab() {
        let (mut world, player) = world_with_player();
        world
            .resource_mut::<Input>()
            .add_mouse_delta(glam::Vec2::new(0.0, -1e6));
        world.run_system_once(look_player).unwrap();
        assert_eq!(
            *world.get::<Look>(player).unwrap(),
            Look::default(),
            "no look while the cursor is free"
        );
        world.resource_mut::<Input>().cursor_grabbed = true;
        world.run_system_once(look_player).unwrap();
        let look = *world.get::<Look>(player).unwrap();
        assert_eq!(
            look.pitch,
            Look::MAX_PITCH,
            "huge upward motion clamps short of 90°"
        );
        assert!(look.forward().y < 1.0 && look.forward().is_finite());
    }

    #[test]
    fn yaw_stays_wrapped() {
        let (mut world, player) = world_with_player();
        {
            let mut input = world.resource_mut::<Input>();
            input.cursor_grabbed = true;
            input.add_mouse_delta(glam::Vec2::new(1e5, 0.0));
        }
        world.run_system_once(look_player).unwrap();
        let yaw = world.get::<Look>(player).unwrap().yaw;
        assert!(
            (-std::f32::consts::PI..=std::f32::consts::PI).contains(&yaw),
            "{yaw}"
        );
    }
}
