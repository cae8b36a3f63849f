//! Materials on the GPU: one uniform entry each (dynamic offset) and one bind group of
//! texture maps each, with 1×1 stand-ins for the maps a material lacks or that are
//! still loading.
//!
//! Texture files are read and decoded on worker threads ([`crate::render::loader`]):
//! [`MaterialBindings::upload`] only asks for them, and each frame
//! [`MaterialBindings::poll`] uploads the ones that are ready and swaps them into the
//! bind groups. Until then a map shows its stand-in, so the render thread never reads a
//! file or waits; [`MaterialBindings::wait_for_assets`] is for offscreen renders.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use bytemuck::{Pod, Zeroable};

use super::loader::{Done, Pending, Workers};
use super::texture::{self, ColorSpace, MipChain, TextureLoad};
use super::util;
use crate::material::{MapSlot, MaterialDesc, MaterialId};

/// Material data as the shader reads it (uniform, padded to 256 bytes per entry).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct GpuMaterial {
    /// Linear RGBA albedo.
    pub base_color: [f32; 4],
    /// rgb specular, a shininess.
    pub specular_shininess: [f32; 4],
    /// rgb emissive, a 1 if vertex colours are used.
    pub emissive_flags: [f32; 4],
    /// x metres per repeat (0 = stretch), y parallax depth, z bits of the maps present.
    pub maps: [f32; 4],
    /// Pads the entry to the 256-byte dynamic-offset alignment.
    pub _pad: [[f32; 4]; 12],
}

/// Bit of [`GpuMaterial::maps`]`[2]` saying `slot`'s map is present (the shader's
/// `has_map`): `1 << slot`, like its binding `slot` in the maps group.
pub fn map_bit(slot: MapSlot) -> u32 {
    1 << slot as u32
}

/// How `slot`'s map is sampled, and the 1×1 texel that stands in for it when the
/// material has none (or while it loads): white albedo and mask, a flat normal, full
/// height (no parallax offset), no occlusion.
fn slot_format(slot: MapSlot) -> (ColorSpace, [u8; 4]) {
    match slot {
        MapSlot::Diffuse => (ColorSpace::Srgb, [255; 4]),
        MapSlot::Specular | MapSlot::Height | MapSlot::Ao => (ColorSpace::Linear, [255; 4]),
        MapSlot::Normal => (ColorSpace::Normal, [128, 128, 255, 255]),
    }
}

impl GpuMaterial {
    /// Packs a material.
    pub fn new(m: &MaterialDesc) -> Self {
        let bits = m
            .maps
            .slots()
            .filter(|(_, file)| file.is_some())
            .map(|(slot, _)| map_bit(slot))
            .sum::<u32>();
        let tile = m
            .tile_size
            .filter(|t| t.is_finite() && *t > 0.0)
            .unwrap_or(0.0);
        Self {
            base_color: m.base_color.to_array(),
            specular_shininess: m.specular.extend(m.shininess).to_array(),
            emissive_flags: m.emissive.extend(m.vertex_colors as u32 as f32).to_array(),
            maps: [tile, m.parallax_depth.max(0.0), bits as f32, 0.0],
            _pad: [[0.0; 4]; 12],
        }
    }
}

/// A texture file as sampled in one colour space: what the cache and loads are keyed by.
type TextureKey = (String, ColorSpace);

/// The uniform buffer and texture bind groups of every material.
pub struct MaterialBindings {
    /// Layout of group 1 (the material uniform).
    pub uniform_layout: wgpu::BindGroupLayout,
    /// Layout of group 2 (the maps and sampler).
    pub texture_layout: wgpu::BindGroupLayout,
    buffer: wgpu::Buffer,
    uniform_group: wgpu::BindGroup,
    capacity: usize,
    texture_groups: Vec<wgpu::BindGroup>,
    cache: HashMap<TextureKey, wgpu::TextureView>,
    /// Stand-ins per slot, in [`MapSlot::ALL`] order.
    defaults: Vec<wgpu::TextureView>,
    sampler: wgpu::Sampler,
    assets: PathBuf,
    workers: Workers,
    loading: Pending<TextureKey, (MipChain, TextureLoad)>,
    /// When the loads now in flight began (none in flight: `None`).
    loading_since: Option<Instant>,
    /// The materials of the last upload, to rebuild their bind groups as maps arrive.
    materials: Vec<MaterialDesc>,
    /// Every texture loaded so far: time and fallbacks (for `--report`), by path.
    pub loads: Vec<TextureLoad>,
    /// Wall time textures were loading (from the first request to the last arrival,
    /// decode and mips on the workers, upload here), summed over each batch, ms.
    pub load_ms: f64,
}

/// Binding of the sampler in the maps group, after one texture per [`MapSlot`].
const SAMPLER_BINDING: u32 = MapSlot::ALL.len() as u32;

fn uniform_buffer(device: &wgpu::Device, entries: usize) -> wgpu::Buffer {
    let size = entries.max(1) * std::mem::size_of::<GpuMaterial>();
    util::writable_buffer(device, "materials", size, wgpu::BufferUsages::UNIFORM)
}

impl MaterialBindings {
    /// Creates layouts, the stand-in maps and the sampler; textures load from `assets`
    /// on `workers`.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        (anisotropic, assets): (bool, &Path),
        workers: Workers,
    ) -> Self {
        let uniform_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material layout"),
            entries: &[util::uniform_entry(
                0,
                true,
                wgpu::ShaderStages::VERTEX_FRAGMENT,
            )],
        });
        let mut entries: Vec<wgpu::BindGroupLayoutEntry> = MapSlot::ALL
            .map(|slot| util::texture_entry(slot as u32, wgpu::TextureViewDimension::D2, true))
            .to_vec();
        entries.push(util::sampler_entry(SAMPLER_BINDING));
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material maps layout"),
            entries: &entries,
        });
        let defaults = MapSlot::ALL
            .iter()
            .map(|&slot| {
                let (space, texel) = slot_format(slot);
                texture::solid(device, queue, texel, space)
            })
            .collect();
        let buffer = uniform_buffer(device, 1);
        let uniform_group = Self::uniform_group(device, &uniform_layout, &buffer);
        Self {
            uniform_layout,
            texture_layout,
            buffer,
            uniform_group,
            capacity: 1,
            texture_groups: Vec::new(),
            cache: HashMap::new(),
            defaults,
            sampler: texture::material_sampler(device, anisotropic),
            assets: assets.to_path_buf(),
            workers,
            loading: Pending::default(),
            loading_since: None,
            materials: Vec::new(),
            loads: Vec::new(),
            load_ms: 0.0,
        }
    }

    fn uniform_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        buffer: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("material group"),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(64),
                }),
            }],
        })
    }

    /// Writes every material, asks the workers for the textures not yet loaded and
    /// builds each material's bind group from the textures there are (stand-ins for
    /// the rest). Never reads a file.
    pub fn upload(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        materials: &[MaterialDesc],
    ) {
        let data: Vec<GpuMaterial> = materials.iter().map(GpuMaterial::new).collect();
        if data.len() > self.capacity {
            self.capacity = data.len().next_power_of_two();
            self.buffer = uniform_buffer(device, self.capacity);
            self.uniform_group = Self::uniform_group(device, &self.uniform_layout, &self.buffer);
        }
        if !data.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(&data));
        }
        self.materials = materials.to_vec();
        self.request_missing(device);
        self.rebuild_groups(device);
    }

    /// Uploads the textures that have finished loading and swaps them into the bind
    /// groups; returns at once when none has.
    pub fn poll(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) {
        let done = self.loading.ready();
        self.swap_in(device, queue, done);
    }

    /// Waits for every texture still loading, then swaps them in: for offscreen
    /// renders, whose frames must not depend on how fast the workers were.
    pub fn wait_for_assets(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) {
        let done = self.loading.wait_all();
        self.swap_in(device, queue, done);
    }

    /// Whether textures are still loading.
    pub fn is_loading(&self) -> bool {
        !self.loading.is_empty()
    }

    fn request_missing(&mut self, device: &wgpu::Device) {
        let max_size = device.limits().max_texture_dimension_2d;
        for m in &self.materials {
            for (slot, path) in m.maps.slots() {
                let Some(path) = path else { continue };
                let key = (path.clone(), slot_format(slot).0);
                if self.cache.contains_key(&key) || self.loading.is_waiting(&key) {
                    continue;
                }
                self.loading_since.get_or_insert_with(Instant::now);
                let (file, space) = (self.assets.join(path), key.1);
                self.loading
                    .submit(&self.workers, key, path.clone(), move || {
                        texture::load_or_fallback(&file, space, max_size)
                    });
            }
        }
    }

    /// Uploads finished loads (a failed or panicked one as the checker, for its own
    /// slot only) and rebuilds the bind groups if any arrived.
    fn swap_in(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        done: Vec<Done<TextureKey, (MipChain, TextureLoad)>>,
    ) {
        if done.is_empty() {
            return;
        }
        for ((path, space), result) in done {
            let file = self.assets.join(&path);
            let (chain, load) = result.unwrap_or_else(|why| texture::fallback(&file, space, why));
            let view = texture::upload(device, queue, &chain, space, &path);
            self.cache.insert((path, space), view);
            self.loads.push(load);
        }
        // Arrival order depends on the workers; the report's order must not.
        self.loads.sort_by(|a, b| a.path.cmp(&b.path));
        if self.loading.is_empty()
            && let Some(since) = self.loading_since.take()
        {
            self.load_ms += since.elapsed().as_secs_f64() * 1e3;
        }
        self.rebuild_groups(device);
    }

    fn rebuild_groups(&mut self, device: &wgpu::Device) {
        self.texture_groups = self
            .materials
            .iter()
            .map(|m| self.texture_group(device, m))
            .collect();
    }

    fn texture_group(&self, device: &wgpu::Device, m: &MaterialDesc) -> wgpu::BindGroup {
        let views = m.maps.slots().map(|(slot, path)| {
            path.and_then(|p| self.cache.get(&(p.clone(), slot_format(slot).0)))
                .unwrap_or(&self.defaults[slot as usize])
        });
        let mut entries: Vec<wgpu::BindGroupEntry> = views
            .zip(MapSlot::ALL)
            .map(|(view, slot)| wgpu::BindGroupEntry {
                binding: slot as u32,
                resource: wgpu::BindingResource::TextureView(view),
            })
            .collect();
        entries.push(wgpu::BindGroupEntry {
            binding: SAMPLER_BINDING,
            resource: wgpu::BindingResource::Sampler(&self.sampler),
        });
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&m.name),
            layout: &self.texture_layout,
            entries: &entries,
        })
    }

    /// Whether material `id` is known (and so [`MaterialBindings::bind`] draws it).
    pub fn has(&self, id: MaterialId) -> bool {
        (id.0 as usize) < self.texture_groups.len()
    }

    /// Binds material `id`'s uniform (group 1) and maps (group 2); false if unknown.
    pub fn bind(&self, pass: &mut wgpu::RenderPass<'_>, id: MaterialId) -> bool {
        let Some(maps) = self.texture_groups.get(id.0 as usize) else {
            return false;
        };
        let offset = id.0 * std::mem::size_of::<GpuMaterial>() as u32;
        pass.set_bind_group(1, &self.uniform_group, &[offset]);
        pass.set_bind_group(2, maps, &[]);
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn material_entries_fill_the_dynamic_offset_alignment() {
        assert_eq!(std::mem::size_of::<GpuMaterial>(), 256);
        let m = GpuMaterial::new(&MaterialDesc::flat("x", glam::Vec3::ONE).with_vertex_colors());
        assert_eq!(m.emissive_flags[3], 1.0, "vertex-colour flag packed");
        let tiles =
            MaterialDesc::flat("t", glam::Vec3::ONE).with_maps("textures/tiles", Some(2.0), 0.05);
        let g = GpuMaterial::new(&tiles);
        assert_eq!(
            g.maps,
            [2.0, 0.05, 31.0, 0.0],
            "all five maps, 2 m per repeat"
        );
    }

    #[test]
    fn slots_bind_in_the_shaders_order() {
        // Slot i is binding i of group 2 and bit 1 << i in the shader: one list for both.
        // The composed shader: the declarations may live in any of its parts.
        let mesh = crate::render::shaders::builtin("mesh.wgsl").expect("mesh.wgsl composes");
        let shader = mesh.text.as_str();
        for slot in MapSlot::ALL {
            let binding = format!(
                "@group(2) @binding({}) var {}_map:",
                slot as u32,
                slot.name()
            );
            assert!(shader.contains(&binding), "{binding}");
        }
        let sampler = format!("@group(2) @binding({SAMPLER_BINDING}) var map_sampler:");
        assert!(shader.contains(&sampler), "{sampler}");
        let mut height_only = MaterialDesc::flat("h", glam::Vec3::ONE);
        height_only.maps.height = Some("h.png".into());
        assert_eq!(
            GpuMaterial::new(&height_only).maps[2],
            8.0,
            "the shader's has_map(8u)"
        );
    }
}
