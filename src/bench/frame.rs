//! `vidda bench frame`: what a frame costs against the number of objects — the stress
//! grid of 10 to 100,000 cubes, static and with every cube moving — split into the CPU's
//! phases (simulation, extract, upload, encode) and the GPU's passes.

use std::path::PathBuf;
use std::time::Instant;

use bevy_ecs::prelude::*;
use serde::Serialize;

use crate::game::{Game, Mesh, Settings, Transform};
use crate::headless::{RunError, Stat};
use crate::render::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget};
use crate::render::{Extractor, FrameInputs, Gpu, Renderer};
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
    /// Frames timed per case, after the warm-up.
    #[arg(long, default_value_t = 30)]
    pub frames: u32,
    /// Frames drawn first and not timed (mesh builds, uploads, caches).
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

/// Measures one case: the stress grid of `cubes` at `size` with default settings.
pub fn measure(
    gpu: &Gpu,
    (cubes, moving): (usize, bool),
    size: (u32, u32),
    (warmup, frames): (u32, u32),
) -> Result<FrameRow, RunError> {
    let mut game = Game::new(Settings::default());
    spawn_scene(&mut game.world, &stress_scene(cubes)).map_err(RunError::Usage)?;
    let mut extractor = Extractor::new(&mut game.world);
    let mut renderer = Renderer::new(gpu, OFFSCREEN_FORMAT, size.0, size.1);
    let target = OffscreenTarget::new(&gpu.device, size.0, size.1);
    // sim, extract, prepare, encode, submit, cpu, gpu, frame
    let mut samples: [Vec<f64>; 8] = Default::default();
    let mut stats = Default::default();
    let mut instances = 0;
    for frame in 0..warmup + frames.max(1) {
        if moving {
            bob_cubes(&mut game.world, frame);
        }
        let start = Instant::now();
        game.frame(1.0 / 60.0);
        let sim = ms_since(start);
        let t = Instant::now();
        let scene = extractor.extract(&game.world);
        instances = scene.instances.len();
        let extract = ms_since(t);
        let inputs = FrameInputs { scene, ui: None };
        let t = Instant::now();
        renderer.prepare(&inputs);
        let prepare = ms_since(t);
        // Not timed: offscreen frames wait for the meshes the workers build.
        let waited = renderer.wait_for_assets();
        let t = Instant::now();
        let (commands, draws) = renderer.encode(&inputs, &target.output);
        let encode = ms_since(t);
        let t = Instant::now();
        renderer.submit(commands);
        let submit = ms_since(t);
        gpu.wait_idle().map_err(RunError::Gpu)?;
        stats = draws;
        if frame < warmup {
            continue;
        }
        let cpu = sim + extract + prepare + encode + submit;
        for (k, v) in [sim, extract, prepare, encode, submit, cpu]
            .into_iter()
            .enumerate()
        {
            samples[k].push(v);
        }
        if let Some(passes) = renderer.gpu_pass_ms() {
            samples[6].push(passes.iter().map(|(_, ms)| ms).sum());
        }
        samples[7].push(ms_since(start) - waited);
    }
    Ok(FrameRow {
        cubes,
        moving,
        instances,
        draw_calls: stats.draw_calls,
        triangles: stats.triangles,
        sim_ms: Stat::of(&samples[0]),
        extract_ms: Stat::of(&samples[1]),
        prepare_ms: Stat::of(&samples[2]),
        encode_ms: Stat::of(&samples[3]),
        submit_ms: Stat::of(&samples[4]),
        cpu_ms: Stat::of(&samples[5]),
        gpu_ms: (!samples[6].is_empty()).then(|| Stat::of(&samples[6])),
        frame_ms: Stat::of(&samples[7]),
    })
}

/// Runs every count static and moving; prints the table and writes JSON if asked.
pub fn run(args: &FrameBenchArgs) -> Result<(), RunError> {
    let gpu = Gpu::headless().map_err(RunError::Gpu)?;
    let size = (args.width.clamp(16, 4096), args.height.clamp(16, 4096));
    let mut rows = Vec::new();
    for &cubes in &args.cubes {
        for moving in [false, true] {
            let row = measure(
                &gpu,
                (cubes.min(1_000_000), moving),
                size,
                (args.warmup, args.frames),
            )?;
            eprintln!(
                "measured {cubes} cubes{}: {:.2} ms CPU",
                if moving { " moving" } else { "" },
                row.cpu_ms.median
            );
            rows.push(row);
        }
    }
    let adapter = gpu.adapter_summary().0;
    print_table(&rows, &adapter, size, args);
    if let Some(path) = &args.json {
        let json =
            serde_json::json!({ "adapter": adapter, "size": [size.0, size.1], "rows": rows });
        let bytes = serde_json::to_vec_pretty(&json).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

fn print_table(rows: &[FrameRow], adapter: &str, size: (u32, u32), args: &FrameBenchArgs) {
    println!(
        "| cubes | cubes move | draws | triangles | sim ms | extract ms | prepare ms | encode ms | submit ms | **CPU ms** | GPU ms | frame ms |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for r in rows {
        let gpu = r.gpu_ms.map_or("–".into(), |s| format!("{:.1}", s.median));
        println!(
            "| {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | **{:.3}** | {gpu} | {:.1} |",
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
            r.frame_ms.median,
        );
    }
    println!(
        "\n{adapter} at {}×{}, the stress grid with default settings (clouds, shadows, bloom), \
         medians of {} frames after {} warm-up frames; CPU = simulation + extract + \
         prepare + encode + submit on the main thread, GPU = the passes' timestamps summed.",
        size.0, size.1, args.frames, args.warmup
    );
}
