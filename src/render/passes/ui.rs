//! The egui overlay: drawn last, over the tone-mapped output, with `shaders/ui.wgsl`.
//!
//! egui-wgpu keeps the textures (the font atlas, images) and their bind groups; this pass
//! draws the triangles itself. egui-wgpu's shader picks hardware or software texture
//! filtering by a uniform, and a CPU rasterizer runs both sides of that branch under a
//! mask: its software bilinear filter (four loads, integer modulo per tap) made the
//! overlay pass cost 37–40 ms at 1280×720 with the panel and the HUD on llvmpipe, against
//! 6–7 ms for the hardware path alone, which is all `ui.wgsl` has.

use std::ops::Range;

use super::{Encode, FrameResources, Gpu, NewShader, Pass, PassInputs};
use crate::render::shaders::{self, ShaderError};
use crate::render::util;

/// What the UI produced this frame, ready to draw.
#[derive(Default)]
pub struct UiFrame {
    /// Tessellated shapes, in points.
    pub primitives: Vec<egui::ClippedPrimitive>,
    /// Font and image textures to create, update or free.
    pub textures: egui::TexturesDelta,
    /// Physical pixels per point (the window's scale factor).
    pub pixels_per_point: f32,
}

/// Bytes of one `egui::epaint::Vertex`: position, UV (2 × f32 each) and a packed colour.
const VERTEX_BYTES: u64 = 20;

/// One egui mesh: its texture, clip rectangle and slice of the shared buffers.
struct Draw {
    texture: egui::TextureId,
    /// `x, y, width, height` in physical pixels, inside the target and not empty.
    scissor: [u32; 4],
    indices: Range<u32>,
    base_vertex: i32,
}

/// The overlay's pipeline, buffers and this frame's draws; egui-wgpu's renderer only
/// as the store of egui's textures.
pub struct UiPass {
    textures: egui_wgpu::Renderer,
    /// Freed only after the frame that last drew them was submitted.
    to_free: Vec<egui::TextureId>,
    pipeline: wgpu::RenderPipeline,
    shader: wgpu::ShaderModule,
    format: wgpu::TextureFormat,
    screen: wgpu::Buffer,
    screen_group: wgpu::BindGroup,
    /// The same entries as egui-wgpu's texture layout: wgpu deduplicates equal layouts,
    /// so its texture bind groups fit this pipeline.
    texture_layout: wgpu::BindGroupLayout,
    screen_layout: wgpu::BindGroupLayout,
    vertices: GrowingBuffer,
    indices: GrowingBuffer,
    /// Bytes gathered for this frame's two uploads, kept to reuse their allocation.
    staging: (Vec<u8>, Vec<u8>),
    draws: Vec<Draw>,
    /// A mesh named a texture egui-wgpu does not have (warned once, then skipped).
    warned_missing: bool,
}

impl UiPass {
    /// A pass for `output_format`, a format without sRGB encoding (egui blends in gamma
    /// space, as its colours are specified).
    pub fn new(device: &wgpu::Device, output_format: wgpu::TextureFormat) -> Self {
        let shader = shaders::builtin_module(device, "ui.wgsl");
        let screen_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ui screen layout"),
            entries: &[util::uniform_entry(0, false, wgpu::ShaderStages::VERTEX)],
        });
        let texture_layout = texture_layout(device);
        let pipeline = Self::pipeline(
            device,
            &shader,
            [&screen_layout, &texture_layout],
            output_format,
        );
        let screen = util::writable_buffer(device, "ui screen", 16, wgpu::BufferUsages::UNIFORM);
        let screen_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("ui screen group"),
            layout: &screen_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: screen.as_entire_binding(),
            }],
        });
        Self {
            textures: egui_wgpu::Renderer::new(
                device,
                output_format,
                egui_wgpu::RendererOptions::default(),
            ),
            to_free: Vec::new(),
            pipeline,
            shader,
            format: output_format,
            screen,
            screen_group,
            texture_layout,
            screen_layout,
            vertices: GrowingBuffer::new("ui vertices", wgpu::BufferUsages::VERTEX),
            indices: GrowingBuffer::new("ui indices", wgpu::BufferUsages::INDEX),
            staging: (Vec::new(), Vec::new()),
            draws: Vec::new(),
            warned_missing: false,
        }
    }

    fn pipeline(
        device: &wgpu::Device,
        shader: &wgpu::ShaderModule,
        [screen, texture]: [&wgpu::BindGroupLayout; 2],
        format: wgpu::TextureFormat,
    ) -> wgpu::RenderPipeline {
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ui"),
            bind_group_layouts: &[Some(screen), Some(texture)],
            immediate_size: 0,
        });
        // Premultiplied colour; alpha accumulates coverage, as egui-wgpu blends it.
        let blend = wgpu::BlendState {
            color: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                operation: wgpu::BlendOperation::Add,
            },
            alpha: wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::OneMinusDstAlpha,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Add,
            },
        };
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("ui"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: shader,
                entry_point: Some("vs_ui"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: VERTEX_BYTES,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![
                        0 => Float32x2, 1 => Float32x2, 2 => Uint32
                    ],
                })],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: shader,
                entry_point: Some("fs_ui"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(blend),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Turns this frame's meshes into draws (after those `draws` holds, none once
    /// `prepare` cleared it) and gathers their vertices and indices.
    fn gather(&mut self, ui: &UiFrame, size: (u32, u32)) {
        let (vertices, indices) = (&mut self.staging.0, &mut self.staging.1);
        vertices.clear();
        indices.clear();
        for primitive in &ui.primitives {
            let egui::epaint::Primitive::Mesh(mesh) = &primitive.primitive else {
                // Paint callbacks are egui-wgpu's; the overlay makes none.
                continue;
            };
            let Some(scissor) = scissor(primitive.clip_rect, pixels_per_point(ui), size) else {
                continue;
            };
            if mesh.indices.is_empty() {
                continue;
            }
            let first = (indices.len() / 4) as u32;
            let base_vertex = (vertices.len() as u64 / VERTEX_BYTES) as i32;
            vertices.extend_from_slice(bytemuck::cast_slice(&mesh.vertices));
            indices.extend_from_slice(bytemuck::cast_slice(&mesh.indices));
            self.draws.push(Draw {
                texture: mesh.texture_id,
                scissor,
                indices: first..first + mesh.indices.len() as u32,
                base_vertex,
            });
        }
    }
}

/// The frame's scale, physical pixels per point; a zero, negative or NaN one (a broken
/// window event) draws at 0.1 rather than dividing by it.
fn pixels_per_point(ui: &UiFrame) -> f32 {
    ui.pixels_per_point.max(0.1)
}

/// egui-wgpu's texture bind group layout, entry for entry.
fn texture_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let flags = wgpu::BindGroupLayoutEntry {
        binding: 2,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: wgpu::BufferSize::new(16),
        },
        count: None,
    };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("ui texture layout"),
        entries: &[
            util::texture_entry(0, wgpu::TextureViewDimension::D2, true),
            util::sampler_entry(1),
            flags,
        ],
    })
}

/// The clip rectangle `clip` (points) in physical pixels of a `size` target: edges
/// rounded to the nearest pixel, clamped to the target; `None` when nothing is left
/// (including a NaN rectangle, whose edges round to 0).
fn scissor(clip: egui::Rect, pixels_per_point: f32, size: (u32, u32)) -> Option<[u32; 4]> {
    let edge = |points: f32, limit: u32| ((points * pixels_per_point).round() as u32).min(limit);
    let (x0, y0) = (edge(clip.min.x, size.0), edge(clip.min.y, size.1));
    let (x1, y1) = (edge(clip.max.x, size.0), edge(clip.max.y, size.1));
    (x1 > x0 && y1 > y0).then_some([x0, y0, x1 - x0, y1 - y0])
}

/// A GPU buffer rebuilt at the next power of two when a frame needs more.
struct GrowingBuffer {
    label: &'static str,
    usage: wgpu::BufferUsages,
    buffer: Option<wgpu::Buffer>,
}

impl GrowingBuffer {
    fn new(label: &'static str, usage: wgpu::BufferUsages) -> Self {
        Self {
            label,
            usage,
            buffer: None,
        }
    }

    /// Writes `bytes` (a multiple of 4 long) at the start, growing the buffer first.
    fn write(&mut self, gpu: &Gpu<'_>, bytes: &[u8]) {
        let needed = (bytes.len() as u64).next_power_of_two().max(1 << 16);
        if self
            .buffer
            .as_ref()
            .is_none_or(|b| b.size() < bytes.len() as u64)
        {
            self.buffer = Some(util::writable_buffer(
                gpu.device,
                self.label,
                needed as usize,
                self.usage,
            ));
        }
        if let Some(buffer) = &self.buffer {
            gpu.queue.write_buffer(buffer, 0, bytes);
        }
    }
}

impl Pass for UiPass {
    fn name(&self) -> &'static str {
        "ui"
    }

    fn enabled(&self, inputs: &PassInputs<'_>) -> bool {
        inputs.ui.is_some_and(|ui| !ui.primitives.is_empty())
    }

    /// Frees last frame's released textures (that frame has been submitted), uploads
    /// this frame's new ones, then its vertices, indices and screen size.
    fn prepare(&mut self, gpu: &Gpu<'_>, frame: &FrameResources, inputs: &PassInputs<'_>) {
        for id in self.to_free.drain(..) {
            self.textures.free_texture(&id);
        }
        self.draws.clear();
        let Some(ui) = inputs.ui else {
            return;
        };
        for (id, deltas) in &ui.textures.set {
            for delta in deltas {
                self.textures
                    .update_texture(gpu.device, gpu.queue, *id, delta);
            }
        }
        self.to_free.extend(ui.textures.free.iter().copied());
        self.gather(ui, frame.size);
        if self.draws.is_empty() {
            return;
        }
        let points_per_pixel = 1.0 / pixels_per_point(ui);
        let screen = [
            frame.size.0 as f32 * points_per_pixel,
            frame.size.1 as f32 * points_per_pixel,
            0.0,
            0.0,
        ];
        gpu.queue
            .write_buffer(&self.screen, 0, bytemuck::cast_slice(&screen));
        self.vertices.write(gpu, &self.staging.0);
        self.indices.write(gpu, &self.staging.1);
    }

    fn encode(&mut self, ctx: &mut Encode<'_>, _inputs: &PassInputs<'_>) {
        let (Some(vertices), Some(indices)) = (&self.vertices.buffer, &self.indices.buffer) else {
            return;
        };
        let output = ctx.output;
        let color = super::color_attachment(&output.view, None);
        let mut pass = ctx.render_pass("ui pass", color, None, (true, true));
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.screen_group, &[]);
        pass.set_vertex_buffer(0, vertices.slice(..));
        pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
        for draw in &self.draws {
            let Some(texture) = self.textures.texture(&draw.texture) else {
                if !self.warned_missing {
                    log::warn!(
                        "the overlay drew with an unknown texture {:?}",
                        draw.texture
                    );
                    self.warned_missing = true;
                }
                continue;
            };
            let [x, y, w, h] = draw.scissor;
            pass.set_scissor_rect(x, y, w, h);
            pass.set_bind_group(1, &texture.bind_group, &[]);
            pass.draw_indexed(draw.indices.clone(), draw.base_vertex, 0..1);
        }
    }

    fn reload_shader(
        &mut self,
        device: &wgpu::Device,
        shader: &NewShader<'_>,
    ) -> Result<bool, ShaderError> {
        if shader.name != "ui.wgsl" {
            return Ok(false);
        }
        self.pipeline = shaders::build(device, shader.shown_as, || {
            Self::pipeline(
                device,
                shader.module,
                [&self.screen_layout, &self.texture_layout],
                self.format,
            )
        })?;
        self.shader = shader.module.clone();
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x0: f32, y0: f32, x1: f32, y1: f32) -> egui::Rect {
        egui::Rect::from_min_max(egui::pos2(x0, y0), egui::pos2(x1, y1))
    }

    #[test]
    fn scissor_rounds_to_pixels_and_clamps_to_the_target() {
        assert_eq!(
            scissor(rect(10.2, 20.6, 30.5, 40.4), 1.0, (100, 100)),
            Some([10, 21, 21, 19])
        );
        // Two pixels per point.
        assert_eq!(
            scissor(rect(10.0, 5.0, 20.0, 15.0), 2.0, (100, 100)),
            Some([20, 10, 20, 20])
        );
        // egui's "everything" clip rectangle is infinite.
        assert_eq!(
            scissor(egui::Rect::EVERYTHING, 1.0, (64, 36)),
            Some([0, 0, 64, 36])
        );
    }

    #[test]
    fn scissor_drops_rectangles_with_nothing_on_screen() {
        for clip in [
            rect(200.0, 0.0, 300.0, 50.0),
            rect(-50.0, -50.0, -1.0, 10.0),
            rect(10.0, 10.0, 10.2, 30.0),
            egui::Rect::NOTHING,
            rect(f32::NAN, 0.0, f32::NAN, 10.0),
        ] {
            assert_eq!(scissor(clip, 1.0, (100, 100)), None, "{clip:?}");
        }
    }
}
