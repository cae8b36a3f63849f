//! Schedule labels and system sets, with their one declared order.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleLabel;

/// Runs at the start of every frame, before `Startup` and the fixed steps: swaps the
/// message buffers (see [`build_schedules`]).
#[derive(ScheduleLabel, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct First;

/// Runs once after the scene is spawned.
#[derive(ScheduleLabel, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Startup;

/// Runs 0..n times per frame at the fixed rate (physics, movement).
#[derive(ScheduleLabel, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FixedUpdate;

/// Runs once per frame after the fixed steps (camera look, settings).
#[derive(ScheduleLabel, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Update;

/// Sets of `FixedUpdate`, in this order: `Colliders`, `Movement`, `Physics`, `Messages`.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FixedSystems {
    /// Brings the broad phase up to date with moved or changed hitboxes.
    Colliders,
    /// Turns input into intended velocity (walking, jumping).
    Movement,
    /// Gravity, the swept move, ground detection, triggers.
    Physics,
    /// Signals that a step ran, so the next frame's `First` swaps the message buffers.
    Messages,
}

/// Sets of `Update`, in this order: `Interpolate`, `Input`, `Settings`.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UpdateSystems {
    /// Drawable transforms placed between the last two fixed states.
    Interpolate,
    /// Mouse look and other direct input responses.
    Input,
    /// Runtime settings changed by keys.
    Settings,
}

/// The game's schedules, run by `Game::frame` in field order (`fixed` 0..n times).
pub struct Schedules {
    /// Message buffer swaps.
    pub first: Schedule,
    /// Placing the players, on the first frame only.
    pub startup: Schedule,
    /// The fixed-rate physics.
    pub fixed: Schedule,
    /// Per-frame look and settings.
    pub update: Schedule,
}

/// Builds the schedules with their set order declared.
///
/// Messages ([`crate::game::systems::physics::TriggerEntered`], …) are swapped as
/// Bevy's `App` does with fixed steps: `First` runs `message_update_system` only if a
/// fixed step ran since its last swap (`signal_message_update_system`, last in each
/// step, says so). A message then lives until two swaps later, and between its write
/// and its drop come the rest of its frame (so `Update` sees it) and at least one whole
/// fixed step (so every `FixedUpdate` reader sees it, before or after its writer), at
/// any ratio of frames to steps; each reader's cursor makes it once. Swapping once per
/// frame instead drops messages fixed readers have not seen when frames outnumber
/// steps; once per step drops them before `Update` when steps outnumber frames.
pub fn build_schedules() -> Schedules {
    use super::physics::colliders::sync_colliders;
    use super::systems::{physics, player, setting_keys};
    use bevy_ecs::message::{
        message_update_condition, message_update_system, signal_message_update_system,
    };

    let mut first = Schedule::new(First);
    first.add_systems(message_update_system.run_if(message_update_condition));

    let mut startup = Schedule::new(Startup);
    startup.add_systems(player::place_players_at_spawn);

    let mut fixed = Schedule::new(FixedUpdate);
    fixed.configure_sets(
        (
            FixedSystems::Colliders,
            FixedSystems::Movement,
            FixedSystems::Physics,
            FixedSystems::Messages,
        )
            .chain(),
    );
    fixed.add_systems((
        sync_colliders.in_set(FixedSystems::Colliders),
        physics::control_player.in_set(FixedSystems::Movement),
        (physics::step_player, physics::detect_triggers)
            .chain()
            .in_set(FixedSystems::Physics),
        signal_message_update_system.in_set(FixedSystems::Messages),
    ));

    let mut update = Schedule::new(Update);
    update.configure_sets(
        (
            UpdateSystems::Interpolate,
            UpdateSystems::Input,
            UpdateSystems::Settings,
        )
            .chain(),
    );
    update.add_systems((
        physics::interpolate_player.in_set(UpdateSystems::Interpolate),
        player::look_player.in_set(UpdateSystems::Input),
        (
            setting_keys::adjust_exposure,
            setting_keys::adjust_cloud_range,
        )
            .in_set(UpdateSystems::Settings),
    ));
    Schedules {
        first,
        startup,
        fixed,
        update,
    }
}
