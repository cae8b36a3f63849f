//! Bloom at any output size: every HDR texel reaches the chain, so a point adds the
//! same light wherever it is; smooth light above the threshold is kept at 320x180 and
//! at 4K alike; a +inf texel glows instead of punching a hole. The bloom bench's
//! linear-sampled Gaussian reaches the radius it is built for.
//!
//! "Added light" here is Σ over all pixels and channels of (HDR after bloom − HDR
//! before), in f64: the composite adds the chain onto the HDR image, so this is the
//! light the bloom put into the frame.

use vidda::bench::bloom_error::{
    self, R50_PER_SIGMA, gaussian_image, l1_distance, light_above_threshold, r50,
};
use vidda::bench::gauss_bloom::GaussBloom;
use vidda::render::Gpu;
use vidda::render::extract::{BloomParams, RenderScene};
use vidda::render::offscreen::{OffscreenTarget, read_hdr, write_hdr};
use vidda::render::passes::bloom::BloomPass;
use vidda::render::passes::{Encode, FrameResources, Gpu as PassGpu, Pass, PassInputs};
use vidda::render::scene_gpu::SceneGpu;

use crate::post::{blob, bright_pass};

/// The bloom pass alone on an HDR image of one size: no tone mapping and no output
/// image, since at 3840x2160 on a CPU rasterizer every full-size pass counts.
struct BloomOnly {
    gpu: Gpu,
    frame: FrameResources,
    bloom: BloomPass,
    /// A 1×1 stand-in for the output, which bloom does not draw to.
    target: OffscreenTarget,
}

impl BloomOnly {
    fn new((w, h): (u32, u32)) -> Self {
        let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
        let frame = FrameResources::new(&gpu.device, w, h);
        let bloom = BloomPass::new(&gpu.device, &frame);
        let target = OffscreenTarget::new(&gpu.device, 1, 1);
        Self {
            gpu,
            frame,
            bloom,
            target,
        }
    }

    /// Uploads `hdr` (row-major RGB), blooms it with `params`; the HDR image after.
    fn run(&mut self, hdr: &[[f32; 3]], params: BloomParams) -> Vec<[f32; 3]> {
        let (w, h) = self.frame.size;
        assert_eq!(hdr.len(), (w * h) as usize);
        write_hdr(&self.gpu.queue, &self.frame.hdr.texture, hdr);
        let scene = RenderScene {
            bloom: params,
            ..Default::default()
        };
        let data = SceneGpu::new(&self.gpu);
        let inputs = PassInputs {
            scene: &scene,
            ui: None,
            data: &data,
        };
        let gpu = PassGpu {
            device: &self.gpu.device,
            queue: &self.gpu.queue,
        };
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        self.bloom.prepare(&gpu, &self.frame, &inputs);
        {
            let mut ctx = Encode::new(&mut encoder, &self.frame, &self.target.output, gpu, None);
            self.bloom.encode(&mut ctx, &inputs);
        }
        self.gpu.queue.submit([encoder.finish()]);
        read_hdr(&self.gpu.device, &self.gpu.queue, &self.frame.hdr.texture).expect("read HDR")
    }
}

fn bloom(threshold: f32, knee: f32, intensity: f32) -> BloomParams {
    BloomParams {
        enabled: true,
        threshold,
        knee,
        intensity,
    }
}

/// Added light per channel (see the module doc).
fn added_light(after: &[[f32; 3]], before: &[[f32; 3]]) -> [f64; 3] {
    let mut sum = [0.0; 3];
    for (a, b) in after.iter().zip(before) {
        for c in 0..3 {
            sum[c] += f64::from(a[c]) - f64::from(b[c]);
        }
    }
    sum
}

/// A one-pixel point of 1000 moved in one-pixel steps (diagonally, so both axes move)
/// across one mip-0 texel of a 3840x2160 frame (8.4 px): threshold 0 and no Karis
/// average make the chain linear, so every position must add the same light: the
/// point's own 1000 per channel, since each level holds the image's energy once.
/// With taps spaced in HDR texels, the first downsample read a 5×5 corner of each
/// 8.4×8.4 footprint, and a point elsewhere added nothing.
#[test]
fn a_point_adds_the_same_light_wherever_it_is_at_4k() {
    let (w, h) = (3840u32, 2160u32);
    let mut bloom_only = BloomOnly::new((w, h));
    bloom_only.bloom.karis = false;
    let mut input = vec![[0.0f32; 3]; (w * h) as usize];
    let mut added = Vec::new();
    for step in 0..9 {
        let at = ((h / 2 + step) * w + w / 2 + step) as usize;
        input[at] = [1000.0; 3];
        let after = bloom_only.run(&input, bloom(0.0, 0.0, 1.0));
        added.push(added_light(&after, &input)[1]);
        input[at] = [0.0; 3];
    }
    eprintln!("added light at each position: {added:.1?}");
    let (lo, hi) = added
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), &a| (l.min(a), h.max(a)));
    assert!(
        hi <= 1.05 * lo,
        "the added light varies from {lo:.1} to {hi:.1} as the point moves: {added:.1?}"
    );
    assert!(
        (lo / 1000.0 - 1.0).abs() < 0.05 && (hi / 1000.0 - 1.0).abs() < 0.05,
        "a point of 1000 adds {lo:.1} to {hi:.1}"
    );
}

/// A smooth blob (peak 20, σ = 14 px at 320x180, scaled with the height) adds within
/// 2 % of its light above the threshold, Σ bright_pass(pixel) over the image (the
/// shader's soft knee, in f64), at every output size.
#[test]
fn smooth_light_above_the_threshold_is_kept_at_every_output_size() {
    for (w, h) in [(320u32, 180u32), (1280, 720), (3840, 2160)] {
        let mut bloom_only = BloomOnly::new((w, h));
        let input = blob(w, h, 20.0, 14.0 * h as f32 / 180.0);
        let after = bloom_only.run(&input, bloom(1.0, 0.5, 1.0));
        let got = added_light(&after, &input);
        for (c, got) in got.iter().enumerate() {
            let expected: f64 = input
                .iter()
                .map(|p| bright_pass(p.map(f64::from), 1.0, 0.5)[c])
                .sum();
            let error = (got - expected).abs() / expected;
            eprintln!(
                "{w}x{h} channel {c}: {got:.1} vs {expected:.1} ({:.2} %)",
                100.0 * error
            );
            assert!(
                error < 0.02,
                "{w}x{h} channel {c}: added {got:.1} vs above the threshold {expected:.1} ({:.2} %)",
                error * 100.0
            );
        }
    }
}

/// A +inf texel in the middle of a glow counts as the largest half-float, 65504: the
/// glow around it is at least as bright as without it. Zeroed, it took every tap that
/// touched it down with it and left a dark hole. Checked where the first downsample
/// reads the HDR image itself (320x180) and where it reads a reduction (1920x1080).
#[test]
fn an_inf_texel_in_a_glow_is_bright_not_a_hole() {
    for (w, h) in [(320u32, 180u32), (1920, 1080)] {
        let mut bloom_only = BloomOnly::new((w, h));
        let clean = blob(w, h, 20.0, 14.0 * h as f32 / 180.0);
        let (x, y) = (w / 2 - w / 32, h / 2 - h / 36);
        let mut broken = clean.clone();
        broken[(y * w + x) as usize] = [f32::INFINITY; 3];
        let params = bloom(1.0, 0.5, 1.0);
        let reference = bloom_only.run(&clean, params);
        let after = bloom_only.run(&broken, params);
        let glow = |image: &[[f32; 3]], i: usize| f64::from(image[i][1] - clean[i][1]);
        let r = (h / 45) as i32;
        let mut worst = f64::MAX;
        for dy in -r..=r {
            for dx in -r..=r {
                let i = ((y as i32 + dy) * w as i32 + x as i32 + dx) as usize;
                if (dx, dy) != (0, 0) {
                    worst = worst.min(glow(&after, i) / glow(&reference, i));
                }
            }
        }
        let at = (y * w + x) as usize;
        let finite =
            (after.iter().enumerate()).all(|(i, p)| i == at || p.iter().all(|v| v.is_finite()));
        assert!(
            finite,
            "{w}x{h}: the +inf texel made other pixels inf or NaN"
        );
        let centre = after[at];
        eprintln!("{w}x{h}: darkest neighbour {worst:.3} of the clean glow; centre {centre:?}");
        assert!(
            worst > 0.99,
            "{w}x{h}: the glow within {r} px of the +inf texel falls to {worst:.3} of its clean value"
        );
        assert!(
            centre.iter().all(|&v| v >= 65504.0),
            "{w}x{h}: the +inf texel itself is {centre:?}"
        );
    }
}

/// The bloom bench's alternative, built for an r50 of 8 px in a 64x64 frame (σ 6.8 px,
/// a reduction by 2), reaches it within 5 % by the bench's own point measurement (one
/// pixel of 1000 in the middle), keeps the point's light above the threshold within
/// 1 % and stays close to a Gaussian of the r50 it reached.
#[test]
fn the_bench_gaussian_reaches_the_r50_it_is_built_for() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let (w, h) = (64u32, 64u32);
    let frame = FrameResources::new(&gpu.device, w, h);
    let target = 8.0;
    let curve = (1.5, 0.5);
    let gauss = GaussBloom::new(
        &gpu.device,
        &gpu.queue,
        &frame,
        curve,
        target / R50_PER_SIGMA,
    );
    assert_eq!(gauss.plan().factor, 2, "{:?}", gauss.plan());
    let mut input = vec![[0.0f32; 3]; (w * h) as usize];
    input[((h / 2) * w + w / 2) as usize] = [1000.0; 3];
    write_hdr(&gpu.queue, &frame.hdr.texture, &input);
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    gauss.encode(&mut encoder, &frame, None);
    gpu.queue.submit([encoder.finish()]);
    let after = read_hdr(&gpu.device, &gpu.queue, &frame.hdr.texture).expect("read HDR");
    let added = bloom_error::added_light(&after, &input);
    let centre = (f64::from(w / 2) + 0.5, f64::from(h / 2) + 0.5);
    let got = r50(&added, w, centre);
    let above = light_above_threshold(&input, 1.5, 0.5);
    let energy = added.iter().sum::<f64>() / above;
    let l1 = l1_distance(&added, &gaussian_image((w, h), centre, got / R50_PER_SIGMA));
    eprintln!("r50 {got:.2} px for {target}, energy {energy:.4}, PSF L1 {l1:.4}");
    assert!(
        (got / target - 1.0).abs() < 0.05,
        "r50 {got:.2} px, built for {target}"
    );
    assert!(
        (energy - 1.0).abs() < 0.01,
        "added {energy:.4} of the light"
    );
    assert!(l1 < 0.05, "PSF L1 {l1:.4} from a Gaussian of its r50");
}
