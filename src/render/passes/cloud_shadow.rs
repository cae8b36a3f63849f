//! Cloud shadows (`shaders/cloud_shadow.wgsl`): the sunlight the cloud layer lets
//! through, as a map of the area around the camera that the mesh pass samples for
//! the sun. Runs first in the frame; the wind moves it every frame.

use bytemuck::{Pod, Zeroable};

use super::{Encode, FrameResources, Gpu, NewShader, Pass, PassInputs, Target};
use crate::render::extract::RenderScene;
use crate::render::shaders::{self, ShaderError};
use crate::render::util;

/// Texels along each side of the map.
pub const SHADOW_SIZE: u32 = 128;
/// Metres along each side of the map (≈ 47 m per texel: clouds are hundreds of metres).
pub const SHADOW_EXTENT: f32 = 6000.0;
/// Steps across the layer per texel.
pub const SHADOW_STEPS: u32 = 24;
/// Format of the map: transmittance in R.
pub const SHADOW_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R16Float;

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Uniform {
    area: [f32; 4],
    sun_dir: [f32; 4],
    layer: [f32; 4],
    wind: [f32; 4],
}

/// Where the map lies and whether the mesh pass should use it, for the mesh uniform.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadowArea {
    /// Centre on y = 0 (x, z), m.
    pub centre: [f32; 2],
    /// 1 / extent, per m.
    pub inv_extent: f32,
    /// Whether shadows are on (off: the mesh pass ignores the map).
    pub enabled: bool,
}

impl ShadowArea {
    /// The map's area and use for `scene` (both the shadow and the mesh pass ask).
    pub fn of(scene: &RenderScene) -> Self {
        // Clouds out of range or switched off cast no shadow either.
        let enabled = scene.clouds.has_clouds()
            && scene.cloud_shadows
            && scene.sun_index.is_some()
            && scene.clouds.params.sun_dir.y >= 0.01;
        let camera = scene.camera.position;
        Self {
            centre: snapped_centre(camera.x, camera.z),
            inv_extent: 1.0 / SHADOW_EXTENT,
            enabled,
        }
    }
}

/// The map, its pipeline and uniform.
pub struct CloudShadowPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    group: wgpu::BindGroup,
    map: Target,
    /// Where this frame's map lies.
    pub area: ShadowArea,
}

impl CloudShadowPass {
    fn pipeline(
        device: &wgpu::Device,
        shader: &wgpu::ShaderModule,
        layout: &wgpu::BindGroupLayout,
    ) -> wgpu::RenderPipeline {
        util::fullscreen_pipeline(
            device,
            &util::Fullscreen {
                label: "cloud shadow",
                shader,
                entry_points: ("vs_fullscreen", "fs_shadow"),
                layout,
                format: SHADOW_FORMAT,
                depth: None,
                blend: None,
                constants: &[],
            },
        )
    }

    /// Builds the pass over the clouds' `base_noise` volume and its repeating sampler.
    pub fn new(
        device: &wgpu::Device,
        (base_noise, sampler): (&wgpu::TextureView, &wgpu::Sampler),
    ) -> Self {
        let shader = shaders::builtin_module(device, "cloud_shadow.wgsl");
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cloud shadow layout"),
            entries: &[
                util::uniform_entry(0, false, wgpu::ShaderStages::FRAGMENT),
                util::texture_entry(1, wgpu::TextureViewDimension::D3, true),
                util::sampler_entry(2),
            ],
        });
        let pipeline = Self::pipeline(device, &shader, &layout);
        let uniform = util::writable_buffer(
            device,
            "cloud shadow uniform",
            std::mem::size_of::<Uniform>(),
            wgpu::BufferUsages::UNIFORM,
        );
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cloud shadow group"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(base_noise),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(sampler),
                },
            ],
        });
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC;
        let map = Target::new(
            device,
            "cloud shadow map",
            (SHADOW_SIZE, SHADOW_SIZE),
            SHADOW_FORMAT,
            usage,
        );
        Self {
            pipeline,
            layout,
            uniform,
            group,
            map,
            area: ShadowArea::default(),
        }
    }

    /// The map the mesh pass samples.
    pub fn map(&self) -> &Target {
        &self.map
    }
}

/// The map's centre for a camera at (x, z): snapped to whole texels so the shadows
/// do not shimmer as the player walks.
pub fn snapped_centre(x: f32, z: f32) -> [f32; 2] {
    let texel = SHADOW_EXTENT / SHADOW_SIZE as f32;
    [(x / texel).round() * texel, (z / texel).round() * texel]
}

impl Pass for CloudShadowPass {
    fn name(&self) -> &'static str {
        "cloud shadows"
    }

    fn enabled(&self, inputs: &PassInputs<'_>) -> bool {
        ShadowArea::of(inputs.scene).enabled
    }

    fn prepare(&mut self, gpu: &Gpu<'_>, _frame: &FrameResources, inputs: &PassInputs<'_>) {
        let p = &inputs.scene.clouds.params;
        self.area = ShadowArea::of(inputs.scene);
        let centre = self.area.centre;
        let u = Uniform {
            area: [centre[0], centre[1], SHADOW_EXTENT, SHADOW_STEPS as f32],
            sun_dir: [
                p.sun_dir.x as f32,
                p.sun_dir.y as f32,
                p.sun_dir.z as f32,
                p.extinction as f32,
            ],
            layer: [
                p.bottom as f32,
                p.top as f32,
                p.coverage as f32,
                p.base_scale as f32,
            ],
            wind: [p.wind.x as f32, p.wind.y as f32, 0.0, 0.0],
        };
        gpu.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
    }

    fn encode(&mut self, ctx: &mut Encode<'_>, _inputs: &PassInputs<'_>) {
        let color = super::color_attachment(&self.map.view, Some(wgpu::Color::WHITE));
        let mut pass = ctx.render_pass("cloud shadow pass", color, None, (true, true));
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.group, &[]);
        pass.draw(0..3, 0..1);
    }

    fn reload_shader(
        &mut self,
        device: &wgpu::Device,
        shader: &NewShader<'_>,
    ) -> Result<bool, ShaderError> {
        if shader.name != "cloud_shadow.wgsl" {
            return Ok(false);
        }
        self.pipeline = shaders::build(device, shader.shown_as, || {
            Self::pipeline(device, shader.module, &self.layout)
        })?;
        Ok(true)
    }
}
