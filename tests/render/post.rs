//! Bloom and tone mapping on the GPU against CPU references: energy, broken pixels,
//! symmetry, the bright pass and each tone curve.

use vidda::render::Gpu;
use vidda::render::extract::{BloomParams, RenderScene};
use vidda::render::offscreen::{OffscreenTarget, read_hdr, write_hdr};
use vidda::render::passes::bloom::BloomPass;
use vidda::render::passes::tonemap::ToneCurve;
use vidda::render::passes::tonemap::{TonemapPass, curve};
use vidda::render::passes::{Encode, FrameResources, Gpu as PassGpu, Pass, PassInputs};
use vidda::render::scene_gpu::SceneGpu;

/// One GPU, frame resources of one size, and the two post passes.
struct Post {
    gpu: Gpu,
    frame: FrameResources,
    bloom: BloomPass,
    tonemap: TonemapPass,
    target: OffscreenTarget,
}

impl Post {
    fn new(w: u32, h: u32) -> Self {
        let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
        let frame = FrameResources::new(&gpu.device, w, h);
        let bloom = BloomPass::new(&gpu.device, &frame);
        let tonemap = TonemapPass::new(
            &gpu.device,
            vidda::render::offscreen::OFFSCREEN_FORMAT,
            &frame,
        );
        let target = OffscreenTarget::new(&gpu.device, w, h);
        Self {
            gpu,
            frame,
            bloom,
            tonemap,
            target,
        }
    }

    /// Uploads `hdr` (row-major RGB), runs the passes that are enabled for `scene`,
    /// and returns the HDR image after them and the 8-bit output.
    fn run(&mut self, hdr: &[[f32; 3]], scene: &RenderScene) -> (Vec<[f32; 3]>, image::RgbaImage) {
        let (w, h) = self.frame.size;
        assert_eq!(hdr.len(), (w * h) as usize);
        write_hdr(&self.gpu.queue, &self.frame.hdr.texture, hdr);
        let data = SceneGpu::new(&self.gpu);
        let inputs = PassInputs {
            scene,
            ui: None,
            data: &data,
        };
        let gpu = PassGpu {
            device: &self.gpu.device,
            queue: &self.gpu.queue,
        };
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        {
            let mut ctx = Encode::new(&mut encoder, &self.frame, &self.target.output, gpu, None);
            let passes: [&mut dyn Pass; 2] = [&mut self.bloom, &mut self.tonemap];
            for pass in passes {
                pass.prepare(
                    &PassGpu {
                        device: &self.gpu.device,
                        queue: &self.gpu.queue,
                    },
                    &self.frame,
                    &inputs,
                );
                if pass.enabled(&inputs) {
                    pass.encode(&mut ctx, &inputs);
                }
            }
        }
        self.gpu.queue.submit([encoder.finish()]);
        let out = self
            .target
            .read(&self.gpu.device, &self.gpu.queue)
            .expect("read output");
        (self.read_hdr(), out)
    }

    fn read_hdr(&self) -> Vec<[f32; 3]> {
        read_hdr(&self.gpu.device, &self.gpu.queue, &self.frame.hdr.texture).expect("read HDR")
    }
}

fn scene(bloom: BloomParams, tone_curve: ToneCurve, exposure: f32) -> RenderScene {
    RenderScene {
        exposure,
        tone_curve,
        dither: false,
        bloom,
        ..Default::default()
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

/// The soft-knee bright pass in f64 (the shader's formula, written independently; the
/// bloom bench's energy reference is the same function).
pub(crate) use vidda::bench::bloom_error::bright_pass;

/// A smooth blob of peak `peak` and width `sigma` px centred in a `w × h` image.
pub(crate) fn blob(w: u32, h: u32, peak: f32, sigma: f32) -> Vec<[f32; 3]> {
    let (cx, cy) = (w as f32 / 2.0, h as f32 / 2.0);
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let d2 = (x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2);
            let v = peak * (-d2 / (2.0 * sigma * sigma)).exp();
            [v, 0.8 * v, 0.6 * v]
        })
        .collect()
}

fn added(after: &[[f32; 3]], before: &[[f32; 3]]) -> Vec<[f64; 3]> {
    after
        .iter()
        .zip(before)
        .map(|(a, b)| [0, 1, 2].map(|c| f64::from(a[c]) - f64::from(b[c])))
        .collect()
}

#[test]
fn bloom_adds_exactly_the_light_above_the_threshold() {
    let (w, h) = (320, 180);
    let mut post = Post::new(w, h);
    let input = blob(w, h, 20.0, 14.0);
    let (after, _) = post.run(
        &input,
        &scene(bloom(1.0, 0.5, 1.0), ToneCurve::Exponential, 1.0),
    );
    let glow = added(&after, &input);
    for c in 0..3 {
        let expected: f64 = input
            .iter()
            .map(|p| bright_pass(p.map(f64::from), 1.0, 0.5)[c])
            .sum();
        let got: f64 = glow.iter().map(|p| p[c]).sum();
        let error = (got - expected).abs() / expected;
        assert!(
            error < 0.02,
            "channel {c}: bloom total {got:.1} vs thresholded {expected:.1} ({:.2} %)",
            error * 100.0
        );
    }
}

#[test]
fn an_inf_and_a_nan_pixel_spread_nothing() {
    let (w, h) = (160, 90);
    let mut post = Post::new(w, h);
    let clean = blob(w, h, 20.0, 8.0);
    let mut broken = clean.clone();
    let (inf, nan) = (5 * w as usize + 5, 80 * w as usize + 150);
    // −inf: +inf is the brightest half-float instead, and glows (tests/render/bloom.rs).
    broken[inf] = [f32::NEG_INFINITY; 3];
    broken[nan] = [f32::NAN, 0.0, 0.0];
    let params = scene(bloom(1.0, 0.5, 1.0), ToneCurve::Exponential, 1.0);
    let (reference, _) = post.run(&clean, &params);
    let (after, image) = post.run(&broken, &params);
    for (i, (a, r)) in after.iter().zip(&reference).enumerate() {
        if i == inf || i == nan {
            continue;
        }
        assert!(a.iter().all(|v| v.is_finite()), "pixel {i} is {a:?}");
        for c in 0..3 {
            assert!(
                (a[c] - r[c]).abs() <= 1e-2 * r[c].abs().max(1.0),
                "pixel {i}: {a:?} vs {r:?}"
            );
        }
    }
    let magenta = image.get_pixel(150, 80);
    assert_eq!(
        (magenta[0], magenta[1], magenta[2]),
        (255, 0, 255),
        "the NaN itself still shows"
    );
}

#[test]
fn the_glow_of_a_point_is_round() {
    let (w, h) = (181, 181);
    let mut post = Post::new(w, h);
    let mut input = vec![[0.0f32; 3]; (w * h) as usize];
    input[(90 * w + 90) as usize] = [2000.0; 3];
    let (after, _) = post.run(
        &input,
        &scene(bloom(0.0, 0.0, 1.0), ToneCurve::Exponential, 1.0),
    );
    let at = |x: i32, y: i32| after[(y * w as i32 + x) as usize][0] as f64;
    for r in [3, 6, 12, 24, 48] {
        let ring = [
            at(90 + r, 90),
            at(90 - r, 90),
            at(90, 90 + r),
            at(90, 90 - r),
        ];
        let (lo, hi) = ring
            .iter()
            .fold((f64::MAX, 0.0f64), |(l, h), v| (l.min(*v), h.max(*v)));
        assert!(lo > 0.0, "the glow reaches {r} px");
        assert!(
            hi / lo < 1.15,
            "radius {r}: axis values {ring:?} differ by more than 15 %"
        );
        let diagonal = (r as f64 / 2f64.sqrt()).round() as i32;
        let d = at(90 + diagonal, 90 + diagonal);
        assert!(
            (d / ring[0] - 1.0).abs() < 0.3,
            "radius {r}: diagonal {d} vs axis {}",
            ring[0]
        );
    }
}

#[test]
fn bright_pass_and_tone_map_match_a_cpu_reference() {
    let (threshold, knee, intensity, exposure) = (1.0, 0.5, 0.8, 0.7);
    for value in [0.25f32, 0.6, 1.0, 1.3, 2.0, 5.0, 40.0] {
        // Uniform images: every mip level is the same bright colour, so the bloom adds
        // exactly intensity · bright_pass(value).
        let mut post = Post::new(24, 16);
        let input = vec![[value, 0.5 * value, 0.25 * value]; 24 * 16];
        let params = scene(
            bloom(threshold, knee, intensity),
            ToneCurve::Exponential,
            exposure,
        );
        let (after, image) = post.run(&input, &params);
        let base = input[0].map(f64::from);
        let bright = bright_pass(base, f64::from(threshold), f64::from(knee));
        for c in 0..3 {
            let hdr = base[c] + f64::from(intensity) * bright[c];
            let got = f64::from(after[200][c]);
            assert!(
                (got - hdr).abs() <= 2e-3 * hdr.max(1.0),
                "value {value} channel {c}: {got} vs {hdr}"
            );
            let display = srgb(curve(ToneCurve::Exponential, hdr * f64::from(exposure)));
            let pixel = f64::from(image.get_pixel(12, 8)[c]);
            assert!(
                (pixel - display).abs() <= 1.0,
                "value {value} channel {c}: {pixel} vs {display:.2}"
            );
        }
    }
}

/// The sRGB encoding of linear `v`, in 8-bit levels.
fn srgb(v: f64) -> f64 {
    let v = v.clamp(0.0, 1.0);
    let e = if v <= 0.0031308 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    e * 255.0
}

#[test]
fn each_tone_curve_matches_its_formula_on_the_gpu() {
    let values: Vec<f32> = (0..64).map(|i| (i as f32 / 4.0 - 10.0).exp2()).collect();
    let mut post = Post::new(64, 1);
    let input: Vec<[f32; 3]> = values.iter().map(|v| [*v, *v, *v]).collect();
    for tm in ToneCurve::ALL {
        let off = BloomParams::default();
        for exposure in [0.0f32, 1.0, 3.0] {
            let (_, image) = post.run(&input, &scene(off, tm, exposure));
            for (i, v) in values.iter().enumerate() {
                let expected = srgb(curve(tm, f64::from(*v) * f64::from(exposure)));
                let got = f64::from(image.get_pixel(i as u32, 0)[0]);
                assert!(
                    (got - expected).abs() <= 1.0,
                    "{tm:?} at {v}·{exposure}: {got} vs {expected:.2}"
                );
                if exposure == 0.0 {
                    assert_eq!(got, 0.0, "{tm:?}: exposure 0 is black");
                }
            }
        }
        let (_, image) = post.run(&vec![[1e6; 3]; 64], &scene(off, tm, 1e3));
        assert!(
            image.get_pixel(0, 0)[0] >= 254,
            "{tm:?}: huge exposure is white"
        );
    }
}

#[test]
fn bloom_off_leaves_the_hdr_image_untouched() {
    let (w, h) = (64, 36);
    let mut post = Post::new(w, h);
    let input = blob(w, h, 50.0, 6.0);
    for off in [
        BloomParams {
            enabled: false,
            ..bloom(1.0, 0.5, 1.0)
        },
        bloom(1.0, 0.5, 0.0),
    ] {
        let (after, _) = post.run(&input, &scene(off, ToneCurve::Exponential, 1.0));
        for (a, b) in after.iter().zip(&input) {
            for c in 0..3 {
                // Exact up to the f16 storage of the input.
                let stored = half::f16::from_f32(b[c]).to_f32();
                assert_eq!(a[c], stored, "{off:?}");
            }
        }
    }
}

#[test]
fn tiny_odd_and_very_wide_outputs_bloom_without_error() {
    for (w, h) in [(1, 1), (7, 3), (2000, 3), (3, 700)] {
        let mut post = Post::new(w, h);
        let input = vec![[30.0f32, 10.0, 5.0]; (w * h) as usize];
        let (after, _) = post.run(
            &input,
            &scene(bloom(1.0, 0.5, 1.0), ToneCurve::Exponential, 1.0),
        );
        let added = f64::from(after[0][0]) - 30.0;
        // Uniform light above the threshold: bloom adds intensity · (30 − 1) everywhere.
        assert!((added - 29.0).abs() < 0.5, "{w}x{h}: added {added}");
        assert!(
            after.iter().all(|p| p.iter().all(|v| v.is_finite())),
            "{w}x{h}"
        );
    }
}

/// Dithering is a pipeline constant (`ToneVariant`): switched on and off on one pass, a
/// flat grey gains ±1 LSB of noise whose mean is the exact (unrounded) level, then
/// loses it again.
#[test]
fn dither_switches_on_and_off_and_keeps_the_mean() {
    let (w, h) = (64, 64);
    let mut post = Post::new(w, h);
    let input = vec![[0.3f32; 3]; (w * h) as usize];
    let off = BloomParams::default();
    let plain = scene(off, ToneCurve::Exponential, 1.0);
    let dithered = RenderScene {
        dither: true,
        ..scene(off, ToneCurve::Exponential, 1.0)
    };
    let reds =
        |image: &image::RgbaImage| image.pixels().map(|p| i32::from(p[0])).collect::<Vec<_>>();
    let flat = reds(&post.run(&input, &plain).1);
    let noisy = reds(&post.run(&input, &dithered).1);
    let again = reds(&post.run(&input, &plain).1);
    let level = flat[0];
    assert!(flat.iter().all(|&v| v == level), "undithered grey is flat");
    assert_eq!(again, flat, "dither off again gives the flat image");
    assert!(
        noisy.iter().all(|&v| (v - level).abs() <= 1),
        "±1 LSB at most"
    );
    let moved = noisy.iter().filter(|&&v| v != level).count();
    assert!(moved > noisy.len() / 4, "dither moves many pixels: {moved}");
    let mean = noisy.iter().map(|&v| f64::from(v)).sum::<f64>() / noisy.len() as f64;
    let exact = srgb(curve(ToneCurve::Exponential, f64::from(0.3f32)));
    assert!(
        (exact - f64::from(level)).abs() > 0.2,
        "the test needs a level between two codes"
    );
    eprintln!("dithered mean {mean:.3}, exact {exact:.3}, undithered {level}");
    // Interleaved gradient noise at two offsets gave 138.72 here: half a code low.
    // docs/rendering.md says 0.03 of a code; the hashed noise is the same every run.
    assert!((mean - exact).abs() < 0.03, "mean {mean} vs {exact:.3}");
}
