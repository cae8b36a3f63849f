//! The forward pass: lit, instanced meshes into the HDR target.

mod draw;
mod pipelines;

use bytemuck::{Pod, Zeroable};

use super::cloud_shadow::ShadowArea;
use super::shadow_layers::CasterSpan;
use super::shadows::{CasterDraw, ShadowBindings};
use super::{Encode, FrameInputs, FrameResources, Gpu, Pass};
use std::ops::Range;
use std::sync::Arc;

use crate::render::clusters::{self, ClusterBuffer, ClusterView};
use crate::render::culling::{CullStats, Frustum, WorldBox, visible_runs};
use crate::render::extract::{self, InstanceRaw, RenderScene};
use crate::render::lights::LightBuffer;
use crate::render::materials::MaterialBindings;
use crate::render::meshes::MeshCache;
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
    /// Material uniforms and maps.
    pub materials: MaterialBindings,
    instance_buffer: wgpu::Buffer,
    instance_capacity: usize,
    meshes: MeshCache,
    /// The lights every pipeline reads.
    pub lights: LightBuffer,
    /// Which bounded lights each cluster of the view lists.
    pub clusters: ClusterBuffer,
    /// The cloud shadow map (sampled for the sun) and its sampler.
    shadow_map: wgpu::TextureView,
    shadow_sampler: wgpu::Sampler,
    /// The shadow maps, their comparison sampler and uniform.
    shadow_maps: ShadowBindings,
    /// Instance data writes so far (tests check static scenes are not re-sent).
    pub instance_uploads: u64,
    /// Every instance's world box, for culling (this pass's and the shadow maps').
    boxes: Arc<Vec<WorldBox>>,
    /// The instances as uploaded (the shadow pass tells by them whether a spot light's
    /// casters changed).
    instance_data: Arc<Vec<InstanceRaw>>,
    /// This frame's camera view: the visible runs of instances, and where each batch's
    /// runs start in them (one more entry than batches).
    runs: Vec<Range<u32>>,
    batch_runs: Vec<usize>,
    /// What the last encoded frame drew.
    pub stats: DrawStats,
}

impl MeshPass {
    /// Builds the three pipelines (plain, vertex-coloured, textured) and empty buffers;
    /// meshes are built on `meshes`' workers.
    pub fn new(
        device: &wgpu::Device,
        (materials, meshes): (MaterialBindings, MeshCache),
        (shadow_map, shadow_maps): (&wgpu::TextureView, &ShadowBindings),
    ) -> Self {
        let lights = LightBuffer::new(device, 16);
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
        let clusters = ClusterBuffer::new(device);
        let shadow = (shadow_map, &shadow_sampler, shadow_maps);
        let buffers = (&frame_buffer, &lights, &clusters);
        let frame_group = Self::frame_group(device, &frame_layout, buffers, shadow);
        Self {
            pipelines,
            calm_frames: 0,
            pipeline_layout: layout,
            depth_layout,
            shader,
            frame_layout,
            frame_buffer,
            frame_group,
            materials,
            instance_buffer: util::writable_buffer(
                device,
                "instances",
                0,
                wgpu::BufferUsages::VERTEX,
            ),
            instance_capacity: 0,
            meshes,
            lights,
            clusters,
            shadow_map: shadow_map.clone(),
            shadow_sampler,
            shadow_maps: shadow_maps.clone(),
            instance_uploads: 0,
            stats: DrawStats::default(),
            boxes: Arc::default(),
            instance_data: Arc::default(),
            runs: Vec::new(),
            batch_runs: Vec::new(),
        }
    }

    fn frame_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        (frame, lights, clusters): (&wgpu::Buffer, &LightBuffer, &ClusterBuffer),
        (shadow_map, shadow_sampler, maps): (&wgpu::TextureView, &wgpu::Sampler, &ShadowBindings),
    ) -> wgpu::BindGroup {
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

    fn rebind(&mut self, device: &wgpu::Device) {
        let shadow = (&self.shadow_map, &self.shadow_sampler, &self.shadow_maps);
        let buffers = (&self.frame_buffer, &self.lights, &self.clusters);
        self.frame_group = Self::frame_group(device, &self.frame_layout, buffers, shadow);
    }

    /// Binds new shadow maps (the shadow pass resized them).
    pub fn set_shadow_maps(&mut self, device: &wgpu::Device, maps: &ShadowBindings) {
        self.shadow_maps = maps.clone();
        self.rebind(device);
    }

    /// Finds the runs of instances the camera sees, batch by batch (every instance with
    /// culling off).
    fn cull(&mut self, scene: &RenderScene, view_proj: glam::Mat4) {
        let frustum = scene.frustum_culling.then(|| Frustum::from_clip(view_proj));
        self.runs.clear();
        self.batch_runs.clear();
        for batch in &scene.batches {
            self.batch_runs.push(self.runs.len());
            let range = batch.first_instance..batch.first_instance + batch.count;
            visible_runs(&self.boxes, range, frustum.as_ref(), &mut self.runs);
        }
        self.batch_runs.push(self.runs.len());
    }

    /// Every instance's world box (the shadow pass culls its views with them) and the
    /// instances themselves.
    pub fn culling_data(&self) -> (Arc<Vec<WorldBox>>, Arc<Vec<InstanceRaw>>) {
        (Arc::clone(&self.boxes), Arc::clone(&self.instance_data))
    }

    /// The runs of batch `index` the camera sees this frame.
    fn runs_of(&self, index: usize) -> &[Range<u32>] {
        match (self.batch_runs.get(index), self.batch_runs.get(index + 1)) {
            (Some(&start), Some(&end)) => &self.runs[start..end],
            _ => &[],
        }
    }

    /// The batches that cast shadows, as draws of their meshes' positions, and the
    /// instance buffer they index (meshes still loading are left out, as here).
    pub fn caster_draws(&self, scene: &RenderScene) -> (Vec<CasterDraw>, wgpu::Buffer) {
        let draws = scene
            .batches
            .iter()
            .filter(|b| b.casts_shadow)
            .filter_map(|b| {
                let mesh = self.meshes.get(b.shape)?;
                Some(CasterDraw {
                    positions: mesh.positions.clone(),
                    indices: mesh.indices.clone(),
                    index_count: mesh.index_count,
                    span: CasterSpan {
                        shape: b.shape,
                        triangles: mesh.index_count / 3,
                        instances: b.first_instance..b.first_instance + b.count,
                    },
                })
            })
            .collect();
        (draws, self.instance_buffer.clone())
    }

    /// Waits for the textures and meshes still loading and swaps them in, so the next
    /// frame draws everything the scene asked for (offscreen renders; the window never
    /// calls it).
    pub fn wait_for_assets(&mut self, device: &wgpu::Device, queue: &wgpu::Queue) {
        self.materials.wait_for_assets(device, queue);
        self.meshes.wait_for_assets(device);
    }

    /// Whether textures or meshes are still loading.
    pub fn is_loading(&self) -> bool {
        self.materials.is_loading() || self.meshes.is_loading()
    }

    fn upload_instances(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        instances: &[InstanceRaw],
    ) {
        if instances.len() > self.instance_capacity {
            self.instance_capacity = instances.len().next_power_of_two();
            self.instance_buffer = util::writable_buffer(
                device,
                "instances",
                self.instance_capacity * std::mem::size_of::<InstanceRaw>(),
                wgpu::BufferUsages::VERTEX,
            );
        }
        if !instances.is_empty() {
            queue.write_buffer(&self.instance_buffer, 0, bytemuck::cast_slice(instances));
            self.instance_uploads += 1;
        }
    }

    /// The frame's uniform: camera, light counts and modes, the cloud shadow and the
    /// cluster grid of the last build.
    fn frame_uniform(
        &self,
        frame: &FrameResources,
        scene: &RenderScene,
        view: &ClusterView,
        clustered: bool,
    ) -> FrameUniform {
        let view_proj = extract::view_projection(&scene.camera, frame.aspect());
        let area = ShadowArea::of(scene);
        let sun = scene.clouds.params.sun_dir;
        let slope = [
            (sun.x / sun.y.max(0.01)) as f32,
            (sun.z / sun.y.max(0.01)) as f32,
        ];
        let order = self.lights.order();
        let sun_slot = scene.sun_index.filter(|_| area.enabled);
        let sun_slot = sun_slot.and_then(|i| order.slot_of(i));
        // Lists over their budget are empty: every light is computed then.
        let lists = self.clusters.lists();
        let use_lists = clustered && !lists.overflowed();
        let slicing = lists.slicing();
        FrameUniform {
            view_proj: view_proj.to_cols_array_2d(),
            camera_pos: scene.camera.position.extend(1.0).to_array(),
            counts: [
                self.lights.count(),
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

    /// Uploads what changed: camera always, lights/materials/instances on change,
    /// textures and meshes the workers have finished; asks for meshes the first time a
    /// batch needs them. Never waits for a load.
    fn prepare(&mut self, gpu: &Gpu<'_>, frame: &FrameResources, inputs: &FrameInputs<'_>) {
        let (device, queue, scene) = (gpu.device, gpu.queue, inputs.scene);
        self.materials.poll(device, queue);
        self.meshes.poll(device);
        let mut rebind = self
            .lights
            .upload(device, queue, &scene.lights, scene.lights_changed);
        let view = ClusterView::new(&scene.camera, frame.aspect());
        let clustered = scene.clustered && !self.lights.order().bounds().is_empty();
        if clustered {
            let order = self.lights.order();
            rebind |= self
                .clusters
                .update((device, queue), &view, order, scene.lights_changed);
        } else {
            self.clusters.invalidate();
        }
        if rebind {
            self.rebind(device);
        }
        let uniform = self.frame_uniform(frame, scene, &view, clustered);
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&uniform));
        if scene.materials_changed {
            self.materials.upload(device, queue, &scene.materials);
        }
        if scene.instances_changed {
            self.upload_instances(device, queue, &scene.instances);
            self.boxes = Arc::new(WorldBox::all(&scene.batches, &scene.instances));
            self.instance_data = Arc::new(scene.instances.clone());
        }
        let view_proj = extract::view_projection(&scene.camera, frame.aspect());
        self.cull(scene, view_proj);
        for batch in &scene.batches {
            self.meshes.ensure(device, batch.shape, batch.kind);
        }
        let variant = self
            .pipelines
            .variant
            .settle(MeshVariant::of(scene), &mut self.calm_frames);
        self.specialise(device, variant);
    }

    fn encode(&mut self, ctx: &mut Encode<'_>, inputs: &FrameInputs<'_>) {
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
            self.draw_depth(&mut pass, inputs.scene);
        }
        let load = if prepass { wgpu::LoadOp::Load } else { clear };
        let color = super::color_attachment(&frame.hdr.view, Some(CLEAR_COLOR));
        let mut pass = ctx.render_pass("scene pass", color, Some(depth(load)), (!prepass, true));
        self.stats = self.draw(&mut pass, inputs.scene);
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
