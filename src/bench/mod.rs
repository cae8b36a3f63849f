//! `vidda bench …` suites: a table for people, JSON for scripts.

pub mod bloom;
pub mod bloom_error;
mod bloom_gpu;
pub mod bloom_table;
pub mod broad;
pub mod clouds;
pub mod frame;
pub mod gauss_bloom;
pub mod harness;
pub mod headline;
pub mod lights;
pub mod parallax;
pub mod parallax_exact;
mod parallax_floor;
pub mod parallax_gpu;
pub mod physics;
pub mod plot;
pub mod report;
pub mod scene;
pub mod seed_bloom;
pub mod shaders;
pub mod shadow_reference;
pub mod shadows;
pub mod soak;
pub mod sphere;
pub mod verdict;
