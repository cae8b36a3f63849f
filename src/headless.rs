//! `vidda render`: the same systems and passes as the window, offscreen, with a report.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::frame::FrameDriver;
use crate::game::input::InputScript;
use crate::game::settings::SettingValue;
use crate::game::{Game, Settings};
use crate::render::culling::CullStats;
use crate::render::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget};
use crate::render::texture::TextureLoad;
use crate::render::{Gpu, GpuError, UiFrame};
use crate::scene::{SceneDesc, spawn_scene};
use crate::ui::{HudStats, Overlay};

/// What to render and how.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Output width in pixels.
    pub width: u32,
    /// Output height in pixels.
    pub height: u32,
    /// Frames to simulate and draw; the last one is written.
    pub frames: u32,
    /// Fixed frame time, seconds (deterministic runs).
    pub dt: f64,
    /// The scene.
    pub scene: SceneDesc,
    /// Scripted input, if any.
    pub input: Option<InputScript>,
    /// Settings (after `--set`).
    pub settings: Settings,
}

/// Why a run failed; [`RunError::exit_code`] maps it to the process status.
#[derive(Debug)]
pub enum RunError {
    /// Bad arguments or input files (exit 2).
    Usage(String),
    /// No usable GPU (exit 3).
    Gpu(GpuError),
    /// Writing output failed (exit 1).
    Io(String),
}

impl RunError {
    /// Process exit status for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::Usage(_) => 2,
            Self::Gpu(_) => 3,
            Self::Io(_) => 1,
        }
    }
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Usage(m) | Self::Io(m) => f.write_str(m),
            Self::Gpu(e) => write!(f, "{e}"),
        }
    }
}

/// Median and maximum of a per-frame measurement, milliseconds.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct Stat {
    /// Median over frames.
    pub median: f64,
    /// Maximum over frames.
    pub max: f64,
}

impl Stat {
    /// Summarizes samples (empty gives zeros).
    pub fn of(samples: &[f64]) -> Self {
        if samples.is_empty() {
            return Self::default();
        }
        Self {
            median: median(samples),
            max: samples.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// The median of `samples` (the upper of the two middle ones for an even count); NaN
/// when empty. The one median every report and benchmark uses.
pub fn median(samples: &[f64]) -> f64 {
    percentile(samples, 50)
}

/// The sample at `percent` (0..=100) of the way through `samples` sorted, by rank
/// `len · percent / 100` rounded down; NaN when empty.
pub fn percentile(samples: &[f64], percent: usize) -> f64 {
    let mut sorted = samples.to_vec();
    sorted.sort_by(f64::total_cmp);
    let percent = percent.min(100);
    let rank = (sorted.len() * percent / 100).min(sorted.len().saturating_sub(1));
    sorted.get(rank).copied().unwrap_or(f64::NAN)
}

/// CPU time per frame, split by phase.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct CpuTimes {
    /// Fixed steps and Update.
    pub simulation: Stat,
    /// Building the overlay (panel and HUD) and tessellating it.
    pub ui: Stat,
    /// World → RenderScene and buffer writes.
    pub extract_upload: Stat,
    /// Waiting for textures and meshes still loading on the worker threads, so every
    /// frame shows everything the scene asked for (offscreen only: the window never
    /// waits and shows stand-ins instead).
    pub asset_wait: Stat,
    /// Command recording and submission.
    pub encode_submit: Stat,
    /// Simulation + extract + upload, summed per frame (the CPU cost of the game side).
    pub sim_extract_upload: Stat,
    /// Whole frame including waiting for the GPU to finish it.
    pub frame_total: Stat,
}

/// The player at the end of the run.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct PlayerReport {
    /// Feet position, metres (f64: the physics state, not the drawn copy).
    pub position: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Whether it stood on something.
    pub grounded: bool,
}

/// What `--report` writes.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct RenderReport {
    /// Frames rendered.
    pub frames: u32,
    /// Output size.
    pub size: [u32; 2],
    /// Frame time used, seconds.
    pub dt: f64,
    /// GPU adapter name.
    pub adapter: String,
    /// Graphics backend.
    pub backend: String,
    /// CPU milliseconds per frame.
    pub cpu_ms: CpuTimes,
    /// Draw calls in the last frame.
    pub draw_calls: u32,
    /// Triangles in the last frame.
    pub triangles: u64,
    /// The last frame's scene pass: instances and triangles drawn and culled.
    pub scene_culling: CullStats,
    /// The same over every shadow map layer the last frame drew (a spot light's map
    /// that still held was not drawn, and counts nothing).
    pub shadow_culling: CullStats,
    /// Fixed steps run in total.
    pub fixed_steps: u64,
    /// Times lights were uploaded over the run.
    pub light_uploads: u64,
    /// Times instance data was uploaded over the run.
    pub instance_uploads: u64,
    /// Final player state.
    pub player: PlayerReport,
    /// Every effective setting.
    pub settings: BTreeMap<String, SettingValue>,
    /// Every texture loaded: file, decode + mip time, and the fallback used if it failed.
    pub textures: Vec<TextureLoad>,
    /// Wall time of loading all textures (two decoding threads), ms.
    pub texture_load_ms: f64,
    /// How the cloud noise was obtained (generated, cache, shared) and its time.
    pub cloud_noise: crate::clouds::cache::NoiseLoad,
    /// How GPU times were measured: "timestamp queries", or why there are none.
    pub gpu_timing: String,
    /// GPU milliseconds per pass (median and max over the frames that ran it).
    pub gpu_ms: BTreeMap<String, Stat>,
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}

/// Per-frame timings, milliseconds, one entry per frame.
#[derive(Default)]
pub(crate) struct Samples {
    simulation: Vec<f64>,
    ui: Vec<f64>,
    pub(crate) gpu: BTreeMap<&'static str, Vec<f64>>,
    extract_upload: Vec<f64>,
    asset_wait: Vec<f64>,
    encode_submit: Vec<f64>,
    sim_extract_upload: Vec<f64>,
    pub(crate) frame_total: Vec<f64>,
}

impl Samples {
    fn summary(&self) -> CpuTimes {
        CpuTimes {
            simulation: Stat::of(&self.simulation),
            ui: Stat::of(&self.ui),
            extract_upload: Stat::of(&self.extract_upload),
            asset_wait: Stat::of(&self.asset_wait),
            encode_submit: Stat::of(&self.encode_submit),
            sim_extract_upload: Stat::of(&self.sim_extract_upload),
            frame_total: Stat::of(&self.frame_total),
        }
    }
}

/// The game and the renderer of one headless run.
pub(crate) struct Session {
    /// The game and the renderer.
    pub(crate) driver: FrameDriver,
    pub(crate) target: OffscreenTarget,
    overlay: Overlay,
    hud: HudStats,
    /// egui lays a new window out on its first pass without drawing it.
    overlay_started: bool,
    size: (u32, u32),
}

impl Session {
    pub(crate) fn new(gpu: &Gpu, opts: &RenderOptions) -> Result<Self, RunError> {
        let mut game = Game::new(opts.settings.clone());
        spawn_scene(&mut game.world, &opts.scene).map_err(RunError::Usage)?;
        // A recording made mid-play goes on from where the player and the clock were.
        if let Some(start) = opts.input.as_ref().and_then(|s| s.start.as_ref()) {
            start.restore(&mut game);
        }
        // Scripted mouse motion is meant to turn the view, as if the cursor were grabbed.
        game.input_mut().cursor_grabbed = true;
        // A pass the adapter cannot build (a format it cannot render to) is an error
        // that names the pass, not a panic.
        let size = (opts.width, opts.height);
        let driver = FrameDriver::new(gpu, game, OFFSCREEN_FORMAT, size).map_err(RunError::Gpu)?;
        let target = gpu
            .scoped("building the output", || {
                OffscreenTarget::new(&gpu.device, opts.width, opts.height)
            })
            .map_err(RunError::Gpu)?;
        Ok(Self {
            driver,
            target,
            overlay: Overlay::without_animations(),
            hud: HudStats::default(),
            overlay_started: false,
            size: (opts.width, opts.height),
        })
    }

    /// Runs the overlay when the panel or HUD is on, as the window does, with a
    /// still pointer outside the window.
    fn overlay(&mut self, time: f64) -> Option<UiFrame> {
        let settings = self.driver.game.world.resource::<Settings>();
        if !(settings.ui || settings.hud) {
            return None;
        }
        self.hud.read_player(&mut self.driver.game.world);
        self.hud.gpu_ms = self.driver.renderer.gpu_pass_ms();
        let input = || egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(self.size.0 as f32, self.size.1 as f32),
            )),
            time: Some(time),
            ..Default::default()
        };
        let mut textures = egui::TexturesDelta::default();
        if !std::mem::replace(&mut self.overlay_started, true) {
            let (first, _) =
                self.overlay
                    .run(&mut self.driver.game.world, input(), self.hud.clone());
            textures = first.textures;
        }
        let (mut frame, _) =
            self.overlay
                .run(&mut self.driver.game.world, input(), self.hud.clone());
        textures.append(frame.textures);
        frame.textures = textures;
        Some(frame)
    }

    /// Simulates and draws frame `frame`, waiting for the GPU so the total is real.
    pub(crate) fn frame(
        &mut self,
        gpu: &Gpu,
        opts: &RenderOptions,
        frame: u32,
        samples: &mut Samples,
        report: &mut RenderReport,
    ) -> Result<(), RunError> {
        let start = Instant::now();
        if let Some(script) = &opts.input {
            script.apply(frame, &mut self.driver.game.input_mut());
        }
        // A recording's own frame times, where it has them.
        let dt = opts
            .input
            .as_ref()
            .map_or(opts.dt, |s| s.dt_of(frame, opts.dt));
        report.fixed_steps += self.driver.step(dt).fixed_steps as u64;
        samples.simulation.push(ms(start));

        let t = Instant::now();
        let ui = self.overlay(f64::from(frame) * opts.dt);
        samples.ui.push(ms(t));

        // Deterministic output: every frame (not only the last, since the clouds'
        // history carries over) draws all it asked for, however fast the workers were.
        let t = Instant::now();
        let waited = self.driver.prepare(ui.as_ref(), true);
        samples.extract_upload.push(ms(t) - waited);
        samples.sim_extract_upload.push(ms(start) - waited);
        samples.asset_wait.push(waited);

        let t = Instant::now();
        let stats = self.driver.draw(ui.as_ref(), &self.target.output);
        samples.encode_submit.push(ms(t));
        (report.draw_calls, report.triangles) = (stats.draw_calls, stats.triangles);
        (report.scene_culling, report.shadow_culling) = (stats.scene, stats.shadows);
        self.hud.culling = Some((stats.scene, stats.shadows));
        gpu.wait_idle().map_err(RunError::Gpu)?;
        samples.frame_total.push(ms(start));
        self.hud.push_frame(ms(start) as f32);
        self.hud.cpu_ms = vec![
            ("sim", samples.simulation.last().copied().unwrap_or(0.0)),
            ("ui", samples.ui.last().copied().unwrap_or(0.0)),
            (
                "upload",
                samples.extract_upload.last().copied().unwrap_or(0.0),
            ),
            (
                "encode",
                samples.encode_submit.last().copied().unwrap_or(0.0),
            ),
        ];
        if let Some(passes) = self.driver.renderer.gpu_pass_ms() {
            for (name, ms) in passes {
                samples.gpu.entry(name).or_default().push(ms);
            }
        }
        Ok(())
    }

    /// Fills in what the run left behind: uploads, textures, the player, the settings.
    fn describe(&mut self, report: &mut RenderReport) {
        (report.light_uploads, report.instance_uploads) = self.driver.renderer.upload_counts();
        report.textures = self.driver.renderer.texture_loads();
        report.texture_load_ms = self.driver.renderer.texture_load_ms();
        report.cloud_noise = self.driver.renderer.cloud_noise_load().clone();
        if let Some((body, v, g, _)) = self.driver.game.player_state() {
            report.player = PlayerReport {
                position: body.position.to_array(),
                velocity: v.0.to_array(),
                grounded: g.0,
            };
        }
        let settings = self.driver.game.world.resource::<Settings>().to_map();
        report.settings = settings
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect();
    }
}

/// Runs the game headlessly and returns the report and the last frame.
pub fn run(opts: &RenderOptions) -> Result<(RenderReport, image::RgbaImage), RunError> {
    if opts.width == 0 || opts.height == 0 || opts.width > 8192 || opts.height > 8192 {
        return Err(RunError::Usage(format!(
            "size {}x{} must be between 1x1 and 8192x8192",
            opts.width, opts.height
        )));
    }
    let gpu = Gpu::headless().map_err(RunError::Gpu)?;
    let mut session = Session::new(&gpu, opts)?;
    let frames = opts.frames.max(1);
    let mut samples = Samples::default();
    let mut report = RenderReport::default();
    for frame in 0..frames {
        session.frame(&gpu, opts, frame, &mut samples, &mut report)?;
    }
    let image = session.target.read(&gpu.device, &gpu.queue);
    gpu.errors.check().map_err(RunError::Gpu)?;
    let image = image.map_err(RunError::Io)?;
    session.describe(&mut report);
    (report.adapter, report.backend) = gpu.adapter_summary();
    report.frames = frames;
    report.size = [opts.width, opts.height];
    report.dt = opts.dt;
    report.cpu_ms = samples.summary();
    report.gpu_timing = if session.driver.renderer.gpu_pass_ms().is_some() {
        "timestamp queries".to_string()
    } else {
        "unavailable: the adapter has no timestamp queries".to_string()
    };
    report.gpu_ms = samples
        .gpu
        .iter()
        .map(|(name, ms)| (name.to_string(), Stat::of(ms)))
        .collect();
    Ok((report, image))
}

/// Encodes `image` as PNG and writes it atomically.
pub fn save_png(image: &image::RgbaImage, path: &Path) -> Result<(), String> {
    let mut bytes = Vec::new();
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .map_err(|e| format!("cannot encode PNG: {e}"))?;
    crate::fs::write_atomically(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stat_median_and_max() {
        assert_eq!(
            Stat::of(&[3.0, 1.0, 2.0]),
            Stat {
                median: 2.0,
                max: 3.0
            }
        );
        assert_eq!(Stat::of(&[]), Stat::default());
        assert_eq!(
            median(&[4.0, 1.0, 3.0, 2.0]),
            3.0,
            "upper middle of an even count"
        );
        assert!(median(&[]).is_nan());
    }
}
