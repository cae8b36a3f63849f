//! A short soak: random play with scene reloads and settings changes stays finite, and
//! memory stays flat once warm (the long run is `vidda bench soak`).

use vidda::bench::soak::{SoakArgs, soak};
use vidda::game::Settings;

fn args(frames: u32, change_every: u32) -> SoakArgs {
    SoakArgs {
        frames,
        width: 32,
        height: 18,
        seed: 7,
        warmup: 100,
        reload_every: 100,
        change_every,
        json: None,
        progress_every: 0,
    }
}

#[test]
fn random_play_with_reloads_and_panel_changes_stays_finite() {
    // Clouds on (the default): before shaders/clouds.wgsl steered its branches past
    // lavapipe's uniform inlining, every cloud draw compiled a new shader copy and the
    // process grew ~2.4 MB a frame (~700 MB over these 300 frames).
    let settings = Settings::default();
    assert!(settings.clouds);
    let report = soak(&args(200, 10), settings.clone()).expect("soak runs");
    assert_eq!(report.non_finite_frames, 0, "{:?}", report.first_non_finite);
    assert_eq!(report.reloads, 2);
    assert!(report.settings_changed >= 12, "{}", report.settings_changed);

    // Without settings changes the GPU allocations after the warm-up must not grow:
    // reloads free what they replace.
    let report = soak(&args(300, 0), settings).expect("soak runs");
    assert_eq!(report.non_finite_frames, 0);
    let (gpu, rss) = (report.gpu_growth_mib(), report.rss_growth_mib());
    eprintln!("after warm-up: GPU {gpu:?} MiB, resident {rss:+.1} MiB");
    // lavapipe (CI's adapter) reports its allocations: a missing report fails the
    // check rather than skipping it.
    let gpu = gpu.expect("the adapter reports its GPU allocations");
    assert!(gpu.abs() < 0.5, "GPU memory grew by {gpu:.2} MiB");
    // Flat as a reader means it: a few MiB of allocator slack over 200 frames, where the
    // leak this test was written for grew ~2.4 MB a frame.
    assert!(
        rss < vidda::bench::soak::FLAT_MIB,
        "resident memory grew by {rss:.1} MiB"
    );
}
