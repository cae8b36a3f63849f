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

use std::path::PathBuf;
use std::time::Instant;

use glam::{DMat3, DVec2, DVec3, Vec3};
use serde::Serialize;

use super::parallax_exact::{HeightField, slope};
use super::parallax_gpu::{MarchRay, ParallaxMarch};
use crate::game::{Game, LightColors, Settings, Shape};
use crate::headless::{self, RunError, median};
use crate::render::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget};
use crate::render::texture::{self, ColorSpace};
use crate::render::{Extractor, FrameInputs, Gpu, GpuError, Renderer};
use crate::scene::file::{EntityFile, SceneFile, SpawnFile, SunFile};
use crate::scene::{SceneDesc, default_scene, spawn_scene};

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
    /// Frames timed per step count (the median is reported; they take turns).
    #[arg(long, default_value_t = 25)]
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

fn settings(steps: u32) -> Settings {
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

/// Times every step count in one session, in rounds: each round renders one frame of
/// each step count in turn, so they all see the same load on a shared machine. The
/// first round warms up and is not counted; medians over `args.frames` rounds.
fn interleaved_costs(
    gpu: &Gpu,
    scene: &SceneDesc,
    args: &ParallaxBenchArgs,
    steps: &[u32],
) -> Result<Costs, RunError> {
    let (w, h) = (args.width, args.height);
    let mut game = Game::new(settings(0));
    spawn_scene(&mut game.world, scene).map_err(RunError::Usage)?;
    let mut extractor = Extractor::new(&mut game.world);
    let mut renderer = Renderer::new(gpu, OFFSCREEN_FORMAT, w, h);
    let target = OffscreenTarget::new(&gpu.device, w, h);
    let mut frames = vec![Vec::new(); steps.len()];
    let mut scenes = vec![Vec::new(); steps.len()];
    for round in 0..=args.frames.max(1) {
        for (k, &n) in steps.iter().enumerate() {
            *game.world.resource_mut::<Settings>() = settings(n);
            let start = Instant::now();
            game.frame(1.0 / 60.0);
            let inputs = FrameInputs {
                scene: extractor.extract(&game.world),
                ui: None,
            };
            renderer.prepare(&inputs);
            renderer.wait_for_assets();
            let (commands, _) = renderer.encode(&inputs, &target.output);
            renderer.submit(commands);
            gpu.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| RunError::Gpu(GpuError::Device(e.to_string())))?;
            gpu.errors.check().map_err(RunError::Gpu)?;
            if round == 0 {
                continue;
            }
            frames[k].push(start.elapsed().as_secs_f64() * 1e3);
            // Waited for above, so these are this frame's timestamps.
            let passes = renderer.gpu_pass_ms().unwrap_or_default();
            if let Some((_, ms)) = passes.iter().find(|(name, _)| *name == "scene") {
                scenes[k].push(*ms);
            }
        }
    }
    Ok(frames
        .iter()
        .zip(&scenes)
        .map(|(f, s)| (median(f), (!s.is_empty()).then(|| median(s))))
        .collect())
}

/// The floor's top face as the mesh pass sees it: where it is and how a point on it
/// maps to texture repeats, and its tangent frame.
struct FloorFace {
    centre: DVec3,
    scale: DVec3,
    /// Rows of `(1, x, z) → u` and `→ v` for the unit cube's top face.
    to_uv: [DVec3; 2],
    /// Texture repeats per unit of the cube's face (face size over tile size).
    repeats: DVec2,
    tangent: DVec3,
    bitangent: DVec3,
}

impl FloorFace {
    /// The bench scene's floor: its one mesh, an unrotated cube.
    fn of(scene: &SceneDesc) -> Result<Self, String> {
        let floor = scene
            .entities
            .iter()
            .find(|e| e.shape == Some(Shape::Cube))
            .ok_or("the bench scene has no floor")?;
        let material = scene.materials.first().ok_or("the floor has no material")?;
        let tile = f64::from(
            material
                .tile_size
                .ok_or("the floor material has no tile size")?,
        );
        let cube = Shape::Cube.build();
        let top: Vec<usize> = (0..cube.vertex_count())
            .filter(|&i| cube.normals[i] == [0.0, 1.0, 0.0])
            .collect();
        let [a, b, c, ..] = top[..] else {
            return Err("the cube has no top face".to_string());
        };
        let corner = |i: usize| cube.positions[i].map(f64::from);
        let (pa, pb, pc) = (corner(a), corner(b), corner(c));
        // Rows (1, x, z) of the three corners: rows · (c0, cx, cz) = their u (or v).
        let rows = DMat3::from_cols(
            DVec3::ONE,
            DVec3::new(pa[0], pb[0], pc[0]),
            DVec3::new(pa[2], pb[2], pc[2]),
        );
        let solve = |k: usize| {
            let uv = DVec3::new(
                f64::from(cube.uvs[a][k]),
                f64::from(cube.uvs[b][k]),
                f64::from(cube.uvs[c][k]),
            );
            rows.inverse() * uv
        };
        let scale = floor.transform.scale.as_dvec3();
        let t = cube.tangents[a];
        // Tangents transform with the model matrix (mesh.wgsl's vs_textured).
        let tangent = (DVec3::new(t[0].into(), t[1].into(), t[2].into()) * scale).normalize();
        Ok(Self {
            centre: floor.transform.translation.as_dvec3() + DVec3::Y * 0.5 * scale.y,
            scale,
            to_uv: [solve(0), solve(1)],
            repeats: DVec2::new(scale.x, scale.z) / tile,
            tangent,
            bitangent: DVec3::Y.cross(tangent) * f64::from(t[3]),
        })
    }

    /// Where the ray from `eye` along `dir` meets the face, if it does.
    fn hit(&self, eye: DVec3, dir: DVec3) -> Option<DVec3> {
        let t = (self.centre.y - eye.y) / dir.y;
        let p = eye + dir * t;
        let local = (p - self.centre) / self.scale;
        (t > 0.0 && local.x.abs() <= 0.5 && local.z.abs() <= 0.5).then_some(p)
    }

    /// The point's texture position (repeats) and the unit view vector towards `eye`
    /// in tangent space, as `fs_textured` builds them.
    fn ray(&self, p: DVec3, eye: DVec3) -> (DVec2, DVec3) {
        let local = (p - self.centre) / self.scale;
        let basis = DVec3::new(1.0, local.x, local.z);
        let mesh_uv = DVec2::new(self.to_uv[0].dot(basis), self.to_uv[1].dot(basis));
        let v = (eye - p).normalize();
        let view = DVec3::new(v.dot(self.tangent), v.dot(self.bitangent), v.y);
        (mesh_uv * self.repeats, view)
    }
}

/// The bench camera's pixel rays that meet the floor: every pixel counted, every
/// `stride`-th across and down kept as a sample (entry point, view vector).
fn floor_rays(
    scene: &SceneDesc,
    args: &ParallaxBenchArgs,
) -> Result<(usize, Vec<(DVec2, DVec3)>), String> {
    let mut game = Game::new(settings(32));
    spawn_scene(&mut game.world, scene)?;
    game.frame(1.0 / 60.0);
    let camera = Extractor::new(&mut game.world).extract(&game.world).camera;
    let face = FloorFace::of(scene)?;
    let (w, h) = (args.width, args.height);
    let eye = camera.position.as_dvec3();
    let forward = camera.forward.as_dvec3().normalize();
    let right = forward.cross(DVec3::Y).normalize();
    let up = right.cross(forward);
    let tan = (f64::from(camera.fov_y) * 0.5).tan();
    let aspect = f64::from(w) / f64::from(h);
    let stride = args.sample_stride.max(1);
    let (mut covered, mut samples) = (0, Vec::new());
    for y in 0..h {
        for x in 0..w {
            let ndc_x = (f64::from(x) + 0.5) / f64::from(w) * 2.0 - 1.0;
            let ndc_y = 1.0 - (f64::from(y) + 0.5) / f64::from(h) * 2.0;
            let dir = forward + right * (ndc_x * tan * aspect) + up * (ndc_y * tan);
            let Some(p) = face.hit(eye, dir) else {
                continue;
            };
            covered += 1;
            if x % stride == 0 && y % stride == 0 {
                samples.push(face.ray(p, eye));
            }
        }
    }
    Ok((covered, samples))
}

/// The floor's height map, loaded as the renderer loads it.
fn floor_height(scene: &SceneDesc) -> Result<texture::MipChain, String> {
    let file = scene
        .materials
        .first()
        .and_then(|m| m.maps.height.clone())
        .ok_or("the floor material has no height map")?;
    let path = crate::scene::assets_dir().join(file);
    let (chain, load) = texture::load_or_fallback(&path, ColorSpace::Linear, 8192);
    match load.fallback {
        Some(why) => Err(format!("the floor's height map did not load: {why}")),
        None => Ok(chain),
    }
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
}

impl MarchError {
    fn of(hits: &[DVec2], exact: &[DVec2], unclamped: &[bool], texels: f64) -> Self {
        let d: Vec<f64> = hits
            .iter()
            .zip(exact)
            .map(|(a, b)| (*a - *b).length() * texels)
            .collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let mut sorted = d.clone();
        sorted.sort_unstable_by(|a, b| a.total_cmp(b));
        let free: Vec<f64> = d
            .iter()
            .zip(unclamped)
            .filter_map(|(e, free)| free.then_some(*e))
            .collect();
        Self {
            mean: mean(&d),
            p95: sorted.get(sorted.len() * 95 / 100).copied().unwrap_or(0.0),
            max: sorted.last().copied().unwrap_or(0.0),
            mean_unclamped: mean(&free),
            over_one: d.iter().filter(|e| **e > 1.0).count() as f64 / d.len().max(1) as f64,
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
    /// One entry per step count of `steps`, in order (0: parallax off).
    pub errors: Vec<(u32, MarchError)>,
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
        .map(|(uv, view)| field.intersect(*uv, slope(*view, depth, 0.0)).1)
        .collect();
    let unclamped: Vec<bool> = samples.iter().map(|(_, v)| v.z >= SHADER_Z_FLOOR).collect();
    let march = ParallaxMarch::new(gpu, &chain).map_err(RunError::Gpu)?;
    let rays: Vec<MarchRay> = samples
        .iter()
        .map(|(uv, v)| MarchRay {
            uv: uv.as_vec2().to_array(),
            _pad: [0.0; 2],
            view: v.as_vec3().extend(0.0).to_array(),
        })
        .collect();
    let mut errors = Vec::new();
    for &n in steps {
        let hits: Vec<DVec2> = if n == 0 {
            samples.iter().map(|(uv, _)| *uv).collect()
        } else {
            let hits = march
                .run(gpu, &rays, n, depth as f32)
                .map_err(RunError::Gpu)?;
            hits.iter()
                .map(|h| DVec2::new(h[0].into(), h[1].into()))
                .collect()
        };
        let texels = field.width() as f64;
        errors.push((n, MarchError::of(&hits, &exact, &unclamped, texels)));
    }
    let free = unclamped.iter().filter(|u| **u).count();
    Ok(ErrorSweep {
        covered,
        samples: samples.len(),
        unclamped_share: free as f64 / unclamped.len().max(1) as f64,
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
    for (&(steps, e), &(frame_ms, scene_gpu_ms)) in sweep.errors.iter().zip(&costs) {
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
        });
    }
    let (adapter, backend) = gpu.adapter_summary();
    print_table(&rows, args, &sweep, &format!("{adapter} ({backend})"));
    if let Some(path) = &args.json {
        let bytes = serde_json::to_vec_pretty(&rows).map_err(|e| RunError::Io(e.to_string()))?;
        headless::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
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
         rounds after a warm-up round, each round one frame of every step count in turn (so \
         all see the same load); frame ms: CPU wall time of a frame",
        args.frames
    );
    println!(
        "{:>6} {:>9} {:>10} {:>12} {:>10} {:>9} {:>9} {:>14} {:>9}",
        "steps",
        "frame ms",
        "scene ms",
        "ns/floor px",
        "mean tx",
        "p95 tx",
        "max tx",
        "mean tx z≥.15",
        "> 1 tx"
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
            "{:>6} {:>9.2} {:>10} {:>12.2} {:>10.3} {:>9.3} {:>9.2} {:>14.3} {:>8.2}%",
            steps,
            r.frame_ms,
            scene,
            r.ns_per_floor_pixel,
            r.mean_texels,
            r.p95_texels,
            r.max_texels,
            r.mean_unclamped_texels,
            r.over_one_texel * 100.0
        );
    }
}
