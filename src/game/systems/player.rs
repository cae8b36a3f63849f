//! Player systems: spawn placement, mouse look, the walking direction.

use bevy_ecs::prelude::*;
use glam::Vec3;

use crate::game::components::{Body, Grounded, Look, Player, Transform, Velocity};
use crate::game::input::{Input, Key};
use crate::game::settings::Settings;

/// Puts every player at its spawn point, at rest.
pub fn place_players_at_spawn(
    mut players: Query<(
        &Player,
        &mut Transform,
        &mut Body,
        &mut Velocity,
        &mut Grounded,
    )>,
) {
    for (player, mut transform, mut body, mut velocity, mut grounded) in &mut players {
        transform.translation = player.spawn;
        *body = Body::new(player.spawn.as_dvec3());
        velocity.0 = glam::DVec3::ZERO;
        grounded.0 = false;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::time::Time;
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
                Body::new(glam::DVec3::new(9.0, 9.0, 9.0)),
                Velocity(glam::DVec3::new(1.0, 0.0, 1.0)),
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
        assert_eq!(world.get::<Velocity>(player).unwrap().0, glam::DVec3::ZERO);
        assert_eq!(
            world.get::<Body>(player).unwrap().position,
            glam::DVec3::new(1.0, 0.0, 2.0),
            "the physics body starts there too"
        );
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
