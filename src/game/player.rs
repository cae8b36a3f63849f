//! The player entity: every component it carries, in one bundle.

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::systems::physics::TriggerContacts;
use super::{Body, Camera, Grounded, Look, Player, Transform, Velocity};

/// Every component the player entity carries, standing at `spawn` and looking along
/// `yaw` and `pitch` (clamped short of straight up or down).
pub fn player_bundle(spawn: Vec3, yaw: f32, pitch: f32) -> impl Bundle {
    (
        (
            Player {
                spawn,
                eye_height: 1.7,
            },
            Transform::from_translation(spawn),
            Body::new(spawn.as_dvec3()),
            Velocity::default(),
            Grounded(false),
        ),
        (
            Look {
                yaw,
                pitch: pitch.clamp(-Look::MAX_PITCH, Look::MAX_PITCH),
            },
            Camera { near: 0.05 },
            TriggerContacts::default(),
        ),
    )
}
