//! The forward pass: lit, instanced meshes into the HDR target.

mod draw;
mod pipelines;

use bytemuck::{Pod, Zeroable};

use super::cloud_shadow::ShadowArea;
use super::{Encode, FrameResources, Gpu, Pass, PassInputs};
use std::ops::Range;

use crate::render::clusters;
use crate::render::culling::{CullStats, Frustum, WorldBox, visible_runs};
use crate::render::extract::{self, RenderScene};
use crate::render::scene_gpu::SceneGpu;
use crate::render::util;
pub use pipelines::{MeshPipelines, MeshVariant};

/// Colour behind everything when the skybox is off: a clear daytime blue (linear HDR).
pub const CLEAR_COLOR: wgpu::Color = wgpu::Color {
    r: 0.32,
    g: 0.52,
    b: 0.86,
    a: 1.0,
};

/// Per-frame uniform: camera and light count.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    camera_pos: [f32; 4],
    counts: [u32; 4],
    /// Cloud shadow map: centre x, z, 1 / extent, 1 when in use.
    shadow: [f32; 4],
    /// The sun's slope for projecting onto y = 0: sun.x / sun.y, sun.z / sun.y.
    sun_slope: [f32; 4],
    /// Lights every pixel computes, 1 when cluster lists are used (the light-count
    /// view is a pipeline constant, see `MeshVariant`).
    light_mode: [u32; 4],
    /// Tiles across, tiles down, depth slices.
    cluster_dims: [u32; 4],
    /// Framebuffer size, depth where slice 1 starts, slices per unit of ln(depth).
    cluster_params: [f32; 4],
    /// Unit view direction.
    view_forward: [f32; 4],
}

/// Counts of what a frame drew.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DrawStats {
    /// Draw calls issued by the scene pass.
    pub draw_calls: u32,
    /// Triangles the scene pass submitted (instances × triangles per mesh).
    pub triangles: u64,
    /// The scene pass's instances drawn and culled, and the triangles culled.
    pub scene: CullStats,
    /// The same summed over every shadow map layer drawn this frame.
    pub shadows: CullStats,
}

/// Pipelines and buffers of the forward pass.
pub struct MeshPass {
    pipelines: MeshPipelines,
    /// Frames the pipelines have been more general than needed (see
    /// [`MeshVariant::settle`]).
    calm_frames: u32,
    /// What the pipelines are built from, kept to rebuild them (another variant, a
    /// reloaded shader).
    pipeline_layout: wgpu::PipelineLayout,
    /// The prepass's layout: the frame group alone.
    depth_layout: wgpu::PipelineLayout,
    shader: wgpu::ShaderModule,
    frame_layout: wgpu::BindGroupLayout,
    frame_buffer: wgpu::Buffer,
    frame_group: wgpu::BindGroup,
    /// The [`SceneGpu::generation`] the frame group was built for.
    bound: u64,
    /// The cloud shadow map (sampled for the sun) and its sampler.
    shadow_map: wgpu::TextureView,
    shadow_sampler: wgpu::Sampler,
    /// This frame's camera view: the visible runs of instances, and where each batch's
    /// runs start in them (one more entry than batches).
    runs: Vec<Range<u32>>,
    batch_runs: Vec<usize>,
    /// What the last encoded frame drew.
    pub stats: DrawStats,
}

impl MeshPass {
    /// Builds the pipelines (depth, plain, vertex-coloured, textured) for `data`'s
    /// materials, reading the cloud shadow map `shadow_map`.
    pub fn new(device: &wgpu::Device, data: &SceneGpu, shadow_map: &wgpu::TextureView) -> Self {
        let materials = &data.materials;
        let shader = crate::render::shaders::builtin_module(device, "mesh.wgsl");
        let cluster_entry = wgpu::BindGroupLayoutEntry {
            binding: 4,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Uint,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("frame layout"),
            entries: &[
                util::uniform_entry(0, false, wgpu::ShaderStages::VERTEX_FRAGMENT),
                util::texture_entry(1, wgpu::TextureViewDimension::D2, false),
                util::texture_entry(2, wgpu::TextureViewDimension::D2, true),
                util::sampler_entry(3),
                cluster_entry,
                wgpu::BindGroupLayoutEntry {
                    binding: 5,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2Array,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 6,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
                util::uniform_entry(7, false, wgpu::ShaderStages::FRAGMENT),
                util::uniform_entry(8, false, wgpu::ShaderStages::FRAGMENT),
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mesh pipeline layout"),
            bind_group_layouts: &[
                Some(&frame_layout),
                Some(&materials.uniform_layout),
                Some(&materials.texture_layout),
            ],
            immediate_size: 0,
        });
        let depth_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mesh depth prepass layout"),
            bind_group_layouts: &[Some(&frame_layout)],
            immediate_size: 0,
        });
        let layouts = (&layout, &depth_layout);
        let pipelines = MeshPipelines::new(device, layouts, &shader, MeshVariant::default());
        let frame_buffer = util::writable_buffer(
            device,
            "frame uniform",
            std::mem::size_of::<FrameUniform>(),
            wgpu::BufferUsages::UNIFORM,
        );
        let shadow_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("cloud shadow sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let shadow = (shadow_map, &shadow_sampler);
        let frame_group = Self::frame_group(device, &frame_layout, (&frame_buffer, data), shadow);
        Self {
            pipelines,
            calm_frames: 0,
            pipeline_layout: layout,
            depth_layout,
            shader,
            frame_layout,
            frame_buffer,
            frame_group,
            bound: data.generation,
            shadow_map: shadow_map.clone(),
            shadow_sampler,
            stats: DrawStats::default(),
            runs: Vec::new(),
            batch_runs: Vec::new(),
        }
    }

    fn frame_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        (frame, data): (&wgpu::Buffer, &SceneGpu),
        (shadow_map, shadow_sampler): (&wgpu::TextureView, &wgpu::Sampler),
    ) -> wgpu::BindGroup {
        let (lights, clusters) = (&data.lights, &data.clusters);
        let maps = data.shadow_maps.bindings();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame group"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(lights.view()),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::TextureView(shadow_map),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::Sampler(shadow_sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(clusters.view()),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::TextureView(&maps.maps),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: wgpu::BindingResource::Sampler(&maps.sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 7,
                    resource: maps.uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 8,
                    resource: lights.uniform().as_entire_binding(),
                },
            ],
        })
    }

    /// Builds the frame group again for `data`'s current textures and buffers.
    fn rebind(&mut self, device: &wgpu::Device, data: &SceneGpu) {
        let shadow = (&self.shadow_map, &self.shadow_sampler);
        let buffers = (&self.frame_buffer, data);
        self.frame_group = Self::frame_group(device, &self.frame_layout, buffers, shadow);
        self.bound = data.generation;
    }

    /// Finds the runs of instances the camera sees, batch by batch (every instance with
    /// culling off).
    fn cull(&mut self, scene: &RenderScene, boxes: &[WorldBox], view_proj: glam::Mat4) {
        let frustum = scene.frustum_culling.then(|| Frustum::from_clip(view_proj));
        self.runs.clear();
        self.batch_runs.clear();
        for batch in &scene.batches {
            self.batch_runs.push(self.runs.len());
            let range = batch.first_instance..batch.first_instance + batch.count;
            visible_runs(boxes, range, frustum.as_ref(), &mut self.runs);
        }
        self.batch_runs.push(self.runs.len());
    }

    /// The runs of batch `index` the camera sees this frame.
    fn runs_of(&self, index: usize) -> &[Range<u32>] {
        match (self.batch_runs.get(index), self.batch_runs.get(index + 1)) {
            (Some(&start), Some(&end)) => &self.runs[start..end],
            _ => &[],
        }
    }

    /// The frame's uniform: camera, light counts and modes, the cloud shadow and the
    /// cluster grid of the last build.
    fn frame_uniform(
        &self,
        frame: &FrameResources,
        scene: &RenderScene,
        view_proj: glam::Mat4,
        data: &SceneGpu,
    ) -> FrameUniform {
        let (clustered, view) = (data.clustered, &data.view);
        let area = ShadowArea::of(scene);
        let sun = scene.clouds.params.sun_dir;
        let slope = [
            (sun.x / sun.y.max(0.01)) as f32,
            (sun.z / sun.y.max(0.01)) as f32,
        ];
        let order = data.lights.order();
        let sun_slot = scene.sun_index.filter(|_| area.enabled);
        let sun_slot = sun_slot.and_then(|i| order.slot_of(i));
        // Lists over their budget are empty: every light is computed then.
        let lists = data.clusters.lists();
        let use_lists = clustered && !lists.overflowed();
        let slicing = lists.slicing();
        FrameUniform {
            view_proj: view_proj.to_cols_array_2d(),
            camera_pos: scene.camera.position.extend(1.0).to_array(),
            counts: [
                data.lights.count(),
                scene.toggles,
                scene.parallax_steps,
                sun_slot.unwrap_or(u32::MAX),
            ],
            shadow: [
                area.centre[0],
                area.centre[1],
                area.inv_extent,
                f32::from(u8::from(area.enabled)),
            ],
            sun_slope: [slope[0], slope[1], 0.0, 0.0],
            light_mode: [order.globals(), u32::from(use_lists), 0, 0],
            cluster_dims: [clusters::TILES_X, clusters::TILES_Y, clusters::SLICES, 0],
            cluster_params: [
                frame.size.0 as f32,
                frame.size.1 as f32,
                slicing.first,
                slicing.scale,
            ],
            view_forward: view.forward.extend(0.0).to_array(),
        }
    }

    /// Recompiles the pipelines when the frame needs another variant (a debug view
    /// turned on or off). A shader that cannot be compiled for it (a reloaded one
    /// without the constants) keeps the pipelines it has, and says why once.
    fn specialise(&mut self, device: &wgpu::Device, variant: MeshVariant) {
        if variant == self.pipelines.variant {
            return;
        }
        let (layouts, shader) = ((&self.pipeline_layout, &self.depth_layout), &self.shader);
        match crate::render::shaders::build(device, "mesh.wgsl", || {
            MeshPipelines::new(device, layouts, shader, variant)
        }) {
            Ok(pipelines) => self.pipelines = pipelines,
            Err(e) => {
                log::warn!("cannot specialise the mesh shader for {variant:?}: {e}");
                self.pipelines.variant = variant;
            }
        }
    }
}

impl Pass for MeshPass {
    fn name(&self) -> &'static str {
        "scene"
    }

    /// Writes the camera's uniform, rebinds what [`SceneGpu`] replaced, culls the
    /// instances to the view and picks the pipelines' variant.
    fn prepare(&mut self, gpu: &Gpu<'_>, frame: &FrameResources, inputs: &PassInputs<'_>) {
        let (device, queue, scene, data) = (gpu.device, gpu.queue, inputs.scene, inputs.data);
        if data.generation != self.bound {
            self.rebind(device, data);
        }
        let view_proj = extract::view_projection(&scene.camera, frame.aspect());
        let uniform = self.frame_uniform(frame, scene, view_proj, data);
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&uniform));
        self.cull(scene, &data.instances.boxes, view_proj);
        let variant = self
            .pipelines
            .variant
            .settle(MeshVariant::of(scene), &mut self.calm_frames);
        self.specialise(device, variant);
    }

    fn encode(&mut self, ctx: &mut Encode<'_>, inputs: &PassInputs<'_>) {
        let frame = ctx.frame;
        // As built: lit pipelines made for a prepass draw nothing without one.
        let prepass = self.pipelines.prepass;
        let depth = |load| wgpu::RenderPassDepthStencilAttachment {
            view: &frame.depth.view,
            depth_ops: Some(wgpu::Operations {
                load,
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        };
        // Reversed-Z: clear to the far plane, which is 0; kept for later passes.
        let clear = wgpu::LoadOp::Clear(0.0);
        if prepass {
            let mut pass =
                ctx.render_pass_into("depth prepass", &[], Some(depth(clear)), (true, false));
            self.draw_depth(&mut pass, inputs);
        }
        let load = if prepass { wgpu::LoadOp::Load } else { clear };
        let color = super::color_attachment(&frame.hdr.view, Some(CLEAR_COLOR));
        let mut pass = ctx.render_pass("scene pass", color, Some(depth(load)), (!prepass, true));
        self.stats = self.draw(&mut pass, inputs);
    }

    fn reload_shader(
        &mut self,
        device: &wgpu::Device,
        shader: &super::NewShader<'_>,
    ) -> Result<bool, crate::render::shaders::ShaderError> {
        if shader.name != "mesh.wgsl" {
            return Ok(false);
        }
        let layouts = (&self.pipeline_layout, &self.depth_layout);
        let variant = self.pipelines.variant;
        self.pipelines = crate::render::shaders::build(device, shader.shown_as, || {
            MeshPipelines::new(device, layouts, shader.module, variant)
        })?;
        self.shader = shader.module.clone();
        Ok(true)
    }
}
