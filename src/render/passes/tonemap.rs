//! Tone mapping: HDR scene colour → the output format, through the exposure, the
//! chosen curve (see `shaders/tonemap.wgsl`), sRGB encoding and dithering.

use bytemuck::{Pod, Zeroable};

use super::{Encode, FrameResources, Gpu, NewShader, Pass, PassInputs};
use crate::render::shaders::{self, ShaderError};
use crate::render::util;

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Params {
    exposure: f32,
    _pad: [f32; 3],
}

/// What `tonemap.wgsl` is compiled for: its `override` constants. The curve and the
/// dither change rarely, so they select code at pipeline creation instead of per pixel
/// (a CPU rasterizer runs every branch under a mask: reading them from the uniform made
/// the pass ~1.5× slower on llvmpipe).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct ToneVariant {
    curve: ToneCurve,
    dither: bool,
}

impl ToneVariant {
    fn constants(self) -> [(&'static str, f64); 2] {
        [
            ("TONE_CURVE", f64::from(self.curve as u8)),
            ("DITHER", f64::from(u8::from(self.dither))),
        ]
    }
}

/// The fullscreen tonemap pipeline for one output format.
pub struct TonemapPass {
    pipeline: wgpu::RenderPipeline,
    variant: ToneVariant,
    shader: wgpu::ShaderModule,
    format: wgpu::TextureFormat,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    group: wgpu::BindGroup,
}

/// The tone curves `shaders/tonemap.wgsl` knows; the discriminant is the shader's
/// curve index. The extract step maps the game's setting onto one.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ToneCurve {
    /// `1 − exp(−x)`, the seed's operator.
    #[default]
    Exponential = 0,
    /// Narkowicz's fit of the ACES filmic curve.
    Aces = 1,
    /// AgX (Sobotka), with Wrensch's polynomial fit.
    Agx = 2,
}

impl ToneCurve {
    /// Every curve, in shader-index order.
    pub const ALL: [ToneCurve; 3] = [Self::Exponential, Self::Aces, Self::Agx];
}

/// The tone curve `tone` in f64: the CPU reference the GPU is tested against (`x` is
/// exposure · HDR value, the result is linear display light).
pub fn curve(tone: ToneCurve, x: f64) -> f64 {
    let x = x.clamp(0.0, 65504.0);
    match tone {
        ToneCurve::Exponential => 1.0 - (-x).exp(),
        ToneCurve::Aces => {
            ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
        }
        // A grey input stays grey through AgX's matrices (their rows sum to 1).
        ToneCurve::Agx => {
            let (min_ev, max_ev) = (-12.47393, 4.026069);
            let e = ((x.max(1e-10).log2() - min_ev) / (max_ev - min_ev)).clamp(0.0, 1.0);
            let p = 15.5 * e.powi(6) - 40.14 * e.powi(5) + 31.96 * e.powi(4) - 6.868 * e.powi(3)
                + 0.4298 * e * e
                + 0.1191 * e
                - 0.00232;
            p.clamp(0.0, 1.0).powf(2.2)
        }
    }
}

impl TonemapPass {
    /// Builds the pipeline writing to an `output_format` texture through its plain
    /// view ([`super::Output`]: the shader encodes sRGB), reading the frame's HDR colour.
    pub fn new(
        device: &wgpu::Device,
        output_format: wgpu::TextureFormat,
        frame: &FrameResources,
    ) -> Self {
        let output_format = output_format.remove_srgb_suffix();
        let shader = shaders::builtin_module(device, "tonemap.wgsl");
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tonemap layout"),
            entries: &[
                util::texture_entry(0, wgpu::TextureViewDimension::D2, false),
                util::uniform_entry(1, false, wgpu::ShaderStages::FRAGMENT),
            ],
        });
        let variant = ToneVariant {
            curve: ToneCurve::default(),
            dither: true,
        };
        let pipeline = Self::pipeline(device, (&shader, variant), &layout, output_format);
        let params = util::writable_buffer(
            device,
            "tonemap params",
            std::mem::size_of::<Params>(),
            wgpu::BufferUsages::UNIFORM,
        );
        let group = Self::group(device, &layout, &frame.hdr.view, &params);
        Self {
            pipeline,
            variant,
            shader,
            format: output_format,
            layout,
            params,
            group,
        }
    }

    fn pipeline(
        device: &wgpu::Device,
        (shader, variant): (&wgpu::ShaderModule, ToneVariant),
        layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
    ) -> wgpu::RenderPipeline {
        let constants = variant.constants();
        util::fullscreen_pipeline(
            device,
            &util::Fullscreen {
                label: "tonemap",
                shader,
                entry_points: ("vs_fullscreen", "fs_tonemap"),
                layout,
                format,
                depth: None,
                blend: None,
                constants: &constants,
            },
        )
    }

    fn group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        hdr: &wgpu::TextureView,
        params: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tonemap group"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(hdr),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: params.as_entire_binding(),
                },
            ],
        })
    }
}

impl Pass for TonemapPass {
    fn name(&self) -> &'static str {
        "tonemap"
    }

    fn resize(&mut self, gpu: &Gpu<'_>, frame: &FrameResources) {
        self.group = Self::group(gpu.device, &self.layout, &frame.hdr.view, &self.params);
    }

    /// Writes this frame's exposure (negative or NaN exposure draws black); rebuilds
    /// the pipeline when the curve or the dither changed.
    fn prepare(&mut self, gpu: &Gpu<'_>, _frame: &FrameResources, inputs: &PassInputs<'_>) {
        let scene = inputs.scene;
        let variant = ToneVariant {
            curve: scene.tone_curve,
            dither: scene.dither,
        };
        if variant != self.variant {
            // The built-in shader (or a reloaded one that compiled with the old
            // constants) has them all; a failure keeps the old pipeline.
            let built = shaders::build(gpu.device, "tonemap.wgsl", || {
                Self::pipeline(
                    gpu.device,
                    (&self.shader, variant),
                    &self.layout,
                    self.format,
                )
            });
            match built {
                Ok(pipeline) => self.pipeline = pipeline,
                Err(e) => log::warn!("cannot build the tone pass for {variant:?}: {e}"),
            }
            self.variant = variant;
        }
        let exposure = if scene.exposure.is_finite() {
            scene.exposure.max(0.0)
        } else {
            0.0
        };
        let params = Params {
            exposure,
            _pad: [0.0; 3],
        };
        gpu.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
    }

    fn encode(&mut self, ctx: &mut Encode<'_>, _inputs: &PassInputs<'_>) {
        let output = ctx.output;
        let color = super::color_attachment(&output.view, Some(wgpu::Color::BLACK));
        let mut pass = ctx.render_pass("tonemap pass", color, None, (true, true));
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.group, &[]);
        pass.draw(0..3, 0..1);
    }

    fn reload_shader(
        &mut self,
        device: &wgpu::Device,
        shader: &NewShader<'_>,
    ) -> Result<bool, ShaderError> {
        if shader.name != "tonemap.wgsl" {
            return Ok(false);
        }
        self.pipeline = shaders::build(device, shader.shown_as, || {
            Self::pipeline(
                device,
                (shader.module, self.variant),
                &self.layout,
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

    #[test]
    fn every_curve_is_black_at_zero_white_at_huge_and_monotonic() {
        for tm in ToneCurve::ALL {
            assert!(
                curve(tm, 0.0) < 0.5 / 255.0,
                "{tm:?} at 0: {}",
                curve(tm, 0.0)
            );
            assert!(curve(tm, 1e6) > 0.995, "{tm:?} at 1e6: {}", curve(tm, 1e6));
            assert!(curve(tm, f64::INFINITY).is_finite());
            let mut last = -1.0;
            for i in 0..=4000 {
                let y = curve(tm, (i as f64 / 200.0).exp2() / 1024.0);
                assert!(y >= last - 1e-12, "{tm:?} falls at step {i}");
                last = y;
            }
        }
    }

    #[test]
    fn curves_match_their_published_values() {
        // The seed's operator: 1 − e^(−1) at 1.
        assert!((curve(ToneCurve::Exponential, 1.0) - 0.632_120_558).abs() < 1e-9);
        // Narkowicz's fit: f(1) = 2.54 / 3.16, and it saturates at 2.51 / 2.43 > 1.
        assert!((curve(ToneCurve::Aces, 1.0) - 2.54 / 3.16).abs() < 1e-12);
        assert!((curve(ToneCurve::Aces, 0.18) - 0.2670).abs() < 1e-3);
        // AgX: mid-grey 0.18 sits at log2(0.18) = −2.47 EV, 0.6060 along the
        // [−12.47, 4.03] EV range, where the polynomial gives ≈ 0.5 display value.
        let grey = curve(ToneCurve::Agx, 0.18).powf(1.0 / 2.2);
        assert!((grey - 0.50).abs() < 0.03, "AgX mid-grey {grey}");
    }
}
