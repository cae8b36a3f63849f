//! HDR bloom: a mip chain of 13-tap downsamples and tent upsamples (see
//! `shaders/bloom.wgsl`), added onto the HDR image before tone mapping.
//!
//! Mip 0 is [`MIP0_HEIGHT`] texels high whatever the output size, so the glow reaches
//! the same fraction of the screen at 320×180 and at 4K. The 13 taps of the first
//! downsample span ±3 HDR texels: up to about 3:1 (720p is 2.8:1) every texel of a
//! mip-0 texel's footprint reaches them, beyond it more and more fall between them (at
//! 4K, 8.4:1, most). Above 3:1 an exact box reduction to twice mip 0's size runs first
//! (see [`reduction_size`]); a one-pixel point then adds the same light wherever it
//! is. Below, its share still varies with where it falls between the taps (measured
//! 0.52–1.03 of its light at 1280×720, threshold 0, no Karis average); reducing there
//! too would make it exact, but change the images of 720p and below.

use bytemuck::{Pod, Zeroable};

use super::{Encode, FrameResources, Gpu, HDR_FORMAT, NewShader, Pass, PassInputs, Target};
use crate::render::shaders::{self, ShaderError};
use crate::render::util;

/// Format of the bloom chain.
pub const BLOOM_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Height of mip 0 of the chain, texels. Bloom is low-frequency light: 256 texels
/// resolve it, and the whole chain then costs the same at any output size.
pub const MIP0_HEIGHT: u32 = 256;
/// Most mip levels (256 → 4 texels): the coarsest level spans the screen.
pub const MAX_MIPS: u32 = 7;

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Params {
    threshold: f32,
    knee: f32,
    weight: f32,
    karis: u32,
    /// HDR texels per reduced texel, x and y (the reduction only).
    footprint: [f32; 2],
    pad: [f32; 2],
}

/// Size of mip 0 and the mip count for an output of `size`, keeping the output's
/// aspect within `max_dim` (the adapter's texture limit); every mip is ≥ 1×1.
pub fn chain_size(size: (u32, u32), max_dim: u32) -> ((u32, u32), u32) {
    let scale = f64::from(MIP0_HEIGHT) / f64::from(size.1.max(1));
    let mut w = (f64::from(size.0.max(1)) * scale).round().max(1.0);
    let mut h = f64::from(MIP0_HEIGHT);
    let limit = f64::from(max_dim.max(1));
    if w > limit {
        h = (h * limit / w).round().max(1.0);
        w = limit;
    }
    let (w, h) = (w as u32, h as u32);
    let mips = (w.min(h).ilog2() + 1).min(MAX_MIPS);
    ((w, h), mips)
}

/// Size of the box reduction that runs before the prefilter for an output of `size`
/// whose mip 0 is `mip0`: twice mip 0, where the output is more than 3 texels per
/// mip-0 texel on either axis; `None` (the prefilter reads the HDR image) elsewhere,
/// which keeps the images of 1280×720 and below as they were.
pub fn reduction_size(size: (u32, u32), mip0: (u32, u32)) -> Option<(u32, u32)> {
    let beyond = |out: u32, mip: u32| out > 3 * mip.max(1);
    (beyond(size.0, mip0.0) || beyond(size.1, mip0.1)).then_some((2 * mip0.0, 2 * mip0.1))
}

/// The reduced HDR image and the bind group that reads the HDR image into it.
struct Reduction {
    view: wgpu::TextureView,
    group: wgpu::BindGroup,
    /// HDR texels per reduced texel, x and y.
    footprint: [f32; 2],
}

/// The chain texture, a view per mip, and the bind groups that read each level.
struct Chain {
    mips: Vec<wgpu::TextureView>,
    /// The box reduction in front of the prefilter, above a 3:1 ratio.
    reduction: Option<Reduction>,
    /// Reads the HDR image, or the reduction where there is one (prefilter into mip 0).
    prefilter: wgpu::BindGroup,
    /// `down[i]` reads mip i: the downsample into mip i + 1 and the upsample onto
    /// mip i − 1 both use it.
    down: Vec<wgpu::BindGroup>,
    composite: wgpu::BindGroup,
}

/// Pipelines, the chain and the parameters of the bloom pass.
pub struct BloomPass {
    reduce: wgpu::RenderPipeline,
    prefilter: wgpu::RenderPipeline,
    downsample: wgpu::RenderPipeline,
    upsample: wgpu::RenderPipeline,
    composite: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    params: wgpu::Buffer,
    chain: Chain,
    max_dim: u32,
    /// Firefly reduction (Karis average) on the first downsample; on by default.
    pub karis: bool,
}

impl BloomPass {
    /// Builds the four pipelines and a chain for `frame`.
    pub fn new(device: &wgpu::Device, frame: &FrameResources) -> Self {
        let shader = shaders::builtin_module(device, "bloom.wgsl");
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bloom layout"),
            entries: &[
                util::texture_entry(0, wgpu::TextureViewDimension::D2, true),
                util::sampler_entry(1),
                util::uniform_entry(2, false, wgpu::ShaderStages::FRAGMENT),
            ],
        });
        let [reduce, prefilter, downsample, upsample, composite] =
            Self::pipelines(device, &shader, &layout);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("bloom sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let params = util::writable_buffer(
            device,
            "bloom params",
            std::mem::size_of::<Params>(),
            wgpu::BufferUsages::UNIFORM,
        );
        let max_dim = device.limits().max_texture_dimension_2d;
        let chain = build_chain(device, &layout, &sampler, &params, frame, max_dim);
        Self {
            reduce,
            prefilter,
            downsample,
            upsample,
            composite,
            layout,
            sampler,
            params,
            chain,
            max_dim,
            karis: true,
        }
    }

    /// The reduce, prefilter, downsample, upsample and composite pipelines from `shader`.
    fn pipelines(
        device: &wgpu::Device,
        shader: &wgpu::ShaderModule,
        layout: &wgpu::BindGroupLayout,
    ) -> [wgpu::RenderPipeline; 5] {
        let pipeline = |label, entry, format, blend| {
            util::fullscreen_pipeline(
                device,
                &util::Fullscreen {
                    label,
                    shader,
                    entry_points: ("vs_fullscreen", entry),
                    layout,
                    format,
                    depth: None,
                    blend,
                    constants: &[],
                },
            )
        };
        [
            pipeline("bloom reduce", "fs_reduce", BLOOM_FORMAT, None),
            pipeline("bloom prefilter", "fs_prefilter", BLOOM_FORMAT, None),
            pipeline("bloom downsample", "fs_downsample", BLOOM_FORMAT, None),
            pipeline(
                "bloom upsample",
                "fs_upsample",
                BLOOM_FORMAT,
                Some(util::ADDITIVE),
            ),
            pipeline(
                "bloom composite",
                "fs_composite",
                HDR_FORMAT,
                Some(util::ADDITIVE),
            ),
        ]
    }

    /// Mip levels in the current chain.
    pub fn mip_count(&self) -> u32 {
        self.chain.mips.len() as u32
    }

    fn draw(
        ctx: &mut Encode<'_>,
        label: &str,
        target: &wgpu::TextureView,
        pipeline: &wgpu::RenderPipeline,
        group: &wgpu::BindGroup,
        (clear, times): (bool, (bool, bool)),
    ) {
        let clear = clear.then_some(wgpu::Color::TRANSPARENT);
        let color = super::color_attachment(target, clear);
        let mut pass = ctx.render_pass(label, color, None, times);
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.draw(0..3, 0..1);
    }
}

fn build_chain(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    sampler: &wgpu::Sampler,
    params: &wgpu::Buffer,
    frame: &FrameResources,
    max_dim: u32,
) -> Chain {
    let ((w, h), mips) = chain_size(frame.size, max_dim);
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("bloom chain"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: mips,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: BLOOM_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let views: Vec<_> = (0..mips)
        .map(|level| {
            texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some("bloom mip"),
                base_mip_level: level,
                mip_level_count: Some(1),
                ..Default::default()
            })
        })
        .collect();
    let group = |source: &wgpu::TextureView| {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("bloom group"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(source),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: params.as_entire_binding(),
                },
            ],
        })
    };
    let reduction = reduction_size(frame.size, (w, h)).map(|(rw, rh)| {
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let target = Target::new(device, "bloom reduction", (rw, rh), BLOOM_FORMAT, usage);
        Reduction {
            group: group(&frame.hdr.view),
            footprint: [
                frame.size.0 as f32 / rw as f32,
                frame.size.1 as f32 / rh as f32,
            ],
            view: target.view,
        }
    });
    Chain {
        prefilter: group(reduction.as_ref().map_or(&frame.hdr.view, |r| &r.view)),
        reduction,
        down: views.iter().map(group).collect(),
        composite: group(&views[0]),
        mips: views,
    }
}

impl Pass for BloomPass {
    fn name(&self) -> &'static str {
        "bloom"
    }

    fn enabled(&self, inputs: &PassInputs<'_>) -> bool {
        let bloom = &inputs.scene.bloom;
        bloom.enabled && bloom.intensity > 0.0 && bloom.intensity.is_finite()
    }

    fn resize(&mut self, gpu: &Gpu<'_>, frame: &FrameResources) {
        self.chain = build_chain(
            gpu.device,
            &self.layout,
            &self.sampler,
            &self.params,
            frame,
            self.max_dim,
        );
    }

    fn prepare(&mut self, gpu: &Gpu<'_>, _frame: &FrameResources, inputs: &PassInputs<'_>) {
        let bloom = &inputs.scene.bloom;
        let finite_or = |v: f32, fallback: f32| if v.is_finite() { v } else { fallback };
        let params = Params {
            threshold: finite_or(bloom.threshold, 1.0).max(0.0),
            knee: finite_or(bloom.knee, 0.5).clamp(0.0, 1.0),
            // Each level holds the image's energy once; mip 0 ends as their sum.
            weight: finite_or(bloom.intensity, 0.0).max(0.0) / self.mip_count() as f32,
            karis: self.karis as u32,
            footprint: self
                .chain
                .reduction
                .as_ref()
                .map_or([1.0; 2], |r| r.footprint),
            pad: [0.0; 2],
        };
        gpu.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
    }

    fn encode(&mut self, ctx: &mut Encode<'_>, _inputs: &PassInputs<'_>) {
        let chain = &self.chain;
        let last = chain.mips.len() - 1;
        let mip0 = &chain.mips[0];
        if let Some(reduction) = &chain.reduction {
            Self::draw(
                ctx,
                "bloom reduce",
                &reduction.view,
                &self.reduce,
                &reduction.group,
                (true, (true, false)),
            );
        }
        Self::draw(
            ctx,
            "bloom prefilter",
            mip0,
            &self.prefilter,
            &chain.prefilter,
            (true, (chain.reduction.is_none(), false)),
        );
        for level in 1..=last {
            Self::draw(
                ctx,
                "bloom downsample",
                &chain.mips[level],
                &self.downsample,
                &chain.down[level - 1],
                (true, (false, false)),
            );
        }
        for level in (0..last).rev() {
            Self::draw(
                ctx,
                "bloom upsample",
                &chain.mips[level],
                &self.upsample,
                &chain.down[level + 1],
                (false, (false, false)),
            );
        }
        let frame = ctx.frame;
        let hdr = &frame.hdr.view;
        Self::draw(
            ctx,
            "bloom composite",
            hdr,
            &self.composite,
            &chain.composite,
            (false, (false, true)),
        );
    }

    fn reload_shader(
        &mut self,
        device: &wgpu::Device,
        shader: &NewShader<'_>,
    ) -> Result<bool, ShaderError> {
        if shader.name != "bloom.wgsl" {
            return Ok(false);
        }
        let built = shaders::build(device, shader.shown_as, || {
            Self::pipelines(device, shader.module, &self.layout)
        })?;
        [
            self.reduce,
            self.prefilter,
            self.downsample,
            self.upsample,
            self.composite,
        ] = built;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_keeps_mip0_height_and_adapts_its_mip_count() {
        assert_eq!(chain_size((1280, 720), 8192), ((455, 256), 7));
        assert_eq!(
            chain_size((320, 180), 8192),
            ((455, 256), 7),
            "same reach at any size"
        );
        assert_eq!(chain_size((1, 1), 8192), ((256, 256), 7));
        // Very wide: the width hits the texture limit, the height shrinks with it.
        let ((w, h), mips) = chain_size((8192, 1), 8192);
        assert_eq!((w, h, mips), (8192, 1, 1));
        let ((w, h), mips) = chain_size((4000, 3), 8192);
        assert!(w <= 8192 && h >= 1 && mips >= 1 && (w.min(h) >> (mips - 1)) >= 1);
        assert_eq!(
            chain_size((0, 0), 8192).1,
            7,
            "a 0×0 size is treated as 1×1"
        );
    }

    #[test]
    fn the_reduction_runs_only_above_three_hdr_texels_per_mip0_texel() {
        let at = |size| reduction_size(size, chain_size(size, 8192).0);
        assert_eq!(at((1280, 720)), None, "720p keeps reading the HDR image");
        assert_eq!(at((320, 180)), None);
        assert_eq!(at((1920, 1080)), Some((910, 512)));
        assert_eq!(at((3840, 2160)), Some((910, 512)), "twice mip 0 (455×256)");
        assert_eq!(
            at((2000, 3)),
            None,
            "a strip whose mip 0 is larger than itself"
        );
        assert_eq!(at((3, 2000)), Some((2, 512)), "a tall strip, by its height");
        assert_eq!(at((0, 0)), None);
    }
}
