//! Collision and motion: boxes, the broad phase, sweeps and the player controller.

pub mod aabb;
pub mod broad;
pub mod colliders;
pub mod controller;
pub mod narrow;
