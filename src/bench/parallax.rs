//! `vidda bench parallax`: how far parallax-occlusion mapping's march lands from the
//! exact height-field intersection, and what each step costs per floor pixel.
//!
//! Error: the shipped `parallax_uv` (run on the GPU by [`parallax_gpu`]) against the
//! exact f64 intersection ([`parallax_exact`]) for the view rays of sample pixels of
//! the floor, in texels of the height map. Cost: the scene pass's GPU time over parallax
//! off, divided by the pixels the floor covers.
//!
//! [`parallax_gpu`]: super::parallax_gpu
//! [`parallax_exact`]: super::parallax_exact

use super::headline::{Headline, write_json};
use std::path::PathBuf;
use std::time::Instant;

use glam::{DVec2, Vec3};
use serde::Serialize;

use super::harness::Harness;
use super::parallax_exact::{HeightField, slope};
use super::parallax_floor::{FloorRay, floor_height, floor_rays};
use super::parallax_gpu::{MarchRay, ParallaxMarch};
use crate::frame::Offscreen;
use crate::game::{LightColors, Settings};
use crate::headless::{RunError, percentile};
use crate::render::Gpu;
use crate::scene::file::{EntityFile, SceneFile, SpawnFile, SunFile};
use crate::scene::{SceneDesc, default_scene};

/// The step counts measured (0: parallax off).
const STEPS: [u32; 9] = [0, 2, 4, 8, 16, 32, 64, 128, 256];

/// The shader's clamp on the view vector's `z` (`max(view_ts.z, 0.15)` in mesh.wgsl).
const SHADER_Z_FLOOR: f64 = 0.15;

/// Options of `vidda bench parallax`.
#[derive(clap::Args, Clone, Debug)]
pub struct ParallaxBenchArgs {
    /// Output width, pixels (large enough that per-pixel cost beats timer noise).
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Output height, pixels.
    #[arg(long, default_value_t = 360)]
    pub height: u32,
    /// Blocks timed, each one frame of every step count (the median is reported).
    #[arg(long, visible_alias = "blocks", default_value_t = 25)]
    pub frames: u32,
    /// Every how many pixels, across and down, a pixel is a sample for the error.
    #[arg(long, default_value_t = 4)]
    pub sample_stride: u32,
    /// Also write the rows as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// One step count, measured.
#[derive(Clone, Debug, Serialize)]
pub struct ParallaxRow {
    /// Most layers per pixel (`parallax_steps`); 0 means parallax off.
    pub steps: u32,
    /// Median frame time (CPU wall, waiting for the GPU), ms.
    pub frame_ms: f64,
    /// Median GPU time of the scene pass, ms (`None`: no timestamp queries).
    pub scene_gpu_ms: Option<f64>,
    /// Extra scene-pass time over parallax off per pixel the floor covers, ns.
    pub ns_per_floor_pixel: f64,
    /// Mean distance from the exact intersection over the sample rays, texels.
    pub mean_texels: f64,
    /// 95th percentile of that distance, texels.
    pub p95_texels: f64,
    /// Largest distance, texels.
    pub max_texels: f64,
    /// Mean distance over the rays the shader's z clamp leaves alone (z ≥ 0.15), texels.
    pub mean_unclamped_texels: f64,
    /// Share of sample rays more than one texel off.
    pub over_one_texel: f64,
    /// Mean distance from the exact intersection, in pixels on screen.
    pub mean_pixels: f64,
    /// 95th percentile of that distance, pixels.
    pub p95_pixels: f64,
    /// Mean distance in texels had every ray taken the layers of its angle alone (no
    /// limit by the pixels its offset crosses): what the screen limit costs.
    pub mean_texels_without_screen_limit: f64,
}

/// A tiled floor from the default scene, seen at a grazing angle where parallax
/// matters most, lit by the sun.
fn grazing_floor() -> Result<SceneDesc, String> {
    let base = default_scene();
    let floor = base
        .materials
        .iter()
        .find(|m| m.name == "floor")
        .cloned()
        .ok_or("the default scene has no floor material")?;
    let file = SceneFile {
        materials: vec![floor],
        spawn: SpawnFile {
            position: Vec3::ZERO,
            yaw: 0.0,
            pitch: -25.0,
        },
        sun: Some(SunFile {
            direction: Vec3::new(0.8, -0.9, -0.5),
            colors: LightColors {
                ambient: Vec3::splat(0.1),
                diffuse: Vec3::splat(1.5),
                specular: Vec3::splat(1.5),
            },
            shadows: true,
        }),
        entities: vec![EntityFile {
            name: Some("floor".into()),
            mesh: Some(crate::game::Shape::Cube),
            material: Some("floor".into()),
            position: Vec3::new(0.0, -0.1, 0.0),
            rotation: Vec3::ZERO,
            scale: Vec3::new(60.0, 0.2, 60.0),
            // Solid, so the viewer stands still on it for every frame.
            hitbox: Some(crate::game::Hitbox {
                scale: Vec3::ONE,
                solid: true,
            }),
            light: None,
            casts_shadow: false,
        }],
    };
    file.resolve()
}

/// The bench's settings at `steps` layers (0: parallax off); no skybox.
pub(super) fn settings(steps: u32) -> Settings {
    Settings {
        parallax: steps > 0,
        parallax_steps: steps.max(1) as f32,
        skybox: false,
        ..Settings::default()
    }
}

/// Median frame ms (CPU wall, waiting for the GPU) and scene-pass GPU ms (`None`: no
/// timestamp queries) of each step count in `steps`.
type Costs = Vec<(f64, Option<f64>)>;

/// Times every step count in one session on [`Harness`]: a warm-up round, then
/// `args.frames` blocks of one frame of each step count, the order rotating block by
/// block, so they all see the same load on a shared machine; medians over the blocks.
fn interleaved_costs(
    gpu: &Gpu,
    scene: &SceneDesc,
    args: &ParallaxBenchArgs,
    steps: &[u32],
) -> Result<Costs, RunError> {
    let (w, h) = (args.width, args.height);
    let mut offscreen = Offscreen::new(gpu, scene, settings(0), (w, h)).map_err(RunError::Usage)?;
    let harness = Harness {
        warmup: 1,
        blocks: args.frames.max(1) as usize,
    };
    let blocks = harness.run(steps.len(), |k| -> Result<[f64; 2], RunError> {
        *offscreen.game().world.resource_mut::<Settings>() = settings(steps[k]);
        let start = Instant::now();
        offscreen.frame(1.0 / 60.0);
        gpu.wait_idle().map_err(RunError::Gpu)?;
        let frame = start.elapsed().as_secs_f64() * 1e3;
        // Waited for above, so these are this frame's timestamps.
        let passes = offscreen.driver.renderer.gpu_pass_ms().unwrap_or_default();
        let scene = passes.iter().find(|(name, _)| *name == "scene");
        Ok([frame, scene.map_or(f64::NAN, |(_, ms)| *ms)])
    })?;
    let (frames, scenes) = (blocks.map(|s| s[0]), blocks.map(|s| s[1]));
    Ok((0..steps.len())
        .map(|k| {
            let scene = scenes.spread(k).median;
            (frames.median(k), scene.is_finite().then_some(scene))
        })
        .collect())
}

/// How far one step count's march lands from the exact intersections, in texels.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct MarchError {
    /// Mean over the sample rays.
    pub mean: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
    /// Mean over the rays the shader's z clamp leaves alone (z ≥ 0.15).
    pub mean_unclamped: f64,
    /// Share of rays more than one texel off.
    pub over_one: f64,
    /// Mean over the sample rays, pixels on screen.
    pub mean_pixels: f64,
    /// 95th percentile, pixels on screen.
    pub p95_pixels: f64,
}

impl MarchError {
    fn of(hits: &[DVec2], exact: &[DVec2], rays: &[FloorRay], texels: f64) -> Self {
        let d: Vec<f64> = hits
            .iter()
            .zip(exact)
            .map(|(a, b)| (*a - *b).length() * texels)
            .collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let free: Vec<f64> = d
            .iter()
            .zip(rays)
            .filter_map(|(e, ray)| (ray.view.z >= SHADER_Z_FLOOR).then_some(*e))
            .collect();
        let pixels: Vec<f64> = hits
            .iter()
            .zip(exact)
            .zip(rays)
            .map(|((a, b), ray)| ray.pixels(*a - *b))
            .collect();
        // Zero, not NaN, for no rays: the table prints it.
        let p95 = |v: &[f64]| if v.is_empty() { 0.0 } else { percentile(v, 95) };
        Self {
            mean: mean(&d),
            p95: p95(&d),
            max: d.iter().copied().fold(0.0, f64::max),
            mean_unclamped: mean(&free),
            over_one: d.iter().filter(|e| **e > 1.0).count() as f64 / d.len().max(1) as f64,
            mean_pixels: mean(&pixels),
            p95_pixels: p95(&pixels),
        }
    }
}

/// The error side of the bench: the sample rays, and each step count's error.
pub struct ErrorSweep {
    /// Pixels the floor covers.
    pub covered: usize,
    /// Sample rays.
    pub samples: usize,
    /// Share of them the shader's z clamp leaves alone.
    pub unclamped_share: f64,
    /// Height-map texels across.
    pub texels: usize,
    /// One entry per step count of `steps`, in order (0: parallax off): the shipped
    /// march, and the same without the screen limit on its layers.
    pub errors: Vec<(u32, MarchError, MarchError)>,
}

/// Marches the bench's sample rays with each of `steps` layers (0: off) on the GPU
/// and measures them against the exact intersections.
pub fn march_errors(
    gpu: &Gpu,
    args: &ParallaxBenchArgs,
    steps: &[u32],
) -> Result<ErrorSweep, RunError> {
    let scene = grazing_floor().map_err(RunError::Usage)?;
    let (covered, samples) = floor_rays(&scene, args).map_err(RunError::Usage)?;
    let chain = floor_height(&scene).map_err(RunError::Io)?;
    let field = HeightField::new(
        chain.width as usize,
        chain.height as usize,
        chain.levels[0].chunks_exact(4).map(|px| px[0]),
    );
    let depth = f64::from(scene.materials[0].parallax_depth);
    let exact: Vec<DVec2> = samples
        .iter()
        .map(|r| field.intersect(r.uv, slope(r.view, depth, 0.0)).1)
        .collect();
    let march = ParallaxMarch::new(gpu, &chain).map_err(RunError::Gpu)?;
    // Zero derivatives leave each ray the layers of its angle alone.
    let rays = |limited: bool| -> Vec<MarchRay> {
        let d = |v: DVec2| {
            if limited {
                v.as_vec2().to_array()
            } else {
                [0.0; 2]
            }
        };
        samples
            .iter()
            .map(|r| MarchRay {
                uv: r.uv.as_vec2().to_array(),
                dx: d(r.dx),
                view: r.view.as_vec3().extend(0.0).to_array(),
                dy: d(r.dy),
                _pad: [0.0; 2],
            })
            .collect()
    };
    let (limited, unlimited) = (rays(true), rays(false));
    let texels = field.width() as f64;
    let mut errors = Vec::new();
    for &n in steps {
        let hits = |rays: &[MarchRay]| -> Result<Vec<DVec2>, RunError> {
            if n == 0 {
                return Ok(samples.iter().map(|r| r.uv).collect());
            }
            let hits = march
                .run(gpu, rays, n, depth as f32)
                .map_err(RunError::Gpu)?;
            Ok(hits
                .iter()
                .map(|h| DVec2::new(h[0].into(), h[1].into()))
                .collect())
        };
        let (shipped, without) = (hits(&limited)?, hits(&unlimited)?);
        errors.push((
            n,
            MarchError::of(&shipped, &exact, &samples, texels),
            MarchError::of(&without, &exact, &samples, texels),
        ));
    }
    let free = samples
        .iter()
        .filter(|r| r.view.z >= SHADER_Z_FLOOR)
        .count();
    Ok(ErrorSweep {
        covered,
        samples: samples.len(),
        unclamped_share: free as f64 / samples.len().max(1) as f64,
        texels: field.width(),
        errors,
    })
}

/// Runs the sweep, prints the table, optionally writes JSON.
pub fn run(args: &ParallaxBenchArgs) -> Result<(), RunError> {
    let scene = grazing_floor().map_err(RunError::Usage)?;
    let gpu = Gpu::headless().map_err(RunError::Gpu)?;
    let sweep = march_errors(&gpu, args, &STEPS)?;
    let costs = interleaved_costs(&gpu, &scene, args, &STEPS)?;
    let (off_frame, off_scene) = costs[0];
    let mut rows = Vec::new();
    for (&(steps, e, without), &(frame_ms, scene_gpu_ms)) in sweep.errors.iter().zip(&costs) {
        let extra_ms = match (scene_gpu_ms, off_scene) {
            (Some(on), Some(base)) => on - base,
            _ => frame_ms - off_frame,
        };
        rows.push(ParallaxRow {
            steps,
            frame_ms,
            scene_gpu_ms,
            // Signed: under load a cheap setting can time below parallax off.
            ns_per_floor_pixel: extra_ms * 1e6 / sweep.covered.max(1) as f64,
            mean_texels: e.mean,
            p95_texels: e.p95,
            max_texels: e.max,
            mean_unclamped_texels: e.mean_unclamped,
            over_one_texel: e.over_one,
            mean_pixels: e.mean_pixels,
            p95_pixels: e.p95_pixels,
            mean_texels_without_screen_limit: without.mean,
        });
    }
    let (adapter, backend) = gpu.adapter_summary();
    print_table(&rows, args, &sweep, &format!("{adapter} ({backend})"));
    if let Some(path) = &args.json {
        let json = serde_json::json!({ "rows": rows });
        write_json(path, &json, &headline(&rows)).map_err(RunError::Io)?;
    }
    Ok(())
}

/// The README's row: the default step count's error and cost.
fn headline(rows: &[ParallaxRow]) -> Headline {
    let steps = crate::game::Settings::default().parallax_steps as u32;
    let figure = rows.iter().find(|r| r.steps == steps).map_or_else(
        || format!("{steps} steps (default) not measured"),
        |r| {
            format!(
                "{steps} steps (default): {:.3} px mean error ({:.3} texels, p95 {:.3}), \
                 {:.1} ns per floor pixel",
                r.mean_pixels, r.mean_texels, r.p95_texels, r.ns_per_floor_pixel
            )
        },
    );
    Headline::without_goal(figure, "exact f64 height-field intersection", "—".into())
}

fn print_table(rows: &[ParallaxRow], args: &ParallaxBenchArgs, about: &ErrorSweep, adapter: &str) {
    println!(
        "Parallax occlusion mapping: tiled floor at a grazing view, {}x{} on {}; the floor \
         covers {} pixels ({:.0} %)",
        args.width,
        args.height,
        adapter,
        about.covered,
        100.0 * about.covered as f64 / f64::from(args.width * args.height).max(1.0)
    );
    println!(
        "  error: the shipped parallax_uv, run on the GPU for {} sample rays (every {}th \
         floor pixel across and down, level 0 of the {}-texel height map), against the \
         exact f64 intersection of the same rays with the bilinear height field, without \
         the shader's z ≥ {SHADER_Z_FLOOR} clamp ({:.0} % of the rays are not clamped); \
         in texels",
        about.samples,
        args.sample_stride.max(1),
        about.texels,
        100.0 * about.unclamped_share
    );
    println!(
        "  cost: scene-pass GPU time over parallax off, per floor pixel; medians of {} \
         blocks after a warm-up round, each block one frame of every step count in an order \
         that rotates block by block (so all see the same load); frame ms: CPU wall time of a frame",
        args.frames
    );
    println!(
        "  layers: at most `steps` at grazing angles, a quarter head on, and no more than twice \
         the pixels the ray's whole offset crosses on screen (mean px: the error in pixels; \
         no px limit: the mean in texels had every ray taken its angle's layers)"
    );
    println!(
        "{:>6} {:>9} {:>10} {:>12} {:>10} {:>9} {:>9} {:>14} {:>9} {:>9} {:>8} {:>13}",
        "steps",
        "frame ms",
        "scene ms",
        "ns/floor px",
        "mean tx",
        "p95 tx",
        "max tx",
        "mean tx z≥.15",
        "> 1 tx",
        "mean px",
        "p95 px",
        "no px limit"
    );
    for r in rows {
        let steps = if r.steps == 0 {
            "off".to_string()
        } else {
            r.steps.to_string()
        };
        let scene = r
            .scene_gpu_ms
            .map_or_else(|| "—".to_string(), |ms| format!("{ms:.2}"));
        println!(
            "{:>6} {:>9.2} {:>10} {:>12.2} {:>10.3} {:>9.3} {:>9.2} {:>14.3} {:>8.2}% {:>9.3} {:>8.3} {:>13.3}",
            steps,
            r.frame_ms,
            scene,
            r.ns_per_floor_pixel,
            r.mean_texels,
            r.p95_texels,
            r.max_texels,
            r.mean_unclamped_texels,
            r.over_one_texel * 100.0,
            r.mean_pixels,
            r.p95_pixels,
            r.mean_texels_without_screen_limit
        );
    }
}
