//! The game's systems, grouped by what they act on.

pub mod setting_keys;
pub mod physics;
pub mod player;
