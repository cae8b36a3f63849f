//! `vidda bench lights`: frame time against the number of point lights, clustered
//! against brute force in the same run, and what the CPU cluster build costs.

use std::path::PathBuf;
use std::time::Instant;

use bevy_ecs::prelude::*;
use serde::Serialize;

use super::harness::{Harness, Spread};
use super::headline::Headline;
use super::verdict::{Better, Verdict, verdict};
use crate::frame::Offscreen;
use crate::game::settings::LightCulling;
use crate::game::{Game, Light, Settings, Transform};
use crate::headless::{RunError, Stat};
use crate::render::clusters::{ClusterLists, ClusterView, MAX_INDICES};
use crate::render::lights::ShaderOrder;
use crate::render::{Extractor, Gpu};
use crate::scene::{lights_scene, spawn_scene};

/// Options of `vidda bench lights`.
#[derive(clap::Args, Clone, Debug)]
pub struct LightBenchArgs {
    /// Output width, pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Output height, pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Blocks timed, each one frame of every case (the median is reported).
    #[arg(long, visible_alias = "blocks", default_value_t = 7)]
    pub frames: u32,
    /// Rounds of one frame per case drawn first and not timed (pipelines, uploads,
    /// caches).
    #[arg(long, default_value_t = 2)]
    pub warmup: u32,
    /// Light counts, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [1usize, 16, 256, 1024])]
    pub counts: Vec<usize>,
    /// Methods to measure, comma separated: `clustered`, `off` (brute force).
    #[arg(long, value_delimiter = ',', default_values_t = [String::from("clustered"), String::from("off")])]
    pub methods: Vec<String>,
    /// Also write the rows as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// One light count with one method, measured.
#[derive(Clone, Debug, Serialize)]
pub struct LightRow {
    /// Point lights in the scene.
    pub lights: usize,
    /// "clustered" or "brute force".
    pub method: String,
    /// Whole frame: CPU wall time from simulation to the GPU finishing, ms.
    pub frame_ms: Stat,
    /// The same over the blocks: smallest, median, largest.
    pub frame_spread: Spread,
    /// The scene pass on the GPU (timestamp queries), ms; `None` without timestamps.
    pub scene_gpu_ms: Option<Stat>,
    /// CPU time of the cluster build per frame, ms (0 for brute force).
    pub cluster_build_ms: Stat,
    /// Light indices in all cluster lists (last frame).
    pub list_entries: usize,
    /// The longest cluster list (last frame).
    pub longest_list: u32,
}

/// The CPU cluster build alone, on the bench's view.
#[derive(Clone, Debug, Serialize)]
pub struct BuildRow {
    /// Point lights.
    pub lights: usize,
    /// Median build time over the runs, ms.
    pub build_ms: Stat,
    /// Light indices in all lists.
    pub list_entries: usize,
}

/// A goal on the clustered frame time: `lights` lights against one light, per block.
#[derive(Clone, Debug, Serialize)]
pub struct GoalRow {
    /// Point lights.
    pub lights: usize,
    /// At most this many times one light's frame.
    pub goal: f64,
    /// The ratio block by block: smallest, median, largest.
    pub ratio: Spread,
    /// Met only when every block's ratio is within the goal (see [`verdict`]).
    pub verdict: Verdict,
}

/// Everything the bench measured.
#[derive(Clone, Debug, Serialize)]
pub struct LightReport {
    /// Adapter and backend.
    pub adapter: String,
    /// Output size.
    pub size: [u32; 2],
    /// Timed frames per case, after `warmup` frames.
    pub frames: u32,
    /// Untimed frames per case.
    pub warmup: u32,
    /// One row per light count and method.
    pub rows: Vec<LightRow>,
    /// The goals on the clustered frame time.
    pub goals: Vec<GoalRow>,
    /// The cluster build alone.
    pub builds: Vec<BuildRow>,
    /// The README's row.
    pub headline: Headline,
}

/// Settings of every case: only the scene pass and the tone mapping run, so the
/// table shows lighting rather than sky, clouds or bloom.
fn settings(culling: LightCulling) -> Settings {
    Settings {
        light_culling: culling,
        clouds: false,
        bloom: false,
        skybox: false,
        ..Settings::default()
    }
}

/// Moves every light by a millimetre, up or down by frame parity: lights change
/// every frame, so every frame uploads them and rebuilds the clusters, as a game
/// with moving lights would.
fn bob_lights(world: &mut World, frame: u32) {
    let step = if frame.is_multiple_of(2) { 1e-3 } else { -1e-3 };
    let mut lights = world.query_filtered::<&mut Transform, With<Light>>();
    for mut t in lights.iter_mut(world) {
        t.translation.y += step;
    }
}

/// One light count with one method: its own game and renderer, and its samples.
struct Case {
    lights: usize,
    culling: LightCulling,
    offscreen: Offscreen,
    frames: u32,
}

/// One frame of a case: frame ms, cluster build ms, scene pass GPU ms (NaN without
/// timestamps).
type Sample = [f64; 3];

impl Case {
    fn new(
        gpu: &Gpu,
        size: (u32, u32),
        lights: usize,
        culling: LightCulling,
    ) -> Result<Self, RunError> {
        let mut game = Game::new(settings(culling));
        spawn_scene(&mut game.world, &lights_scene(lights)).map_err(RunError::Usage)?;
        Ok(Self {
            lights,
            culling,
            offscreen: Offscreen::with_game(gpu, game, size).map_err(RunError::Gpu)?,
            frames: 0,
        })
    }

    /// Draws one frame, waits for it and returns its times.
    fn frame(&mut self, gpu: &Gpu) -> Result<Sample, RunError> {
        let start = Instant::now();
        bob_lights(&mut self.offscreen.game().world, self.frames);
        self.frames += 1;
        // Offscreen: the first frame waits for the floor mesh the workers build.
        self.offscreen.frame(1.0 / 60.0);
        gpu.wait_idle().map_err(RunError::Gpu)?;
        let frame_ms = start.elapsed().as_secs_f64() * 1e3;
        let renderer = &mut self.offscreen.driver.renderer;
        let stats = renderer.light_cluster_stats();
        let build_ms = if stats.rebuilt { stats.build_ms } else { 0.0 };
        let passes = renderer.gpu_pass_ms().unwrap_or_default();
        let scene_ms = passes
            .iter()
            .find(|(name, _)| *name == "scene")
            .map_or(f64::NAN, |(_, ms)| *ms);
        Ok([frame_ms, build_ms, scene_ms])
    }

    /// The row of this case from its samples, one per block.
    fn row(&self, samples: &[Sample]) -> LightRow {
        let stats = self.offscreen.driver.renderer.light_cluster_stats();
        let column = |c: usize| -> Vec<f64> { samples.iter().map(|s| s[c]).collect() };
        let scene: Vec<f64> = column(2).into_iter().filter(|v| v.is_finite()).collect();
        LightRow {
            lights: self.lights,
            method: match self.culling {
                LightCulling::Clustered => "clustered".into(),
                LightCulling::Off => "brute force".into(),
            },
            frame_ms: Stat::of(&column(0)),
            frame_spread: Spread::of(&column(0)),
            scene_gpu_ms: (!scene.is_empty()).then(|| Stat::of(&scene)),
            cluster_build_ms: Stat::of(&column(1)),
            list_entries: if stats.in_use { stats.entries } else { 0 },
            longest_list: if stats.in_use { stats.longest } else { 0 },
        }
    }
}

/// The goals: `lights` lights at most `goal` times one light's clustered frame time.
const GOALS: [(usize, f64); 2] = [(256, 2.0), (1024, 3.0)];

/// Measures every case on [`Harness`]: `--warmup` rounds, then `--frames` blocks of one
/// frame per case, the order rotating, so a change in the machine's load during the run
/// falls on every case alike; the goals from the per-block ratios.
fn measure(
    gpu: &Gpu,
    args: &LightBenchArgs,
    methods: &[LightCulling],
) -> Result<(Vec<LightRow>, Vec<GoalRow>), RunError> {
    let mut cases = Vec::new();
    for &lights in &args.counts {
        for &culling in methods {
            cases.push(Case::new(gpu, (args.width, args.height), lights, culling)?);
        }
    }
    let harness = Harness {
        warmup: args.warmup as usize,
        blocks: args.frames.max(1) as usize,
    };
    let (mut calls, per_round) = (0, cases.len());
    let blocks = harness.run(cases.len(), |k| {
        calls += 1;
        if calls % per_round == 0 {
            eprintln!("round {} done", calls / per_round);
        }
        cases[k].frame(gpu)
    })?;
    let rows = cases
        .iter()
        .enumerate()
        .map(|(k, c)| c.row(blocks.of(k)))
        .collect();
    let frames = blocks.map(|s| s[0]);
    let find = |lights: usize| {
        cases
            .iter()
            .position(|c| c.lights == lights && c.culling == LightCulling::Clustered)
    };
    let goals = GOALS
        .iter()
        .filter_map(|&(lights, goal)| {
            let (k, one) = (find(lights)?, find(1)?);
            let ratios = frames.ratios(k, one);
            Some(GoalRow {
                lights,
                goal,
                ratio: Spread::of(&ratios),
                verdict: verdict(&ratios, goal, Better::Lower),
            })
        })
        .collect();
    Ok((rows, goals))
}

/// The cluster build alone for `lights` lights, seen from the bench's spawn point.
fn time_build(args: &LightBenchArgs, lights: usize, runs: u32) -> Result<BuildRow, RunError> {
    let mut game = Game::new(settings(LightCulling::Clustered));
    spawn_scene(&mut game.world, &lights_scene(lights)).map_err(RunError::Usage)?;
    game.frame(1.0 / 60.0);
    let mut extractor = Extractor::new(&mut game.world);
    let scene = extractor.extract(&game.world);
    let aspect = args.width as f32 / args.height.max(1) as f32;
    let view = ClusterView::new(&scene.camera, aspect);
    let mut order = ShaderOrder::default();
    order.sort(&scene.lights);
    let mut lists = ClusterLists::default();
    let mut times = Vec::new();
    for _ in 0..runs + 2 {
        let start = Instant::now();
        lists.build(&view, order.bounds(), order.globals(), MAX_INDICES);
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    // The first two builds grow the buffers.
    Ok(BuildRow {
        lights,
        build_ms: Stat::of(&times[2..]),
        list_entries: lists.total(),
    })
}

/// Runs the bench, prints the tables, optionally writes JSON.
pub fn run(args: &LightBenchArgs) -> Result<(), RunError> {
    let gpu = Gpu::headless().map_err(RunError::Gpu)?;
    let (adapter, backend) = gpu.adapter_summary();
    let mut methods = Vec::new();
    for name in &args.methods {
        methods.push(match name.as_str() {
            "clustered" => LightCulling::Clustered,
            "off" => LightCulling::Off,
            other => {
                return Err(RunError::Usage(format!(
                    "--methods: unknown method '{other}' (clustered, off)"
                )));
            }
        });
    }
    let (rows, goals) = measure(&gpu, args, &methods)?;
    let mut builds = Vec::new();
    for lights in [1, 16, 256, 1024, 4096] {
        builds.push(time_build(args, lights, 25)?);
    }
    let headline = headline(&rows, &goals);
    let report = LightReport {
        headline,
        adapter: format!("{adapter} ({backend})"),
        size: [args.width, args.height],
        frames: args.frames.max(1),
        warmup: args.warmup,
        rows,
        goals,
        builds,
    };
    print_tables(&report);
    if let Some(path) = &args.json {
        let bytes = serde_json::to_vec_pretty(&report).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

/// The README's row: each goal's ratio, the brute-force loop at the most lights of a
/// goal, and the goals' verdicts together (the spread is the largest count's).
fn headline(rows: &[LightRow], goals: &[GoalRow]) -> Headline {
    let Some(last) = goals.last() else {
        return Headline::without_goal("no goal measured".into(), "", "—".into());
    };
    let ratios: Vec<String> = goals
        .iter()
        .map(|g| format!("{} lights {:.2}×", g.lights, g.ratio.median))
        .collect();
    let brute = frame_of(rows, last.lights, "brute force")
        .zip(frame_of(rows, last.lights, "clustered"))
        .map_or(String::new(), |(b, c)| {
            format!("; brute force {:.2}× clustered at {}", b / c, last.lights)
        });
    let goal_text: Vec<String> = goals
        .iter()
        .map(|g| format!("≤ {}× at {}", g.goal, g.lights))
        .collect();
    let verdict = goals.iter().fold(Verdict::Met, |v, g| v.and(g.verdict));
    Headline::with_goal(
        format!(
            "{} the one-light frame (clustered){brute}",
            ratios.join(", ")
        ),
        "one light, same method; every light in one loop",
        &last.ratio,
        verdict,
        &goal_text.join(", "),
    )
}

/// The median frame of `lights` lights with `method`, if measured.
fn frame_of(rows: &[LightRow], lights: usize, method: &str) -> Option<f64> {
    rows.iter()
        .find(|r| r.lights == lights && r.method == method)
        .map(|r| r.frame_ms.median)
}

fn print_tables(report: &LightReport) {
    let rows = &report.rows;
    let base = rows.first().map(|r| r.lights);
    println!(
        "\n| lights | method | frame ms | scene pass GPU ms | × {} light(s), same method | \
         cluster build CPU ms | list entries | longest list |",
        base.unwrap_or(1)
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for r in rows {
        let ratio = base
            .and_then(|b| frame_of(rows, b, &r.method))
            .map_or("—".to_string(), |b| {
                format!("{:.2}", r.frame_ms.median / b)
            });
        let gpu = r
            .scene_gpu_ms
            .map_or("—".to_string(), |s| format!("{:.1}", s.median));
        println!(
            "| {} | {} | {:.1} | {gpu} | {ratio} | {:.3} | {} | {} |",
            r.lights,
            r.method,
            r.frame_ms.median,
            r.cluster_build_ms.median,
            r.list_entries,
            r.longest_list
        );
    }
    println!(
        "\n{}×{} on {}; frame = CPU wall time of a whole frame (simulation to the GPU \
         finishing it), scene pass = GPU timestamp queries, both the median of {} blocks \
         after {} warm-up rounds, a block being one frame of every case in an order that \
         rotates block by block, so load changes fall on all cases alike; every light moves every frame, so each frame \
         uploads the lights and rebuilds the clusters; sky, clouds and bloom off; \
         clustered and brute force measured in this same run (brute force: every light in \
         one plain loop, its pipeline compiled without the cluster lookups).",
        report.size[0], report.size[1], report.adapter, report.frames, report.warmup
    );
    for g in &report.goals {
        println!(
            "Goal {} lights ≤ {}× one light (clustered frame time, ratio per block, median \
             (min–max)): {} — {}.",
            g.lights,
            g.goal,
            g.ratio.times(2),
            g.verdict
        );
    }
    println!("\n| lights | cluster build CPU ms (median of 25) | list entries |");
    println!("| --- | --- | --- |");
    for b in &report.builds {
        println!(
            "| {} | {:.3} | {} |",
            b.lights, b.build_ms.median, b.list_entries
        );
    }
    println!(
        "\nThe build alone on this machine's CPU (one thread), from the bench's view at \
         {}×{}.",
        report.size[0], report.size[1]
    );
}
