//! Schedule labels and system sets, with their one declared order.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleLabel;

/// Runs once after the scene is spawned.
#[derive(ScheduleLabel, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Startup;

/// Runs 0..n times per frame at the fixed rate (physics, movement).
#[derive(ScheduleLabel, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FixedUpdate;

/// Runs once per frame after the fixed steps (camera look, settings).
#[derive(ScheduleLabel, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Update;

/// Sets of `FixedUpdate`, in this order: `Colliders`, `Movement`, `Physics`.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FixedSystems {
    /// Brings the broad phase up to date with moved or changed hitboxes.
    Colliders,
    /// Turns input into intended velocity (walking, jumping).
    Movement,
    /// Gravity, the swept move, ground detection, triggers.
    Physics,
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

/// Builds the three schedules with their set order declared.
pub fn build_schedules() -> (Schedule, Schedule, Schedule) {
    use super::physics::colliders::sync_colliders;
    use super::systems::{physics, player, setting_keys};

    let mut startup = Schedule::new(Startup);
    startup.add_systems(player::place_players_at_spawn);

    let mut fixed = Schedule::new(FixedUpdate);
    fixed.configure_sets(
        (
            FixedSystems::Colliders,
            FixedSystems::Movement,
            FixedSystems::Physics,
        )
            .chain(),
    );
    fixed.add_systems((
        sync_colliders.in_set(FixedSystems::Colliders),
        physics::control_player.in_set(FixedSystems::Movement),
        (physics::step_player, physics::detect_triggers)
            .chain()
            .in_set(FixedSystems::Physics),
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
    (startup, fixed, update)
}
