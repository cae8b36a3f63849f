//! `vidda bench frame`: what a frame costs against the number of objects — the stress
//! grid of 10 to 100,000 cubes, static and with every cube moving — split into the CPU's
//! phases (simulation, extract, upload, encode) and the GPU's passes.

use std::path::PathBuf;
use std::time::Instant;

use bevy_ecs::prelude::*;
use serde::Serialize;

use super::harness::{Harness, Spread};
use super::headline::Headline;
use crate::frame::Offscreen;
use crate::game::{Game, Mesh, Settings, Transform};
use crate::headless::{RunError, Stat};
use crate::render::Gpu;
use crate::scene::{spawn_scene, stress_scene};

/// Options of `vidda bench frame`.
#[derive(clap::Args, Clone, Debug)]
pub struct FrameBenchArgs {
    /// Cube counts, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [10usize, 1_000, 10_000, 100_000])]
    pub cubes: Vec<usize>,
    /// Output width, pixels (small: the CPU side is what scales with objects).
    #[arg(long, default_value_t = 320)]
    pub width: u32,
    /// Output height, pixels.
    #[arg(long, default_value_t = 180)]
    pub height: u32,
    /// Blocks timed, each one frame of every case (the median is reported).
    #[arg(long, visible_alias = "blocks", default_value_t = 30)]
    pub frames: u32,
    /// Rounds of one frame per case drawn first and not timed (mesh builds, uploads,
    /// caches).
    #[arg(long, default_value_t = 5)]
    pub warmup: u32,
    /// Also write the rows as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// One cube count, static or moving.
#[derive(Clone, Debug, Serialize)]
pub struct FrameRow {
    /// Cubes in the grid (plus the floor).
    pub cubes: usize,
    /// Every cube moved every frame.
    pub moving: bool,
    /// Instances drawn.
    pub instances: usize,
    /// Draw calls of the scene pass.
    pub draw_calls: u32,
    /// Triangles the scene pass submitted.
    pub triangles: u64,
    /// `Game::frame`: input, fixed steps, physics, ms.
    pub sim_ms: Stat,
    /// World → render scene, ms.
    pub extract_ms: Stat,
    /// `Renderer::prepare`: uploads, light clusters, shadow plan, ms.
    pub prepare_ms: Stat,
    /// Recording the passes, ms.
    pub encode_ms: Stat,
    /// `Queue::submit` (wgpu's validation and tracking, the driver's submit), ms.
    pub submit_ms: Stat,
    /// Sum of the five above: the CPU's share of a frame, ms.
    pub cpu_ms: Stat,
    /// The same over the blocks: smallest, median, largest.
    pub cpu_spread: Spread,
    /// Sum of the passes' GPU times (timestamp queries), ms.
    pub gpu_ms: Option<Stat>,
    /// Wall time of the whole frame, GPU included, ms.
    pub frame_ms: Stat,
}

/// Moves every cube (not the floor) by a millimetre, up or down by frame parity.
fn bob_cubes(world: &mut World, frame: u32) {
    let step = if frame.is_multiple_of(2) { 1e-3 } else { -1e-3 };
    let mut q = world.query_filtered::<&mut Transform, With<Mesh>>();
    for mut t in q.iter_mut(world) {
        if t.scale.x < 10.0 {
            t.translation.y += step;
        }
    }
}

fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// Times of one frame: sim, extract, prepare, encode, submit, their sum (CPU), the
/// passes' GPU sum (NaN without timestamps) and the wall time, ms.
type Sample = [f64; 8];

/// One case: the stress grid of `cubes`, static or moving, with its own frame driver.
struct Case {
    cubes: usize,
    moving: bool,
    offscreen: Offscreen,
    frames: u32,
    instances: usize,
    stats: crate::render::DrawStats,
}

impl Case {
    /// The stress grid of `cubes` at `size` with default settings.
    fn new(gpu: &Gpu, (cubes, moving): (usize, bool), size: (u32, u32)) -> Result<Self, RunError> {
        let mut game = Game::new(Settings::default());
        spawn_scene(&mut game.world, &stress_scene(cubes)).map_err(RunError::Usage)?;
        Ok(Self {
            cubes,
            moving,
            offscreen: Offscreen::with_game(gpu, game, size).map_err(RunError::Gpu)?,
            frames: 0,
            instances: 0,
            stats: Default::default(),
        })
    }

    /// Draws one frame, waits for the GPU, returns its times.
    fn frame(&mut self, gpu: &Gpu) -> Result<Sample, RunError> {
        let Offscreen { driver, target } = &mut self.offscreen;
        if self.moving {
            bob_cubes(&mut driver.game.world, self.frames);
        }
        self.frames += 1;
        let start = Instant::now();
        driver.step(1.0 / 60.0);
        let sim = ms_since(start);
        let t = Instant::now();
        self.instances = driver.extract().instances.len();
        let extract = ms_since(t);
        let t = Instant::now();
        driver.upload(None);
        let prepare = ms_since(t);
        // Not timed: offscreen frames wait for the meshes the workers build.
        let waited = driver.renderer.wait_for_assets();
        let t = Instant::now();
        let (commands, draws) = driver.encode(None, &target.output);
        let encode = ms_since(t);
        let t = Instant::now();
        driver.renderer.submit(commands);
        let submit = ms_since(t);
        gpu.wait_idle().map_err(RunError::Gpu)?;
        self.stats = draws;
        let gpu_ms = driver
            .renderer
            .gpu_pass_ms()
            .map_or(f64::NAN, |passes| passes.iter().map(|(_, ms)| ms).sum());
        let cpu = sim + extract + prepare + encode + submit;
        let frame = ms_since(start) - waited;
        Ok([sim, extract, prepare, encode, submit, cpu, gpu_ms, frame])
    }

    /// The row of this case from its samples, one per block.
    fn row(&self, samples: &[Sample]) -> FrameRow {
        let column = |c: usize| -> Vec<f64> {
            samples
                .iter()
                .map(|s| s[c])
                .filter(|v| v.is_finite())
                .collect()
        };
        let gpu = column(6);
        FrameRow {
            cubes: self.cubes,
            moving: self.moving,
            instances: self.instances,
            draw_calls: self.stats.draw_calls,
            triangles: self.stats.triangles,
            sim_ms: Stat::of(&column(0)),
            extract_ms: Stat::of(&column(1)),
            prepare_ms: Stat::of(&column(2)),
            encode_ms: Stat::of(&column(3)),
            submit_ms: Stat::of(&column(4)),
            cpu_ms: Stat::of(&column(5)),
            cpu_spread: Spread::of(&column(5)),
            gpu_ms: (!gpu.is_empty()).then(|| Stat::of(&gpu)),
            frame_ms: Stat::of(&column(7)),
        }
    }
}

/// Runs every count static and moving, all cases on one [`Harness`] (`--warmup`
/// rounds, then `--frames` blocks of one frame per case, the order rotating); prints the
/// table and writes JSON if asked.
pub fn run(args: &FrameBenchArgs) -> Result<(), RunError> {
    let gpu = Gpu::headless().map_err(RunError::Gpu)?;
    let size = (args.width.clamp(16, 4096), args.height.clamp(16, 4096));
    let mut cases = Vec::new();
    for &cubes in &args.cubes {
        for moving in [false, true] {
            cases.push(Case::new(&gpu, (cubes.min(1_000_000), moving), size)?);
        }
    }
    let harness = Harness {
        warmup: args.warmup as usize,
        blocks: args.frames.max(1) as usize,
    };
    let blocks = harness.run(cases.len(), |k| cases[k].frame(&gpu))?;
    let rows: Vec<FrameRow> = cases
        .iter()
        .enumerate()
        .map(|(k, c)| c.row(blocks.of(k)))
        .collect();
    let adapter = gpu.adapter_summary().0;
    print_table(&rows, &adapter, size, args);
    if let Some(path) = &args.json {
        let json = serde_json::json!({
            "adapter": adapter, "size": [size.0, size.1], "rows": rows,
            "headline": headline(&rows),
        });
        let bytes = serde_json::to_vec_pretty(&json).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

/// The README's row: the CPU's share of a frame at the largest count, static and
/// moving.
fn headline(rows: &[FrameRow]) -> Headline {
    let most = rows.iter().map(|r| r.cubes).max().unwrap_or(0);
    let of = |moving: bool| rows.iter().find(|r| r.cubes == most && r.moving == moving);
    let figure = match (of(false), of(true)) {
        (Some(still), Some(moving)) => format!(
            "{most} cubes: {:.2} ms of CPU a frame static, {:.2} ms all moving",
            still.cpu_ms.median, moving.cpu_ms.median
        ),
        _ => "no rows".into(),
    };
    let spread = of(false).map_or("—".into(), |r| {
        format!("{:.2}–{:.2} ms static", r.cpu_spread.min, r.cpu_spread.max)
    });
    Headline::without_goal(figure, "—", spread)
}

fn print_table(rows: &[FrameRow], adapter: &str, size: (u32, u32), args: &FrameBenchArgs) {
    println!(
        "| cubes | cubes move | draws | triangles | sim ms | extract ms | prepare ms | encode ms | submit ms | **CPU ms** | CPU min–max | GPU ms | frame ms |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for r in rows {
        let gpu = r.gpu_ms.map_or("–".into(), |s| format!("{:.1}", s.median));
        println!(
            "| {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | **{:.3}** | {:.3}–{:.3} | {gpu} | {:.1} |",
            r.cubes,
            if r.moving { "all" } else { "no" },
            r.draw_calls,
            r.triangles,
            r.sim_ms.median,
            r.extract_ms.median,
            r.prepare_ms.median,
            r.encode_ms.median,
            r.submit_ms.median,
            r.cpu_ms.median,
            r.cpu_spread.min,
            r.cpu_spread.max,
            r.frame_ms.median,
        );
    }
    println!(
        "\n{adapter} at {}×{}, the stress grid with default settings (clouds, shadows, bloom), \
         medians of {} blocks after {} warm-up rounds, a block being one frame of every \
         case in an order that rotates block by block; CPU = simulation + extract + \
         prepare + encode + submit on the main thread, GPU = the passes' timestamps summed.",
        size.0, size.1, args.frames, args.warmup
    );
}
