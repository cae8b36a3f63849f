//! vidda: a first-person 3D scene built the Bevy way (bevy_ecs systems over
//! components), rendered with wgpu.
//!
//! The crate root only declares modules; `game` is the simulation (no wgpu),
//! `render` is everything GPU, and `render::extract` is the one seam between them.
#![warn(missing_docs)]

pub mod app;
pub mod bench;
pub mod clouds;
pub mod config;
pub mod editor;
pub mod frame;
pub mod fs;
pub mod game;
pub mod headless;
pub mod material;
pub mod mesh;
pub mod render;
pub mod scene;
pub mod suggest;
pub mod ui;
pub mod utc;
