//! Shadow maps (`shaders/shadow.wgsl`): the depth of every shadow caster as the sun's
//! cascades and the nearest spot lights see it, one layer of a depth array each, read
//! by the scene pass with a comparison sampler. Where the maps look from is planned in
//! prepare (`render::shadow_maps`); the casters are the scene's meshes and instances
//! (`render::scene_gpu`), the same the scene pass draws.

use super::shadow_layers::{CasterSpan, LayerDraws, LayerKey};
use super::{Encode, FrameResources, Gpu, NewShader, Pass, PassInputs};
use crate::render::culling::CullStats;
use crate::render::scene_gpu::SceneGpu;
use crate::render::shaders::ShaderError;
use crate::render::shadow_maps::SHADOW_MAP_FORMAT;
use crate::render::shadows::{MAX_CASCADES, MAX_SPOT_SHADOWS};
use crate::render::util;
/// Bytes between the layers' matrices in their uniform buffer (wgpu's dynamic-offset
/// alignment).
const LAYER_STRIDE: u64 = 256;
/// Most map layers: every cascade and every spot light at once.
const MAX_LAYERS: usize = MAX_CASCADES + MAX_SPOT_SHADOWS;
/// Slope-scaled depth bias, in the rasterizer's units: the depth a texel spans on a
/// sloped face, so a face does not shadow itself between texel centres (acne).
const SLOPE_BIAS: f32 = 1.5;

/// One instanced draw of casters: a mesh's positions and indices, and which instances.
#[derive(Clone)]
pub struct CasterDraw {
    /// Positions, `Float32x3`.
    pub positions: wgpu::Buffer,
    /// `u32` indices.
    pub indices: wgpu::Buffer,
    /// Number of indices.
    pub index_count: u32,
    /// Its mesh and instances, as culling sees them.
    pub span: CasterSpan,
}

/// The pipeline drawing into the maps, each layer's matrix, and what the spot layers
/// hold.
pub struct ShadowPass {
    pipeline: wgpu::RenderPipeline,
    layer_layout: wgpu::BindGroupLayout,
    layer_buffer: wgpu::Buffer,
    layer_group: wgpu::BindGroup,
    /// The maps' [`crate::render::shadow_maps::ShadowMaps::generation`] `kept` is about.
    maps_seen: u64,
    /// What each spot light's layer holds, from the frame that drew it (`None`: nothing
    /// known, draw it).
    kept: Vec<Option<LayerKey>>,
    /// What the layers drew and culled last frame.
    pub stats: CullStats,
}

impl ShadowPass {
    /// The pipeline and the layers' uniform.
    pub fn new(device: &wgpu::Device) -> Self {
        let shader = crate::render::shaders::builtin_module(device, "shadow.wgsl");
        let layer_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow layer layout"),
            entries: &[util::uniform_entry(0, true, wgpu::ShaderStages::VERTEX)],
        });
        let layer_buffer = util::writable_buffer(
            device,
            "shadow layers",
            MAX_LAYERS * LAYER_STRIDE as usize,
            wgpu::BufferUsages::UNIFORM,
        );
        let layer_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow layer group"),
            layout: &layer_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &layer_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(64),
                }),
            }],
        });
        let pipeline = Self::pipeline(device, &layer_layout, &shader);
        Self {
            pipeline,
            layer_layout,
            layer_buffer,
            layer_group,
            maps_seen: 0,
            kept: Vec::new(),
            stats: CullStats::default(),
        }
    }

    fn pipeline(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        shader: &wgpu::ShaderModule,
    ) -> wgpu::RenderPipeline {
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow pipeline layout"),
            bind_group_layouts: &[Some(layout)],
            immediate_size: 0,
        });
        let [positions, instances] = crate::render::scene_gpu::POSITION_AND_MODEL;
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("shadow casters"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(positions), Some(instances)],
            },
            // Both faces: a single-sided quad (the triangle, a rectangle) still casts.
            primitive: wgpu::PrimitiveState {
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: SHADOW_MAP_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: wgpu::DepthBiasState {
                    constant: 1,
                    slope_scale: SLOPE_BIAS,
                    clamp: 0.0,
                },
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        })
    }

    /// A layer's depth attachment, cleared to the far plane or kept.
    fn depth_attachment(
        view: &wgpu::TextureView,
        load: wgpu::LoadOp<f32>,
    ) -> wgpu::RenderPassDepthStencilAttachment<'_> {
        wgpu::RenderPassDepthStencilAttachment {
            view,
            depth_ops: Some(wgpu::Operations {
                load,
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }
    }

    /// Each layer's draws of `casters`, culled to its frustum, or `None` for a spot
    /// light's layer whose map still holds what it would draw.
    fn plan_layers(
        &mut self,
        inputs: &PassInputs<'_>,
        casters: &[CasterDraw],
        count: usize,
    ) -> Vec<Option<LayerDraws>> {
        let data: &SceneGpu = inputs.data;
        let plan = data.shadow_maps.plan();
        let culling = inputs.scene.frustum_culling;
        let spans: Vec<CasterSpan> = casters.iter().map(|d| d.span.clone()).collect();
        let (boxes, instances) = (&data.instances.boxes, &data.instances.raw);
        self.kept.resize(count, None);
        (0..count)
            .map(|i| {
                let clip = plan.layers[i];
                // A cascade's casters: in its box and able to shadow what the view sees.
                let volume = plan.volumes.get(i).filter(|_| culling);
                let layer = LayerDraws::cull(&spans, boxes, volume);
                if i < plan.cascades {
                    // Cascades follow the camera: drawn every frame, over whatever a
                    // spot light left in this layer.
                    self.kept[i] = None;
                    return Some(layer);
                }
                let key = layer.key(clip, &spans, instances);
                let holds = self.kept[i] == Some(key);
                self.kept[i] = Some(key);
                (!holds).then_some(layer)
            })
            .collect()
    }
}

impl Pass for ShadowPass {
    fn name(&self) -> &'static str {
        "shadows"
    }

    fn enabled(&self, inputs: &PassInputs<'_>) -> bool {
        !inputs.data.shadow_maps.plan().layers.is_empty()
    }

    /// Uploads each layer's matrix; a new map texture holds nothing, so every spot map
    /// is drawn again.
    fn prepare(&mut self, gpu: &Gpu<'_>, _frame: &FrameResources, inputs: &PassInputs<'_>) {
        self.stats = CullStats::default();
        let maps = &inputs.data.shadow_maps;
        if maps.generation != self.maps_seen {
            self.kept.clear();
            self.maps_seen = maps.generation;
        }
        for (i, layer) in maps.plan().layers.iter().enumerate() {
            let matrix = layer.to_cols_array();
            let offset = i as u64 * LAYER_STRIDE;
            gpu.queue
                .write_buffer(&self.layer_buffer, offset, bytemuck::cast_slice(&matrix));
        }
    }

    fn reload_shader(
        &mut self,
        device: &wgpu::Device,
        shader: &NewShader<'_>,
    ) -> Result<bool, ShaderError> {
        if shader.name != "shadow.wgsl" {
            return Ok(false);
        }
        let layout = &self.layer_layout;
        self.pipeline = crate::render::shaders::build(device, shader.shown_as, || {
            Self::pipeline(device, layout, shader.module)
        })?;
        // Maps drawn by the old shader are drawn again by the new one.
        self.kept.clear();
        Ok(true)
    }

    fn encode(&mut self, ctx: &mut Encode<'_>, inputs: &PassInputs<'_>) {
        let maps = &inputs.data.shadow_maps;
        let views = maps.layer_views();
        let count = maps.plan().layers.len().min(views.len());
        // Taken now, not in prepare: meshes that finished loading since (offscreen
        // renders wait for them) cast too.
        let casters = inputs.data.caster_draws(inputs.scene);
        let layers = self.plan_layers(inputs, &casters, count);
        let instances = &inputs.data.instances.buffer;
        let drawn: Vec<usize> = (0..count).filter(|&i| layers[i].is_some()).collect();
        self.stats = CullStats::default();
        if drawn.is_empty() {
            // Every map still holds: an empty pass keeps the GPU timer's pair written.
            let depth = Self::depth_attachment(&views[0], wgpu::LoadOp::Load);
            ctx.render_pass_into("shadow maps kept", &[], Some(depth), (true, true));
            return;
        }
        for (n, &i) in drawn.iter().enumerate() {
            let Some(layer) = &layers[i] else { continue };
            self.stats += layer.stats;
            let depth = Self::depth_attachment(&views[i], wgpu::LoadOp::Clear(1.0));
            let times = (n == 0, n + 1 == drawn.len());
            let mut pass = ctx.render_pass_into("shadow map", &[], Some(depth), times);
            pass.set_pipeline(&self.pipeline);
            let offset = (i as u64 * LAYER_STRIDE) as u32;
            pass.set_bind_group(0, &self.layer_group, &[offset]);
            pass.set_vertex_buffer(1, instances.slice(..));
            for (d, draw) in casters.iter().enumerate() {
                let runs = layer.runs_of(d);
                if runs.is_empty() {
                    continue;
                }
                pass.set_vertex_buffer(0, draw.positions.slice(..));
                pass.set_index_buffer(draw.indices.slice(..), wgpu::IndexFormat::Uint32);
                for run in runs {
                    pass.draw_indexed(0..draw.index_count, 0, run.clone());
                }
            }
        }
    }
}
