//! `vidda bench bloom`'s printed report, and the whole frame's share of bloom and the
//! overlay it ends with.

use serde::Serialize;

use super::bloom::{BloomRow, SizeTiming};
use super::headline::Headline;
use crate::game::Settings;
use crate::headless::{self, RenderOptions, RunError};
use crate::scene::default_scene;

/// Share of one frame per pass, from `vidda render`'s report.
#[derive(Clone, Debug, Serialize)]
pub struct FrameShare {
    /// Output size.
    pub size: [u32; 2],
    /// Whole frame, CPU wall time including the GPU wait, median ms.
    pub frame_ms: f64,
    /// GPU ms per pass (median).
    pub passes: Vec<(String, f64)>,
    /// Bloom's share of the summed pass times, %.
    pub bloom_percent: f64,
    /// The overlay's share of the summed pass times, %.
    pub ui_percent: f64,
}

/// The default scene at 1280×720 with bloom, panel and HUD, as `vidda render` runs it.
pub fn frame_share(frames: u32) -> Result<FrameShare, RunError> {
    let settings = Settings {
        ui: true,
        hud: true,
        ..Settings::default()
    };
    let opts = RenderOptions {
        width: 1280,
        height: 720,
        frames,
        dt: 1.0 / 60.0,
        scene: default_scene(),
        input: None,
        settings,
    };
    let (report, _) = headless::run(&opts)?;
    let passes: Vec<(String, f64)> = report
        .gpu_ms
        .iter()
        .map(|(k, v)| (k.clone(), v.median))
        .collect();
    let total: f64 = passes.iter().map(|p| p.1).sum();
    let share = |name: &str| {
        100.0 * passes.iter().find(|p| p.0 == name).map_or(0.0, |p| p.1) / total.max(1e-9)
    };
    Ok(FrameShare {
        size: [1280, 720],
        frame_ms: report.cpu_ms.frame_total.median,
        bloom_percent: share("bloom"),
        ui_percent: share("ui"),
        passes,
    })
}

/// `v` with `decimals` decimals, or a dash where it was not measured.
fn cell(v: Option<f64>, decimals: usize) -> String {
    v.filter(|v| v.is_finite())
        .map_or_else(|| "—".into(), |v| format!("{v:.decimals$}"))
}

/// The table's line for `r`.
fn table_line(r: &BloomRow) -> String {
    let time = match (&r.not_timed, r.gpu_ms) {
        (Some(why), _) => why.clone(),
        (None, ms) => cell(ms, 2),
    };
    let r50 = match (r.r50_px, r.target_r50_px) {
        (Some(got), Some(target)) => format!("{got:.1} ({:+.1} %)", 100.0 * (got / target - 1.0)),
        (got, _) => cell(got, 1),
    };
    format!(
        "| {}x{} | {} | {} | {time} | {r50} | {} | {} | {} |",
        r.size[0],
        r.size[1],
        r.method,
        r.passes,
        cell(r.psf_l1, 3),
        cell(r.energy_point, 3),
        cell(r.energy_scene, 3),
    )
}

/// The per-block ratios and the blocks behind them, one line.
fn ratio_line(timing: &[SizeTiming]) -> String {
    let sizes = |f: &dyn Fn(&SizeTiming) -> Option<String>| -> String {
        timing
            .iter()
            .filter_map(|t| Some(format!("{}x{} {}", t.size[0], t.size[1], f(t)?)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let blocks = sizes(&|t| {
        let slow = if t.warmup < 2 {
            format!(
                ", a round of every method taking {:.1} s, over 2 s: --slow-blocks",
                t.round_s
            )
        } else {
            String::new()
        };
        let rounds = if t.warmup == 1 { "round" } else { "rounds" };
        Some(format!(
            "{} blocks after {} warm-up {rounds}{slow}",
            t.blocks, t.warmup
        ))
    });
    format!(
        "Ratio per block, chain / linear-sampled Gaussian: {} ({}); chain / seed at the same \
         r50: {}. Blocks: {blocks}.",
        sizes(&|t| Some(t.chain_over_gauss.times(2))),
        sizes(&|t| Some(t.verdict.to_string())),
        sizes(&|t| t.chain_over_seed.map(|s| s.times(3))),
    )
}

/// Prints the table, the ratio line, the method, the headline and the frame share.
pub fn print(
    rows: &[BloomRow],
    timing: &[SizeTiming],
    adapter: &str,
    headline: &Headline,
    frame: &FrameShare,
) {
    println!(
        "| size | method | passes / taps | GPU ms | r50 px (vs the chain's) | PSF L1 | \
         energy, point | energy, scene |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for r in rows {
        println!("{}", table_line(r));
    }
    let sizes: Vec<String> = timing
        .iter()
        .map(|t| format!("{}x{}", t.size[0], t.size[1]))
        .collect();
    println!(
        "\nGPU timestamps on {adapter} at {}, the median over blocks of one run of every \
         method in an order rotating block by block, on the default scene's HDR frame \
         (threshold 1.5, knee 0.5); r50 is the radius holding half the light added around \
         one pixel of 1000 in the middle of the frame, PSF L1 the L1 distance (0 the same, \
         2 disjoint) of that added light, normalised to sum 1, from a 2D Gaussian of the \
         row's own r50 integrated over each pixel in f64, and energy the light added over \
         the light above the threshold computed in f64 on the CPU from the soft-knee curve, \
         for the point and for the scene frame.",
        sizes.join(", ")
    );
    println!("{}", ratio_line(timing));
    println!(
        "Headline: {}; against {}; {}; {}.",
        headline.figure, headline.against, headline.spread, headline.verdict
    );
    println!(
        "Default scene 1280x720 with bloom, panel and HUD: frame {:.1} ms; bloom {:.1} %, UI {:.1} % of GPU pass time ({})",
        frame.frame_ms,
        frame.bloom_percent,
        frame.ui_percent,
        frame
            .passes
            .iter()
            .map(|(n, ms)| format!("{n} {ms:.1}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}
