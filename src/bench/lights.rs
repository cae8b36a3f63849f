//! `vidda bench lights`: frame time against the number of point lights, clustered
//! against brute force in the same run, and what the CPU cluster build costs.

use std::path::PathBuf;
use std::time::Instant;

use bevy_ecs::prelude::*;
use serde::Serialize;

use crate::game::settings::LightCulling;
use crate::game::{Game, Light, Settings, Transform};
use crate::headless::{RunError, Stat};
use crate::render::clusters::{ClusterLists, ClusterView, MAX_INDICES};
use crate::render::lights::ShaderOrder;
use crate::render::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget};
use crate::render::{Extractor, FrameInputs, Gpu, Renderer};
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
    /// Frames timed per case, after the warm-up (the median is reported).
    #[arg(long, default_value_t = 7)]
    pub frames: u32,
    /// Frames drawn first and not timed (pipelines, uploads, caches).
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
    /// The cluster build alone.
    pub builds: Vec<BuildRow>,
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
    game: Game,
    extractor: Extractor,
    renderer: Renderer,
    target: OffscreenTarget,
    frames: u32,
    /// Frame ms, cluster build ms, scene pass GPU ms.
    samples: [Vec<f64>; 3],
}

impl Case {
    fn new(
        gpu: &Gpu,
        size: (u32, u32),
        lights: usize,
        culling: LightCulling,
    ) -> Result<Self, RunError> {
        let mut game = Game::new(settings(culling));
        spawn_scene(&mut game.world, &lights_scene(lights)).map_err(RunError::Usage)?;
        let (renderer, target) = gpu
            .scoped("building the passes", || {
                let renderer = Renderer::new(gpu, OFFSCREEN_FORMAT, size.0, size.1);
                (renderer, OffscreenTarget::new(&gpu.device, size.0, size.1))
            })
            .map_err(RunError::Gpu)?;
        Ok(Self {
            lights,
            culling,
            extractor: Extractor::new(&mut game.world),
            game,
            renderer,
            target,
            frames: 0,
            samples: Default::default(),
        })
    }

    /// Draws one frame and waits for it; keeps its times when `timed`.
    fn frame(&mut self, gpu: &Gpu, timed: bool) -> Result<(), RunError> {
        let start = Instant::now();
        bob_lights(&mut self.game.world, self.frames);
        self.frames += 1;
        self.game.frame(1.0 / 60.0);
        let scene = self.extractor.extract(&self.game.world);
        let inputs = FrameInputs { scene, ui: None };
        // Offscreen: the first frame waits for the floor mesh the workers build.
        self.renderer.draw_loaded(&inputs, &self.target.output);
        gpu.wait_idle().map_err(RunError::Gpu)?;
        if !timed {
            return Ok(());
        }
        self.samples[0].push(start.elapsed().as_secs_f64() * 1e3);
        let stats = self.renderer.light_cluster_stats();
        self.samples[1].push(if stats.rebuilt { stats.build_ms } else { 0.0 });
        let passes = self.renderer.gpu_pass_ms().unwrap_or_default();
        if let Some((_, ms)) = passes.iter().find(|(name, _)| *name == "scene") {
            self.samples[2].push(*ms);
        }
        Ok(())
    }

    fn row(&self) -> LightRow {
        let stats = self.renderer.light_cluster_stats();
        LightRow {
            lights: self.lights,
            method: match self.culling {
                LightCulling::Clustered => "clustered".into(),
                LightCulling::Off => "brute force".into(),
            },
            frame_ms: Stat::of(&self.samples[0]),
            scene_gpu_ms: (!self.samples[2].is_empty()).then(|| Stat::of(&self.samples[2])),
            cluster_build_ms: Stat::of(&self.samples[1]),
            list_entries: if stats.in_use { stats.entries } else { 0 },
            longest_list: if stats.in_use { stats.longest } else { 0 },
        }
    }
}

/// Measures every case in rounds, one frame of each per round, so a change in the
/// machine's load during the run falls on every case alike.
fn measure(
    gpu: &Gpu,
    args: &LightBenchArgs,
    methods: &[LightCulling],
) -> Result<Vec<LightRow>, RunError> {
    let mut cases = Vec::new();
    for &lights in &args.counts {
        for &culling in methods {
            cases.push(Case::new(gpu, (args.width, args.height), lights, culling)?);
        }
    }
    let rounds = args.warmup + args.frames.max(1);
    for round in 0..rounds {
        for case in &mut cases {
            case.frame(gpu, round >= args.warmup)?;
        }
        eprintln!("round {} of {rounds} done", round + 1);
    }
    Ok(cases.iter().map(Case::row).collect())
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
    let rows = measure(&gpu, args, &methods)?;
    let mut builds = Vec::new();
    for lights in [1, 16, 256, 1024, 4096] {
        builds.push(time_build(args, lights, 25)?);
    }
    let report = LightReport {
        adapter: format!("{adapter} ({backend})"),
        size: [args.width, args.height],
        frames: args.frames.max(1),
        warmup: args.warmup,
        rows,
        builds,
    };
    print_tables(&report);
    if let Some(path) = &args.json {
        let bytes = serde_json::to_vec_pretty(&report).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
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
         finishing it), scene pass = GPU timestamp queries, both the median of {} frames \
         after {} warm-up frames, measured in rounds of one frame per case so load \
         changes fall on all cases alike; every light moves every frame, so each frame \
         uploads the lights and rebuilds the clusters; sky, clouds and bloom off; \
         clustered and brute force measured in this same run.",
        report.size[0], report.size[1], report.adapter, report.frames, report.warmup
    );
    for (lights, goal) in [(256, 2.0), (1024, 3.0)] {
        let ratio = frame_of(rows, lights, "clustered")
            .zip(frame_of(rows, 1, "clustered"))
            .map(|(n, one)| n / one);
        if let Some(ratio) = ratio {
            let verdict = if ratio <= goal { "met" } else { "NOT met" };
            println!(
                "Goal {lights} lights ≤ {goal}× one light (clustered frame time): {ratio:.2}× — {verdict}."
            );
        }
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
