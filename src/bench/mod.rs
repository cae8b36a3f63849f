//! `vidda bench …` suites: a table for people, JSON for scripts.

pub mod broad;
pub mod parallax;
pub mod physics;
pub mod scene;
pub mod sphere;
