//! The light storage buffer: grows to any number of lights, written only on change.

use super::extract::{GpuLight, NO_LIGHT};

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
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lights"),
            size: (capacity * std::mem::size_of::<GpuLight>()) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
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
