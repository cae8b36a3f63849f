//! Parallax-occlusion mapping against the exact answer: the shipped march, run on the
//! GPU, converges to the f64 height-field intersection wherever the shader's clamp on
//! grazing view vectors does not apply.

use vidda::bench::parallax::{ParallaxBenchArgs, march_errors};
use vidda::render::Gpu;

#[test]
fn the_march_converges_to_the_exact_intersection() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let args = ParallaxBenchArgs {
        width: 160,
        height: 90,
        frames: 1,
        sample_stride: 2,
        json: None,
    };
    let sweep = march_errors(&gpu, &args, &[0, 4, 16, 64, 256]).expect("sweep");
    assert!(sweep.samples > 1000, "{} sample rays", sweep.samples);
    let free: Vec<f64> = sweep.errors.iter().map(|(_, e)| e.mean_unclamped).collect();
    // Parallax off is texels away; each finer march is closer, and the finest is
    // within a few hundredths of a texel of the exact crossing.
    assert!(free[0] > 1.0, "off: {free:?}");
    assert!(
        free[..4].windows(2).all(|w| w[1] < w[0]),
        "finer is closer: {free:?}"
    );
    assert!(free[4] < 0.05, "256 steps: {free:?}");
    // The old table measured 256 steps against its own 256-step image and printed 0;
    // against the exact answer the clamped grazing rays stay off.
    let all = sweep.errors[4].1;
    assert!(all.mean > free[4] && all.max > 1.0, "{all:?}");
}
