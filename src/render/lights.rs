//! The light storage buffer: grows to any number of lights, written only on change.
//!
//! It reads [`GpuLight`]s only; packing a game light into one is the extract step's
//! job (`render::extract`), so nothing here knows the game's types.

use bytemuck::{Pod, Zeroable};

/// One light as the shader reads it (std430, 96 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    /// xyz position, w kind (0 directional, 1 point, 2 spot).
    pub position_kind: [f32; 4],
    /// xyz unit direction the light travels, w cos(inner angle).
    pub direction_cos_inner: [f32; 4],
    /// rgb ambient, a cos(outer angle).
    pub ambient_cos_outer: [f32; 4],
    /// rgb diffuse, a constant attenuation.
    pub diffuse_constant: [f32; 4],
    /// rgb specular, a linear attenuation.
    pub specular_linear: [f32; 4],
    /// x quadratic attenuation; yzw unused.
    pub quadratic: [f32; 4],
}

/// Unused-light padding: a zeroed light contributes nothing.
pub const NO_LIGHT: GpuLight = GpuLight {
    position_kind: [0.0; 4],
    direction_cos_inner: [0.0; 4],
    ambient_cos_outer: [0.0; 4],
    diffuse_constant: [0.0; 4],
    specular_linear: [0.0; 4],
    quadratic: [0.0; 4],
};

/// GPU copy of the scene's lights.
pub struct LightBuffer {
    buffer: wgpu::Buffer,
    capacity: usize,
    count: u32,
    /// How many times lights were written (tests check that unchanged lights are not).
    pub uploads: u64,
}

impl LightBuffer {
    /// A buffer with room for `capacity` lights (at least one: empty bindings are invalid).
    pub fn new(device: &wgpu::Device, capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self {
            buffer: Self::create(device, capacity),
            capacity,
            count: 0,
            uploads: 0,
        }
    }

    fn create(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
        let size = capacity * std::mem::size_of::<GpuLight>();
        super::util::writable_buffer(device, "lights", size, wgpu::BufferUsages::STORAGE)
    }

    /// Writes `lights` if `changed`; returns true when the buffer was reallocated
    /// (bind groups that use it must be rebuilt).
    pub fn upload(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lights: &[GpuLight],
        changed: bool,
    ) -> bool {
        if !changed {
            return false;
        }
        let mut grown = false;
        if lights.len() > self.capacity {
            self.capacity = lights.len().next_power_of_two();
            self.buffer = Self::create(device, self.capacity);
            grown = true;
        }
        if lights.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytemuck::bytes_of(&NO_LIGHT));
        } else {
            queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(lights));
        }
        self.count = lights.len() as u32;
        self.uploads += 1;
        grown
    }

    /// The buffer to bind.
    pub fn buffer(&self) -> &wgpu::Buffer {
        &self.buffer
    }

    /// Number of valid lights in it.
    pub fn count(&self) -> u32 {
        self.count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_light_is_96_bytes_and_padding_is_dark() {
        assert_eq!(
            std::mem::size_of::<GpuLight>(),
            96,
            "std430 layout of the shader"
        );
        assert_eq!(bytemuck::bytes_of(&NO_LIGHT), &[0u8; 96][..]);
    }
}
