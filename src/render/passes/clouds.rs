//! Volumetric clouds (`shaders/clouds.wgsl`): a ray march into a low-resolution
//! target, stopped by the scene's depth, then a depth-aware composite onto HDR.

use super::cloud_history::{CloudHistory, block_offset};
use super::cloud_rows::{NO_CLOUD, NOTHING_MET, cloud_rows, draw_rows, target_rows};
use super::cloud_uniform::{Uniform, filters_rays, uniform};
use super::{Encode, FrameResources, Gpu, HDR_FORMAT, NewShader, Pass, PassInputs, Target};
use crate::clouds::cache::NoiseLoad;
use crate::clouds::noise::{CloudNoise, Volume};
use crate::render::extract;
use crate::render::shaders::{self, ShaderError};
use crate::render::util;

/// Format of the march's light (rgb) and transmittance (a).
pub const CLOUD_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Format of the distances each low-resolution ray stopped at and first met cloud.
pub const CLOUD_DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Float;

/// The low-resolution targets and the bind groups that use them.
struct Targets {
    color: Target,
    depth: Target,
    divisor: u32,
    march: wgpu::BindGroup,
    composite: wgpu::BindGroup,
}

/// Pipelines, noise volumes and targets of the cloud pass.
pub struct CloudPass {
    march: wgpu::RenderPipeline,
    composite: wgpu::RenderPipeline,
    march_layout: wgpu::BindGroupLayout,
    composite_layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    sampler: wgpu::Sampler,
    base: wgpu::TextureView,
    detail: wgpu::TextureView,
    targets: Targets,
    history: CloudHistory,
    /// Whether the targets were built for temporal accumulation.
    temporal: bool,
    /// Rows of the image whose rays can meet the layer this frame (see `cloud_rows`).
    rows: Option<(u32, u32)>,
    /// This frame's view-projection and wind, for the history once the frame is drawn.
    drawn_as: Option<(glam::Mat4, glam::DVec2)>,
    /// Frames this pass has drawn (varies the march's jitter).
    drawn_frames: u32,
    /// How the noise was obtained (cache or generated) and how long it took.
    pub noise_load: NoiseLoad,
}

fn upload_volume(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    volume: &Volume,
    label: &str,
) -> wgpu::TextureView {
    let size = wgpu::Extent3d {
        width: volume.size,
        height: volume.size,
        depth_or_array_layers: volume.size,
    };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D3,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    queue.write_texture(
        texture.as_image_copy(),
        &volume.texels,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(volume.size * 4),
            rows_per_image: Some(volume.size),
        },
        size,
    );
    texture.create_view(&wgpu::TextureViewDescriptor::default())
}

fn entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty,
        count: None,
    }
}

fn texture(
    dimension: wgpu::TextureViewDimension,
    sample_type: wgpu::TextureSampleType,
) -> wgpu::BindingType {
    wgpu::BindingType::Texture {
        sample_type,
        view_dimension: dimension,
        multisampled: false,
    }
}

const UNFILTERED: wgpu::TextureSampleType = wgpu::TextureSampleType::Float { filterable: false };

/// How clouds cover what is behind them: hdr' = cloud light + hdr · transmittance;
/// the HDR alpha is kept.
pub const OVER: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::SrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::Zero,
        dst_factor: wgpu::BlendFactor::One,
        operation: wgpu::BlendOperation::Add,
    },
};

impl CloudPass {
    /// The march and composite pipelines from `shader`.
    fn pipelines(
        device: &wgpu::Device,
        shader: &wgpu::ShaderModule,
        march_layout: &wgpu::BindGroupLayout,
        composite_layout: &wgpu::BindGroupLayout,
    ) -> [wgpu::RenderPipeline; 2] {
        let composite_target = wgpu::ColorTargetState {
            format: HDR_FORMAT,
            blend: Some(OVER),
            write_mask: wgpu::ColorWrites::ALL,
        };
        [
            util::fullscreen_pipeline_into(
                device,
                "cloud march",
                march_layout,
                shader,
                "fs_march",
                &[Some(CLOUD_FORMAT.into()), Some(CLOUD_DEPTH_FORMAT.into())],
            ),
            util::fullscreen_pipeline_into(
                device,
                "cloud composite",
                composite_layout,
                shader,
                "fs_composite",
                &[Some(composite_target)],
            ),
        ]
    }

    /// Builds the pipelines, uploads `noise` and makes targets for `frame`.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &FrameResources,
        (noise, noise_load): (&CloudNoise, NoiseLoad),
    ) -> Self {
        let shader = shaders::builtin_module(device, "clouds.wgsl");
        let uniform_entry = util::uniform_entry(0, false, wgpu::ShaderStages::FRAGMENT);
        let depth_entry = entry(
            1,
            texture(
                wgpu::TextureViewDimension::D2,
                wgpu::TextureSampleType::Depth,
            ),
        );
        let march_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cloud march layout"),
            entries: &[
                uniform_entry,
                depth_entry,
                util::texture_entry(2, wgpu::TextureViewDimension::D3, true),
                util::texture_entry(3, wgpu::TextureViewDimension::D3, true),
                util::sampler_entry(4),
            ],
        });
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cloud composite layout"),
            entries: &[
                uniform_entry,
                depth_entry,
                entry(5, texture(wgpu::TextureViewDimension::D2, UNFILTERED)),
                entry(6, texture(wgpu::TextureViewDimension::D2, UNFILTERED)),
            ],
        });
        let [march, composite] = Self::pipelines(device, &shader, &march_layout, &composite_layout);
        let uniform = util::writable_buffer(
            device,
            "cloud uniform",
            std::mem::size_of::<Uniform>(),
            wgpu::BufferUsages::UNIFORM,
        );
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("cloud noise sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            address_mode_w: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let base = upload_volume(device, queue, &noise.base, "cloud base noise");
        let detail = upload_volume(device, queue, &noise.detail, "cloud detail noise");
        let history = CloudHistory::new(device, &shader);
        let mut pass = Self {
            targets: Targets::placeholder(device),
            history,
            temporal: false,
            rows: None,
            drawn_as: None,
            drawn_frames: 0,
            march,
            composite,
            march_layout,
            composite_layout,
            uniform,
            sampler,
            base,
            detail,
            noise_load,
        };
        pass.targets = pass.build_targets(device, frame, 4);
        pass
    }

    /// Rebuilds the targets for `divisor` and the temporal mode (histories too).
    fn rebuild(
        &mut self,
        device: &wgpu::Device,
        frame: &FrameResources,
        divisor: u32,
        temporal: bool,
    ) {
        self.targets = self.build_targets(device, frame, divisor);
        self.temporal = temporal;
        if temporal {
            let views = (&self.targets.color.view, &self.targets.depth.view);
            self.history.rebuild(device, frame, &self.uniform, views);
        } else {
            self.history.invalidate();
        }
    }

    fn build_targets(
        &self,
        device: &wgpu::Device,
        frame: &FrameResources,
        divisor: u32,
    ) -> Targets {
        let divisor = divisor.clamp(1, 8);
        let size = (
            frame.size.0.div_ceil(divisor),
            frame.size.1.div_ceil(divisor),
        );
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC;
        let color = Target::new(device, "cloud light", size, CLOUD_FORMAT, usage);
        let depth = Target::new(
            device,
            "cloud ray distance",
            size,
            CLOUD_DEPTH_FORMAT,
            usage,
        );
        let bind = |binding, resource| wgpu::BindGroupEntry { binding, resource };
        let march = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cloud march group"),
            layout: &self.march_layout,
            entries: &[
                bind(0, self.uniform.as_entire_binding()),
                bind(1, wgpu::BindingResource::TextureView(&frame.depth.view)),
                bind(2, wgpu::BindingResource::TextureView(&self.base)),
                bind(3, wgpu::BindingResource::TextureView(&self.detail)),
                bind(4, wgpu::BindingResource::Sampler(&self.sampler)),
            ],
        });
        let composite = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cloud composite group"),
            layout: &self.composite_layout,
            entries: &[
                bind(0, self.uniform.as_entire_binding()),
                bind(1, wgpu::BindingResource::TextureView(&frame.depth.view)),
                bind(5, wgpu::BindingResource::TextureView(&color.view)),
                bind(6, wgpu::BindingResource::TextureView(&depth.view)),
            ],
        });
        Targets {
            color,
            depth,
            divisor,
            march,
            composite,
        }
    }

    /// The base noise volume and its repeating sampler (the shadow pass reads them too).
    pub fn base_noise(&self) -> (&wgpu::TextureView, &wgpu::Sampler) {
        (&self.base, &self.sampler)
    }

    /// The march's output texture (light and transmittance), for tests and benches.
    pub fn cloud_texture(&self) -> &wgpu::Texture {
        &self.targets.color.texture
    }
}

impl Targets {
    /// A 1×1 stand-in until the real targets are built (bind groups need a layout).
    fn placeholder(device: &wgpu::Device) -> Self {
        let usage = wgpu::TextureUsages::TEXTURE_BINDING;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: None,
            entries: &[],
        });
        let empty = || {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &layout,
                entries: &[],
            })
        };
        Self {
            color: Target::new(device, "cloud light", (1, 1), CLOUD_FORMAT, usage),
            depth: Target::new(
                device,
                "cloud ray distance",
                (1, 1),
                CLOUD_DEPTH_FORMAT,
                usage,
            ),
            divisor: 0,
            march: empty(),
            composite: empty(),
        }
    }
}

impl Pass for CloudPass {
    fn name(&self) -> &'static str {
        "clouds"
    }

    fn enabled(&self, inputs: &PassInputs<'_>) -> bool {
        inputs.scene.clouds.has_clouds()
    }

    fn resize(&mut self, gpu: &Gpu<'_>, frame: &FrameResources) {
        let (divisor, temporal) = (self.targets.divisor.max(1), self.temporal);
        self.rebuild(gpu.device, frame, divisor, temporal);
    }

    fn prepare(&mut self, gpu: &Gpu<'_>, frame: &FrameResources, inputs: &PassInputs<'_>) {
        let clouds = &inputs.scene.clouds;
        if !clouds.has_clouds() {
            // Nothing is drawn into the history while there are no clouds, so by the
            // time they come back it shows another view and another wind.
            self.history.invalidate();
        }
        let divisor = clouds.divisor.clamp(1, 8);
        if divisor != self.targets.divisor || clouds.temporal != self.temporal {
            self.rebuild(gpu.device, frame, divisor, clouds.temporal);
        }
        let mut u = uniform(clouds, &inputs.scene.camera, frame.aspect());
        // The jitter follows the frames drawn: one prepared and skipped moves nothing.
        u.forward[3] = (self.drawn_frames % (1 << 24)) as f32;
        let p = &clouds.params;
        self.rows = cloud_rows(
            glam::Mat4::from_cols_array_2d(&u.inv_view_proj),
            inputs.scene.camera.position.y,
            (p.bottom as f32, p.top as f32, p.range as f32),
            frame.size.1,
        );
        let full_size = divisor == 1 || clouds.temporal;
        u.counts[3] = u32::from(full_size && filters_rays(inputs.scene.camera.fov_y, frame.size.1));
        let view_proj = extract::view_projection(&inputs.scene.camera, frame.aspect());
        if self.temporal {
            let offset = block_offset(self.history.frame, self.targets.divisor);
            let valid = self.history.valid && self.history.is_built();
            u.temporal = [
                offset[0] as f32,
                offset[1] as f32,
                f32::from(u8::from(valid)),
                1.0,
            ];
            u.prev_view_proj = self.history.prev_view_proj.to_cols_array_2d();
            // The wind offset wraps now and then (see `cloud_params`): no motion then.
            let moved = clouds.params.wind - self.history.prev_wind;
            let moved = if moved.length() < 1000.0 {
                moved
            } else {
                glam::DVec2::ZERO
            };
            u.motion = [moved.x as f32, moved.y as f32, 0.0, 0.0];
        }
        // Kept only once the frame is drawn (in `encode`): a frame prepared and then
        // skipped (surface outdated) must not become the view the next one reprojects.
        self.drawn_as = Some((view_proj, clouds.params.wind));
        gpu.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
    }

    fn encode(&mut self, ctx: &mut Encode<'_>, _inputs: &PassInputs<'_>) {
        if let Some((view_proj, wind)) = self.drawn_as.take() {
            self.history.prev_view_proj = view_proj;
            self.history.prev_wind = wind;
        }
        self.drawn_frames = self.drawn_frames.wrapping_add(1);
        let targets = &self.targets;
        let (width, height) = ctx.frame.size;
        let rows = self.rows;
        // What each stage must draw for the composite's rows: the resolve one row more
        // either side (the neighbour filter), the march a texel more (the upsampling).
        let resolved = rows.map(|r| target_rows(r, 1, 2, height));
        let marched = if self.temporal {
            resolved.map(|r| target_rows(r, targets.divisor, 1, height))
        } else {
            rows.map(|r| target_rows(r, targets.divisor, 2, height))
        };
        {
            let colors = [
                Some(super::color_attachment(&targets.color.view, Some(NO_CLOUD))),
                Some(super::color_attachment(
                    &targets.depth.view,
                    Some(NOTHING_MET),
                )),
            ];
            let mut pass = ctx.render_pass_into("cloud march", &colors, None, (true, false));
            if let Some(span) = marched {
                draw_rows(&mut pass, width.div_ceil(targets.divisor.max(1)), span);
                pass.set_pipeline(&self.march);
                pass.set_bind_group(0, &targets.march, &[]);
                pass.draw(0..3, 0..1);
            }
        }
        if self.temporal {
            self.history.encode(ctx, resolved, rows);
            return;
        }
        let frame = ctx.frame;
        let color = super::color_attachment(&frame.hdr.view, None);
        let mut pass = ctx.render_pass("cloud composite", color, None, (false, true));
        if let Some(span) = rows {
            draw_rows(&mut pass, width, span);
            pass.set_pipeline(&self.composite);
            pass.set_bind_group(0, &targets.composite, &[]);
            pass.draw(0..3, 0..1);
        }
    }

    fn reload_shader(
        &mut self,
        device: &wgpu::Device,
        shader: &NewShader<'_>,
    ) -> Result<bool, ShaderError> {
        if shader.name != "clouds.wgsl" {
            return Ok(false);
        }
        let (layouts, module) = ((&self.march_layout, &self.composite_layout), shader.module);
        let (own, history) = shaders::build(device, shader.shown_as, || {
            let own = Self::pipelines(device, module, layouts.0, layouts.1);
            (own, self.history.pipelines_from(device, module))
        })?;
        [self.march, self.composite] = own;
        self.history.use_pipelines(history);
        Ok(true)
    }
}
