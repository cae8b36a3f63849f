//! `vidda bench scene`: frame cost of the default scene and of a stress grid of cubes.

use std::path::PathBuf;
use std::time::Instant;

use bevy_ecs::prelude::*;
use serde::Serialize;

use crate::game::{Game, Settings, Transform};
use crate::headless::{self, RenderOptions, RunError, Stat};
use crate::render::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget};
use crate::render::{Extractor, Gpu, Renderer};
use crate::scene::{default_scene, spawn_scene, stress_scene};

/// Options of `vidda bench scene`.
#[derive(clap::Args, Clone, Debug)]
pub struct SceneBenchArgs {
    /// Cubes in the stress grid.
    #[arg(long, default_value_t = 10_000)]
    pub cubes: usize,
    /// Frames measured per case.
    #[arg(long, default_value_t = 120)]
    pub frames: u32,
    /// Also write the rows as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// One measured case.
#[derive(Clone, Debug, Serialize)]
pub struct SceneRow {
    /// What was measured.
    pub case: String,
    /// Output size.
    pub size: [u32; 2],
    /// Entities drawn.
    pub instances: usize,
    /// Draw calls per frame.
    pub draw_calls: u32,
    /// Simulation + extract + upload CPU ms per frame.
    pub sim_extract_upload_ms: Stat,
    /// Encode + submit CPU ms per frame.
    pub encode_submit_ms: Stat,
    /// Whole frame including the GPU finishing it, ms.
    pub frame_ms: Stat,
}

/// Runs the suite, prints a table and optionally writes JSON.
pub fn run(args: &SceneBenchArgs) -> Result<(), RunError> {
    let gpu = Gpu::headless().map_err(RunError::Gpu)?;
    let (adapter, backend) = gpu.adapter_summary();
    let frames = args.frames.max(1);
    let mut rows = Vec::new();
    // The default scene at 1280x720 through the same path as `vidda render`.
    let opts = RenderOptions {
        width: 1280,
        height: 720,
        frames: frames.min(60),
        dt: 1.0 / 60.0,
        scene: default_scene(),
        input: None,
        settings: Settings::default(),
    };
    let (report, _) = headless::run(&opts)?;
    rows.push(SceneRow {
        case: "default scene".into(),
        size: [1280, 720],
        instances: default_scene()
            .entities
            .iter()
            .filter(|e| e.shape.is_some())
            .count(),
        draw_calls: report.draw_calls,
        sim_extract_upload_ms: report.cpu_ms.sim_extract_upload,
        encode_submit_ms: report.cpu_ms.encode_submit,
        frame_ms: report.cpu_ms.frame_total,
    });
    for moving in [false, true] {
        rows.push(stress(&gpu, args.cubes, frames, moving)?);
    }
    print_table(&rows, &adapter, &backend);
    if let Some(path) = &args.json {
        let json = serde_json::json!({ "adapter": adapter, "backend": backend, "rows": rows });
        let bytes = serde_json::to_vec_pretty(&json).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

/// The stress grid at a small size: static (steady state) or with every cube moved
/// each frame (the worst case: all instance data rebuilt and re-uploaded).
fn stress(gpu: &Gpu, cubes: usize, frames: u32, moving: bool) -> Result<SceneRow, RunError> {
    let (w, h) = (320, 180);
    let scene = stress_scene(cubes);
    let mut game = Game::new(Settings::default());
    spawn_scene(&mut game.world, &scene).map_err(RunError::Usage)?;
    let mut extractor = Extractor::new(&mut game.world);
    let mut renderer = Renderer::new(gpu, OFFSCREEN_FORMAT, w, h);
    let target = OffscreenTarget::new(&gpu.device, w, h);
    let mut samples: [Vec<f64>; 3] = Default::default();
    let mut draw_calls = 0;
    for frame in 0..frames + 5 {
        if moving {
            // Every cube bobs (not the floor, which would lift the player).
            let mut q = game
                .world
                .query_filtered::<&mut Transform, bevy_ecs::query::With<crate::game::Mesh>>();
            for mut t in q.iter_mut(&mut game.world) {
                if t.scale.x < 10.0 {
                    t.translation.y += if frame % 2 == 0 { 1e-3 } else { -1e-3 };
                }
            }
        }
        let start = Instant::now();
        game.frame(1.0 / 60.0);
        let scene = extractor.extract(&game.world);
        let inputs = crate::render::FrameInputs { scene, ui: None };
        renderer.prepare(&inputs);
        let sim_upload = start.elapsed().as_secs_f64() * 1e3;
        // The first frame's meshes build on the workers; steady state starts later.
        renderer.wait_for_assets();
        let t = Instant::now();
        let (commands, stats) = renderer.encode(&inputs, &target.output);
        renderer.submit(commands);
        let encode = t.elapsed().as_secs_f64() * 1e3;
        gpu.wait_idle().map_err(RunError::Gpu)?;
        draw_calls = stats.draw_calls;
        // The first frames upload meshes and warm caches; they are not steady state.
        if frame >= 5 {
            samples[0].push(sim_upload);
            samples[1].push(encode);
            samples[2].push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    Ok(SceneRow {
        case: format!(
            "{cubes} cubes, {}",
            if moving { "all moving" } else { "static" }
        ),
        size: [w, h],
        instances: extractor.extract(&game.world).instances.len(),
        draw_calls,
        sim_extract_upload_ms: Stat::of(&samples[0]),
        encode_submit_ms: Stat::of(&samples[1]),
        frame_ms: Stat::of(&samples[2]),
    })
}

fn print_table(rows: &[SceneRow], adapter: &str, backend: &str) {
    println!("vidda bench scene — adapter: {adapter} ({backend})");
    println!(
        "{:<26} {:>9} {:>9} {:>6} {:>22} {:>18} {:>18}",
        "case",
        "size",
        "instances",
        "draws",
        "sim+extract+upload ms",
        "encode+submit ms",
        "frame ms"
    );
    println!(
        "{:<26} {:>9} {:>9} {:>6} {:>22} {:>18} {:>18}",
        "", "", "", "", "median / max", "median / max", "median / max"
    );
    for r in rows {
        println!(
            "{:<26} {:>9} {:>9} {:>6} {:>22} {:>18} {:>18}",
            r.case,
            format!("{}x{}", r.size[0], r.size[1]),
            r.instances,
            r.draw_calls,
            format!(
                "{:.3} / {:.3}",
                r.sim_extract_upload_ms.median, r.sim_extract_upload_ms.max
            ),
            format!(
                "{:.3} / {:.3}",
                r.encode_submit_ms.median, r.encode_submit_ms.max
            ),
            format!("{:.2} / {:.2}", r.frame_ms.median, r.frame_ms.max),
        );
    }
}
