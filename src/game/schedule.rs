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

/// Sets of `FixedUpdate`, in this order: `Movement` then `Physics`.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FixedSystems {
    /// Turns input into intended velocity and moves the player.
    Movement,
    /// Collision and gravity (later issues add theirs here).
    Physics,
}

/// Sets of `Update`, in this order: `Input` then `Settings`.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UpdateSystems {
    /// Mouse look and other direct input responses.
    Input,
    /// Runtime settings changed by keys.
    Settings,
}

/// Builds the three schedules with their set order declared.
pub fn build_schedules() -> (Schedule, Schedule, Schedule) {
    use super::systems::{exposure, player};

    let mut startup = Schedule::new(Startup);
    startup.add_systems(player::place_players_at_spawn);

    let mut fixed = Schedule::new(FixedUpdate);
    fixed.configure_sets((FixedSystems::Movement, FixedSystems::Physics).chain());
    fixed.add_systems(player::move_player.in_set(FixedSystems::Movement));

    let mut update = Schedule::new(Update);
    update.configure_sets((UpdateSystems::Input, UpdateSystems::Settings).chain());
    update.add_systems((
        player::look_player.in_set(UpdateSystems::Input),
        exposure::adjust_exposure.in_set(UpdateSystems::Settings),
    ));
    (startup, fixed, update)
}
