//! The skybox pass: a cubemap drawn behind everything at the far plane, in HDR.

use std::path::Path;

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use super::{DEPTH_FORMAT, Encode, FrameInputs, FrameResources, Gpu, HDR_FORMAT, Pass};
use crate::render::extract::CameraView;
use crate::render::texture::{self, ColorSpace, TextureLoad};
use crate::render::util;

/// Face files in wgpu's layer order: +X, −X, +Y, −Y, +Z, −Z.
pub const FACES: [&str; 6] = ["px", "nx", "py", "ny", "pz", "nz"];

/// Radiance scale of sky texels: with `1 − exp(−x)` tone mapping at exposure 1, a texel
/// of value c shows as about c when scaled by ≈1.6 in the mid-tones the sky uses.
pub const SKY_RADIANCE: f32 = 1.6;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct SkyUniform {
    inv_view_proj: [[f32; 4]; 4],
    params: [f32; 4],
}

/// Pipeline, cubemap and uniform of the sky.
pub struct SkyboxPass {
    pipeline: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    group: wgpu::BindGroup,
    /// How the six faces loaded.
    pub loads: Vec<TextureLoad>,
}

/// Loads the six faces of `dir` (missing or mismatched faces become checkers of the
/// first face's size) and uploads them as one cube texture.
fn load_cubemap(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    dir: &Path,
) -> (wgpu::TextureView, Vec<TextureLoad>) {
    let mut faces: Vec<_> = FACES
        .iter()
        .map(|f| texture::load_or_fallback(&dir.join(format!("{f}.png")), ColorSpace::Srgb))
        .collect();
    let size = faces[0].0.width.max(faces[0].0.height);
    for (chain, load) in &mut faces {
        if chain.width != size || chain.height != size {
            let why = format!(
                "{}: face is {}x{}, expected {size}x{size}",
                load.path, chain.width, chain.height
            );
            log::warn!("skybox {why}; using the checker");
            let checker = image::imageops::resize(
                &texture::checker(),
                size,
                size,
                image::imageops::FilterType::Nearest,
            );
            *chain = texture::build_mips(checker, ColorSpace::Srgb);
            load.fallback = Some(why);
        }
    }
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("skybox"),
        size: wgpu::Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 6,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: ColorSpace::Srgb.format(),
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (layer, (chain, _)) in faces.iter().enumerate() {
        texture::write_level(
            queue,
            &texture,
            0,
            layer as u32,
            size,
            size,
            &chain.levels[0],
        );
    }
    let view = texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::Cube),
        ..Default::default()
    });
    (view, faces.into_iter().map(|(_, load)| load).collect())
}

impl SkyboxPass {
    /// Builds the pipeline and loads the cubemap from `dir`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, dir: &Path) -> Self {
        let shader = util::shader(
            device,
            "skybox.wgsl",
            include_str!("../../../shaders/skybox.wgsl"),
        );
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("skybox layout"),
            entries: &[
                util::uniform_entry(0, false, wgpu::ShaderStages::FRAGMENT),
                util::texture_entry(1, wgpu::TextureViewDimension::Cube, true),
                util::sampler_entry(2),
            ],
        });
        let pipeline = util::fullscreen_pipeline(
            device,
            &util::Fullscreen {
                label: "skybox",
                shader: &shader,
                entry_points: ("vs_sky", "fs_sky"),
                layout: &layout,
                format: HDR_FORMAT,
                depth: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(false),
                    // Cleared depth is 0 (far); the sky at 0 passes only where it still is.
                    depth_compare: Some(wgpu::CompareFunction::GreaterEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                blend: None,
            },
        );
        let uniform = util::writable_buffer(
            device,
            "skybox uniform",
            std::mem::size_of::<SkyUniform>(),
            wgpu::BufferUsages::UNIFORM,
        );
        let (view, loads) = load_cubemap(device, queue, dir);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("skybox sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("skybox group"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
            ],
        });
        Self {
            pipeline,
            uniform,
            group,
            loads,
        }
    }
}

impl Pass for SkyboxPass {
    fn name(&self) -> &'static str {
        "sky"
    }

    fn enabled(&self, inputs: &FrameInputs<'_>) -> bool {
        inputs.scene.skybox
    }

    /// Writes this frame's camera rotation and projection.
    fn prepare(&mut self, gpu: &Gpu<'_>, frame: &FrameResources, inputs: &FrameInputs<'_>) {
        let at_origin = CameraView {
            position: Vec3::ZERO,
            ..inputs.scene.camera
        };
        let inv: Mat4 =
            crate::render::extract::view_projection(&at_origin, frame.aspect()).inverse();
        let uniform = SkyUniform {
            inv_view_proj: inv.to_cols_array_2d(),
            params: [SKY_RADIANCE, 0.0, 0.0, 0.0],
        };
        gpu.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
    }

    /// Draws the sky where the scene pass left the far plane (depth is loaded).
    fn encode(&mut self, ctx: &mut Encode<'_>, _inputs: &FrameInputs<'_>) {
        let frame = ctx.frame;
        let depth = wgpu::RenderPassDepthStencilAttachment {
            view: &frame.depth.view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        };
        let color = super::color_attachment(&frame.hdr.view, None);
        let mut pass = ctx.render_pass("sky pass", color, Some(depth), (true, true));
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.group, &[]);
        pass.draw(0..3, 0..1);
    }
}
