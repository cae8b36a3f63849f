//! The shadow maps as a resource of the frame: this frame's plan (where each layer
//! looks from, `render::shadows`), the depth array the shadow pass draws into and what
//! the scene pass binds to read it. Planned in prepare, before any pass runs.

use crate::render::extract::RenderScene;
use crate::render::lights::ShaderOrder;
use crate::render::shadows::{ShadowFrame, ShadowUniform};
use crate::render::util;

/// Format of the maps: 32-bit depth, so the bias can stay small.
pub const SHADOW_MAP_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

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

/// The maps' texture, its layers, the plan and the bindings.
pub struct ShadowMaps {
    texture: wgpu::Texture,
    layer_views: Vec<wgpu::TextureView>,
    bindings: ShadowBindings,
    /// (resolution, layers) of the texture.
    allocated: (u32, u32),
    plan: ShadowFrame,
    /// Bumped each time the texture is replaced: what its layers held is gone, and
    /// the bindings changed.
    pub generation: u64,
}

impl ShadowMaps {
    /// A 1-layer placeholder (the first frame with shadows sizes it).
    pub fn new(device: &wgpu::Device) -> Self {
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
            texture,
            layer_views,
            bindings,
            allocated: (1, 1),
            plan: ShadowFrame {
                layers: Vec::new(),
                cascades: 0,
                volumes: Vec::new(),
                uniform: ShadowUniform::none(),
            },
            generation: 0,
        }
    }

    /// Plans the frame from the scene and the lights' shader order, resizes the maps if
    /// the settings or the number of shadowed lights changed, and uploads the uniform.
    pub fn prepare(
        &mut self,
        (device, queue): (&wgpu::Device, &wgpu::Queue),
        aspect: f32,
        scene: &RenderScene,
        order: &ShaderOrder,
    ) {
        let lights = (&scene.lights[..], scene.sun_index, order);
        // Planned at the size the device can hold, so the texel snapping matches.
        let mut settings = scene.shadows;
        settings.resolution = settings
            .resolution
            .min(device.limits().max_texture_dimension_2d);
        self.plan = ShadowFrame::plan(&settings, &scene.camera, aspect, lights);
        let layers = (self.plan.layers.len() as u32).max(1);
        // Grow to what is asked, but keep a bigger array rather than reallocate each
        // time a spot light leaves the set; one over twice the size asked is freed (a
        // smaller resolution always is: 4096² × 8 layers is 512 MiB).
        // With no shadow to draw (shadows off, no shadowed light) the maps shrink to
        // the 1×1 placeholder.
        let wanted = match self.plan.layers.is_empty() {
            true => (1, 1),
            false => (settings.resolution, layers),
        };
        let fits = match self.plan.layers.is_empty() {
            true => self.allocated == wanted,
            false => {
                self.allocated.0 == settings.resolution
                    && (layers..=2 * layers).contains(&self.allocated.1)
            }
        };
        if !fits {
            let (texture, views, maps) = Self::maps(device, wanted.0, wanted.1);
            (self.texture, self.layer_views, self.bindings.maps) = (texture, views, maps);
            self.allocated = wanted;
            self.generation += 1;
        }
        queue.write_buffer(
            &self.bindings.uniform,
            0,
            bytemuck::bytes_of(&self.plan.uniform),
        );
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

    /// This frame's plan.
    pub fn plan(&self) -> &ShadowFrame {
        &self.plan
    }

    /// One view per layer, for drawing into.
    pub fn layer_views(&self) -> &[wgpu::TextureView] {
        &self.layer_views
    }

    /// The map texture (for tests that read it).
    pub fn texture(&self) -> &wgpu::Texture {
        &self.texture
    }
}
