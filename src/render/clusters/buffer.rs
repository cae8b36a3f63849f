//! The cluster lists on the GPU (a texture), rebuilt and written only when the view or the lights
//! changed since the last build.

use std::time::Instant;

use super::{CLUSTERS, ClusterLists, ClusterView, MAX_INDICES};
use crate::render::data_texture::DataTexture;
use crate::render::lights::ShaderOrder;

/// What the latest frame did with the cluster lists (for reports and the bench).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct ClusterStats {
    /// Pixels looped over their cluster's list (not over every light).
    pub in_use: bool,
    /// The lists were rebuilt this frame (the view or the lights changed).
    pub rebuilt: bool,
    /// CPU time of the latest build, ms.
    pub build_ms: f64,
    /// Builds so far.
    pub builds: u64,
    /// Light indices in all lists of the latest build.
    pub entries: usize,
    /// The longest list of the latest build.
    pub longest: u32,
}

/// Words per row of the cluster texture (the shader finds word i at (i % width, i / width)).
pub const CLUSTER_ROW: u32 = 4096;

/// The texture the mesh shader reads its cluster lists from, a u32 word per texel
/// (see [`DataTexture`] for why not a storage buffer).
pub struct ClusterBuffer {
    texture: DataTexture,
    lists: ClusterLists,
    /// The view of the last build; `None` forces the next one.
    built_for: Option<ClusterView>,
    max_indices: usize,
    /// Builds so far (a static view of static lights builds once).
    pub builds: u64,
    /// CPU time of the last build, ms.
    pub build_ms: f64,
    /// Whether the latest frame built new lists.
    pub rebuilt: bool,
    /// Whether the latest frame's pixels used the lists.
    pub in_use: bool,
}

impl ClusterBuffer {
    /// Empty lists, with an index budget the device's texture size allows.
    pub fn new(device: &wgpu::Device) -> Self {
        let width = CLUSTER_ROW.min(DataTexture::max_rows(device));
        let words = u64::from(width) * u64::from(DataTexture::max_rows(device));
        let limit = usize::try_from(words).unwrap_or(usize::MAX);
        let rows = (2 * CLUSTERS).div_ceil(width as usize) as u32;
        let format = wgpu::TextureFormat::R32Uint;
        Self {
            texture: DataTexture::new(device, "light clusters", format, width, rows),
            lists: ClusterLists::default(),
            built_for: None,
            max_indices: MAX_INDICES.min(limit.saturating_sub(2 * CLUSTERS)),
            builds: 0,
            build_ms: 0.0,
            rebuilt: false,
            in_use: false,
        }
    }

    /// Rebuilds and writes the lists when `view` or the lights changed; returns true
    /// when the texture was reallocated (bind groups that use it must be rebuilt).
    pub fn update(
        &mut self,
        gpu: (&wgpu::Device, &wgpu::Queue),
        view: &ClusterView,
        lights: &ShaderOrder,
        lights_changed: bool,
    ) -> bool {
        self.rebuilt = lights_changed || self.built_for != Some(*view);
        self.in_use = true;
        if !self.rebuilt {
            self.in_use = !self.lists.overflowed();
            return false;
        }
        let start = Instant::now();
        self.lists
            .build(view, lights.bounds(), lights.globals(), self.max_indices);
        self.build_ms = start.elapsed().as_secs_f64() * 1e3;
        self.builds += 1;
        self.built_for = Some(*view);
        self.in_use = !self.lists.overflowed();
        let data = bytemuck::cast_slice(self.lists.data());
        self.texture.write(gpu.0, gpu.1, data)
    }

    /// Makes the next [`ClusterBuffer::update`] build (after frames that used none).
    pub fn invalidate(&mut self) {
        self.built_for = None;
        (self.rebuilt, self.in_use) = (false, false);
    }

    /// The texture to bind.
    pub fn view(&self) -> &wgpu::TextureView {
        self.texture.view()
    }

    /// What the latest frame did with the lists.
    pub fn stats(&self) -> ClusterStats {
        ClusterStats {
            in_use: self.in_use,
            rebuilt: self.rebuilt,
            build_ms: self.build_ms,
            builds: self.builds,
            entries: self.lists.total(),
            longest: self.lists.max_count(),
        }
    }

    /// The lists of the last build.
    pub fn lists(&self) -> &ClusterLists {
        &self.lists
    }
}
