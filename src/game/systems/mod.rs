//! The game's systems, grouped by what they act on.

pub mod physics;
pub mod player;
pub mod setting_keys;
