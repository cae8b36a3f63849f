//! Volumetric clouds on the CPU side: the noise they are made of, its disk cache, and
//! the f64 model of the layer that the GPU pass is tested against.

pub mod cache;
pub mod model;
pub mod noise;
