//! `vidda bench clouds`: cloud pass time against its error for step counts and
//! resolutions, against the f64 model marched with 2048 steps; noise generation and
//! cache load times; and the cloud pass's share of a whole frame.

use std::path::PathBuf;
use std::time::Instant;

use glam::{DVec3, DVec4, Vec3};
use serde::Serialize;

use crate::clouds::cache::{encode, file_name, load_or_generate};
use crate::clouds::model::march;
use crate::clouds::noise::{NoiseParams, generate};
use crate::clouds::shared_noise;
use crate::game::settings::CloudResolution;
use crate::game::{Game, Settings};
use crate::headless::{self, RenderOptions, RunError, Stat};
use crate::render::extract::{CameraView, CloudFrame, view_projection};
use crate::render::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget, read_hdr};
use crate::render::{Extractor, FrameInputs, Gpu, GpuError, Renderer};
use crate::scene::{SceneDesc, default_scene, spawn_scene};

/// Options of `vidda bench clouds`.
#[derive(clap::Args, Clone, Debug)]
pub struct CloudBenchArgs {
    /// Output width, pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Output height, pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Steps of each march towards the sun (`cloud_light_steps`).
    #[arg(long, default_value_t = 6)]
    pub light_steps: u32,
    /// Timed frames per row after one warm-up frame (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub frames: u32,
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
    /// GPU time of the cloud pass (march + composite), median ms.
    pub gpu_ms: f64,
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
}

/// The default scene's sun and sky alone, looking 25° up: every pixel above the
/// horizon sees the layer.
fn open_sky() -> SceneDesc {
    let mut scene = default_scene();
    scene
        .entities
        .retain(|e| e.light.is_some() && e.shape.is_none());
    scene.spawn_pitch = 25f32.to_radians();
    scene
}

/// A renderer of the open sky at one size.
struct Sky {
    gpu: Gpu,
    size: (u32, u32),
}

/// The HDR image, the cloud pass's median GPU ms, the cloud frame and the camera.
type Rendered = (Vec<[f32; 3]>, f64, CloudFrame, CameraView);

impl Sky {
    /// Renders `frames` + 1 frames, turning the view by `turn` mouse units a frame.
    fn render(&self, settings: Settings, frames: u32, turn: f32) -> Result<Rendered, RunError> {
        let mut game = Game::new(settings);
        spawn_scene(&mut game.world, &open_sky()).map_err(RunError::Usage)?;
        game.input_mut().cursor_grabbed = true;
        let mut extractor = Extractor::new(&mut game.world);
        let (w, h) = self.size;
        let mut renderer = Renderer::new(&self.gpu, OFFSCREEN_FORMAT, w, h);
        let target = OffscreenTarget::new(&self.gpu.device, w, h);
        let mut times = Vec::new();
        let mut last = None;
        for frame in 0..frames + 1 {
            game.input_mut().add_mouse_delta(glam::Vec2::new(turn, 0.0));
            game.frame(1.0 / 60.0);
            let scene = extractor.extract(&game.world);
            let inputs = FrameInputs { scene, ui: None };
            renderer.prepare(&inputs);
            renderer.wait_for_assets();
            let (commands, _) = renderer.encode(&inputs, &target.output);
            renderer.submit(commands);
            self.gpu
                .device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| RunError::Gpu(GpuError::Device(e.to_string())))?;
            let clouds = renderer
                .gpu_pass_ms()
                .and_then(|p| p.iter().find(|(n, _)| *n == "clouds").map(|(_, ms)| *ms));
            if frame > 0 {
                times.push(clouds.unwrap_or(f64::NAN));
            }
            last = Some((scene.clouds, scene.camera));
        }
        let hdr = read_hdr(
            &self.gpu.device,
            &self.gpu.queue,
            &renderer.frame_resources().hdr.texture,
        )
        .map_err(RunError::Io)?;
        let (clouds, camera) = last.ok_or_else(|| RunError::Usage("no frames".into()))?;
        Ok((hdr, Stat::of(&times).median, clouds, camera))
    }
}

fn luminance(c: DVec3) -> f64 {
    c.dot(DVec3::new(0.2126, 0.7152, 0.0722))
}

/// Reference for sample pixels: (pixel index, composited luminance over `background`,
/// luminance of the cloud light alone).
fn reference(
    size: (u32, u32),
    clouds: &CloudFrame,
    camera: &CameraView,
    background: &[[f32; 3]],
) -> Vec<(usize, f64, f64)> {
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
    // A 16 × 12 grid over the upper 60 % of the image, where the layer is.
    for gy in 0..12 {
        for gx in 0..16 {
            let (x, y) = ((gx * w + w / 2) / 16, (gy * h * 6 / 10 + h / 20) / 12);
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
    std::fs::write(
        dir.path().join(file_name(&params)),
        encode(&generate(params)),
    )
    .map_err(|e| RunError::Io(e.to_string()))?;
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

/// Runs the suite, prints the tables and writes JSON if asked.
pub fn run(args: &CloudBenchArgs) -> Result<(), RunError> {
    let size = (args.width.clamp(16, 4096), args.height.clamp(16, 4096));
    let frames = args.frames.max(1);
    let sky = Sky {
        gpu: Gpu::headless().map_err(RunError::Gpu)?,
        size,
    };
    let base = Settings {
        bloom: false,
        cloud_light_steps: args.light_steps.clamp(0, 16) as f32,
        ..Settings::default()
    };
    let no_clouds = Settings {
        clouds: false,
        ..base.clone()
    };
    let (background, ..) = sky.render(no_clouds.clone(), 1, 0.0)?;
    let mut rows = Vec::new();
    let mut reference_pixels = None;
    let configs = [8, 16, 32, 64, 128, 256]
        .map(|s| (s, CloudResolution::Full, ""))
        .into_iter()
        .chain([
            (32, CloudResolution::Half, ""),
            (32, CloudResolution::Quarter, ""),
            (32, CloudResolution::Temporal, " (still, 32 frames)"),
        ]);
    for (steps, resolution, note) in configs {
        let settings = Settings {
            cloud_steps: steps as f32,
            cloud_resolution: resolution,
            ..base.clone()
        };
        let temporal = resolution == CloudResolution::Temporal;
        let run_frames = if temporal { 32 } else { frames };
        let (hdr, gpu_ms, clouds, camera) = sky.render(settings, run_frames, 0.0)?;
        let reference =
            reference_pixels.get_or_insert_with(|| reference(size, &clouds, &camera, &background));
        let names = ["full", "half", "quarter", "temporal"];
        let name = format!("{}{note}", names[resolution as usize]);
        println!("measured {steps} steps at {name}: {gpu_ms:.1} ms");
        rows.push(CloudRow {
            steps,
            resolution: name,
            gpu_ms,
            rmse_percent: rmse_percent(&hdr, reference),
        });
    }
    // A steady turn (2 mouse units a frame: about 17°/s at 60 fps and the default
    // sensitivity): the last frame against the reference for its own view.
    let turning = Settings {
        cloud_resolution: CloudResolution::Temporal,
        ..base.clone()
    };
    let (hdr, gpu_ms, clouds, camera) = sky.render(turning, 32, 2.0)?;
    let (turned_background, ..) = sky.render(no_clouds, 32, 2.0)?;
    let turned_reference = reference(size, &clouds, &camera, &turned_background);
    rows.push(CloudRow {
        steps: 32,
        resolution: "temporal (turning 17°/s)".to_string(),
        gpu_ms,
        rmse_percent: rmse_percent(&hdr, &turned_reference),
    });
    let (noise_generate_ms, noise_cached_ms) = noise_times()?;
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
    let frame_passes: Vec<(String, f64)> = frame
        .gpu_ms
        .iter()
        .map(|(k, v)| (k.clone(), v.median))
        .collect();
    let report = CloudReport {
        adapter: sky.gpu.adapter_summary().0,
        size: [size.0, size.1],
        light_steps: args.light_steps.clamp(0, 16),
        rows,
        noise_generate_ms,
        noise_cached_ms,
        frame_ms: frame.cpu_ms.frame_total.median,
        frame_passes,
    };
    print_report(&report, frames);
    if let Some(path) = &args.json {
        let bytes = serde_json::to_vec_pretty(&report).map_err(|e| RunError::Io(e.to_string()))?;
        headless::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

fn print_report(report: &CloudReport, frames: u32) {
    println!("\n| steps | resolution | cloud pass GPU ms | RMSE, % of mean cloud luminance |");
    println!("| --- | --- | --- | --- |");
    for r in &report.rows {
        println!(
            "| {} | {} | {:.1} | {:.2} |",
            r.steps, r.resolution, r.gpu_ms, r.rmse_percent
        );
    }
    println!(
        "\n{}x{} on {}, open sky 25° up, {} light steps; GPU timestamps, median of {frames} \
         frames after one warm-up; error of 192 sample pixels against the f64 model marched \
         with 2048 steps and 64 towards the sun (no jitter, no early exit), composited over \
         the same sky.",
        report.size[0], report.size[1], report.adapter, report.light_steps
    );
    println!(
        "Noise 128³ + 32³: generated in {:.0} ms (median of 3), loaded from the cache in {:.1} ms (median of 5).",
        report.noise_generate_ms, report.noise_cached_ms
    );
    let total: f64 = report.frame_passes.iter().map(|p| p.1).sum();
    let clouds = report
        .frame_passes
        .iter()
        .find(|p| p.0 == "clouds")
        .map_or(0.0, |p| p.1);
    println!(
        "Default scene with clouds, bloom and HUD: frame {:.1} ms; clouds {:.1} ms = {:.0} % of GPU pass time ({}).",
        report.frame_ms,
        clouds,
        100.0 * clouds / total.max(1e-9),
        report
            .frame_passes
            .iter()
            .map(|(n, ms)| format!("{n} {ms:.1}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}
