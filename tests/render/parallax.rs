//! Parallax-occlusion mapping against the exact answer: the shipped march, run on the
//! GPU, converges to the f64 height-field intersection wherever the shader's clamp on
//! grazing view vectors does not apply.

use vidda::bench::parallax::{ErrorSweep, ParallaxBenchArgs, march_errors};
use vidda::render::Gpu;

/// The march's errors at `steps` layers on a `width × height` view, every second pixel.
fn sweep(width: u32, height: u32, steps: &[u32]) -> ErrorSweep {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let args = ParallaxBenchArgs {
        width,
        height,
        frames: 1,
        sample_stride: 2,
        json: None,
    };
    march_errors(&gpu, &args, steps).expect("sweep")
}

#[test]
fn the_march_converges_to_the_exact_intersection() {
    let sweep = sweep(160, 90, &[0, 4, 16, 64, 256]);
    assert!(sweep.samples > 1000, "{} sample rays", sweep.samples);
    // Without the screen limit on its layers: parallax off is texels away, each finer
    // march is closer, and the finest is within a few hundredths of a texel of the
    // exact crossing.
    let free: Vec<f64> = sweep
        .errors
        .iter()
        .map(|(_, _, e)| e.mean_unclamped)
        .collect();
    assert!(free[0] > 1.0, "off: {free:?}");
    assert!(
        free[..4].windows(2).all(|w| w[1] < w[0]),
        "finer is closer: {free:?}"
    );
    assert!(free[4] < 0.05, "256 steps: {free:?}");
    // The old table measured 256 steps against its own 256-step image and printed 0;
    // against the exact answer the clamped grazing rays stay off.
    let all = sweep.errors[4].2;
    assert!(all.mean > free[4] && all.max > 1.0, "{all:?}");
}

#[test]
fn the_shipped_march_lands_within_a_fraction_of_a_pixel() {
    // The shipped march takes no more layers than twice the pixels its offset crosses
    // on screen: in texels it stays off where a pixel spans many, but on screen it is
    // a small fraction of a pixel from the exact crossing, where parallax off is not.
    let sweep = sweep(320, 180, &[0, 8, 32, 256]);
    let pixels: Vec<(f64, f64)> = sweep
        .errors
        .iter()
        .map(|(_, e, _)| (e.mean_pixels, e.p95_pixels))
        .collect();
    eprintln!("mean and p95 pixels at off, 8, 32, 256 layers: {pixels:?}");
    assert!(pixels[0].0 > 0.2, "parallax off is visibly off: {pixels:?}");
    for &(mean, p95) in &pixels[2..] {
        // Half-pixel layers, and the last two interpolated: about half a layer at worst.
        assert!(mean < 0.1 && p95 < 0.6, "{pixels:?}");
    }
    // The limit trades texels nobody sees for layers: without it the march is closer
    // in texels at 32 layers, and with it no further off on screen than a tenth of one.
    let (shipped, without) = (sweep.errors[2].1, sweep.errors[2].2);
    assert!(shipped.mean >= without.mean, "{shipped:?} {without:?}");
}
