//! `vidda bench bloom`: the shipped mip-chain bloom against what a user would pick for
//! the same glow, both built for the chain's r50: the seed's ping-pong Gaussian run at
//! the pass count that reaches it, and a separable linear-sampled Gaussian on a reduced
//! image ([`super::gauss_bloom`]). Per size: GPU time on one harness, how far each
//! one's point response is from a Gaussian, and how much of the light above the
//! threshold it adds (references in [`super::bloom_error`]); then the share of a whole
//! frame spent in bloom and in the overlay.

use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;

use super::bloom_error::R50_PER_SIGMA;
use super::bloom_gpu::{Bench, KNEE, Method, PointResponse, THRESHOLD, Timed, time_methods};
use super::bloom_table::{self, FrameShare};
use super::gauss_bloom::{GaussBloom, GaussPlan};
use super::harness::Spread;
use super::headline::Headline;
use super::seed_bloom::{PASS_VARIANCE, SeedBloom};
use super::verdict::{Better, Verdict, verdict};
use crate::headless::RunError;
use crate::render::Gpu;
use crate::render::passes::bloom::BloomPass;

/// Options of `vidda bench bloom`.
#[derive(clap::Args, Clone, Debug)]
pub struct BloomBenchArgs {
    /// Blocks timed per size, each one run of every method, after two warm-up rounds
    /// (the median is reported); see `--slow-blocks` for a size whose round is slow.
    #[arg(long, visible_alias = "blocks", default_value_t = 15)]
    pub runs: u32,
    /// Blocks at a size where one round of every method takes over 2 s (the seed at
    /// 1280x720: some 20 s on a CPU rasterizer), after one warm-up round.
    #[arg(long, default_value_t = 5)]
    pub slow_blocks: u32,
    /// Also write the rows as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// One method at one size.
#[derive(Clone, Debug, Serialize)]
pub struct BloomRow {
    /// Output size.
    pub size: [u32; 2],
    /// "mip chain (shipped)", "linear-sampled Gaussian" or "seed's Gaussian".
    pub method: String,
    /// Mip levels, blur passes, or the reduction and the taps.
    pub passes: String,
    /// GPU time, median over the blocks, ms; `None` where not timed.
    pub gpu_ms: Option<f64>,
    /// GPU time over the blocks: smallest, median, largest.
    pub gpu_spread: Option<Spread>,
    /// Why the row was not timed: the passes and the estimated time of one run.
    pub not_timed: Option<String>,
    /// Radius holding half the light added around one bright pixel, px.
    pub r50_px: Option<f64>,
    /// The r50 the method was built for (the chain's), px; `None` for the chain.
    pub target_r50_px: Option<f64>,
    /// L1 distance of the point's added light from a pixel-integrated Gaussian of the
    /// row's own r50, both normalised to sum 1 (0 the same, 2 disjoint).
    pub psf_l1: Option<f64>,
    /// Light added around the point over its light above the threshold (f64).
    pub energy_point: Option<f64>,
    /// Light added to the default scene's HDR frame over its light above the
    /// threshold (f64).
    pub energy_scene: Option<f64>,
}

/// How one size was timed and what the per-block ratios say.
#[derive(Clone, Debug, Serialize)]
pub struct SizeTiming {
    /// Output size.
    pub size: [u32; 2],
    /// Blocks kept.
    pub blocks: usize,
    /// Warm-up rounds before them.
    pub warmup: usize,
    /// Wall time of the first round of every method, s (it sets the block count).
    pub round_s: f64,
    /// The chain's GPU time over the linear-sampled Gaussian's, per block.
    pub chain_over_gauss_blocks: Vec<f64>,
    /// Their spread.
    pub chain_over_gauss: Spread,
    /// The chain's over the seed's at the same r50, where the seed was timed.
    pub chain_over_seed: Option<Spread>,
    /// The chain against the Gaussian, goal ≤ 1×.
    pub verdict: Verdict,
}

/// Everything the bench measured.
#[derive(Clone, Debug, Serialize)]
pub struct BloomReport {
    /// The adapter.
    pub adapter: String,
    /// One row per method and size.
    pub rows: Vec<BloomRow>,
    /// Per size: blocks and ratios.
    pub timing: Vec<SizeTiming>,
    /// The suite's row of the README's performance table.
    pub headline: Headline,
    /// The default scene with bloom, panel and HUD.
    pub frame: FrameShare,
}

/// Output sizes, smallest first: each size's seed cost predicts the next one's.
pub const SIZES: [(u32, u32); 3] = [(320, 180), (1280, 720), (3840, 2160)];
/// A seed run estimated to take longer than this is not timed, s.
const SEED_RUN_LIMIT_S: f64 = 30.0;
/// The size the headline is taken at.
const HEADLINE_SIZE: [u32; 2] = [1280, 720];

/// Blur passes of the seed whose r50 is that of a Gaussian of σ `sigma`: σ² per axis
/// grows by [`PASS_VARIANCE`] with each pair of passes (one along x, one along y), so
/// the nearest whole number of pairs, at least one.
pub fn seed_passes(sigma: f64) -> u32 {
    let pairs = (sigma * sigma / PASS_VARIANCE).round();
    if pairs.is_finite() {
        2 * (pairs as u32).max(1)
    } else {
        2
    }
}

/// The seed's r50 after `passes` blur passes, by the model (for the table).
fn seed_r50(passes: u32) -> f64 {
    (f64::from(passes / 2) * PASS_VARIANCE).sqrt() * R50_PER_SIGMA
}

/// What one full-size seed pass cost at a measured size, for the next size's estimate.
#[derive(Clone, Copy, Debug)]
struct SeedCost {
    size: (u32, u32),
    ms_per_pass: f64,
}

/// The rows and timing of one size, and the seed's cost there if it ran.
struct SizeResult {
    rows: Vec<BloomRow>,
    timing: SizeTiming,
    seed_cost: Option<SeedCost>,
}

fn row(size: (u32, u32), method: &str, passes: String, point: Option<PointResponse>) -> BloomRow {
    let finite = |v: f64| v.is_finite().then_some(v);
    BloomRow {
        size: [size.0, size.1],
        method: method.into(),
        passes,
        gpu_ms: None,
        gpu_spread: None,
        not_timed: None,
        r50_px: point.and_then(|p| finite(p.r50)),
        target_r50_px: None,
        psf_l1: point.and_then(|p| finite(p.psf_l1)),
        energy_point: point.and_then(|p| finite(p.energy)),
        energy_scene: None,
    }
}

/// The seed's estimated seconds for one run of `passes` at `size`, from its cost at
/// the size before: a run is its bright pass, its blurs and its composite, each over
/// the whole frame.
fn seed_estimate_s(size: (u32, u32), passes: u32, cost: Option<SeedCost>) -> Option<f64> {
    let pixels = |s: (u32, u32)| f64::from(s.0) * f64::from(s.1);
    cost.map(|c| c.ms_per_pass * pixels(size) / pixels(c.size) * f64::from(passes + 2) / 1000.0)
}

/// The rows of one size, untimed: the chain, the linear-sampled Gaussian, the seed.
fn rows_of(
    size: (u32, u32),
    mips: u32,
    plan: &GaussPlan,
    passes: u32,
    [chain, gauss, seed]: [Option<PointResponse>; 3],
) -> Vec<BloomRow> {
    let reduced = format!(
        "÷{}, {} taps in {} fetches per axis",
        plan.factor,
        plan.taps(),
        plan.fetch_count()
    );
    let model = format!(
        "{passes} passes (r50 {:.1} px by the model)",
        seed_r50(passes)
    );
    vec![
        row(size, "mip chain (shipped)", format!("{mips} mips"), chain),
        row(size, "linear-sampled Gaussian", reduced, gauss),
        row(size, "seed's Gaussian", model, seed),
    ]
}

/// Measures the chain and both alternatives at `size`, the seed only where its run is
/// estimated at most [`SEED_RUN_LIMIT_S`]; `cost` is the seed's at the size before.
fn measure(
    size: (u32, u32),
    args: &BloomBenchArgs,
    cost: Option<SeedCost>,
) -> Result<SizeResult, RunError> {
    eprintln!("bloom bench: {}x{}", size.0, size.1);
    let mut bench = Bench::new(size)?;
    let adapter = bench.gpu.adapter_summary().0;
    let mut chain = BloomPass::new(&bench.gpu.device, &bench.frame);
    let mips = chain.mip_count();
    let chain_point = bench.point_response(&mut Method::Chain(&mut chain))?;
    let sigma = chain_point.r50 / R50_PER_SIGMA;
    let (device, queue) = (&bench.gpu.device, &bench.gpu.queue);
    let gauss = GaussBloom::new(device, queue, &bench.frame, (THRESHOLD, KNEE), sigma);
    let gauss_point = bench.point_response(&mut Method::Gauss(&gauss))?;
    let passes = seed_passes(sigma);
    let too_slow = seed_estimate_s(size, passes, cost).filter(|&s| s > SEED_RUN_LIMIT_S);
    let (device, queue) = (&bench.gpu.device, &bench.gpu.queue);
    let seed = too_slow
        .is_none()
        .then(|| SeedBloom::new(device, queue, &bench.frame, THRESHOLD, KNEE));
    let seed_point = match &seed {
        Some(s) => Some(bench.point_response(&mut Method::Seed(s, passes))?),
        None => None,
    };
    let plan = gauss.plan().clone();
    let mut methods = vec![Method::Chain(&mut chain), Method::Gauss(&gauss)];
    methods.extend(seed.as_ref().map(|s| Method::Seed(s, passes)));
    eprintln!("bloom bench: timing {} methods", methods.len());
    let timed = time_methods(&mut bench, &mut methods, (args.runs, args.slow_blocks))?;
    let points = [Some(chain_point), Some(gauss_point), seed_point];
    let mut rows = rows_of(size, mips, &plan, passes, points);
    if let (Some(s), Some(c)) = (too_slow, cost) {
        rows[2].not_timed = Some(format!(
            "not timed: {passes} passes ≈ {s:.0} s a run on {adapter} ({:.1} ms a full-size \
             pass at {}x{}, scaled by pixels)",
            c.ms_per_pass, c.size.0, c.size.1
        ));
    }
    fill_timing(&mut rows, &timed, chain_point.r50);
    let seed_cost = seed.is_some().then(|| SeedCost {
        size,
        ms_per_pass: timed.blocks.median(2) / f64::from(passes + 2),
    });
    Ok(SizeResult {
        rows,
        timing: size_timing(size, &timed),
        seed_cost,
    })
}

/// Each timed row's times and scene energy; the alternatives' target r50.
fn fill_timing(rows: &mut [BloomRow], timed: &Timed, target_r50: f64) {
    for (k, row) in rows.iter_mut().enumerate().take(timed.blocks.things()) {
        row.gpu_ms = Some(timed.blocks.median(k));
        row.gpu_spread = Some(timed.blocks.spread(k));
        row.energy_scene = Some(timed.energy[k]);
    }
    for row in rows.iter_mut().skip(1) {
        row.target_r50_px = Some(target_r50).filter(|r| r.is_finite());
    }
}

/// The blocks and ratios of one size: methods 0, 1 and (if timed) 2 are the chain,
/// the linear-sampled Gaussian and the seed.
fn size_timing(size: (u32, u32), timed: &Timed) -> SizeTiming {
    let ratios = timed.blocks.ratios(0, 1);
    SizeTiming {
        size: [size.0, size.1],
        blocks: timed.blocks.of(0).len(),
        warmup: timed.warmup,
        round_s: timed.round_s,
        chain_over_gauss: Spread::of(&ratios),
        verdict: verdict(&ratios, 1.0, Better::Lower),
        chain_over_gauss_blocks: ratios,
        chain_over_seed: (timed.blocks.things() > 2).then(|| timed.blocks.ratio(0, 2)),
    }
}

/// The suite's headline: the chain's time and PSF error at [`HEADLINE_SIZE`] and its
/// verdict against the linear-sampled Gaussian.
fn headline(rows: &[BloomRow], timing: &[SizeTiming]) -> Headline {
    let chain = rows
        .iter()
        .find(|r| r.size == HEADLINE_SIZE && r.method.starts_with("mip chain"));
    let at = timing.iter().find(|t| t.size == HEADLINE_SIZE);
    let number = |v: Option<f64>, d: usize| v.map_or("—".into(), |v| format!("{v:.d$}"));
    let figure = format!(
        "mip chain {} ms at {}x{}, PSF L1 {} against a Gaussian of its r50",
        number(chain.and_then(|r| r.gpu_ms), 1),
        HEADLINE_SIZE[0],
        HEADLINE_SIZE[1],
        number(chain.and_then(|r| r.psf_l1), 2),
    );
    Headline::with_goal(
        figure,
        "the seed's Gaussian and a linear-sampled Gaussian, both at the chain's r50",
        &at.map_or_else(|| Spread::of(&[]), |t| t.chain_over_gauss),
        at.map_or(Verdict::NotMeasured, |t| t.verdict),
        "≤ 1× the Gaussian's time",
    )
}

/// Runs the suite, prints the tables and writes JSON if asked.
pub fn run(args: &BloomBenchArgs) -> Result<(), RunError> {
    let started = Instant::now();
    let (mut rows, mut timing, mut cost) = (Vec::new(), Vec::new(), None);
    for size in SIZES {
        let result = measure(size, args, cost)?;
        cost = result.seed_cost.or(cost);
        rows.extend(result.rows);
        timing.push(result.timing);
    }
    let frame = bloom_table::frame_share(args.runs.max(5))?;
    let adapter = Gpu::headless().map_err(RunError::Gpu)?.adapter_summary().0;
    let headline = headline(&rows, &timing);
    bloom_table::print(&rows, &timing, &adapter, &headline, &frame);
    eprintln!(
        "bloom bench: {:.0} s in all",
        started.elapsed().as_secs_f64()
    );
    if let Some(path) = &args.json {
        let report = BloomReport {
            adapter,
            rows,
            timing,
            headline,
            frame,
        };
        let bytes = serde_json::to_vec_pretty(&report).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_seed_runs_the_pairs_of_passes_that_reach_a_sigma() {
        // The chain's r50 of 28.8 px at 1280x720 needs 210 pairs: 420 passes.
        assert_eq!(seed_passes(28.8 / R50_PER_SIGMA), 420);
        let passes = seed_passes(7.0 / R50_PER_SIGMA);
        assert_eq!(passes % 2, 0, "as many along x as along y");
        assert!(
            (seed_r50(passes) / 7.0 - 1.0).abs() < 0.05,
            "{}",
            seed_r50(passes)
        );
        assert_eq!(seed_passes(f64::NAN), 2, "a radius not measured: one pair");
        assert_eq!(seed_passes(0.1), 2);
    }
}
