//! `vidda bench bloom`: the shipped mip-chain bloom against the seed's ping-pong
//! Gaussian on the same HDR frame, with the blur radius each reaches, and the share of
//! a whole frame spent in bloom and in the overlay.

use std::path::PathBuf;

use serde::Serialize;

use super::harness::{Blocks, Harness, Spread};
use super::seed_bloom::{PASS_VARIANCE, SeedBloom};
use crate::frame::Offscreen;
use crate::game::{Game, Settings};
use crate::headless::{self, RenderOptions, RunError};
use crate::render::Gpu;
use crate::render::extract::{BloomParams, RenderScene};
use crate::render::offscreen::{OffscreenTarget, read_hdr, write_hdr};
use crate::render::passes::bloom::BloomPass;
use crate::render::passes::{Encode, FrameResources, Gpu as PassGpu, Pass, PassInputs};
use crate::render::scene_data::SceneData;
use crate::render::timing::GpuTimer;
use crate::scene::{default_scene, spawn_scene};

/// Options of `vidda bench bloom`.
#[derive(clap::Args, Clone, Debug)]
pub struct BloomBenchArgs {
    /// Blocks timed per size, each one run of every method, after two warm-up rounds
    /// (the median is reported).
    #[arg(long, visible_alias = "blocks", default_value_t = 15)]
    pub runs: u32,
    /// Also write the rows as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// One method at one size.
#[derive(Clone, Debug, Serialize)]
pub struct BloomRow {
    /// Output size.
    pub size: [u32; 2],
    /// "mip chain", "seed, 10 passes", …
    pub method: String,
    /// Blur passes (mip levels for the chain).
    pub passes: u32,
    /// GPU time, median over the blocks, ms (extrapolated rows: from the measured rows).
    pub gpu_ms: f64,
    /// Radius holding half the added light of a point, pixels.
    pub r50_px: f64,
    /// The same as a share of the output height, %.
    pub r50_percent_height: f64,
    /// Whether the row is extrapolated rather than measured.
    pub extrapolated: bool,
    /// The chain's row only: its time over the seed's at the same radius, block by
    /// block (each block's own seed runs extrapolated): smallest, median, largest.
    pub vs_seed: Option<Spread>,
}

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

/// Everything the bench measured.
#[derive(Clone, Debug, Serialize)]
pub struct BloomReport {
    /// The adapter.
    pub adapter: String,
    /// One row per method and size.
    pub rows: Vec<BloomRow>,
    /// The default scene with bloom, panel and HUD.
    pub frame: FrameShare,
}

const THRESHOLD: f32 = 1.5;
const KNEE: f32 = 0.5;

/// The default scene's HDR image at `size`, without bloom.
fn scene_hdr(gpu: &Gpu, size: (u32, u32)) -> Result<Vec<[f32; 3]>, RunError> {
    let settings = Settings {
        bloom: false,
        ..Settings::default()
    };
    let mut game = Game::new(settings);
    spawn_scene(&mut game.world, &default_scene()).map_err(RunError::Usage)?;
    let mut offscreen = Offscreen::with_game(gpu, game, size).map_err(RunError::Gpu)?;
    offscreen.frame(1.0 / 60.0);
    offscreen.hdr(gpu).map_err(RunError::Io)
}

/// A method under test: records itself onto `frame.hdr`, timed in the given slot.
enum Method<'a> {
    Chain(&'a mut BloomPass),
    Seed(&'a SeedBloom, u32),
}

struct Bench {
    gpu: Gpu,
    frame: FrameResources,
    target: OffscreenTarget,
    timer: GpuTimer,
    scene: RenderScene,
    /// Empty: bloom reads none of it.
    data: SceneData,
}

impl Bench {
    /// Uploads `input`, runs `method` once, waits; returns GPU ms and the HDR result.
    fn run(&mut self, method: &mut Method<'_>, input: &[[f32; 3]]) -> Result<f64, RunError> {
        write_hdr(&self.gpu.queue, &self.frame.hdr.texture, input);
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        self.timer.begin_frame();
        let gpu = PassGpu {
            device: &self.gpu.device,
            queue: &self.gpu.queue,
        };
        match method {
            Method::Chain(pass) => {
                let inputs = PassInputs {
                    scene: &self.scene,
                    ui: None,
                    data: &self.data,
                };
                pass.prepare(&gpu, &self.frame, &inputs);
                let mut ctx = Encode::new(
                    &mut encoder,
                    &self.frame,
                    &self.target.output,
                    gpu,
                    Some(&mut self.timer),
                );
                pass.encode(&mut ctx, &inputs);
            }
            Method::Seed(seed, passes) => {
                seed.encode(
                    &mut encoder,
                    &self.frame,
                    *passes,
                    Some((&mut self.timer, 0)),
                );
            }
        }
        self.timer.resolve(&mut encoder);
        self.gpu.queue.submit([encoder.finish()]);
        self.timer.after_submit();
        self.gpu.wait_idle().map_err(RunError::Gpu)?;
        Ok(self.timer.latest().first().map_or(f64::NAN, |(_, ms)| *ms))
    }

    /// Radius holding half the light `method` adds around one bright pixel.
    fn r50(&mut self, method: &mut Method<'_>) -> Result<f64, RunError> {
        let (w, h) = self.frame.size;
        let (cx, cy) = (w / 2, h / 2);
        let mut point = vec![[0.0f32; 3]; (w * h) as usize];
        point[(cy * w + cx) as usize] = [1000.0; 3];
        self.run(method, &point)?;
        let out = read_hdr(&self.gpu.device, &self.gpu.queue, &self.frame.hdr.texture)
            .map_err(RunError::Io)?;
        let mut rings: Vec<(f64, f64)> = out
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let (x, y) = (
                    (i as u32 % w) as f64 - cx as f64,
                    (i as u32 / w) as f64 - cy as f64,
                );
                let added = f64::from(p[0]) - f64::from(point[i][0]);
                ((x * x + y * y).sqrt(), added.max(0.0))
            })
            .collect();
        rings.sort_by(|a, b| a.0.total_cmp(&b.0));
        let total: f64 = rings.iter().map(|r| r.1).sum();
        let mut sum = 0.0;
        for (r, e) in rings {
            sum += e;
            if sum >= 0.5 * total {
                return Ok(r);
            }
        }
        Ok(f64::NAN)
    }
}

/// GPU ms per block of the chain and of the seed at 2 and 10 passes, on one
/// [`Harness`]: two warm-up rounds, then `runs` blocks of one run each, the order
/// rotating.
fn time_methods(
    bench: &mut Bench,
    (chain, seed): (&mut BloomPass, &SeedBloom),
    input: &[[f32; 3]],
    runs: u32,
) -> Result<Blocks<f64>, RunError> {
    let mut methods = [
        Method::Chain(chain),
        Method::Seed(seed, 2),
        Method::Seed(seed, 10),
    ];
    let harness = Harness {
        warmup: 2,
        blocks: runs as usize,
    };
    harness.run(methods.len(), |k| bench.run(&mut methods[k], input))
}

/// Measures both methods at `size`.
fn measure(size: (u32, u32), runs: u32) -> Result<Vec<BloomRow>, RunError> {
    let gpu = Gpu::headless().map_err(RunError::Gpu)?;
    let input = scene_hdr(&gpu, size)?;
    let frame = FrameResources::new(&gpu.device, size.0, size.1);
    let timer = GpuTimer::new(&gpu.device, &gpu.queue, &["bloom"]).ok_or_else(|| {
        RunError::Usage("this adapter has no timestamp queries, which the bloom bench needs".into())
    })?;
    let mut chain = BloomPass::new(&gpu.device, &frame);
    let seed = SeedBloom::new(&gpu.device, &gpu.queue, &frame, THRESHOLD, KNEE);
    let scene = RenderScene {
        bloom: BloomParams {
            enabled: true,
            threshold: THRESHOLD,
            knee: KNEE,
            intensity: 1.0,
        },
        ..Default::default()
    };
    let target = OffscreenTarget::new(&gpu.device, size.0, size.1);
    let mut bench = Bench {
        data: SceneData::new(&gpu),
        gpu,
        frame,
        target,
        timer,
        scene,
    };
    let row = |method: &str, passes, gpu_ms, r50_px: f64, extrapolated| BloomRow {
        size: [size.0, size.1],
        method: method.to_string(),
        passes,
        gpu_ms,
        r50_px,
        r50_percent_height: 100.0 * r50_px / f64::from(size.1),
        extrapolated,
        vs_seed: None,
    };
    let mips = chain.mip_count();
    let blocks = time_methods(&mut bench, (&mut chain, &seed), &input, runs)?;
    // A point's bloom must pass the threshold: the point image uses threshold 1.5 too.
    let chain_r50 = bench.r50(&mut Method::Chain(&mut chain))?;
    let seed_r50 = bench.r50(&mut Method::Seed(&seed, 10))?;
    // The seed's blur is Gaussian: σ² per axis grows by PASS_VARIANCE every two passes,
    // and r50 = σ·√(2 ln 2). Its time is linear in the passes (measured at 2 and 10).
    let sigma = chain_r50 / (2.0 * std::f64::consts::LN_2).sqrt();
    let passes = (2.0 * sigma * sigma / PASS_VARIANCE).ceil().max(2.0) as u32;
    let same = |two: f64, ten: f64| two + (ten - two) / 8.0 * f64::from(passes.saturating_sub(2));
    // Per block: the chain over the seed at its radius, from that block's two runs.
    let per_block: Vec<f64> = (0..blocks.of(0).len())
        .map(|b| blocks.of(0)[b] / same(blocks.of(1)[b], blocks.of(2)[b]))
        .collect();
    let (chain_ms, seed2, seed10) = (blocks.median(0), blocks.median(1), blocks.median(2));
    Ok(vec![
        BloomRow {
            vs_seed: Some(Spread::of(&per_block)),
            ..row("mip chain (shipped)", mips, chain_ms, chain_r50, false)
        },
        row("seed, 2 passes", 2, seed2, f64::NAN, false),
        row("seed, 10 passes", 10, seed10, seed_r50, false),
        row(
            "seed at the chain's radius",
            passes,
            same(seed2, seed10),
            chain_r50,
            true,
        ),
    ])
}

/// The default scene at 1280×720 with bloom, panel and HUD, as `vidda render` runs it.
fn frame_share(frames: u32) -> Result<FrameShare, RunError> {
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

/// Runs the suite, prints the tables and writes JSON if asked.
pub fn run(args: &BloomBenchArgs) -> Result<(), RunError> {
    let runs = args.runs.max(1);
    let mut rows = Vec::new();
    for size in [(1280, 720), (1920, 1080)] {
        rows.extend(measure(size, runs)?);
    }
    let frame = frame_share(runs.max(5))?;
    let adapter = Gpu::headless().map_err(RunError::Gpu)?.adapter_summary().0;
    println!("| size | method | passes | GPU ms | r50 px | r50 % of height |");
    println!("| --- | --- | --- | --- | --- | --- |");
    for r in &rows {
        let mark = if r.extrapolated {
            " (extrapolated)"
        } else {
            ""
        };
        let r50 = if r.r50_px.is_finite() {
            format!("{:.1}", r.r50_px)
        } else {
            "—".into()
        };
        let pct = if r.r50_px.is_finite() {
            format!("{:.2}", r.r50_percent_height)
        } else {
            "—".into()
        };
        println!(
            "| {}x{} | {}{mark} | {} | {:.2} | {r50} | {pct} |",
            r.size[0], r.size[1], r.method, r.passes, r.gpu_ms
        );
    }
    for pair in rows.chunks(4) {
        if let [chain, _, ten, _] = pair {
            // The extrapolation's model checked where it can be: r50 after 10 passes.
            let predicted = (5.0 * PASS_VARIANCE).sqrt() * (2.0 * std::f64::consts::LN_2).sqrt();
            println!(
                "{}x{}: the chain takes {} the seed's time at the same radius, per block \
                 (seed model: r50 after 10 passes {predicted:.2} px predicted, {:.2} measured)",
                chain.size[0],
                chain.size[1],
                chain.vs_seed.unwrap_or_default().times(3),
                ten.r50_px
            );
        }
    }
    println!(
        "\nGPU timestamps on {adapter}, median of {runs} blocks after 2 warm-up rounds, a block \
         being one run of every method in an order that rotates block by block, on the default \
         scene's HDR frame; r50 = radius holding half the light added around one bright pixel."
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
    if let Some(path) = &args.json {
        let report = BloomReport {
            adapter,
            rows,
            frame,
        };
        let bytes = serde_json::to_vec_pretty(&report).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}
