//! The game's systems, grouped by what they act on.

pub mod exposure;
pub mod physics;
pub mod player;
