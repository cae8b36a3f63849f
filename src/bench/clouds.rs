//! `vidda bench clouds`: cloud pass time against its error for step counts and
//! resolutions, against the f64 model marched with 2048 steps; noise generation and
//! cache load times; and the cloud pass's share of a whole frame.

mod print;

use std::path::PathBuf;
use std::time::Instant;

use glam::{DVec3, DVec4, Vec3};
use serde::Serialize;

use super::harness::{Harness, Spread};
use super::headline::Headline;
use crate::clouds::cache::{encode, file_name, load_or_generate};
use crate::clouds::model::{CloudParams, march};
use crate::clouds::noise::{NoiseParams, generate};
use crate::clouds::shared_noise;
use crate::frame::Offscreen;
use crate::game::settings::CloudResolution;
use crate::game::{Game, Settings};
use crate::headless::{self, RenderOptions, RunError, Stat};
use crate::render::Gpu;
use crate::render::extract::{CameraView, CloudFrame, view_projection};
use crate::scene::{FLOOR_MATERIAL, SceneDesc, default_scene, spawn_scene};
use print::print_report;

/// Frames of the temporal rows: every pixel marched eight times over.
const TEMPORAL_FRAMES: u32 = 128;

/// Options of `vidda bench clouds`.
#[derive(clap::Args, Clone, Debug)]
pub struct CloudBenchArgs {
    /// Output width, pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Output height, pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Steps of each march towards the sun [default: `cloud_light_steps`].
    #[arg(long)]
    pub light_steps: Option<u32>,
    /// Blocks timed, each one frame of every row, after one warm-up round (the median
    /// is reported).
    #[arg(long, visible_alias = "blocks", default_value_t = 5)]
    pub frames: u32,
    /// Primary step counts of the full-resolution rows (0: none).
    #[arg(long, value_delimiter = ',', default_values_t = [8, 16, 32, 64, 128, 256])]
    pub steps: Vec<u32>,
    /// Only the full-resolution rows (no half, quarter, temporal or frame rows).
    #[arg(long)]
    pub full_only: bool,
    /// Also write the rows as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// One configuration, measured.
#[derive(Clone, Debug, Serialize)]
pub struct CloudRow {
    /// Primary steps.
    pub steps: u32,
    /// "full", "half" or "quarter".
    pub resolution: String,
    /// GPU time of the cloud pass (march + composite), median ms over the blocks.
    pub gpu_ms: f64,
    /// The same: smallest, median, largest over the blocks.
    pub gpu_spread: Spread,
    /// RMSE of the composited luminance against the reference, % of the mean cloud
    /// luminance.
    pub rmse_percent: f64,
}

/// Everything the bench measured.
#[derive(Clone, Debug, Serialize)]
pub struct CloudReport {
    /// The adapter.
    pub adapter: String,
    /// Output size.
    pub size: [u32; 2],
    /// Steps of each march towards the sun.
    pub light_steps: u32,
    /// Steps × resolution rows.
    pub rows: Vec<CloudRow>,
    /// Generating 128³ + 32³ noise, median of 3, ms.
    pub noise_generate_ms: f64,
    /// Loading it from the disk cache, median of 5, ms.
    pub noise_cached_ms: f64,
    /// The default scene with clouds, bloom and HUD: whole frame, median ms.
    pub frame_ms: f64,
    /// GPU ms per pass in that frame (median).
    pub frame_passes: Vec<(String, f64)>,
    /// The README's row.
    pub headline: Headline,
}

/// The default scene's sun, sky and floor alone, looking 25° up: every pixel above
/// the horizon sees the layer, and the player stands still on the floor (a falling
/// camera would make the temporal rows measure a moving view).
fn open_sky() -> SceneDesc {
    let mut scene = default_scene();
    let floor = scene
        .materials
        .iter()
        .position(|m| m.name == FLOOR_MATERIAL)
        .map(|i| i as u32);
    scene.entities.retain(|e| {
        (e.light.is_some() && e.shape.is_none()) || (floor.is_some() && e.material == floor)
    });
    scene.spawn_pitch = 25f32.to_radians();
    scene
}

/// A renderer of the open sky at one size.
struct Sky {
    gpu: Gpu,
    size: (u32, u32),
}

/// The HDR image, the cloud frame and the camera of a case's last frame.
type Rendered = (Vec<[f32; 3]>, CloudFrame, CameraView);

/// One configuration of the open sky: its own game and renderer, turning the view by
/// `turn` mouse units a frame.
struct SkyCase {
    offscreen: Offscreen,
    turn: f32,
    drawn: u32,
    last: Option<(CloudFrame, CameraView)>,
}

impl SkyCase {
    fn new(sky: &Sky, settings: Settings, turn: f32) -> Result<Self, RunError> {
        let mut game = Game::new(settings);
        spawn_scene(&mut game.world, &open_sky()).map_err(RunError::Usage)?;
        game.input_mut().cursor_grabbed = true;
        Ok(Self {
            offscreen: Offscreen::with_game(&sky.gpu, game, sky.size).map_err(RunError::Gpu)?,
            turn,
            drawn: 0,
            last: None,
        })
    }

    /// Draws one frame and waits for it: the cloud pass's GPU ms (NaN without it).
    fn frame(&mut self, gpu: &Gpu) -> Result<f64, RunError> {
        let turn = glam::Vec2::new(self.turn, 0.0);
        self.offscreen.game().input_mut().add_mouse_delta(turn);
        self.offscreen.frame(1.0 / 60.0);
        gpu.wait_idle().map_err(RunError::Gpu)?;
        self.drawn += 1;
        let scene = self.offscreen.driver.scene();
        self.last = Some((scene.clouds, scene.camera));
        let passes = self
            .offscreen
            .driver
            .renderer
            .gpu_pass_ms()
            .unwrap_or_default();
        let clouds = passes.iter().find(|(n, _)| *n == "clouds");
        Ok(clouds.map_or(f64::NAN, |(_, ms)| *ms))
    }

    /// Draws untimed frames until `frames` are drawn, then reads the last one back.
    fn finish(&mut self, gpu: &Gpu, frames: u32) -> Result<Rendered, RunError> {
        while self.drawn < frames {
            self.frame(gpu)?;
        }
        let hdr = self.offscreen.hdr(gpu).map_err(RunError::Io)?;
        let (clouds, camera) = self
            .last
            .ok_or_else(|| RunError::Usage("no frames".into()))?;
        Ok((hdr, clouds, camera))
    }
}

impl Sky {
    /// Renders `frames` + 1 frames, turning the view by `turn` mouse units a frame.
    fn render(&self, settings: Settings, frames: u32, turn: f32) -> Result<Rendered, RunError> {
        SkyCase::new(self, settings, turn)?.finish(&self.gpu, frames + 1)
    }
}

fn luminance(c: DVec3) -> f64 {
    c.dot(DVec3::new(0.2126, 0.7152, 0.0722))
}

/// Columns and rows of the grid of sample pixels.
const SAMPLE_COLUMNS: u32 = 32;
const SAMPLE_ROWS: u32 = 18;

/// Where in its grid cell a sample pixel sits, 0..1 each way (a fixed hash).
fn cell_offset(gx: u32, gy: u32) -> (f32, f32) {
    let mut z = u64::from(gx) << 32 | u64::from(gy);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    let unit = |bits: u64| (bits & 0xff_ffff) as f32 / 16_777_216.0;
    (unit(z), unit(z >> 32))
}

/// Per sample pixel: its index, the reference's composited luminance and the
/// luminance of its cloud light alone.
type Reference = Vec<(usize, f64, f64)>;

/// Reference for sample pixels: (pixel index, composited luminance over `background`,
/// luminance of the cloud light alone).
fn reference(
    size: (u32, u32),
    clouds: &CloudFrame,
    camera: &CameraView,
    background: &[[f32; 3]],
) -> Reference {
    let (noise, _) = shared_noise();
    let (w, h) = size;
    let at_origin = CameraView {
        position: Vec3::ZERO,
        ..*camera
    };
    let inv = view_projection(&at_origin, w as f32 / h as f32)
        .inverse()
        .as_dmat4();
    let mut out = Vec::new();
    // One pixel at a hashed spot in each cell of a 32 × 18 grid over the upper 60 % of
    // the image, where the layer is: a regular grid would line up with the jitter's
    // spatial pattern and measure a few of its values only.
    for gy in 0..SAMPLE_ROWS {
        for gx in 0..SAMPLE_COLUMNS {
            let (hx, hy) = cell_offset(gx, gy);
            let x = (gx * w + (hx * w as f32) as u32) / SAMPLE_COLUMNS;
            let y = (gy * h * 6 / 10 + ((hy * 6.0 / 10.0) * h as f32) as u32) / SAMPLE_ROWS;
            let (x, y) = (x.min(w - 1), y.min(h - 1));
            let ndc = [
                (f64::from(x) + 0.5) / f64::from(w) * 2.0 - 1.0,
                1.0 - (f64::from(y) + 0.5) / f64::from(h) * 2.0,
            ];
            let p = inv * DVec4::new(ndc[0], ndc[1], 1.0, 1.0);
            let dir = (p.truncate() / p.w).normalize();
            // Converged in both marches: 2048 steps along the ray, 64 towards the sun.
            let steps = (2048, 64, 0.5);
            let r = march(
                &noise,
                &clouds.params,
                camera.position.as_dvec3(),
                dir,
                f64::INFINITY,
                steps,
            );
            let i = (y * w + x) as usize;
            let bg = DVec3::new(
                background[i][0].into(),
                background[i][1].into(),
                background[i][2].into(),
            );
            out.push((
                i,
                luminance(r.light + bg * r.transmittance),
                luminance(r.light),
            ));
        }
    }
    out
}

fn rmse_percent(hdr: &[[f32; 3]], reference: &[(usize, f64, f64)]) -> f64 {
    let n = reference.len().max(1) as f64;
    let err2: f64 = reference
        .iter()
        .map(|(i, want, _)| {
            let got = luminance(DVec3::new(
                hdr[*i][0].into(),
                hdr[*i][1].into(),
                hdr[*i][2].into(),
            ));
            (got - want).powi(2)
        })
        .sum();
    let mean_cloud: f64 = reference.iter().map(|r| r.2).sum::<f64>() / n;
    100.0 * (err2 / n).sqrt() / mean_cloud.max(1e-9)
}

fn noise_times() -> Result<(f64, f64), RunError> {
    let params = NoiseParams::default();
    let mut made = Vec::new();
    for _ in 0..3 {
        let t = Instant::now();
        let noise = generate(params);
        made.push(t.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(&noise);
    }
    let dir = tempfile::tempdir().map_err(|e| RunError::Io(e.to_string()))?;
    crate::fs::write_atomically(
        &dir.path().join(file_name(&params)),
        &encode(&generate(params)),
    )
    .map_err(RunError::Io)?;
    let mut loaded = Vec::new();
    for _ in 0..5 {
        let (_, load) = load_or_generate(params, Some(dir.path()));
        if load.source != "cache" {
            return Err(RunError::Io(format!(
                "the cache did not load: {}",
                load.source
            )));
        }
        loaded.push(load.ms);
    }
    Ok((Stat::of(&made).median, Stat::of(&loaded).median))
}

/// The references of the still rows so far, over the still sky `background`: one per
/// view and cloud state, since rows that ran more frames saw the wind carry the layer
/// further, and are measured against the layer as it was then.
struct References {
    background: Vec<[f32; 3]>,
    known: Vec<(CloudParams, CameraView, Reference)>,
}

impl References {
    /// The reference for `clouds` seen from `camera`, computed the first time.
    fn of(&mut self, size: (u32, u32), clouds: &CloudFrame, camera: &CameraView) -> &Reference {
        let at = self
            .known
            .iter()
            .position(|(p, c, _)| *p == clouds.params && c == camera);
        let index = at.unwrap_or_else(|| {
            let pixels = reference(size, clouds, camera, &self.background);
            self.known.push((clouds.params, *camera, pixels));
            self.known.len() - 1
        });
        &self.known[index].2
    }
}

/// Every row of [`configs_of`] from `base` on one [`Harness`] (a warm-up round, then
/// `--frames` blocks of one frame per row, the order rotating); then each row's error
/// against the reference for its last frame (`no_clouds` draws the sky behind it).
fn measure_rows(
    sky: &Sky,
    args: &CloudBenchArgs,
    base: &Settings,
    no_clouds: &Settings,
) -> Result<Vec<CloudRow>, RunError> {
    let (background, ..) = sky.render(no_clouds.clone(), 1, 0.0)?;
    let mut cases = Vec::new();
    let mut configs = Vec::new();
    for (steps, resolution, name, turn) in configs_of(args) {
        let settings = Settings {
            cloud_steps: steps as f32,
            cloud_resolution: resolution,
            ..base.clone()
        };
        cases.push(SkyCase::new(sky, settings, turn)?);
        configs.push((steps, resolution, name, turn));
    }
    // Every row on one harness: a warm-up round, then blocks of one frame per row.
    let harness = Harness {
        warmup: 1,
        blocks: args.frames.max(1) as usize,
    };
    let times = harness.run(cases.len(), |k| cases[k].frame(&sky.gpu))?;
    let mut rows = Vec::new();
    let mut references = References {
        background,
        known: Vec::new(),
    };
    for (k, (steps, resolution, name, turn)) in configs.into_iter().enumerate() {
        let temporal = resolution == CloudResolution::Temporal;
        let total = if temporal { TEMPORAL_FRAMES + 1 } else { 0 };
        let (hdr, clouds, camera) = cases[k].finish(&sky.gpu, total)?;
        let reference = if turn != 0.0 {
            // The turned view's own sky behind the clouds.
            let (turned, ..) = sky.render(no_clouds.clone(), TEMPORAL_FRAMES, turn)?;
            reference(sky.size, &clouds, &camera, &turned)
        } else {
            references.of(sky.size, &clouds, &camera).clone()
        };
        let gpu = times.spread(k);
        println!("measured {steps} steps at {name}: {:.1} ms", gpu.median);
        rows.push(CloudRow {
            steps,
            resolution: name,
            gpu_ms: gpu.median,
            gpu_spread: gpu,
            rmse_percent: rmse_percent(&hdr, &reference),
        });
    }
    Ok(rows)
}

/// Runs the suite from `settings` (the defaults with `--set` applied), prints the
/// tables and writes JSON if asked.
pub fn run(args: &CloudBenchArgs, settings: Settings) -> Result<(), RunError> {
    let size = (args.width.clamp(16, 4096), args.height.clamp(16, 4096));
    let frames = args.frames.max(1);
    let sky = Sky {
        gpu: Gpu::headless().map_err(RunError::Gpu)?,
        size,
    };
    let light_steps = args
        .light_steps
        .unwrap_or(settings.cloud_light_steps as u32)
        .clamp(0, 16);
    let base = Settings {
        bloom: false,
        cloud_light_steps: light_steps as f32,
        ..settings
    };
    let no_clouds = Settings {
        clouds: false,
        ..base.clone()
    };
    let rows = measure_rows(&sky, args, &base, &no_clouds)?;
    let (noise_generate_ms, noise_cached_ms, frame_ms, frame_passes) = if args.full_only {
        (f64::NAN, f64::NAN, f64::NAN, Vec::new())
    } else {
        let (generated, cached) = noise_times()?;
        let (frame_ms, passes) = default_frame(size, frames)?;
        (generated, cached, frame_ms, passes)
    };
    let report = CloudReport {
        headline: headline(&rows),
        adapter: sky.gpu.adapter_summary().0,
        size: [size.0, size.1],
        light_steps,
        rows,
        noise_generate_ms,
        noise_cached_ms,
        frame_ms,
        frame_passes,
    };
    print_report(&report, frames);
    if let Some(path) = &args.json {
        let bytes = serde_json::to_vec_pretty(&report).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

/// The README's row: the default (temporal, 32 steps) still and turning, beside the
/// full-resolution march at 32 steps.
fn headline(rows: &[CloudRow]) -> Headline {
    let find = |prefix: &str| {
        rows.iter()
            .find(|r| r.steps == 32 && r.resolution.starts_with(prefix))
    };
    let part = |r: Option<&CloudRow>, what: &str| {
        r.map(|r| format!("{what} {:.1} ms, {:.2} % RMSE", r.gpu_ms, r.rmse_percent))
    };
    let parts: Vec<String> = [
        part(
            find("temporal (still"),
            "32 steps, temporal (default), still:",
        ),
        find("temporal (turning").map(|r| format!("turning {:.2} %", r.rmse_percent)),
        part(find("full"), "full resolution"),
    ]
    .into_iter()
    .flatten()
    .collect();
    let spread = find("temporal (still").map_or("—".into(), |r| {
        format!("{:.1}–{:.1} ms", r.gpu_spread.min, r.gpu_spread.max)
    });
    Headline::without_goal(
        parts.join("; "),
        "f64 model marched with 2048 steps",
        spread,
    )
}

/// The rows: the full-resolution step counts of `--steps`, then (unless `--full-only`)
/// half, quarter and temporal at 32 steps, still, and temporal while turning steadily
/// (2 mouse units a frame: about 17°/s at 60 fps and the default sensitivity). Each:
/// steps, resolution, its name in the table, and the turn per frame.
fn configs_of(args: &CloudBenchArgs) -> Vec<(u32, CloudResolution, String, f32)> {
    let full = args
        .steps
        .iter()
        .filter(|&&s| s > 0)
        .map(|&s| (s.min(4096), CloudResolution::Full, "full".into(), 0.0));
    let extra = [
        (32, CloudResolution::Half, "half".into(), 0.0),
        (32, CloudResolution::Quarter, "quarter".into(), 0.0),
        (
            32,
            CloudResolution::Temporal,
            format!("temporal (still, {TEMPORAL_FRAMES} frames)"),
            0.0,
        ),
        (
            32,
            CloudResolution::Temporal,
            "temporal (turning 17°/s)".into(),
            2.0,
        ),
    ];
    full.chain(extra.into_iter().filter(|_| !args.full_only))
        .collect()
}

/// The default scene with clouds, bloom and the HUD: median frame ms and GPU ms per pass.
fn default_frame(size: (u32, u32), frames: u32) -> Result<(f64, Vec<(String, f64)>), RunError> {
    let opts = RenderOptions {
        width: size.0,
        height: size.1,
        frames: frames.max(5),
        dt: 1.0 / 60.0,
        scene: default_scene(),
        input: None,
        settings: Settings {
            hud: true,
            ..Settings::default()
        },
    };
    let (frame, _) = headless::run(&opts)?;
    let passes = frame
        .gpu_ms
        .iter()
        .map(|(k, v)| (k.clone(), v.median))
        .collect();
    Ok((frame.cpu_ms.frame_total.median, passes))
}
