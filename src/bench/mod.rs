//! `vidda bench …` suites: a table for people, JSON for scripts.

pub mod scene;
pub mod sphere;
