//! Tone mapping: HDR scene colour → the output format, `1 − exp(−hdr · exposure)`.

use bytemuck::{Pod, Zeroable};

use super::util;

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Params {
    exposure: f32,
    encode_srgb: u32,
    _pad: [f32; 2],
}

/// The fullscreen tonemap pipeline for one output format.
pub struct TonemapPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    group: wgpu::BindGroup,
    encode_srgb: bool,
}

impl TonemapPass {
    /// Builds the pipeline writing to `output_format`, reading `hdr`.
    pub fn new(
        device: &wgpu::Device,
        output_format: wgpu::TextureFormat,
        hdr: &wgpu::TextureView,
    ) -> Self {
        let shader = util::shader(
            device,
            "tonemap.wgsl",
            include_str!("../../shaders/tonemap.wgsl"),
        );
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tonemap layout"),
            entries: &[
                util::texture_entry(0, wgpu::TextureViewDimension::D2, false),
                util::uniform_entry(1, false, wgpu::ShaderStages::FRAGMENT),
            ],
        });
        let pipeline = util::fullscreen_pipeline(
            device,
            &util::Fullscreen {
                label: "tonemap",
                shader: &shader,
                entry_points: ("vs_fullscreen", "fs_tonemap"),
                layout: &layout,
                format: output_format,
                depth: None,
            },
        );
        let params = util::writable_buffer(
            device,
            "tonemap params",
            std::mem::size_of::<Params>(),
            wgpu::BufferUsages::UNIFORM,
        );
        let group = Self::group(device, &layout, hdr, &params);
        Self {
            pipeline,
            layout,
            params,
            group,
            encode_srgb: !output_format.is_srgb(),
        }
    }

    fn group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        hdr: &wgpu::TextureView,
        params: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap group"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(hdr),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: params.as_entire_binding(),
                },
            ],
        })
    }

    /// Rebinds to a new HDR target (after a resize).
    pub fn set_input(&mut self, device: &wgpu::Device, hdr: &wgpu::TextureView) {
        self.group = Self::group(device, &self.layout, hdr, &self.params);
    }

    /// Writes this frame's exposure (negative or NaN exposure draws black).
    pub fn prepare(&self, queue: &wgpu::Queue, exposure: f32) {
        let exposure = if exposure.is_finite() {
            exposure.max(0.0)
        } else {
            0.0
        };
        let params = Params {
            exposure,
            encode_srgb: self.encode_srgb as u32,
            _pad: [0.0; 2],
        };
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
    }

    /// Draws the fullscreen triangle into `output`.
    pub fn draw(&self, encoder: &mut wgpu::CommandEncoder, output: &wgpu::TextureView) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("tonemap pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: output,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.group, &[]);
        pass.draw(0..3, 0..1);
    }
}
