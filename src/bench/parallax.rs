//! `vidda bench parallax`: cost per pixel of parallax-occlusion mapping against its step
//! count, and the visible error against a 256-step reference.

use std::path::PathBuf;

use glam::Vec3;
use serde::Serialize;

use crate::game::{LightColors, Settings};
use crate::headless::{self, RenderOptions, RunError};
use crate::scene::file::{EntityFile, SceneFile, SpawnFile, SunFile};
use crate::scene::{SceneDesc, default_scene};

/// Options of `vidda bench parallax`.
#[derive(clap::Args, Clone, Debug)]
pub struct ParallaxBenchArgs {
    /// Output width, pixels (large enough that per-pixel cost beats timer noise).
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Output height, pixels.
    #[arg(long, default_value_t = 360)]
    pub height: u32,
    /// Frames timed per step count (the median is reported).
    #[arg(long, default_value_t = 25)]
    pub frames: u32,
    /// Also write the rows as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// One step count, measured.
#[derive(Clone, Debug, Serialize)]
pub struct ParallaxRow {
    /// Most layers per pixel (`parallax_steps`); 0 means parallax off.
    pub steps: u32,
    /// Median frame time, ms.
    pub frame_ms: f64,
    /// Extra time per pixel over parallax off, ns.
    pub ns_per_pixel: f64,
    /// Mean absolute difference from the 256-step image, in 8-bit levels.
    pub mean_error: f64,
    /// Share of pixels more than 8 levels (about 3 %) off the reference.
    pub visible_fraction: f64,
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
        }],
    };
    file.resolve()
}

/// Median frame ms, the image, and the adapter it ran on.
type Rendered = (f64, image::RgbaImage, String);

fn render(scene: &SceneDesc, args: &ParallaxBenchArgs, steps: u32) -> Result<Rendered, RunError> {
    let settings = Settings {
        parallax: steps > 0,
        parallax_steps: steps.max(1) as f32,
        skybox: false,
        ..Settings::default()
    };
    let opts = RenderOptions {
        width: args.width,
        height: args.height,
        frames: args.frames.max(1) + 1,
        dt: 1.0 / 60.0,
        scene: scene.clone(),
        input: None,
        settings,
    };
    let (report, image) = headless::run(&opts)?;
    let adapter = format!("{} ({})", report.adapter, report.backend);
    Ok((report.cpu_ms.frame_total.median, image, adapter))
}

/// Runs the sweep, prints the table, optionally writes JSON.
pub fn run(args: &ParallaxBenchArgs) -> Result<(), RunError> {
    let scene = grazing_floor().map_err(RunError::Usage)?;
    let (_, reference, adapter) = render(&scene, args, 256)?;
    let (off_ms, ..) = render(&scene, args, 0)?;
    let pixels = (args.width * args.height) as f64;
    let mut rows = Vec::new();
    for steps in [0, 2, 4, 8, 16, 32, 64, 128, 256] {
        let (ms, image, _) = render(&scene, args, steps)?;
        let (mean, visible) = error(&image, &reference);
        rows.push(ParallaxRow {
            steps,
            frame_ms: ms,
            ns_per_pixel: ((ms - off_ms) * 1e6 / pixels).max(0.0),
            mean_error: mean,
            visible_fraction: visible,
        });
    }
    print_table(&rows, args, &adapter);
    if let Some(path) = &args.json {
        let bytes = serde_json::to_vec_pretty(&rows).map_err(|e| RunError::Io(e.to_string()))?;
        headless::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

fn error(a: &image::RgbaImage, b: &image::RgbaImage) -> (f64, f64) {
    let (mut sum, mut visible) = (0.0, 0usize);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let d: Vec<f64> = (0..3).map(|c| (p[c] as f64 - q[c] as f64).abs()).collect();
        sum += d.iter().sum::<f64>() / 3.0;
        if d.iter().any(|&x| x > 8.0) {
            visible += 1;
        }
    }
    let n = (a.width() * a.height()).max(1) as f64;
    (sum / n, visible as f64 / n)
}

fn print_table(rows: &[ParallaxRow], args: &ParallaxBenchArgs, adapter: &str) {
    println!(
        "Parallax occlusion mapping: tiled floor at a grazing view, {}x{}, median of {} \
         frames, on {adapter}",
        args.width, args.height, args.frames
    );
    println!("  error = |image − 256-step image| in 8-bit levels; visible = pixels off by > 8");
    println!(
        "{:>6} {:>10} {:>12} {:>11} {:>9}",
        "steps", "frame ms", "ns/pixel", "mean error", "visible"
    );
    for r in rows {
        let steps = if r.steps == 0 {
            "off".to_string()
        } else {
            r.steps.to_string()
        };
        println!(
            "{:>6} {:>10.2} {:>12.1} {:>11.3} {:>8.2}%",
            steps,
            r.frame_ms,
            r.ns_per_pixel,
            r.mean_error,
            r.visible_fraction * 100.0
        );
    }
}
