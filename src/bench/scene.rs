//! `vidda bench scene`: frame cost of the default scene and of a stress grid of cubes.

use std::path::PathBuf;
use std::time::Instant;

use bevy_ecs::prelude::*;
use serde::Serialize;

use super::harness::Harness;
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
    /// Frames measured per case (the stress rows: blocks of one frame of each, the order
    /// rotating).
    #[arg(long, visible_alias = "blocks", default_value_t = 120)]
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
    rows.extend(stress(&gpu, args.cubes, frames)?);
    print_table(&rows, &adapter, &backend);
    if let Some(path) = &args.json {
        let json = serde_json::json!({ "adapter": adapter, "backend": backend, "rows": rows });
        let bytes = serde_json::to_vec_pretty(&json).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

/// Size of the stress rows.
const STRESS_SIZE: (u32, u32) = (320, 180);

/// The stress grid of `cubes` with its own renderer, static or with every cube moved
/// each frame (the worst case: all instance data rebuilt and re-uploaded).
struct Stress {
    moving: bool,
    game: Game,
    extractor: Extractor,
    renderer: Renderer,
    target: OffscreenTarget,
    frames: u32,
    draw_calls: u32,
}

impl Stress {
    fn new(gpu: &Gpu, cubes: usize, moving: bool) -> Result<Self, RunError> {
        let (w, h) = STRESS_SIZE;
        let mut game = Game::new(Settings::default());
        spawn_scene(&mut game.world, &stress_scene(cubes)).map_err(RunError::Usage)?;
        Ok(Self {
            moving,
            extractor: Extractor::new(&mut game.world),
            game,
            renderer: Renderer::new(gpu, OFFSCREEN_FORMAT, w, h),
            target: OffscreenTarget::new(&gpu.device, w, h),
            frames: 0,
            draw_calls: 0,
        })
    }

    /// One frame: simulation + extract + upload ms, encode + submit ms, whole frame ms.
    fn frame(&mut self, gpu: &Gpu) -> Result<[f64; 3], RunError> {
        if self.moving {
            // Every cube bobs (not the floor, which would lift the player).
            let step = if self.frames.is_multiple_of(2) {
                1e-3
            } else {
                -1e-3
            };
            let world = &mut self.game.world;
            let mut q = world.query_filtered::<&mut Transform, With<crate::game::Mesh>>();
            for mut t in q.iter_mut(world) {
                if t.scale.x < 10.0 {
                    t.translation.y += step;
                }
            }
        }
        self.frames += 1;
        let start = Instant::now();
        self.game.frame(1.0 / 60.0);
        let scene = self.extractor.extract(&self.game.world);
        let inputs = crate::render::FrameInputs { scene, ui: None };
        self.renderer.prepare(&inputs);
        let sim_upload = start.elapsed().as_secs_f64() * 1e3;
        // The first frame's meshes build on the workers; steady state starts later.
        self.renderer.wait_for_assets();
        let t = Instant::now();
        let (commands, stats) = self.renderer.encode(&inputs, &self.target.output);
        self.renderer.submit(commands);
        let encode = t.elapsed().as_secs_f64() * 1e3;
        gpu.wait_idle().map_err(RunError::Gpu)?;
        self.draw_calls = stats.draw_calls;
        Ok([sim_upload, encode, start.elapsed().as_secs_f64() * 1e3])
    }
}

/// The stress grid static and moving on one [`Harness`]: 5 warm-up rounds (meshes
/// uploaded, caches warm), then `frames` blocks of one frame of each, the order
/// rotating.
fn stress(gpu: &Gpu, cubes: usize, frames: u32) -> Result<Vec<SceneRow>, RunError> {
    let mut cases = [
        Stress::new(gpu, cubes, false)?,
        Stress::new(gpu, cubes, true)?,
    ];
    let harness = Harness {
        warmup: 5,
        blocks: frames as usize,
    };
    let blocks = harness.run(cases.len(), |k| cases[k].frame(gpu))?;
    Ok(cases
        .iter_mut()
        .enumerate()
        .map(|(k, c)| {
            let column = |i: usize| blocks.map(|s| s[i]).of(k).to_vec();
            SceneRow {
                case: format!(
                    "{cubes} cubes, {}",
                    if c.moving { "all moving" } else { "static" }
                ),
                size: [STRESS_SIZE.0, STRESS_SIZE.1],
                instances: c.extractor.extract(&c.game.world).instances.len(),
                draw_calls: c.draw_calls,
                sim_extract_upload_ms: Stat::of(&column(0)),
                encode_submit_ms: Stat::of(&column(1)),
                frame_ms: Stat::of(&column(2)),
            }
        })
        .collect())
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
    println!(
        "{adapter}: the default scene through `vidda render`'s path, medians over its frames; \
         the stress grid static and moving on one harness, 5 warm-up rounds, then blocks of \
         one frame of each in an order that rotates block by block; max: the slowest frame."
    );
}
