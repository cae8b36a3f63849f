//! Shadow maps (`shaders/shadow.wgsl`): the depth of every shadow caster as the sun's
//! cascades and the nearest spot lights see it, one layer of a depth array each, read
//! by the scene pass with a comparison sampler. Where the maps look from is planned in
//! `render::shadows`; the casters are the scene pass's own meshes and instances.

use std::sync::Arc;

use super::mesh::MeshPass;
use super::shadow_layers::{CasterSpan, LayerDraws, LayerKey};
use super::{Encode, FrameInputs, FrameResources, Gpu, NewShader, Pass};
use crate::render::culling::{CullStats, Frustum, WorldBox};
use crate::render::extract::InstanceRaw;
use crate::render::shaders::ShaderError;
use crate::render::shadows::{MAX_CASCADES, MAX_SPOT_SHADOWS, ShadowFrame, ShadowUniform};
use crate::render::util;

/// Format of the maps: 32-bit depth, so the bias can stay small.
pub const SHADOW_MAP_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Bytes between the layers' matrices in their uniform buffer (wgpu's dynamic-offset
/// alignment).
const LAYER_STRIDE: u64 = 256;
/// Most map layers: every cascade and every spot light at once.
const MAX_LAYERS: usize = MAX_CASCADES + MAX_SPOT_SHADOWS;
/// Slope-scaled depth bias, in the rasterizer's units: the depth a texel spans on a
/// sloped face, so a face does not shadow itself between texel centres (acne).
const SLOPE_BIAS: f32 = 1.5;

/// What the scene pass binds to read the maps.
#[derive(Clone)]
pub struct ShadowBindings {
    /// Every layer, as a depth array.
    pub maps: wgpu::TextureView,
    /// "Less or equal" comparison with bilinear filtering (2×2 taps per lookup).
    pub sampler: wgpu::Sampler,
    /// The [`ShadowUniform`].
    pub uniform: wgpu::Buffer,
}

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

/// The maps, their pipeline and this frame's plan.
pub struct ShadowPass {
    pipeline: wgpu::RenderPipeline,
    layer_layout: wgpu::BindGroupLayout,
    layer_buffer: wgpu::Buffer,
    layer_group: wgpu::BindGroup,
    texture: wgpu::Texture,
    layer_views: Vec<wgpu::TextureView>,
    bindings: ShadowBindings,
    /// (resolution, layers) of the texture.
    allocated: (u32, u32),
    plan: ShadowFrame,
    draws: Vec<CasterDraw>,
    instances: Option<wgpu::Buffer>,
    /// Every instance's box and data, from the scene pass.
    culling_data: (Arc<Vec<WorldBox>>, Arc<Vec<InstanceRaw>>),
    /// Each layer culls its casters to its own frustum.
    culling: bool,
    /// What each spot light's layer holds, from the frame that drew it (`None`: nothing
    /// known, draw it).
    kept: Vec<Option<LayerKey>>,
    /// What the layers drew and culled last frame.
    pub stats: CullStats,
}

impl ShadowPass {
    /// The pipeline and a 1-layer placeholder map (the first frame sizes it).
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
        let (texture, layer_views, maps) = Self::maps(device, 1, 1);
        let bindings = ShadowBindings {
            maps,
            sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("shadow comparison sampler"),
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                compare: Some(wgpu::CompareFunction::LessEqual),
                ..Default::default()
            }),
            uniform: util::writable_buffer(
                device,
                "shadow uniform",
                std::mem::size_of::<ShadowUniform>(),
                wgpu::BufferUsages::UNIFORM,
            ),
        };
        Self {
            pipeline,
            layer_layout,
            layer_buffer,
            layer_group,
            texture,
            layer_views,
            bindings,
            allocated: (1, 1),
            plan: ShadowFrame {
                layers: Vec::new(),
                cascades: 0,
                uniform: ShadowUniform::none(),
            },
            draws: Vec::new(),
            instances: None,
            culling_data: Default::default(),
            culling: false,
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
        let positions = wgpu::VertexBufferLayout {
            array_stride: 12,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3],
        };
        // The model matrix only: the scale correction for normals is not needed here.
        let instances = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<InstanceRaw>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &wgpu::vertex_attr_array![
                4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4
            ],
        };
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

    /// A depth array of `layers` layers at `resolution`², its per-layer views and the
    /// whole-array view.
    fn maps(
        device: &wgpu::Device,
        resolution: u32,
        layers: u32,
    ) -> (wgpu::Texture, Vec<wgpu::TextureView>, wgpu::TextureView) {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow maps"),
            size: wgpu::Extent3d {
                width: resolution,
                height: resolution,
                depth_or_array_layers: layers,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: SHADOW_MAP_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let views = (0..layers)
            .map(|layer| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("shadow map layer"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let array = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("shadow maps"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        (texture, views, array)
    }

    /// What the scene pass binds.
    pub fn bindings(&self) -> &ShadowBindings {
        &self.bindings
    }

    /// This frame's plan (for tests and benchmarks).
    pub fn plan(&self) -> &ShadowFrame {
        &self.plan
    }

    /// The map texture (for tests that read it).
    pub fn texture(&self) -> &wgpu::Texture {
        &self.texture
    }

    /// Plans the frame from the scene and the scene pass's light order, resizes the maps
    /// if the settings or the number of shadowed lights changed (then the scene pass
    /// rebinds them) and uploads the matrices. Runs after the scene pass's `prepare`,
    /// which orders the lights.
    pub fn prepare_with(
        &mut self,
        gpu: &Gpu<'_>,
        frame: &FrameResources,
        inputs: &FrameInputs<'_>,
        mesh: &mut MeshPass,
    ) {
        self.stats = CullStats::default();
        let scene = inputs.scene;
        let order = mesh.lights.order();
        let lights = (&scene.lights[..], scene.sun_index, order);
        // Planned at the size the device can hold, so the texel snapping matches.
        let mut settings = scene.shadows;
        settings.resolution = settings
            .resolution
            .min(gpu.device.limits().max_texture_dimension_2d);
        self.plan = ShadowFrame::plan(&settings, &scene.camera, frame.aspect(), lights);
        let layers = (self.plan.layers.len() as u32).max(1);
        // Grow to what is asked, but keep a bigger array rather than reallocate each
        // time a spot light leaves the set; one over twice the size asked is freed (a
        // smaller resolution always is: 4096² × 8 layers is 512 MiB).
        let fits = self.allocated.0 == settings.resolution
            && (layers..=2 * layers).contains(&self.allocated.1);
        if !self.plan.layers.is_empty() && !fits {
            let (texture, views, maps) = Self::maps(gpu.device, settings.resolution, layers);
            (self.texture, self.layer_views, self.bindings.maps) = (texture, views, maps);
            self.allocated = (settings.resolution, layers);
            // A new texture holds nothing: every spot map is drawn again.
            self.kept.clear();
            mesh.set_shadow_maps(gpu.device, &self.bindings);
        }
        gpu.queue.write_buffer(
            &self.bindings.uniform,
            0,
            bytemuck::bytes_of(&self.plan.uniform),
        );
        for (i, layer) in self.plan.layers.iter().enumerate() {
            let matrix = layer.to_cols_array();
            let offset = i as u64 * LAYER_STRIDE;
            gpu.queue
                .write_buffer(&self.layer_buffer, offset, bytemuck::cast_slice(&matrix));
        }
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

    /// Takes this frame's casters from the scene pass, just before encoding: meshes
    /// that finished loading after `prepare` (offscreen renders wait for them) cast too.
    pub fn take_casters(&mut self, mesh: &MeshPass, inputs: &FrameInputs<'_>) {
        let (draws, instances) = mesh.caster_draws(inputs.scene);
        self.draws = draws;
        self.instances = Some(instances);
        self.culling_data = mesh.culling_data();
        self.culling = inputs.scene.frustum_culling;
    }

    /// Each layer's draws, culled to its frustum, or `None` for a spot light's layer
    /// whose map still holds what it would draw.
    fn plan_layers(&mut self, count: usize) -> Vec<Option<LayerDraws>> {
        let spans: Vec<CasterSpan> = self.draws.iter().map(|d| d.span.clone()).collect();
        let (boxes, instances) = &self.culling_data;
        self.kept.resize(count, None);
        (0..count)
            .map(|i| {
                let clip = self.plan.layers[i];
                let frustum = self.culling.then(|| Frustum::from_clip(clip));
                let layer = LayerDraws::cull(&spans, boxes, frustum.as_ref());
                if i < self.plan.cascades {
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

    fn enabled(&self, _inputs: &FrameInputs<'_>) -> bool {
        !self.plan.layers.is_empty()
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

    fn encode(&mut self, ctx: &mut Encode<'_>, _inputs: &FrameInputs<'_>) {
        let count = self.plan.layers.len().min(self.layer_views.len());
        let layers = self.plan_layers(count);
        let Some(instances) = &self.instances else {
            return;
        };
        let drawn: Vec<usize> = (0..count).filter(|&i| layers[i].is_some()).collect();
        self.stats = CullStats::default();
        if drawn.is_empty() {
            // Every map still holds: an empty pass keeps the GPU timer's pair written.
            let depth = Self::depth_attachment(&self.layer_views[0], wgpu::LoadOp::Load);
            ctx.render_pass_into("shadow maps kept", &[], Some(depth), (true, true));
            return;
        }
        for (n, &i) in drawn.iter().enumerate() {
            let Some(layer) = &layers[i] else { continue };
            self.stats += layer.stats;
            let depth = Self::depth_attachment(&self.layer_views[i], wgpu::LoadOp::Clear(1.0));
            let times = (n == 0, n + 1 == drawn.len());
            let mut pass = ctx.render_pass_into("shadow map", &[], Some(depth), times);
            pass.set_pipeline(&self.pipeline);
            let offset = (i as u64 * LAYER_STRIDE) as u32;
            pass.set_bind_group(0, &self.layer_group, &[offset]);
            pass.set_vertex_buffer(1, instances.slice(..));
            for (d, draw) in self.draws.iter().enumerate() {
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
