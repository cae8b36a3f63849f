//! The level editor's selection (`shaders/selection.wgsl`): the selected meshes
//! outlined in orange with a light tint over their visible pixels, and in edit mode a
//! small disc for every light without a mesh, ringed when selected.
//!
//! Drawn over the tone-mapped output, as editors draw their overlays: the orange is the
//! same at any exposure or tone curve and bloom never smears it. The selected meshes
//! are drawn into a mask first, depth-tested against the scene's depth, so only their
//! visible parts are marked: a selection behind a wall is not shown at all. The outline
//! is the mask's edge widened in screen space (uniform width for any shape, Blender's
//! way), run only over the selection's screen rectangle. With nothing selected and edit
//! mode off the pass is disabled and costs nothing.

use bytemuck::{Pod, Zeroable};

use super::{DEPTH_FORMAT, Encode, FrameResources, Gpu, NewShader, Pass, PassInputs, Target};
use crate::render::culling::{WorldBox, screen_rect};
use crate::render::extract::{self, InstanceRaw};
use crate::render::shaders::{self, ShaderError};
use crate::render::util;

/// Outline and tint colour, sRGB-encoded: the orange Blender and Godot outline a
/// selection in.
pub const OUTLINE_COLOR: [f32; 3] = [1.0, 0.5, 0.0];
/// Opacity of the tint over the selection's visible pixels (0: none, 1: flat orange).
pub const TINT_OPACITY: f32 = 0.15;
/// Format of the selection mask: 1 where a selected mesh is seen.
const MASK_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R8Unorm;

/// The outline's width in pixels for an output `height` pixels tall: 2 up to 720
/// lines, then growing with the height so it reads the same on a 4K screen (at most 4,
/// the shader's search reach).
pub fn outline_width(height: u32) -> f32 {
    (height as f32 / 360.0).clamp(2.0, 4.0)
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct SelectionUniform {
    view_proj: [[f32; 4]; 4],
    camera_pos: [f32; 4],
    right: [f32; 4],
    up: [f32; 4],
    color: [f32; 4],
    params: [f32; 4],
}

/// One light marker as the shader reads it.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct MarkerRaw {
    /// Position, and 1 when selected.
    center_selected: [f32; 4],
    /// Linear colour.
    color: [f32; 4],
}

/// A vertex buffer written every frame the pass runs, grown when too small.
struct Stream {
    buffer: wgpu::Buffer,
    capacity: usize,
    label: &'static str,
}

impl Stream {
    fn new(device: &wgpu::Device, label: &'static str) -> Self {
        Self {
            buffer: util::writable_buffer(device, label, 0, wgpu::BufferUsages::VERTEX),
            capacity: 0,
            label,
        }
    }

    fn write<T: Pod>(&mut self, gpu: &Gpu<'_>, data: &[T]) {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        if bytes.len() > self.capacity {
            self.capacity = bytes.len().next_power_of_two();
            let usage = wgpu::BufferUsages::VERTEX;
            self.buffer = util::writable_buffer(gpu.device, self.label, self.capacity, usage);
        }
        if !bytes.is_empty() {
            gpu.queue.write_buffer(&self.buffer, 0, bytes);
        }
    }
}

/// The pass's three pipelines, built together from one module.
struct Pipelines {
    mask: wgpu::RenderPipeline,
    outline: wgpu::RenderPipeline,
    marker: wgpu::RenderPipeline,
}

/// The bind group layouts: the uniform alone (the mask pass writes the mask, so it
/// cannot bind it), and the uniform with the mask.
struct Layouts {
    uniform: wgpu::BindGroupLayout,
    full: wgpu::BindGroupLayout,
}

/// Reads the scene's depth with `compare`; never writes it.
fn depth_test(compare: wgpu::CompareFunction) -> Option<wgpu::DepthStencilState> {
    Some(wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(false),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: Default::default(),
    })
}

impl Pipelines {
    fn new(
        device: &wgpu::Device,
        layouts: &Layouts,
        shader: &wgpu::ShaderModule,
        format: wgpu::TextureFormat,
    ) -> Self {
        let outline = util::fullscreen_pipeline(
            device,
            &util::Fullscreen {
                label: "selection outline",
                shader,
                entry_points: ("vs_fullscreen", "fs_outline"),
                layout: &layouts.full,
                format,
                // The outline lies outside the mesh, over whatever is there.
                depth: depth_test(wgpu::CompareFunction::Always),
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                constants: &[],
            },
        );
        Self {
            mask: Self::mask(device, &layouts.uniform, shader),
            outline,
            marker: Self::marker(device, &layouts.full, shader, format),
        }
    }

    fn layout(device: &wgpu::Device, group: &wgpu::BindGroupLayout) -> wgpu::PipelineLayout {
        device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("selection"),
            bind_group_layouts: &[Some(group)],
            immediate_size: 0,
        })
    }

    /// The selected meshes into the mask, as the scene pass draws them: positions and
    /// the model matrix, back faces culled, depth ≥ the scene's (reversed-Z).
    fn mask(
        device: &wgpu::Device,
        group: &wgpu::BindGroupLayout,
        shader: &wgpu::ShaderModule,
    ) -> wgpu::RenderPipeline {
        let [positions, instances] = crate::render::scene_gpu::POSITION_AND_MODEL;
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("selection mask"),
            layout: Some(&Self::layout(device, group)),
            vertex: wgpu::VertexState {
                module: shader,
                entry_point: Some("vs_mask"),
                compilation_options: Default::default(),
                buffers: &[Some(positions), Some(instances)],
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: Some(wgpu::Face::Back),
                ..Default::default()
            },
            depth_stencil: depth_test(wgpu::CompareFunction::GreaterEqual),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: shader,
                entry_point: Some("fs_mask"),
                compilation_options: Default::default(),
                targets: &[Some(MASK_FORMAT.into())],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Camera-facing discs, one instance per light marker, depth-tested.
    fn marker(
        device: &wgpu::Device,
        group: &wgpu::BindGroupLayout,
        shader: &wgpu::ShaderModule,
        format: wgpu::TextureFormat,
    ) -> wgpu::RenderPipeline {
        let markers = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<MarkerRaw>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &wgpu::vertex_attr_array![0 => Float32x4, 1 => Float32x4],
        };
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("light markers"),
            layout: Some(&Self::layout(device, group)),
            vertex: wgpu::VertexState {
                module: shader,
                entry_point: Some("vs_marker"),
                compilation_options: Default::default(),
                buffers: &[Some(markers)],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleStrip,
                ..Default::default()
            },
            depth_stencil: depth_test(wgpu::CompareFunction::GreaterEqual),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: shader,
                entry_point: Some("fs_marker"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }
}

/// Pipelines, the mask and this frame's selection.
pub struct SelectionPass {
    format: wgpu::TextureFormat,
    layouts: Layouts,
    pipelines: Pipelines,
    uniform: wgpu::Buffer,
    mask: Target,
    /// The uniform alone, for the mask pass.
    mask_group: wgpu::BindGroup,
    /// The uniform and the mask, for the outline and the markers.
    group: wgpu::BindGroup,
    draws: Stream,
    markers: Stream,
    marker_count: u32,
    /// Where the outline may fall this frame; `None`: no selected mesh on screen.
    scissor: Option<[u32; 4]>,
}

impl SelectionPass {
    /// Builds the pipelines for output in `format` (the output's plain view) and the
    /// mask at `frame`'s size.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat, frame: &FrameResources) -> Self {
        let shader = shaders::builtin_module(device, "selection.wgsl");
        let uniform_entry = util::uniform_entry(0, false, wgpu::ShaderStages::VERTEX_FRAGMENT);
        let layouts = Layouts {
            uniform: device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("selection uniform layout"),
                entries: &[uniform_entry],
            }),
            full: device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("selection layout"),
                entries: &[
                    uniform_entry,
                    util::texture_entry(1, wgpu::TextureViewDimension::D2, false),
                ],
            }),
        };
        let uniform = util::writable_buffer(
            device,
            "selection uniform",
            std::mem::size_of::<SelectionUniform>(),
            wgpu::BufferUsages::UNIFORM,
        );
        let mask = Self::mask_target(device, frame.size);
        let (mask_group, group) = Self::groups(device, &layouts, &uniform, &mask);
        Self {
            pipelines: Pipelines::new(device, &layouts, &shader, format),
            format,
            layouts,
            uniform,
            mask,
            mask_group,
            group,
            draws: Stream::new(device, "selected instances"),
            markers: Stream::new(device, "light markers"),
            marker_count: 0,
            scissor: None,
        }
    }

    fn mask_target(device: &wgpu::Device, size: (u32, u32)) -> Target {
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        Target::new(device, "selection mask", size, MASK_FORMAT, usage)
    }

    fn groups(
        device: &wgpu::Device,
        layouts: &Layouts,
        uniform: &wgpu::Buffer,
        mask: &Target,
    ) -> (wgpu::BindGroup, wgpu::BindGroup) {
        let uniform_entry = wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform.as_entire_binding(),
        };
        let mask_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("selection uniform group"),
            layout: &layouts.uniform,
            entries: std::slice::from_ref(&uniform_entry),
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("selection group"),
            layout: &layouts.full,
            entries: &[
                uniform_entry.clone(),
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&mask.view),
                },
            ],
        });
        (mask_group, group)
    }

    /// The selected meshes into the mask (cleared first); only meshes already built.
    fn draw_mask(&self, pass: &mut wgpu::RenderPass<'_>, inputs: &PassInputs<'_>) {
        pass.set_pipeline(&self.pipelines.mask);
        pass.set_bind_group(0, &self.mask_group, &[]);
        pass.set_vertex_buffer(1, self.draws.buffer.slice(..));
        for (i, draw) in inputs.scene.selection.draws.iter().enumerate() {
            let Some(mesh) = inputs.data.meshes.get(draw.shape) else {
                continue;
            };
            let instance = i as u32;
            pass.set_vertex_buffer(0, mesh.positions.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, instance..instance + 1);
        }
    }
}

/// The scene's depth, loaded and kept.
fn scene_depth(frame: &FrameResources) -> wgpu::RenderPassDepthStencilAttachment<'_> {
    wgpu::RenderPassDepthStencilAttachment {
        view: &frame.depth.view,
        depth_ops: Some(wgpu::Operations {
            load: wgpu::LoadOp::Load,
            store: wgpu::StoreOp::Store,
        }),
        stencil_ops: None,
    }
}

impl Pass for SelectionPass {
    fn name(&self) -> &'static str {
        "selection"
    }

    fn enabled(&self, inputs: &PassInputs<'_>) -> bool {
        !inputs.scene.selection.is_empty()
    }

    fn resize(&mut self, gpu: &Gpu<'_>, frame: &FrameResources) {
        self.mask = Self::mask_target(gpu.device, frame.size);
        let (mask_group, group) =
            Self::groups(gpu.device, &self.layouts, &self.uniform, &self.mask);
        (self.mask_group, self.group) = (mask_group, group);
    }

    /// Writes the camera, the selected instances and the markers, and finds the
    /// outline's rectangle; nothing when there is nothing to draw.
    fn prepare(&mut self, gpu: &Gpu<'_>, frame: &FrameResources, inputs: &PassInputs<'_>) {
        let selection = &inputs.scene.selection;
        if selection.is_empty() {
            return;
        }
        let camera = &inputs.scene.camera;
        let view_proj = extract::view_projection(camera, frame.aspect());
        let (_, right, up) = extract::view_basis(camera);
        let width = outline_width(frame.size.1);
        let [r, g, b] = OUTLINE_COLOR;
        let uniform = SelectionUniform {
            view_proj: view_proj.to_cols_array_2d(),
            camera_pos: camera
                .position
                .extend(extract::selection::MARKER_RADIUS)
                .to_array(),
            right: right.extend(0.0).to_array(),
            up: up.extend(0.0).to_array(),
            color: [r, g, b, TINT_OPACITY],
            params: [width, 0.0, 0.0, 0.0],
        };
        gpu.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
        let instances: Vec<InstanceRaw> = selection.draws.iter().map(|d| d.instance).collect();
        self.draws.write(gpu, &instances);
        let markers: Vec<MarkerRaw> = selection
            .markers
            .iter()
            .map(|m| MarkerRaw {
                center_selected: m
                    .position
                    .extend(f32::from(u8::from(m.selected)))
                    .to_array(),
                color: m.color.extend(1.0).to_array(),
            })
            .collect();
        self.markers.write(gpu, &markers);
        self.marker_count = markers.len() as u32;
        let boxes = selection
            .draws
            .iter()
            .map(|d| WorldBox::of(d.shape, &d.instance));
        self.scissor = screen_rect(view_proj, boxes, frame.size, width + 1.0);
    }

    /// The mask (when a selected mesh is on screen), then the outline and tint over
    /// its rectangle and the markers, over the output.
    fn encode(&mut self, ctx: &mut Encode<'_>, inputs: &PassInputs<'_>) {
        let (frame, output) = (ctx.frame, ctx.output);
        let outline = self.scissor;
        if outline.is_some() {
            let clear = Some(wgpu::Color::TRANSPARENT);
            let color = super::color_attachment(&self.mask.view, clear);
            let depth = Some(scene_depth(frame));
            let mut pass = ctx.render_pass("selection mask", color, depth, (true, false));
            self.draw_mask(&mut pass, inputs);
        }
        let color = super::color_attachment(&output.view, None);
        let depth = Some(scene_depth(frame));
        let times = (outline.is_none(), true);
        let mut pass = ctx.render_pass("selection", color, depth, times);
        pass.set_bind_group(0, &self.group, &[]);
        if let Some([x, y, w, h]) = outline {
            pass.set_scissor_rect(x, y, w, h);
            pass.set_pipeline(&self.pipelines.outline);
            pass.draw(0..3, 0..1);
            pass.set_scissor_rect(0, 0, frame.size.0, frame.size.1);
        }
        if self.marker_count > 0 {
            pass.set_pipeline(&self.pipelines.marker);
            pass.set_vertex_buffer(0, self.markers.buffer.slice(..));
            pass.draw(0..4, 0..self.marker_count);
        }
    }

    fn reload_shader(
        &mut self,
        device: &wgpu::Device,
        shader: &NewShader<'_>,
    ) -> Result<bool, ShaderError> {
        if shader.name != "selection.wgsl" {
            return Ok(false);
        }
        let (layouts, format) = (&self.layouts, self.format);
        self.pipelines = shaders::build(device, shader.shown_as, || {
            Pipelines::new(device, layouts, shader.module, format)
        })?;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_outline_is_two_pixels_to_720_lines_then_grows_to_four() {
        assert_eq!(outline_width(0), 2.0);
        assert_eq!(outline_width(180), 2.0);
        assert_eq!(outline_width(720), 2.0);
        assert_eq!(outline_width(1080), 3.0);
        assert_eq!(outline_width(4320), 4.0);
    }
}
