//! Integration tests that need the GPU (lavapipe in CI) and the built binary.
//! One binary for all of them: each file in tests/ links all of wgpu.

mod bare;
mod bloom;
mod cli;
mod clouds;
mod clouds_thin;
mod clusters;
mod compare;
mod culling;
mod docs;
mod gameplay;
mod gpu_errors;
mod images;
mod layering;
mod light_window;
mod lighting;
mod loading;
mod materials;
mod mesh_cases;
mod overlay;
mod parallax;
mod parts;
mod post;
mod prepass;
mod reload;
mod selection;
mod shaders;
mod shadows;
mod skipped_frames;
mod sky;
mod soak;
mod surface;
mod window;
