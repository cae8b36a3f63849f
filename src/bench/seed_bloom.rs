//! The seed's bloom, kept only as the benchmark's baseline: a bright pass, then
//! ping-pong 9-tap Gaussian blurs at full resolution, then an additive composite
//! (`shaders/seed_bloom.wgsl`).

use bytemuck::{Pod, Zeroable};

use crate::render::passes::{FrameResources, HDR_FORMAT, Target, color_attachment};
use crate::render::timing::GpuTimer;
use crate::render::util;

/// Variance along one axis of one blur pass: 2 · Σ wᵢ · i² over the seed's weights.
pub const PASS_VARIANCE: f64 =
    2.0 * (0.194_594_6 * 1.0 + 0.121_621_6 * 4.0 + 0.054_054 * 9.0 + 0.016_216 * 16.0);

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
    threshold: f32,
    knee: f32,
    horizontal: u32,
    _pad: u32,
}

/// Pipelines, two full-size ping-pong targets and their bind groups.
pub struct SeedBloom {
    bright: wgpu::RenderPipeline,
    blur: wgpu::RenderPipeline,
    composite: wgpu::RenderPipeline,
    targets: [Target; 2],
    /// Reads the HDR image (bright pass).
    from_hdr: wgpu::BindGroup,
    /// `blur[i]` reads target i (horizontally for 0, vertically for 1).
    blur_groups: [wgpu::BindGroup; 2],
    /// Kept with the groups that read them.
    _params: [wgpu::Buffer; 2],
}

impl SeedBloom {
    /// Builds the baseline for `frame`'s size with the given bright-pass curve.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &FrameResources,
        threshold: f32,
        knee: f32,
    ) -> Self {
        let shader = crate::render::shaders::builtin_module(device, "seed_bloom.wgsl");
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("seed bloom layout"),
            entries: &[
                util::texture_entry(0, wgpu::TextureViewDimension::D2, false),
                util::uniform_entry(1, false, wgpu::ShaderStages::FRAGMENT),
            ],
        });
        let pipeline = |entry, blend| {
            util::fullscreen_pipeline(
                device,
                &util::Fullscreen {
                    label: "seed bloom",
                    shader: &shader,
                    entry_points: ("vs_fullscreen", entry),
                    layout: &layout,
                    format: HDR_FORMAT,
                    depth: None,
                    blend,
                    constants: &[],
                },
            )
        };
        let additive = wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent::REPLACE,
        };
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let targets =
            [0, 1].map(|_| Target::new(device, "seed bloom target", frame.size, HDR_FORMAT, usage));
        let params = [1u32, 0].map(|horizontal| {
            let buffer = util::writable_buffer(
                device,
                "seed bloom params",
                std::mem::size_of::<Params>(),
                wgpu::BufferUsages::UNIFORM,
            );
            let p = Params {
                threshold,
                knee,
                horizontal,
                _pad: 0,
            };
            queue.write_buffer(&buffer, 0, bytemuck::bytes_of(&p));
            buffer
        });
        let group = |view: &wgpu::TextureView, params: &wgpu::Buffer| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("seed bloom group"),
                layout: &layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: params.as_entire_binding(),
                    },
                ],
            })
        };
        Self {
            bright: pipeline("fs_bright", None),
            blur: pipeline("fs_blur", None),
            composite: pipeline("fs_composite", Some(additive)),
            from_hdr: group(&frame.hdr.view, &params[0]),
            blur_groups: [
                group(&targets[0].view, &params[0]),
                group(&targets[1].view, &params[1]),
            ],
            targets,
            _params: params,
        }
    }

    /// Records the bright pass, `passes` blurs and the composite onto `frame.hdr`,
    /// timed in `timer` slot `slot` if given.
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        passes: u32,
        mut timer: Option<(&mut GpuTimer, usize)>,
    ) {
        let mut draw = |target: &wgpu::TextureView,
                        pipeline: &wgpu::RenderPipeline,
                        group: &wgpu::BindGroup,
                        clear: bool,
                        times: (bool, bool)| {
            let timestamp_writes = match timer.as_mut() {
                Some((t, slot)) => t.writes(*slot, times.0, times.1),
                None => None,
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("seed bloom"),
                color_attachments: &[Some(color_attachment(
                    target,
                    clear.then_some(wgpu::Color::TRANSPARENT),
                ))],
                depth_stencil_attachment: None,
                timestamp_writes,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.draw(0..3, 0..1);
        };
        draw(
            &self.targets[0].view,
            &self.bright,
            &self.from_hdr,
            true,
            (true, false),
        );
        for i in 0..passes as usize {
            // Pass i reads target i % 2 and writes the other, horizontal on even passes.
            let (read, write) = (i % 2, 1 - i % 2);
            draw(
                &self.targets[write].view,
                &self.blur,
                &self.blur_groups[read],
                true,
                (false, false),
            );
        }
        let last = passes as usize % 2;
        draw(
            &frame.hdr.view,
            &self.composite,
            &self.blur_groups[last],
            false,
            (false, true),
        );
    }
}
