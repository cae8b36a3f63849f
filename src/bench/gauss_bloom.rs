//! The best simple alternative to the mip chain, for `vidda bench bloom` only: the
//! chain's soft-knee bright pass on every HDR texel, a tent downsample by an integer
//! factor (along x, then y), a separable Gaussian on the small image whose taps are
//! merged in pairs into bilinear fetches ("linear sampling"), and a bilinear upsample
//! added onto the HDR image (`shaders/gauss_bloom.wgsl`).
//!
//! Why tents at both ends: a tent downsample splits a texel between the two nearest
//! reduced texels in proportion to its distance, so a point keeps its centroid (a box
//! moves it up to half a reduced texel, which at 1280×720 alone puts an L1 error of
//! about 0.16 on the response), and a bilinear upsample is the same tent. Both add
//! light's variance but keep its sum, and the blur is sized for what they leave.

use bytemuck::{Pod, Zeroable};

use crate::render::passes::{FrameResources, HDR_FORMAT, Target, color_attachment};
use crate::render::timing::GpuTimer;
use crate::render::util;

/// The σ the blur aims to run at, in reduced texels: the factor is ⌊σ / 3⌋, so the
/// blur's σ lands between about 2.9 and 6 reduced texels. Smaller, the tents of the
/// down- and upsampling (σ² of about f²/6 each) would carry more than 4 % of the
/// variance and bend the response away from a Gaussian; larger only adds taps, while
/// the full-size downsample and composite, the bulk of the cost, stay the same.
pub const REDUCED_SIGMA: f64 = 3.0;
/// The blur's kernel ends at this many σ (the tail it drops, 0.27 %, is renormalised).
pub const TAIL_SIGMAS: f64 = 3.0;
/// Most bilinear fetches on one side of the kernel's centre, the centre included
/// (the uniform's array): 16 covers a σ of 10 reduced texels, where the plan's is < 7.
pub const MAX_FETCHES: usize = 16;

/// How the alternative reaches a given σ at a given output size.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussPlan {
    /// Full-size pixels per reduced texel along each axis.
    pub factor: u32,
    /// Size of the reduced image (the last texel may reach past the output's edge).
    pub reduced: (u32, u32),
    /// σ the kernel's weights were sampled at, reduced texels.
    pub sigma_reduced: f64,
    /// The blur's weights from the centre out (the kernel is symmetric), summing to 1
    /// over both sides.
    pub weights: Vec<f64>,
    /// The same kernel as bilinear fetches from the centre out, (offset in texels,
    /// weight); every fetch but the centre is made on both sides.
    pub fetches: Vec<(f64, f64)>,
    /// σ of the whole response per axis, full-size pixels: downsample, blur and
    /// upsample, averaged over where a point falls in its reduced texel.
    pub sigma: f64,
}

impl GaussPlan {
    /// Taps of the discrete kernel along one axis.
    pub fn taps(&self) -> usize {
        2 * self.weights.len() - 1
    }

    /// Texture fetches of one blur pass per pixel.
    pub fn fetch_count(&self) -> usize {
        2 * self.fetches.len() - 1
    }
}

/// The plan that makes the response's σ per axis `sigma` full-size pixels at `size`.
/// A σ that is not a positive number is taken as 1 px.
pub fn plan(size: (u32, u32), sigma: f64) -> GaussPlan {
    let sigma = if sigma.is_finite() && sigma > 0.0 {
        sigma
    } else {
        1.0
    };
    let factor = ((sigma / REDUCED_SIGMA).floor() as u32).max(1);
    let f = f64::from(factor);
    // What the blur must add, in reduced texels², after both tents' share.
    let wanted = ((sigma * sigma - 2.0 * tent_variance(factor)) / (f * f)).max(0.0);
    let mut s = wanted.sqrt();
    // The sampled, truncated kernel's variance falls short of s²: scale s until the
    // kernel itself has the variance wanted.
    for _ in 0..6 {
        let v = kernel_variance(&gaussian_weights(s));
        if v <= 0.0 || wanted <= 0.0 {
            break;
        }
        s *= (wanted / v).sqrt();
    }
    let weights = gaussian_weights(s);
    let fetches = merge_linear(&weights);
    let reach = f * f * kernel_variance(&weights) + 2.0 * tent_variance(factor);
    GaussPlan {
        factor,
        reduced: (
            size.0.max(1).div_ceil(factor),
            size.1.max(1).div_ceil(factor),
        ),
        sigma_reduced: s,
        weights,
        fetches,
        sigma: reach.sqrt(),
    }
}

/// Variance, px², of a bilinear upsample by `factor` (a tent of half-width `factor`
/// sampled at the full-size pixels around one reduced texel); the tent downsample's
/// split of a texel, averaged over its place, has the same.
pub fn tent_variance(factor: u32) -> f64 {
    let f = f64::from(factor.max(1));
    let (mut sum, mut moment) = (0.0, 0.0);
    for j in -i64::from(factor.max(1))..=2 * i64::from(factor.max(1)) {
        // Pixel j's centre (j + 0.5) relative to the reduced texel's centre at f / 2:
        // half-integers for an even factor, integers for an odd one.
        let u = j as f64 + 0.5 - f / 2.0;
        let w = (1.0 - u.abs() / f).max(0.0);
        sum += w;
        moment += w * u * u;
    }
    moment / sum
}

/// A Gaussian of σ `sigma` sampled at whole texels out to [`TAIL_SIGMAS`] σ (an even
/// number of them, so they merge in pairs), from the centre out, normalised to sum 1
/// over both sides; `[1]` for a σ of 0.
pub fn gaussian_weights(sigma: f64) -> Vec<f64> {
    let max_radius = 2 * (MAX_FETCHES - 1);
    let radius = (2.0 * (TAIL_SIGMAS * sigma / 2.0).ceil()).clamp(0.0, max_radius as f64);
    if sigma.is_nan() || sigma <= 0.0 || radius == 0.0 {
        return vec![1.0];
    }
    let raw: Vec<f64> = (0..=radius as usize)
        .map(|i| (-((i * i) as f64) / (2.0 * sigma * sigma)).exp())
        .collect();
    let total = raw[0] + 2.0 * raw[1..].iter().sum::<f64>();
    raw.into_iter().map(|w| w / total).collect()
}

/// Variance of a symmetric kernel given from the centre out, texels².
pub fn kernel_variance(weights: &[f64]) -> f64 {
    weights
        .iter()
        .enumerate()
        .map(|(i, w)| 2.0 * w * (i * i) as f64)
        .sum()
}

/// The kernel's taps as bilinear fetches, from the centre out: the centre alone, then
/// taps i and i + 1 as one fetch at their weighted mean offset with their summed
/// weight (a bilinear fetch there weighs texel i and i + 1 as the two taps did); a
/// last unpaired tap stays on its texel.
pub fn merge_linear(weights: &[f64]) -> Vec<(f64, f64)> {
    let Some((&centre, rest)) = weights.split_first() else {
        return Vec::new();
    };
    let mut fetches = vec![(0.0, centre)];
    for (pair, w) in rest.chunks(2).enumerate() {
        let near = (2 * pair + 1) as f64;
        match *w {
            [a, b] if a + b > 0.0 => fetches.push(((near * a + (near + 1.0) * b) / (a + b), a + b)),
            [a, _] | [a] => fetches.push((near, a)),
            _ => {}
        }
    }
    fetches
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
    threshold: f32,
    knee: f32,
    factor: f32,
    count: u32,
    /// x: offset in texels, y: weight (z, w unused: a uniform array's stride is 16).
    taps: [[f32; 4]; MAX_FETCHES],
}

/// The pipelines, the three reduced targets and their bind groups.
pub struct GaussBloom {
    plan: GaussPlan,
    /// In order: tent down along x (with the bright pass), along y, blur x, blur y,
    /// composite.
    pipelines: [wgpu::RenderPipeline; 5],
    /// Reduced along x only: `reduced.0 × height`.
    wide: Target,
    /// The reduced image, and the blur's other target.
    reduced: [Target; 2],
    /// Read the HDR image, `wide`, `reduced[0]` and `reduced[1]`.
    groups: [wgpu::BindGroup; 4],
    /// Kept with the groups that read it.
    _params: wgpu::Buffer,
}

impl GaussBloom {
    /// Builds the alternative for `frame`'s size whose response has σ `sigma` px per
    /// axis, with the chain's bright-pass curve.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &FrameResources,
        (threshold, knee): (f32, f32),
        sigma: f64,
    ) -> Self {
        let plan = plan(frame.size, sigma);
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gauss bloom layout"),
            entries: &[
                util::texture_entry(0, wgpu::TextureViewDimension::D2, true),
                util::sampler_entry(1),
                util::uniform_entry(2, false, wgpu::ShaderStages::FRAGMENT),
            ],
        });
        let pipelines = Self::pipelines(device, &layout);
        let params = Self::params(device, queue, &plan, (threshold, knee));
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("gauss bloom sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let target = |size| Target::new(device, "gauss bloom target", size, HDR_FORMAT, usage);
        let wide = target((plan.reduced.0, frame.size.1));
        let reduced = [target(plan.reduced), target(plan.reduced)];
        let group = |view: &wgpu::TextureView| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("gauss bloom group"),
                layout: &layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::Sampler(&sampler),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: params.as_entire_binding(),
                    },
                ],
            })
        };
        let groups = [
            group(&frame.hdr.view),
            group(&wide.view),
            group(&reduced[0].view),
            group(&reduced[1].view),
        ];
        Self {
            plan,
            pipelines,
            wide,
            reduced,
            groups,
            _params: params,
        }
    }

    /// The five pipelines of `shaders/gauss_bloom.wgsl`, in the order they run.
    fn pipelines(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
    ) -> [wgpu::RenderPipeline; 5] {
        let shader = crate::render::shaders::builtin_module(device, "gauss_bloom.wgsl");
        let pipeline = |entry, blend| {
            util::fullscreen_pipeline(
                device,
                &util::Fullscreen {
                    label: "gauss bloom",
                    shader: &shader,
                    entry_points: ("vs_fullscreen", entry),
                    layout,
                    format: HDR_FORMAT,
                    depth: None,
                    blend,
                    constants: &[],
                },
            )
        };
        [
            pipeline("fs_down_x", None),
            pipeline("fs_down_y", None),
            pipeline("fs_blur_x", None),
            pipeline("fs_blur_y", None),
            pipeline("fs_composite", Some(util::ADDITIVE)),
        ]
    }

    /// The uniform every pass reads: the curve, the factor and the fetches.
    fn params(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        plan: &GaussPlan,
        (threshold, knee): (f32, f32),
    ) -> wgpu::Buffer {
        let buffer = util::writable_buffer(
            device,
            "gauss bloom params",
            std::mem::size_of::<Params>(),
            wgpu::BufferUsages::UNIFORM,
        );
        let mut taps = [[0.0f32; 4]; MAX_FETCHES];
        for (tap, (offset, weight)) in taps.iter_mut().zip(&plan.fetches) {
            *tap = [*offset as f32, *weight as f32, 0.0, 0.0];
        }
        let p = Params {
            threshold,
            knee,
            factor: plan.factor as f32,
            count: plan.fetches.len().min(MAX_FETCHES) as u32,
            taps,
        };
        queue.write_buffer(&buffer, 0, bytemuck::bytes_of(&p));
        buffer
    }

    /// The factor, kernel and reach this pass was built with.
    pub fn plan(&self) -> &GaussPlan {
        &self.plan
    }

    /// Records the five passes onto `frame.hdr`, timed in `timer` slot `slot` if given
    /// (from the first pass's start to the composite's end).
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        frame: &FrameResources,
        mut timer: Option<(&mut GpuTimer, usize)>,
    ) {
        // (target, pipeline, group read): HDR → wide → reduced[0] → [1] → [0] → HDR.
        let steps = [
            (&self.wide.view, 0, 0),
            (&self.reduced[0].view, 1, 1),
            (&self.reduced[1].view, 2, 2),
            (&self.reduced[0].view, 3, 3),
            (&frame.hdr.view, 4, 2),
        ];
        for (i, (target, pipeline, group)) in steps.into_iter().enumerate() {
            let (first, last) = (i == 0, i == steps.len() - 1);
            let timestamp_writes = match timer.as_mut() {
                Some((t, slot)) => t.writes(*slot, first, last),
                None => None,
            };
            // The composite adds onto the HDR image; the others replace their target.
            let clear = (!last).then_some(wgpu::Color::TRANSPARENT);
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("gauss bloom"),
                color_attachments: &[Some(color_attachment(target, clear))],
                depth_stencil_attachment: None,
                timestamp_writes,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipelines[pipeline]);
            pass.set_bind_group(0, &self.groups[group], &[]);
            pass.draw(0..3, 0..1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D signal sampled at `x` (texels, centres at whole numbers) by linear
    /// interpolation, clamped to the edges as the sampler is.
    fn bilinear(signal: &[f64], x: f64) -> f64 {
        let last = signal.len() as f64 - 1.0;
        let x = x.clamp(0.0, last);
        let i = x.floor();
        let t = x - i;
        let j = (i + 1.0).min(last);
        signal[i as usize] * (1.0 - t) + signal[j as usize] * t
    }

    #[test]
    fn merged_fetches_give_what_the_discrete_kernel_gives() {
        // A fixed pseudo-random signal (a 64-bit LCG), so the test is the same each run.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let signal: Vec<f64> = (0..200)
            .map(|_| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (state >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect();
        for sigma in [0.0, 0.4, 1.0, 2.9, 3.0, 4.5, 6.2] {
            let weights = gaussian_weights(sigma);
            let sum = weights[0] + 2.0 * weights[1..].iter().sum::<f64>();
            assert!((sum - 1.0).abs() < 1e-12, "σ {sigma}: weights sum to {sum}");
            let fetches = merge_linear(&weights);
            assert_eq!(fetches.len(), 1 + weights.len() / 2, "σ {sigma}: pairs");
            let r = weights.len() as i64 - 1;
            for x in 0..signal.len() as i64 {
                let at = |i: i64| signal[i.clamp(0, signal.len() as i64 - 1) as usize];
                let exact: f64 = (-r..=r)
                    .map(|k| weights[k.unsigned_abs() as usize] * at(x + k))
                    .sum();
                let merged: f64 = fetches
                    .iter()
                    .enumerate()
                    .map(|(i, &(o, w))| {
                        let both =
                            bilinear(&signal, x as f64 + o) + bilinear(&signal, x as f64 - o);
                        if i == 0 {
                            w * bilinear(&signal, x as f64)
                        } else {
                            w * both
                        }
                    })
                    .sum();
                assert!(
                    (exact - merged).abs() < 1e-6,
                    "σ {sigma} at {x}: {exact} vs {merged}"
                );
            }
        }
    }

    #[test]
    fn an_odd_last_tap_stays_on_its_texel() {
        let fetches = merge_linear(&[0.4, 0.2, 0.1, 0.1]);
        assert_eq!(fetches[0], (0.0, 0.4));
        assert!((fetches[1].0 - 4.0 / 3.0).abs() < 1e-12 && (fetches[1].1 - 0.3).abs() < 1e-12);
        assert_eq!(fetches[2], (3.0, 0.1));
        assert!(merge_linear(&[]).is_empty());
    }

    #[test]
    fn the_plan_reaches_the_sigma_it_is_asked_for() {
        for (size, sigma) in [((320, 180), 6.1), ((1280, 720), 24.5), ((3840, 2160), 73.4)] {
            let p = plan(size, sigma);
            assert!(
                (p.sigma / sigma - 1.0).abs() < 1e-3,
                "{size:?}: σ {} for {sigma}",
                p.sigma
            );
            assert!(
                (2.5..7.0).contains(&p.sigma_reduced),
                "{size:?}: the blur's σ {} is a handful of reduced texels",
                p.sigma_reduced
            );
            assert!(p.fetches.len() <= MAX_FETCHES && p.fetch_count() < p.taps());
        }
        assert_eq!(plan((1280, 720), 24.5).factor, 8);
        assert_eq!(plan((1280, 720), 24.5).reduced, (160, 90));
        assert_eq!(
            plan((10, 10), f64::NAN).factor,
            1,
            "a NaN σ is taken as 1 px"
        );
        assert_eq!(
            tent_variance(1),
            0.0,
            "a factor of 1 neither reduces nor blurs"
        );
        assert!((tent_variance(2) - 0.75).abs() < 1e-12);
        // Factor 3: weights 1/3, 2/3, 1, 2/3, 1/3 at −2…2: Σ w u² = 2 (4/3 + 2/3) = 4
        // over Σ w = 3.
        assert!((tent_variance(3) - 4.0 / 3.0).abs() < 1e-12);
        // Large factors approach the continuous tent's f² / 6.
        assert!((tent_variance(64) / (64.0 * 64.0 / 6.0) - 1.0).abs() < 1e-3);
    }
}
