//! `vidda bench shadows`: what shadow maps cost per frame and how often they are wrong,
//! per map size and filter, on the default scene. The error is the share of pixels
//! whose map visibility is on the other side of ½ from an f64 ray test against the
//! casters' own triangles ([`super::shadow_reference`]), for the sun and for the spot
//! light ([`spot`]), counted apart over pixels in shadow, at shadow edges and lit.

mod print;
pub mod spot;

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use glam::DVec3;
use serde::Serialize;

use super::harness::{Blocks, Harness, Spread};
use super::headline::Headline;
use super::shadow_reference::{
    Classes, DebugFrame, Occluders, Sample, ShadowMistakes, classify, sun_samples,
};
use crate::frame::Offscreen;
use crate::game::{Game, LightKind, Settings};
use crate::headless::{RunError, Stat};
use crate::render::extract::CameraView;
use crate::render::offscreen::{read_depth, read_hdr};
use crate::render::{Gpu, Renderer};
use crate::scene::{SceneDesc, default_scene, spawn_scene};
use print::print_report;
use spot::SpotCheck;

/// Options of `vidda bench shadows`.
#[derive(Args, Clone, Debug)]
pub struct ShadowBenchArgs {
    /// Output width, pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Output height, pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Blocks timed, each one frame of every case (the median is reported).
    #[arg(long, visible_alias = "blocks", default_value_t = 5)]
    pub frames: u32,
    /// Rounds of one frame per case drawn first and not timed.
    #[arg(long, default_value_t = 2)]
    pub warmup: u32,
    /// Shadow map sizes, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = [512u32, 1024, 2048, 4096])]
    pub resolutions: Vec<u32>,
    /// Filter taps, comma separated (rounded to 1, 4, 9 or 16).
    #[arg(long, value_delimiter = ',', default_values_t = [1u32, 4, 9, 16])]
    pub pcf: Vec<u32>,
    /// Also write the report as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// A frame's cost: wall time and GPU time of the passes that shadows touch.
#[derive(Clone, Debug, Default, Serialize)]
pub struct FrameCost {
    /// CPU wall time from simulation to the GPU finishing, ms.
    pub frame_ms: Stat,
    /// Sum of every pass's GPU time, ms (`None` without timestamp queries).
    pub gpu_ms: Option<Stat>,
    /// The shadow map pass, GPU ms.
    pub shadow_pass_ms: Option<Stat>,
    /// The scene pass (where the maps are filtered), GPU ms.
    pub scene_pass_ms: Option<Stat>,
}

/// One map size with one filter.
#[derive(Clone, Debug, Serialize)]
pub struct ShadowRow {
    /// Texels along a map's side.
    pub resolution: u32,
    /// Comparison taps per lookup.
    pub pcf: u32,
    /// What a default frame with these maps costs.
    pub cost: FrameCost,
    /// The sun's pixels nearer than [`NEAR_SPLIT`] and beyond, its pixels by class and
    /// the spot light's by class, and how many were wrong.
    pub mistakes: MistakeCounts,
}

/// The sun's [`ShadowMistakes`] with their shares, and both lights' [`Classes`], for
/// JSON.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct MistakeCounts {
    /// The sun's near pixels counted.
    pub near: usize,
    /// Near pixels wrong, %.
    pub near_wrong_percent: f64,
    /// The sun's far pixels counted.
    pub far: usize,
    /// Far pixels wrong, %.
    pub far_wrong_percent: f64,
    /// All the sun's pixels wrong, % (mostly open floor: see `sun` for the shadows).
    pub wrong_percent: f64,
    /// The sun's pixels in shadow, at an edge and lit, with their shares wrong.
    pub sun: ClassShares,
    /// The same for the spot light (none counted when the scene has no shadowed spot).
    pub spot: ClassShares,
}

/// [`Classes`] with the share of each that was wrong.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ClassShares {
    /// The counts.
    pub classes: Classes,
    /// Pixels in shadow (by the ray test, as are their neighbours) wrong, %.
    pub shadowed_wrong_percent: f64,
    /// Pixels at a shadow's edge wrong, %.
    pub edge_wrong_percent: f64,
    /// Lit pixels wrong, %.
    pub lit_wrong_percent: f64,
    /// All of them wrong, %.
    pub wrong_percent: f64,
}

impl From<Classes> for ClassShares {
    fn from(c: Classes) -> Self {
        Self {
            classes: c,
            shadowed_wrong_percent: c.shadowed.percent(),
            edge_wrong_percent: c.edge.percent(),
            lit_wrong_percent: c.lit.percent(),
            wrong_percent: c.all().percent(),
        }
    }
}

impl MistakeCounts {
    fn new(m: ShadowMistakes, sun: Classes, spot: Classes) -> Self {
        Self {
            near: m.near,
            near_wrong_percent: m.near_percent(),
            far: m.far,
            far_wrong_percent: m.far_percent(),
            wrong_percent: m.percent(),
            sun: sun.into(),
            spot: spot.into(),
        }
    }
}

/// Everything the bench measured.
#[derive(Clone, Debug, Serialize)]
pub struct ShadowReport {
    /// Adapter and backend.
    pub adapter: String,
    /// Output size.
    pub size: [u32; 2],
    /// Timed frames per case.
    pub frames: u32,
    /// The default frame with shadows off.
    pub without: FrameCost,
    /// The default frame with the default shadows.
    pub default: FrameCost,
    /// Share of the default frame's time that shadows take, %, block by block (GPU
    /// time if measured, else wall time): smallest, median, largest.
    pub default_share_percent: Spread,
    /// One row per size and filter.
    pub rows: Vec<ShadowRow>,
    /// The README's row.
    pub headline: Headline,
}

/// View depth splitting "near" from "far" pixels, metres.
pub const NEAR_SPLIT: f64 = 10.0;

/// The frame driver on one scene at one size, drawing frames offscreen.
pub struct Shot {
    offscreen: Offscreen,
    size: (u32, u32),
    camera: CameraView,
}

/// Per pass GPU ms of one frame.
type PassTimes = Vec<(&'static str, f64)>;

/// A frame read back: the HDR target, the depth buffer and the camera, row-major.
pub type ReadBack = (Vec<[f32; 3]>, Vec<f32>, CameraView);

impl Shot {
    /// Spawns `scene` with `settings` and builds a renderer of `size`.
    pub fn new(
        gpu: &Gpu,
        scene: &SceneDesc,
        settings: Settings,
        size: (u32, u32),
    ) -> Result<Self, RunError> {
        let mut game = Game::new(settings);
        spawn_scene(&mut game.world, scene).map_err(RunError::Usage)?;
        Ok(Self {
            offscreen: Offscreen::with_game(gpu, game, size).map_err(RunError::Gpu)?,
            size,
            camera: CameraView::default(),
        })
    }

    /// The game, to move the player or change settings between frames.
    pub fn game_mut(&mut self) -> &mut Game {
        self.offscreen.game()
    }

    /// The renderer (for its plan and textures).
    pub fn renderer(&self) -> &Renderer {
        &self.offscreen.driver.renderer
    }

    /// Draws one frame (after `dt` of game time) and waits for the GPU: wall ms and
    /// the GPU ms of every pass that ran.
    pub fn frame(&mut self, gpu: &Gpu, dt: f64) -> Result<(f64, PassTimes), RunError> {
        let start = Instant::now();
        self.offscreen.frame(dt);
        self.camera = self.offscreen.driver.scene().camera;
        gpu.wait_idle().map_err(RunError::Gpu)?;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let passes = self.offscreen.driver.renderer.gpu_pass_ms();
        Ok((ms, passes.unwrap_or_default()))
    }

    /// The last frame's HDR target and depth buffer, and the camera it was drawn from.
    pub fn read_back(&self, gpu: &Gpu) -> Result<ReadBack, RunError> {
        let frame = self.renderer().frame_resources();
        let hdr = read_hdr(&gpu.device, &gpu.queue, &frame.hdr.texture).map_err(RunError::Io)?;
        let depth =
            read_depth(&gpu.device, &gpu.queue, &frame.depth.texture).map_err(RunError::Io)?;
        Ok((hdr, depth, self.camera))
    }

    /// Output size.
    pub fn size(&self) -> (u32, u32) {
        self.size
    }
}

/// The unit direction towards the first directional light of `scene`.
pub fn to_sun(scene: &SceneDesc) -> Option<DVec3> {
    scene.entities.iter().find_map(|e| match e.light?.kind {
        LightKind::Directional { direction } => Some(-direction.as_dvec3().normalize()),
        _ => None,
    })
}

/// Draws the shadow debug view of `shot`'s current view (clouds and bloom off, so the
/// HDR target holds the view's values as written) and counts its mistakes against the
/// ray test, at every second pixel each way: near and far, and by class.
pub fn mistakes(
    gpu: &Gpu,
    shot: &mut Shot,
    scene: &SceneDesc,
    reach: f64,
) -> Result<(ShadowMistakes, Classes), RunError> {
    let saved = shot.game_mut().world.resource::<Settings>().clone();
    *shot.game_mut().world.resource_mut::<Settings>() = Settings {
        shadow_debug: true,
        clouds: false,
        bloom: false,
        ..saved.clone()
    };
    shot.frame(gpu, 0.0)?;
    let (hdr, depth, camera) = shot.read_back(gpu)?;
    *shot.game_mut().world.resource_mut::<Settings>() = saved;
    let sun = to_sun(scene).ok_or_else(|| RunError::Usage("the scene has no sun".into()))?;
    let frame = DebugFrame {
        hdr: &hdr,
        depth: &depth,
        camera: &camera,
        size: shot.size,
    };
    let occluders = Occluders::of(scene);
    let every_second = |x: u32, y: u32| x.is_multiple_of(2) && y.is_multiple_of(2);
    let samples = sun_samples(&frame, &occluders, sun, reach, every_second);
    let mut near_far = ShadowMistakes::default();
    for (s, depth) in &samples {
        let wrong = usize::from(s.wrong());
        if *depth < NEAR_SPLIT {
            near_far.near += 1;
            near_far.near_wrong += wrong;
        } else {
            near_far.far += 1;
            near_far.far_wrong += wrong;
        }
    }
    let samples: Vec<Sample> = samples.into_iter().map(|(s, _)| s).collect();
    Ok((near_far, classify(&samples, 2)))
}

/// Frame wall ms, GPU ms summed, shadow pass ms, scene pass ms.
type CostSamples = [Vec<f64>; 4];

fn record(samples: &mut CostSamples, (ms, passes): (f64, PassTimes)) {
    samples[0].push(ms);
    if !passes.is_empty() {
        samples[1].push(passes.iter().map(|(_, ms)| ms).sum());
    }
    for (name, k) in [("shadows", 2), ("scene", 3)] {
        if let Some((_, ms)) = passes.iter().find(|(n, _)| *n == name) {
            samples[k].push(*ms);
        }
    }
}

fn summary(samples: &CostSamples) -> FrameCost {
    let stat = |s: &Vec<f64>| (!s.is_empty()).then(|| Stat::of(s));
    FrameCost {
        frame_ms: Stat::of(&samples[0]),
        gpu_ms: stat(&samples[1]),
        shadow_pass_ms: stat(&samples[2]),
        scene_pass_ms: stat(&samples[3]),
    }
}

/// Times every shot on [`Harness`]: `warmup` rounds, then `frames` blocks of one frame
/// per shot in an order that rotates block by block, so a change in load falls on all
/// of them alike. Per shot its cost, and per block the GPU sum (else the wall time).
fn costs(
    gpu: &Gpu,
    shots: &mut [Shot],
    warmup: u32,
    frames: u32,
) -> Result<(Vec<FrameCost>, Blocks<f64>), RunError> {
    let harness = Harness {
        warmup: warmup as usize,
        blocks: frames.max(1) as usize,
    };
    let blocks = harness.run(shots.len(), |k| shots[k].frame(gpu, 1.0 / 60.0))?;
    let costs = (0..shots.len())
        .map(|k| {
            let mut samples = CostSamples::default();
            for frame in blocks.of(k) {
                record(&mut samples, frame.clone());
            }
            summary(&samples)
        })
        .collect();
    let totals = blocks.map(|(ms, passes)| {
        if passes.is_empty() {
            *ms
        } else {
            passes.iter().map(|(_, ms)| ms).sum()
        }
    });
    Ok((costs, totals))
}

/// The GPU sum if measured, else the wall time.
fn total(cost: &FrameCost) -> f64 {
    cost.gpu_ms.map_or(cost.frame_ms.median, |s| s.median)
}

/// The settings of every row: each map size with each filter.
fn row_settings(args: &ShadowBenchArgs, base: &Settings) -> Vec<(u32, u32, Settings)> {
    let mut out = Vec::new();
    for &resolution in &args.resolutions {
        for &pcf in &args.pcf {
            let settings = Settings {
                shadow_resolution: resolution.clamp(256, 4096) as f32,
                shadow_pcf: pcf.clamp(1, 16) as f32,
                ..base.clone()
            };
            out.push((resolution, pcf, settings));
        }
    }
    out
}

/// Runs the suite: the default frame with and without shadows and every size and
/// filter, all on one harness; then each row's mistakes; prints the tables and writes
/// JSON if asked.
pub fn run(args: &ShadowBenchArgs) -> Result<(), RunError> {
    let gpu = Gpu::headless().map_err(RunError::Gpu)?;
    let size = (args.width.clamp(16, 4096), args.height.clamp(16, 4096));
    let scene = default_scene();
    let base = Settings::default();
    let off = Settings {
        shadows: false,
        ..base.clone()
    };
    let rows_of = row_settings(args, &base);
    let mut shots = vec![
        Shot::new(&gpu, &scene, base.clone(), size)?,
        Shot::new(&gpu, &scene, off, size)?,
    ];
    for (_, _, settings) in &rows_of {
        shots.push(Shot::new(&gpu, &scene, settings.clone(), size)?);
    }
    let (mut all, totals) = costs(&gpu, &mut shots, args.warmup, args.frames)?;
    // Per block, the share of the default frame that shadows take.
    let shares: Vec<f64> = totals
        .ratios(1, 0)
        .iter()
        .map(|off| 100.0 * (1.0 - off))
        .collect();
    drop(shots.drain(..2));
    let mut spot = SpotCheck::new(&gpu, &scene, size)?;
    let mut rows = Vec::new();
    for (k, (resolution, pcf, settings)) in rows_of.into_iter().enumerate() {
        let reach = f64::from(settings.shadow_distance) * 0.9;
        let (near_far, sun) = mistakes(&gpu, &mut shots[k], &scene, reach)?;
        let spot = match &mut spot {
            Some(check) => check.mistakes(&gpu, &settings)?,
            None => Classes::default(),
        };
        let cost = std::mem::take(&mut all[k + 2]);
        println!(
            "measured {resolution}² × {pcf} taps: {:.1} ms, sun edge {:.2} % wrong, spot edge \
             {:.2} % wrong",
            total(&cost),
            sun.edge.percent(),
            spot.edge.percent()
        );
        rows.push(ShadowRow {
            resolution,
            pcf,
            cost,
            mistakes: MistakeCounts::new(near_far, sun, spot),
        });
    }
    let (default, without) = (std::mem::take(&mut all[0]), std::mem::take(&mut all[1]));
    let default_share_percent = Spread::of(&shares);
    let report = ShadowReport {
        headline: headline(&rows, &base, &default_share_percent),
        adapter: gpu.adapter_summary().0,
        size: [size.0, size.1],
        frames: args.frames,
        without,
        default,
        default_share_percent,
        rows,
    };
    print_report(&report);
    if let Some(path) = &args.json {
        let bytes = serde_json::to_vec_pretty(&report).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

/// The README's row: the default map's wrong pixels where they matter (in shadow and
/// at edges, sun and spot) and the share of the frame shadows take.
fn headline(rows: &[ShadowRow], base: &Settings, share: &Spread) -> Headline {
    let default = rows
        .iter()
        .find(|r| r.resolution as f32 == base.shadow_resolution && r.pcf as f32 == base.shadow_pcf);
    let figure = default.map_or_else(
        || "the default map was not among the rows".to_string(),
        |r| {
            let (sun, spot) = (&r.mistakes.sun, &r.mistakes.spot);
            // Pixel counts beside the shares: a class with few pixels says little.
            let class = |c: &ClassShares| {
                format!(
                    "{:.2} % of {} px in shadow, {:.2} % of {} at edges",
                    c.shadowed_wrong_percent,
                    c.classes.shadowed.pixels,
                    c.edge_wrong_percent,
                    c.classes.edge.pixels
                )
            };
            format!(
                "{}², {} tap(s) (default): sun wrong {}; spot wrong {}; shadows take {:.1} % \
                 of the frame",
                r.resolution,
                r.pcf,
                class(sun),
                class(spot),
                share.median
            )
        },
    );
    Headline::without_goal(
        figure,
        "f64 ray test against the casters' triangles",
        format!("{} % of the frame", share.text(1)),
    )
}
