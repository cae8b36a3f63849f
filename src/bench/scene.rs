//! `vidda bench scene`: frame cost of the default scene and of a stress grid of cubes.

use std::path::PathBuf;
use std::time::Instant;

use bevy_ecs::prelude::*;
use serde::Serialize;

use super::harness::{Harness, Spread};
use super::headline::Headline;
use super::verdict::{Better, Verdict, verdict};
use crate::frame::Offscreen;
use crate::game::{Game, Look, Player, Settings, Transform};
use crate::headless::{self, RenderOptions, RunError, Stat};
use crate::render::{DrawStats, Gpu};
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
    /// Draw calls per frame (the scene pass).
    pub draw_calls: u32,
    /// Triangles the scene pass drew in the last frame.
    pub triangles: u64,
    /// Triangles every shadow map layer drew in the last frame.
    pub shadow_triangles: u64,
    /// Simulation + extract + upload CPU ms per frame.
    pub sim_extract_upload_ms: Stat,
    /// Encode + submit CPU ms per frame.
    pub encode_submit_ms: Stat,
    /// Whole frame including the GPU finishing it, ms.
    pub frame_ms: Stat,
    /// Turned away: the frame against the same grid faced, block by block (with culling
    /// against the culled facing row, without against the unculled one).
    pub away_over_facing: Option<Spread>,
    /// Turned away with culling: the goal's verdict ([`AWAY_GOAL`]).
    pub verdict: Option<Verdict>,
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
        triangles: report.triangles,
        shadow_triangles: report.shadow_culling.triangles,
        sim_extract_upload_ms: report.cpu_ms.sim_extract_upload,
        encode_submit_ms: report.cpu_ms.encode_submit,
        frame_ms: report.cpu_ms.frame_total,
        away_over_facing: None,
        verdict: None,
    });
    rows.extend(stress(&gpu, args.cubes, frames)?);
    print_table(&rows, &adapter, &backend);
    if let Some(path) = &args.json {
        let headline = headline(&rows);
        let json = serde_json::json!({
            "adapter": adapter, "backend": backend, "rows": rows, "headline": headline,
        });
        let bytes = serde_json::to_vec_pretty(&json).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

/// The README's row: the grid turned away with culling against facing it, and the
/// default scene's frame.
fn headline(rows: &[SceneRow]) -> Headline {
    let away = rows.iter().find(|r| r.verdict.is_some());
    let default = rows.first().map_or(f64::NAN, |r| r.frame_ms.median);
    let Some((away, (spread, verdict))) =
        away.and_then(|r| Some((r, (r.away_over_facing?, r.verdict?))))
    else {
        return Headline::without_goal(format!("default scene {default:.1} ms"), "", "—".into());
    };
    // Of all the grid's triangles: what the same view draws without culling.
    let all = rows
        .iter()
        .find(|r| r.case == format!("{}, no culling", away.case))
        .map_or(0, |r| r.triangles);
    Headline::with_goal(
        format!(
            "{}, culled: {:.2}× the frame facing it, {} of {} triangles drawn; default scene \
             {default:.1} ms at 1280x720",
            away.case, spread.median, away.triangles, all
        ),
        "the same grid faced, culled, at 320x180",
        &spread,
        verdict,
        &format!("≤ {AWAY_GOAL}×"),
    )
}

/// Size of the stress rows.
const STRESS_SIZE: (u32, u32) = (320, 180);

/// One stress case: how the grid is seen and changed.
#[derive(Clone, Copy, Debug, PartialEq)]
enum View {
    /// Facing the grid, nothing moving.
    Facing,
    /// Facing it, every cube moved each frame (all instance data rebuilt and re-sent).
    Moving,
    /// Turned half round, away from every cube.
    Away,
}

/// The stress grid of `cubes` driven offscreen, seen as `view`, culled or not.
struct Stress {
    view: View,
    culling: bool,
    offscreen: Offscreen,
    frames: u32,
    stats: DrawStats,
}

impl Stress {
    fn new(gpu: &Gpu, cubes: usize, view: View, culling: bool) -> Result<Self, RunError> {
        let settings = Settings {
            frustum_culling: culling,
            ..Settings::default()
        };
        let mut game = Game::new(settings);
        spawn_scene(&mut game.world, &stress_scene(cubes)).map_err(RunError::Usage)?;
        if view == View::Away {
            let mut looks = game.world.query_filtered::<&mut Look, With<Player>>();
            for mut look in looks.iter_mut(&mut game.world) {
                look.yaw += std::f32::consts::PI;
            }
        }
        Ok(Self {
            view,
            culling,
            offscreen: Offscreen::with_game(gpu, game, STRESS_SIZE).map_err(RunError::Gpu)?,
            frames: 0,
            stats: DrawStats::default(),
        })
    }

    /// What the row is called.
    fn case(&self, cubes: usize) -> String {
        let view = match self.view {
            View::Facing => "static",
            View::Moving => "all moving",
            View::Away => "turned away",
        };
        let culling = if self.culling { "" } else { ", no culling" };
        format!("{cubes} cubes, {view}{culling}")
    }

    /// One frame: simulation + extract + upload ms, encode + submit ms, whole frame ms.
    fn frame(&mut self, gpu: &Gpu) -> Result<[f64; 3], RunError> {
        if self.view == View::Moving {
            // Every cube bobs (not the floor, which would lift the player).
            let step = if self.frames.is_multiple_of(2) {
                1e-3
            } else {
                -1e-3
            };
            let world = &mut self.offscreen.game().world;
            let mut q = world.query_filtered::<&mut Transform, With<crate::game::Mesh>>();
            for mut t in q.iter_mut(world) {
                if t.scale.x < 10.0 {
                    t.translation.y += step;
                }
            }
        }
        self.frames += 1;
        let driver = &mut self.offscreen.driver;
        let start = Instant::now();
        driver.step(1.0 / 60.0);
        driver.prepare(None, false);
        let sim_upload = start.elapsed().as_secs_f64() * 1e3;
        // The first frame's meshes build on the workers; steady state starts later.
        driver.renderer.wait_for_assets();
        let t = Instant::now();
        self.stats = driver.draw(None, &self.offscreen.target.output);
        let encode = t.elapsed().as_secs_f64() * 1e3;
        gpu.wait_idle().map_err(RunError::Gpu)?;
        Ok([sim_upload, encode, start.elapsed().as_secs_f64() * 1e3])
    }
}

/// The stress grid facing, moving and turned away, with culling and without, on one
/// [`Harness`]: 5 warm-up rounds (meshes uploaded, caches warm), then `frames` blocks of
/// one frame of each, the order rotating.
fn stress(gpu: &Gpu, cubes: usize, frames: u32) -> Result<Vec<SceneRow>, RunError> {
    let mut cases = [
        Stress::new(gpu, cubes, View::Facing, true)?,
        Stress::new(gpu, cubes, View::Moving, true)?,
        Stress::new(gpu, cubes, View::Away, true)?,
        Stress::new(gpu, cubes, View::Facing, false)?,
        Stress::new(gpu, cubes, View::Away, false)?,
    ];
    let harness = Harness {
        warmup: 5,
        blocks: frames as usize,
    };
    let blocks = harness.run(cases.len(), |k| cases[k].frame(gpu))?;
    let frame_ms = blocks.map(|s| s[2]);
    // Turned away against facing, block by block, with culling (the goal) and without.
    let away = |k: usize, base: usize| frame_ms.ratios(k, base);
    Ok(cases
        .iter_mut()
        .enumerate()
        .map(|(k, c)| {
            let column = |i: usize| blocks.map(|s| s[i]).of(k).to_vec();
            let ratios = match (c.view, c.culling) {
                (View::Away, true) => away(k, 0),
                (View::Away, false) => away(k, 3),
                _ => Vec::new(),
            };
            SceneRow {
                case: c.case(cubes),
                size: [STRESS_SIZE.0, STRESS_SIZE.1],
                instances: c.offscreen.driver.scene().instances.len(),
                draw_calls: c.stats.draw_calls,
                triangles: c.stats.triangles,
                shadow_triangles: c.stats.shadows.triangles,
                sim_extract_upload_ms: Stat::of(&column(0)),
                encode_submit_ms: Stat::of(&column(1)),
                frame_ms: Stat::of(&column(2)),
                away_over_facing: (!ratios.is_empty()).then(|| Spread::of(&ratios)),
                verdict: (c.view == View::Away && c.culling)
                    .then(|| verdict(&ratios, AWAY_GOAL, Better::Lower)),
            }
        })
        .collect())
}

/// The goal for the grid turned away with culling: at most this share of the frame
/// facing it.
const AWAY_GOAL: f64 = 0.45;

fn print_table(rows: &[SceneRow], adapter: &str, backend: &str) {
    println!("vidda bench scene — adapter: {adapter} ({backend})");
    println!(
        "{:<36} {:>8} {:>9} {:>6} {:>8} {:>8} {:>16} {:>16} {:>16} {:>20}",
        "case",
        "size",
        "instances",
        "draws",
        "tris",
        "shadow",
        "sim+upload ms",
        "encode+submit",
        "frame ms",
        "away / facing"
    );
    for r in rows {
        let away = match (&r.away_over_facing, &r.verdict) {
            (Some(s), Some(v)) => format!("{} {v}", s.times(2)),
            (Some(s), None) => s.times(2),
            _ => String::new(),
        };
        let stat = |s: &Stat| format!("{:.2} / {:.2}", s.median, s.max);
        println!(
            "{:<36} {:>8} {:>9} {:>6} {:>8} {:>8} {:>16} {:>16} {:>16} {:>20}",
            r.case,
            format!("{}x{}", r.size[0], r.size[1]),
            r.instances,
            r.draw_calls,
            r.triangles,
            r.shadow_triangles,
            stat(&r.sim_extract_upload_ms),
            stat(&r.encode_submit_ms),
            stat(&r.frame_ms),
            away,
        );
    }
    println!(
        "{adapter}: the default scene through `vidda render`'s path, medians over its frames \
         (median / max); the stress grid's five cases on one harness, 5 warm-up rounds, then \
         blocks of one frame of each in an order that rotates block by block; tris: the \
         scene pass's last frame, shadow: every shadow layer's; away / facing: the frame \
         turned away over the same grid faced, block by block (min–max), goal ≤ \
         {AWAY_GOAL}× with culling."
    );
}
