//! The shipped parallax march run on the GPU for chosen rays: `parallax_uv` is cut out
//! of `shaders/mesh.wgsl` as composed (its part `mesh/parallax.wgsl`) as it is and
//! called from a compute shader, so the bench measures the code the mesh pass runs,
//! not a copy of it.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use crate::render::texture::{self, ColorSpace, MipChain};
use crate::render::{Gpu, GpuError};

/// The mesh shader as the mesh pass composes it, whose `parallax_uv` is measured.
fn mesh_shader() -> Result<String, String> {
    crate::render::shaders::builtin("mesh.wgsl")
        .map(|composed| composed.text)
        .map_err(|e| e.to_string())
}

/// What the march functions read besides their arguments, with the names they use, and
/// the entry point that marches each ray with the layer count its pixel's UV derivatives
/// give (as the mesh pass does) but samples with zero derivatives, so at level 0, the
/// level the f64 reference filters.
const HARNESS: &str = r"
struct Frame { counts: vec4<u32> };
struct Material { maps: vec4<f32> };
struct Ray { uv: vec2<f32>, dx: vec2<f32>, view: vec4<f32>, dy: vec2<f32>, pad: vec2<f32> };
@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> material: Material;
@group(0) @binding(2) var height_map: texture_2d<f32>;
@group(0) @binding(3) var map_sampler: sampler;
@group(0) @binding(4) var<storage, read> rays: array<Ray>;
@group(0) @binding(5) var<storage, read_write> hits: array<vec2<f32>>;

@compute @workgroup_size(64)
fn march(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= arrayLength(&rays) {
        return;
    }
    let ray = rays[id.x];
    let steps = parallax_layers(ray.view.xyz, ray.dx, ray.dy);
    hits[id.x] = parallax_uv(ray.uv, ray.view.xyz, vec2<f32>(0.0), vec2<f32>(0.0), steps);
}
";

/// One ray for the march: where it enters (texture repeats), the UV's change to the
/// next pixel across and down (zero: no screen limit on the layers) and the unit
/// tangent-space view vector (x along +u, y along −v, z out of the surface).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct MarchRay {
    /// Entry point, texture repeats.
    pub uv: [f32; 2],
    /// UV change one pixel to the right.
    pub dx: [f32; 2],
    /// View vector, `w` unused.
    pub view: [f32; 4],
    /// UV change one pixel down.
    pub dy: [f32; 2],
    /// Pads the struct to its 16-byte alignment.
    pub _pad: [f32; 2],
}

/// The functions of `shaders/mesh.wgsl` the harness runs, in the order they are needed.
const MARCH_FUNCTIONS: [&str; 3] = ["parallax_slope", "parallax_layers", "parallax_uv"];

/// The harness with the shipped march functions, or which one mesh.wgsl lacks.
fn harness_source() -> Result<String, String> {
    let mesh = mesh_shader()?;
    let mut source = HARNESS.to_string();
    for name in MARCH_FUNCTIONS {
        let function = function_text(&mesh, name)
            .ok_or_else(|| format!("shaders/mesh.wgsl has no fn {name}"))?;
        source.push('\n');
        source.push_str(function);
        source.push('\n');
    }
    Ok(source)
}

/// The text of `fn name(…) { … }` in `source`: from its signature to the `}` that
/// closes it at the start of a line (how mesh.wgsl, formatted, ends a function).
pub fn function_text<'a>(source: &'a str, name: &str) -> Option<&'a str> {
    let start = source.find(&format!("fn {name}("))?;
    let end = source[start..].find("\n}")? + start + 2;
    Some(&source[start..end])
}

/// The compute pipeline around the shipped `parallax_uv` and the height map it samples.
pub struct ParallaxMarch {
    pipeline: wgpu::ComputePipeline,
    height: wgpu::TextureView,
    sampler: wgpu::Sampler,
}

impl ParallaxMarch {
    /// Builds the harness around mesh.wgsl's `parallax_uv`, sampling `height`.
    pub fn new(gpu: &Gpu, height: &MipChain) -> Result<Self, GpuError> {
        let source = harness_source().map_err(GpuError::Rejected)?;
        let pipeline = gpu.scoped("the parallax march harness", || {
            let module = gpu
                .device
                .create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some("parallax march"),
                    source: wgpu::ShaderSource::Wgsl(source.into()),
                });
            gpu.device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("parallax march"),
                    layout: None,
                    module: &module,
                    entry_point: Some("march"),
                    compilation_options: Default::default(),
                    cache: None,
                })
        })?;
        Ok(Self {
            pipeline,
            height: texture::upload(
                &gpu.device,
                &gpu.queue,
                height,
                ColorSpace::Linear,
                "height",
            ),
            sampler: texture::material_sampler(&gpu.device, false),
        })
    }

    /// Runs the march for every ray with at most `steps` layers and relief
    /// `parallax_depth` deep; returns where each ray stopped (texture repeats).
    pub fn run(
        &self,
        gpu: &Gpu,
        rays: &[MarchRay],
        steps: u32,
        parallax_depth: f32,
    ) -> Result<Vec<[f32; 2]>, GpuError> {
        let device = &gpu.device;
        let init = |label: &str, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let frame = init(
            "march frame",
            bytemuck::bytes_of(&[0u32, 0, steps, 0]),
            wgpu::BufferUsages::UNIFORM,
        );
        let material = init(
            "march material",
            bytemuck::bytes_of(&[0.0f32, parallax_depth, 0.0, 0.0]),
            wgpu::BufferUsages::UNIFORM,
        );
        let ray_buffer = init(
            "march rays",
            bytemuck::cast_slice(rays),
            wgpu::BufferUsages::STORAGE,
        );
        let size = (rays.len().max(1) * 8) as u64;
        let hits = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("march hits"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("march readback"),
            size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("march"),
            layout: &self.pipeline.get_bind_group_layout(0),
            entries: &[
                entry(0, frame.as_entire_binding()),
                entry(1, material.as_entire_binding()),
                entry(2, wgpu::BindingResource::TextureView(&self.height)),
                entry(3, wgpu::BindingResource::Sampler(&self.sampler)),
                entry(4, ray_buffer.as_entire_binding()),
                entry(5, hits.as_entire_binding()),
            ],
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups((rays.len() as u32).div_ceil(64), 1, 1);
        }
        encoder.copy_buffer_to_buffer(&hits, 0, &readback, 0, size);
        gpu.queue.submit([encoder.finish()]);
        read_back(gpu, &readback, rays.len())
    }
}

fn entry(binding: u32, resource: wgpu::BindingResource<'_>) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry { binding, resource }
}

/// Maps `buffer` and reads `count` vec2<f32>s from it.
fn read_back(gpu: &Gpu, buffer: &wgpu::Buffer, count: usize) -> Result<Vec<[f32; 2]>, GpuError> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| drop(tx.send(r)));
    let lost = |e: String| GpuError::Device(format!("reading the march back: {e}"));
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| lost(e.to_string()))?;
    gpu.errors.check()?;
    rx.recv()
        .map_err(|e| lost(e.to_string()))?
        .map_err(|e| lost(e.to_string()))?;
    let view = buffer
        .get_mapped_range(..)
        .map_err(|e| lost(format!("{e:?}")))?;
    let floats: &[f32] = bytemuck::cast_slice(&view);
    Ok(floats
        .chunks_exact(2)
        .take(count)
        .map(|p| [p[0], p[1]])
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_harness_around_the_shipped_function_validates() {
        // Parsed and validated with naga as the GPU would get it, so an edit to
        // mesh.wgsl that the harness no longer fits fails here, not in the bench.
        let mesh = mesh_shader().expect("mesh.wgsl composes");
        for name in MARCH_FUNCTIONS {
            let function = function_text(&mesh, name).expect("in mesh.wgsl");
            assert!(function.starts_with(&format!("fn {name}(")) && function.ends_with("\n}"));
        }
        let source = harness_source().expect("the functions");
        let module = naga::front::wgsl::parse_str(&source).unwrap_or_else(|e| panic!("{e}"));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{e:?}"));
        assert_eq!(std::mem::size_of::<MarchRay>(), 48, "the WGSL Ray's size");
    }
}
