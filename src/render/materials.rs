//! Materials on the GPU: one uniform entry each (dynamic offset) and one bind group of
//! texture maps each, with 1×1 stand-ins for the maps a material lacks.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use bytemuck::{Pod, Zeroable};

use super::texture::{self, ColorSpace, TextureLoad};
use super::util;
use crate::game::{MaterialDesc, MaterialId};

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

/// Bits of [`GpuMaterial::maps`]`[2]`, one per map kind.
pub const MAP_BITS: [u32; 5] = [1, 2, 4, 8, 16];

impl GpuMaterial {
    /// Packs a material.
    pub fn new(m: &MaterialDesc) -> Self {
        let present = [
            &m.maps.diffuse,
            &m.maps.specular,
            &m.maps.normal,
            &m.maps.height,
            &m.maps.ao,
        ];
        let bits = present
            .iter()
            .zip(MAP_BITS)
            .filter(|(p, _)| p.is_some())
            .map(|(_, b)| b)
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

/// The colour space each map slot is sampled in, in binding order.
const SLOTS: [ColorSpace; 5] = [
    ColorSpace::Srgb,
    ColorSpace::Linear,
    ColorSpace::Normal,
    ColorSpace::Linear,
    ColorSpace::Linear,
];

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
    cache: HashMap<(String, ColorSpace), wgpu::TextureView>,
    defaults: [wgpu::TextureView; 5],
    sampler: wgpu::Sampler,
    assets: PathBuf,
    /// Every texture loaded so far: time and fallbacks (for `--report`).
    pub loads: Vec<TextureLoad>,
    /// Wall time spent loading them (decode, mips and upload), ms.
    pub load_ms: f64,
}

fn uniform_buffer(device: &wgpu::Device, entries: usize) -> wgpu::Buffer {
    let size = entries.max(1) * std::mem::size_of::<GpuMaterial>();
    util::writable_buffer(device, "materials", size, wgpu::BufferUsages::UNIFORM)
}

impl MaterialBindings {
    /// Creates layouts, the stand-in maps and the sampler; textures load from `assets`.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        anisotropic: bool,
        assets: &Path,
    ) -> Self {
        let uniform_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material layout"),
            entries: &[util::uniform_entry(
                0,
                true,
                wgpu::ShaderStages::VERTEX_FRAGMENT,
            )],
        });
        let mut entries: Vec<wgpu::BindGroupLayoutEntry> = (0..5)
            .map(|binding| util::texture_entry(binding, wgpu::TextureViewDimension::D2, true))
            .collect();
        entries.push(util::sampler_entry(5));
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material maps layout"),
            entries: &entries,
        });
        // What a missing map means: white albedo and mask, a flat normal, full height.
        let defaults = [
            texture::solid(device, queue, [255; 4], ColorSpace::Srgb),
            texture::solid(device, queue, [255; 4], ColorSpace::Linear),
            texture::solid(device, queue, [128, 128, 255, 255], ColorSpace::Normal),
            texture::solid(device, queue, [255; 4], ColorSpace::Linear),
            texture::solid(device, queue, [255; 4], ColorSpace::Linear),
        ];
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

    /// Writes every material and builds its maps' bind group, loading new textures
    /// (decoded on two threads; failures fall back to the checker).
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
        self.load_missing(device, queue, materials);
        self.texture_groups = materials
            .iter()
            .map(|m| self.texture_group(device, m))
            .collect();
    }

    fn slots(m: &MaterialDesc) -> [&Option<String>; 5] {
        [
            &m.maps.diffuse,
            &m.maps.specular,
            &m.maps.normal,
            &m.maps.height,
            &m.maps.ao,
        ]
    }

    fn load_missing(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        materials: &[MaterialDesc],
    ) {
        let start = std::time::Instant::now();
        let mut wanted: Vec<(String, ColorSpace)> = Vec::new();
        for m in materials {
            for (path, space) in Self::slots(m).into_iter().zip(SLOTS) {
                if let Some(path) = path {
                    let key = (path.clone(), space);
                    if !self.cache.contains_key(&key) && !wanted.contains(&key) {
                        wanted.push(key);
                    }
                }
            }
        }
        let assets = self.assets.clone();
        let max_size = device.limits().max_texture_dimension_2d;
        let decoded = decode_all(&wanted, |path, space| {
            texture::load_or_fallback(&assets.join(path), space, max_size)
        });
        // One result per wanted slot, in order (see `decode_all`): nothing can shift.
        for ((path, space), result) in wanted.into_iter().zip(decoded) {
            let (chain, load) =
                result.unwrap_or_else(|why| texture::fallback(&assets.join(&path), space, why));
            let view = texture::upload(device, queue, &chain, space, &path);
            self.cache.insert((path, space), view);
            self.loads.push(load);
        }
        self.load_ms += start.elapsed().as_secs_f64() * 1e3;
    }

    fn texture_group(&self, device: &wgpu::Device, m: &MaterialDesc) -> wgpu::BindGroup {
        let views: Vec<&wgpu::TextureView> = Self::slots(m)
            .into_iter()
            .zip(SLOTS)
            .enumerate()
            .map(|(i, (path, space))| {
                path.as_ref()
                    .and_then(|p| self.cache.get(&(p.clone(), space)))
                    .unwrap_or(&self.defaults[i])
            })
            .collect();
        let mut entries: Vec<wgpu::BindGroupEntry> = views
            .iter()
            .enumerate()
            .map(|(i, view)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: wgpu::BindingResource::TextureView(view),
            })
            .collect();
        entries.push(wgpu::BindGroupEntry {
            binding: 5,
            resource: wgpu::BindingResource::Sampler(&self.sampler),
        });
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(&m.name),
            layout: &self.texture_layout,
            entries: &entries,
        })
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

/// Runs `load` for every wanted texture on two threads and returns one result per
/// slot, in `wanted`'s order: a load that panics (or a thread that dies) is that
/// slot's error, never a missing entry that would shift the others onto the wrong
/// materials.
fn decode_all<T: Send>(
    wanted: &[(String, ColorSpace)],
    load: impl Fn(&str, ColorSpace) -> T + Sync,
) -> Vec<Result<T, String>> {
    let one = |(path, space): &(String, ColorSpace)| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| load(path, *space)))
            .map_err(|panic| format!("{path}: decoding it panicked ({})", panic_text(&*panic)))
    };
    let one = &one;
    std::thread::scope(|scope| {
        let half = wanted.len().div_ceil(2).max(1);
        let workers: Vec<_> = wanted
            .chunks(half)
            .map(|chunk| {
                (
                    chunk,
                    scope.spawn(move || chunk.iter().map(one).collect::<Vec<_>>()),
                )
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|(chunk, worker)| {
                worker.join().unwrap_or_else(|_| {
                    let lost = |(path, _): &(String, ColorSpace)| {
                        Err(format!("{path}: the decoding thread stopped"))
                    };
                    chunk.iter().map(lost).collect()
                })
            })
            .collect()
    })
}

/// The message of a caught panic, when it has one.
fn panic_text(panic: &(dyn std::any::Any + Send)) -> &str {
    panic
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| panic.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("no message")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panicking_decode_fails_its_own_slot_only() {
        let wanted: Vec<(String, ColorSpace)> = ["a", "b", "c", "d", "e"]
            .iter()
            .map(|p| (p.to_string(), ColorSpace::Linear))
            .collect();
        // "b" panics: before, its whole thread's results vanished and the zip gave
        // "a" and "b" the textures of "d" and "e".
        let results = decode_all(&wanted, |path, _| {
            assert_ne!(path, "b", "a decoder bug");
            path.to_uppercase()
        });
        assert_eq!(results.len(), wanted.len(), "one result per slot");
        assert_eq!(results[0], Ok("A".to_string()));
        let err = results[1].clone().unwrap_err();
        assert!(err.contains("b:") && err.contains("a decoder bug"), "{err}");
        assert_eq!(
            results[2..],
            [Ok("C".into()), Ok("D".into()), Ok("E".into())]
        );
        assert!(decode_all(&[], |_, _| 0).is_empty());
    }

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
}
