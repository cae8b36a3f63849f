//! `vidda bench scene`: frame cost of the default scene and of a stress grid of cubes.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use bevy_ecs::prelude::*;
use serde::Serialize;

use super::harness::{Harness, Spread};
use super::headline::Headline;
use super::verdict::{Better, Verdict, verdict};
use crate::frame::Offscreen;
use crate::game::{Game, Look, Player, Settings, Transform};
use crate::headless::{self, RenderOptions, RunError, Stat, median};
use crate::render::{DrawStats, Gpu};
use crate::scene::{SceneDesc, default_scene, spawn_scene, stress_scene};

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
    /// Median GPU ms per pass (timestamp queries; empty without them).
    pub gpu_ms: BTreeMap<String, f64>,
    /// The frame over another case's in the same block ([`SceneRow::ratio_of`]).
    pub ratio: Option<Spread>,
    /// What [`SceneRow::ratio`] is over.
    pub ratio_of: Option<String>,
    /// The most [`SceneRow::ratio`] may be, where it has a goal.
    pub goal: Option<f64>,
    /// The goal's verdict on the blocks.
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
        gpu_ms: report
            .gpu_ms
            .iter()
            .map(|(name, s)| (name.clone(), s.median))
            .collect(),
        ratio: None,
        ratio_of: None,
        goal: None,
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

/// The README's row: the grid turned away with culling against facing it, with the
/// floor alone's bound beside it, and the default scene culled against not culled.
fn headline(rows: &[SceneRow]) -> Headline {
    let default = rows.first().map_or(f64::NAN, |r| r.frame_ms.median);
    let with_goal = |goal: f64| {
        rows.iter()
            .find(|r| r.goal == Some(goal))
            .and_then(|r| Some((r, r.ratio?, r.verdict?)))
    };
    let Some((away, spread, verdict)) = with_goal(AWAY_GOAL) else {
        return Headline::without_goal(format!("default scene {default:.1} ms"), "", "—".into());
    };
    // Of all the grid's triangles: what the same view draws without culling.
    let all = rows
        .iter()
        .find(|r| r.case == format!("{}, no culling", away.case))
        .map_or(0, |r| r.triangles);
    let floor = rows
        .iter()
        .find(|r| r.goal.is_none() && r.case.contains("floor alone"))
        .and_then(|r| r.ratio)
        .map_or("—".into(), |s| s.times(2));
    let same = with_goal(NOT_SLOWER).map_or("—".into(), |(_, s, v)| {
        format!("{} the frame not culled, {v} (≤ {NOT_SLOWER}×)", s.times(2))
    });
    Headline::with_goal(
        format!(
            "{}, culled: {:.2}× the frame facing it, {} of {} triangles drawn (the floor \
             alone, the least culling can leave: {floor}); default scene culled: {same}; \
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

/// One scene driven offscreen, seen as `view`, culled or not.
struct Case {
    label: String,
    view: View,
    offscreen: Offscreen,
    frames: u32,
    stats: DrawStats,
    /// Each frame's GPU milliseconds per pass, warm-up frames first.
    passes: Vec<Vec<(&'static str, f64)>>,
}

impl Case {
    fn new(
        gpu: &Gpu,
        scene: &SceneDesc,
        label: String,
        view: View,
        culling: bool,
    ) -> Result<Self, RunError> {
        let settings = Settings {
            frustum_culling: culling,
            ..Settings::default()
        };
        let mut game = Game::new(settings);
        spawn_scene(&mut game.world, scene).map_err(RunError::Usage)?;
        if view == View::Away {
            let mut looks = game.world.query_filtered::<&mut Look, With<Player>>();
            for mut look in looks.iter_mut(&mut game.world) {
                look.yaw += std::f32::consts::PI;
            }
        }
        Ok(Self {
            label,
            view,
            offscreen: Offscreen::with_game(gpu, game, STRESS_SIZE).map_err(RunError::Gpu)?,
            frames: 0,
            stats: DrawStats::default(),
            passes: Vec::new(),
        })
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
        let total = start.elapsed().as_secs_f64() * 1e3;
        let passes = self.offscreen.driver.renderer.gpu_pass_ms();
        self.passes.push(passes.unwrap_or_default());
        Ok([sim_upload, encode, total])
    }

    /// Median GPU milliseconds per pass over the frames after `warmup`.
    fn pass_medians(&self, warmup: usize) -> BTreeMap<String, f64> {
        let mut per: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for frame in self.passes.iter().skip(warmup) {
            for (name, ms) in frame {
                per.entry(name.to_string()).or_default().push(*ms);
            }
        }
        per.into_iter()
            .map(|(name, v)| (name, median(&v)))
            .collect()
    }
}

/// The stress grid without its cubes: its floor and lights alone, so the frame turned
/// away from it is the least any culling of the grid can leave.
fn floor_alone(cubes: usize) -> SceneDesc {
    let mut scene = stress_scene(cubes);
    // `stress_scene` puts the cubes last, after the default scene's lights and floor.
    let keep = scene.entities.len().saturating_sub(cubes);
    scene.entities.truncate(keep);
    scene
}

/// Which case is compared with which, block by block: (case, base, what the base is,
/// the goal at most, if any).
const COMPARISONS: [(usize, usize, &str, Option<f64>); 5] = [
    (0, 3, "over the same not culled", None),
    (2, 0, "over the grid faced, culled", Some(AWAY_GOAL)),
    (4, 3, "over the grid faced, not culled", None),
    (
        5,
        0,
        "over the grid faced, culled: the least culling can reach",
        None,
    ),
    (6, 7, "over the same not culled", Some(NOT_SLOWER)),
];

/// The stress grid facing, moving and turned away, with culling and without, its floor
/// alone, and the default scene culled and not, on one [`Harness`] at [`STRESS_SIZE`]:
/// 5 warm-up rounds (meshes uploaded, caches warm), then `frames` blocks of one frame
/// of each, the order rotating.
fn stress(gpu: &Gpu, cubes: usize, frames: u32) -> Result<Vec<SceneRow>, RunError> {
    let grid = stress_scene(cubes);
    let default = default_scene();
    let case = |scene: &SceneDesc, label: &str, view: View, culling: bool| {
        let label = if culling {
            label.to_string()
        } else {
            format!("{label}, no culling")
        };
        Case::new(gpu, scene, label, view, culling)
    };
    let mut cases = [
        case(&grid, &format!("{cubes} cubes, static"), View::Facing, true)?,
        case(
            &grid,
            &format!("{cubes} cubes, all moving"),
            View::Moving,
            true,
        )?,
        case(
            &grid,
            &format!("{cubes} cubes, turned away"),
            View::Away,
            true,
        )?,
        case(
            &grid,
            &format!("{cubes} cubes, static"),
            View::Facing,
            false,
        )?,
        case(
            &grid,
            &format!("{cubes} cubes, turned away"),
            View::Away,
            false,
        )?,
        case(
            &floor_alone(cubes),
            "their floor alone, turned away",
            View::Away,
            true,
        )?,
        case(&default, "default scene", View::Facing, true)?,
        case(&default, "default scene", View::Facing, false)?,
    ];
    let warmup = 5;
    let harness = Harness {
        warmup,
        blocks: frames as usize,
    };
    let blocks = harness.run(cases.len(), |k| cases[k].frame(gpu))?;
    let frame_ms = blocks.map(|s| s[2]);
    Ok(cases
        .iter_mut()
        .enumerate()
        .map(|(k, c)| {
            let column = |i: usize| blocks.map(|s| s[i]).of(k).to_vec();
            let compared = COMPARISONS.iter().find(|(case, ..)| *case == k);
            let ratios = compared.map(|&(_, base, ..)| frame_ms.ratios(k, base));
            SceneRow {
                case: c.label.clone(),
                size: [STRESS_SIZE.0, STRESS_SIZE.1],
                instances: c.offscreen.driver.scene().instances.len(),
                draw_calls: c.stats.draw_calls,
                triangles: c.stats.triangles,
                shadow_triangles: c.stats.shadows.triangles,
                sim_extract_upload_ms: Stat::of(&column(0)),
                encode_submit_ms: Stat::of(&column(1)),
                frame_ms: Stat::of(&column(2)),
                gpu_ms: c.pass_medians(warmup),
                ratio: ratios.as_ref().map(|r| Spread::of(r)),
                ratio_of: compared.map(|(_, _, of, _)| of.to_string()),
                goal: compared.and_then(|(.., goal)| *goal),
                verdict: compared
                    .and_then(|(.., goal)| *goal)
                    .zip(ratios.as_ref())
                    .map(|(goal, r)| verdict(r, goal, Better::Lower)),
            }
        })
        .collect())
}

/// The goal for the grid turned away with culling: at most this share of the frame
/// facing it.
const AWAY_GOAL: f64 = 0.45;
/// The goal for the default scene: culled, its frame no slower than not culled.
const NOT_SLOWER: f64 = 1.0;

fn print_table(rows: &[SceneRow], adapter: &str, backend: &str) {
    println!("vidda bench scene — adapter: {adapter} ({backend})");
    println!(
        "{:<40} {:>8} {:>9} {:>6} {:>8} {:>8} {:>16} {:>16} {:>16}  frame over another",
        "case",
        "size",
        "instances",
        "draws",
        "tris",
        "shadow",
        "sim+upload ms",
        "encode+submit",
        "frame ms",
    );
    for r in rows {
        let ratio = match (&r.ratio, &r.ratio_of, &r.verdict, r.goal) {
            (Some(s), Some(of), Some(v), Some(goal)) => {
                format!("{} {of}: {v} (≤ {goal}×)", s.times(2))
            }
            (Some(s), Some(of), ..) => format!("{} {of}", s.times(2)),
            _ => String::new(),
        };
        let stat = |s: &Stat| format!("{:.2} / {:.2}", s.median, s.max);
        println!(
            "{:<40} {:>8} {:>9} {:>6} {:>8} {:>8} {:>16} {:>16} {:>16}  {}",
            r.case,
            format!("{}x{}", r.size[0], r.size[1]),
            r.instances,
            r.draw_calls,
            r.triangles,
            r.shadow_triangles,
            stat(&r.sim_extract_upload_ms),
            stat(&r.encode_submit_ms),
            stat(&r.frame_ms),
            ratio,
        );
    }
    println!(
        "{adapter}: the first row is the default scene through `vidda render`'s path, \
         medians over its frames (median / max); the others run on one harness at \
         {}x{}, 5 warm-up rounds, then blocks of one frame of each in an order that rotates \
         block by block; tris: the scene pass's last frame, shadow: every shadow layer's; \
         frame over another: per block (min–max); the floor alone is the grid's floor and \
         lights with no cube, turned away: no culling can draw less.",
        STRESS_SIZE.0, STRESS_SIZE.1
    );
    print_passes(rows);
}

/// Each case's median GPU ms per pass: what culling can touch (scene, shadows) and what
/// it cannot (the full-screen passes).
fn print_passes(rows: &[SceneRow]) {
    let mut names: Vec<&str> = rows
        .iter()
        .flat_map(|r| r.gpu_ms.keys().map(String::as_str))
        .collect();
    names.sort_unstable();
    names.dedup();
    if names.is_empty() {
        return;
    }
    println!();
    let head: String = names.iter().map(|n| format!(" {n:>13}")).collect();
    println!("{:<40} {:>8}{head}", "GPU ms per pass (median)", "size");
    for r in rows {
        let cells: String = names
            .iter()
            .map(|n| {
                r.gpu_ms
                    .get(*n)
                    .map_or(format!(" {:>13}", "—"), |ms| format!(" {ms:>13.1}"))
            })
            .collect();
        println!(
            "{:<40} {:>8}{cells}",
            r.case,
            format!("{}x{}", r.size[0], r.size[1])
        );
    }
    println!("GPU timestamps around each pass, the median over the case's measured frames.");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_floor_alone_is_the_grids_floor_and_lights_without_a_cube() {
        let cubes = 100;
        let (grid, floor) = (stress_scene(cubes), floor_alone(cubes));
        assert_eq!(floor.entities.len() + cubes, grid.entities.len());
        let transforms = |e: &[crate::scene::EntityDesc]| -> Vec<Transform> {
            e.iter().map(|e| e.transform).collect()
        };
        let kept = floor.entities.len();
        assert_eq!(
            transforms(&floor.entities),
            transforms(&grid.entities[..kept])
        );
        // What went is the cubes: meshes without a light, none the floor's size.
        assert!(grid.entities[kept..].iter().all(|e| {
            e.shape.is_some() && e.light.is_none() && e.transform.scale.max_element() < 10.0
        }));
        assert!(
            floor.entities.iter().any(|e| e.transform.scale.x > 10.0),
            "the floor stays"
        );
        let lights = |s: &SceneDesc| s.entities.iter().filter(|e| e.light.is_some()).count();
        assert_eq!(lights(&floor), lights(&grid));
        assert!(lights(&floor) > 0);
    }
}
