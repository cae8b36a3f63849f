//! `vidda bench bloom`'s runs on the GPU: the scene and the point as inputs kept on
//! the GPU, one run of a method timed by its timestamps, its response to the point,
//! and the methods timed on one [`Harness`].

use std::time::Instant;

use super::bloom_error::{
    R50_PER_SIGMA, added_light, gaussian_image, l1_distance, light_above_threshold, r50,
};
use super::gauss_bloom::GaussBloom;
use super::harness::{Blocks, Harness};
use super::seed_bloom::SeedBloom;
use crate::frame::Offscreen;
use crate::game::{Game, Settings};
use crate::headless::RunError;
use crate::render::Gpu;
use crate::render::extract::{BloomParams, RenderScene};
use crate::render::offscreen::{OffscreenTarget, read_hdr, write_hdr};
use crate::render::passes::bloom::BloomPass;
use crate::render::passes::{
    Encode, FrameResources, Gpu as PassGpu, HDR_FORMAT, Pass, PassInputs, Target,
};
use crate::render::scene_gpu::SceneGpu;
use crate::render::timing::GpuTimer;
use crate::scene::{default_scene, spawn_scene};

/// The bright pass of every method: the game's default threshold and knee.
pub const THRESHOLD: f32 = 1.5;
/// See [`THRESHOLD`].
pub const KNEE: f32 = 0.5;
/// The point whose response is measured: far above the threshold.
pub const POINT: f32 = 1000.0;
/// A first round slower than this gets `--slow-blocks` blocks after it, s.
pub const SLOW_ROUND_S: f64 = 2.0;

/// The default scene's HDR image at `size`, without bloom.
fn scene_hdr(gpu: &Gpu, size: (u32, u32)) -> Result<Vec<[f32; 3]>, RunError> {
    let settings = Settings {
        bloom: false,
        ..Settings::default()
    };
    let mut game = Game::new(settings);
    spawn_scene(&mut game.world, &default_scene()).map_err(RunError::Usage)?;
    let mut offscreen = Offscreen::with_game(gpu, game, size).map_err(RunError::Gpu)?;
    offscreen.frame(1.0 / 60.0);
    offscreen.hdr(gpu).map_err(RunError::Io)
}

/// A method under test: records itself onto `frame.hdr`, timed in slot 0.
pub(super) enum Method<'a> {
    /// The shipped mip chain.
    Chain(&'a mut BloomPass),
    /// The linear-sampled Gaussian on a reduced image.
    Gauss(&'a GaussBloom),
    /// The seed's ping-pong Gaussian, with its count of blur passes.
    Seed(&'a SeedBloom, u32),
}

/// Which image a run starts from.
#[derive(Clone, Copy)]
pub(super) enum Input {
    /// The default scene's HDR frame.
    Scene = 0,
    /// One pixel of [`POINT`] in the middle of a black frame.
    Point = 1,
}

/// A method's response to one bright pixel.
#[derive(Clone, Copy, Debug)]
pub(super) struct PointResponse {
    /// Radius holding half the added light, px.
    pub r50: f64,
    /// L1 distance from a Gaussian of that r50 (both normalised).
    pub psf_l1: f64,
    /// Added light over the point's light above the threshold.
    pub energy: f64,
}

/// The GPU, the frame, the timer and both inputs, kept on the GPU to copy from.
pub(super) struct Bench {
    /// The device the methods run on.
    pub gpu: Gpu,
    /// The HDR image they bloom.
    pub frame: FrameResources,
    target: OffscreenTarget,
    timer: GpuTimer,
    scene: RenderScene,
    /// Empty: bloom reads none of it.
    data: SceneGpu,
    inputs: [Target; 2],
    pixels: [Vec<[f32; 3]>; 2],
}

impl Bench {
    /// The methods' shared set-up at `size`: the default scene's HDR frame and the
    /// point image as inputs, a timer and an empty scene for the chain.
    pub fn new(size: (u32, u32)) -> Result<Self, RunError> {
        let gpu = Gpu::headless().map_err(RunError::Gpu)?;
        let scene_pixels = scene_hdr(&gpu, size)?;
        let (w, h) = size;
        let mut point = vec![[0.0f32; 3]; (w * h) as usize];
        point[((h / 2) * w + w / 2) as usize] = [POINT; 3];
        let frame = FrameResources::new(&gpu.device, w, h);
        let timer = GpuTimer::new(&gpu.device, &gpu.queue, &["bloom"]).ok_or_else(|| {
            RunError::Usage(
                "this adapter has no timestamp queries, which the bloom bench needs".into(),
            )
        })?;
        let usage = wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST;
        let pixels = [scene_pixels, point];
        let inputs = [0, 1].map(|i| {
            let input = Target::new(&gpu.device, "bloom bench input", size, HDR_FORMAT, usage);
            write_hdr(&gpu.queue, &input.texture, &pixels[i]);
            input
        });
        let scene = RenderScene {
            bloom: BloomParams {
                enabled: true,
                threshold: THRESHOLD,
                knee: KNEE,
                intensity: 1.0,
            },
            ..Default::default()
        };
        Ok(Self {
            target: OffscreenTarget::new(&gpu.device, 1, 1),
            data: SceneGpu::new(&gpu),
            gpu,
            frame,
            timer,
            scene,
            inputs,
            pixels,
        })
    }

    /// Copies `input` into the HDR image, runs `method` once, waits; the GPU ms.
    pub fn run(&mut self, method: &mut Method<'_>, input: Input) -> Result<f64, RunError> {
        // The copy is its own submission, waited for, so no timed pass carries it (on
        // llvmpipe a timestamp marks when the queue thread reached the pass).
        let mut copy = self.gpu.device.create_command_encoder(&Default::default());
        copy.copy_texture_to_texture(
            self.inputs[input as usize].texture.as_image_copy(),
            self.frame.hdr.texture.as_image_copy(),
            self.frame.hdr.texture.size(),
        );
        self.gpu.queue.submit([copy.finish()]);
        self.gpu.wait_idle().map_err(RunError::Gpu)?;
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        self.timer.begin_frame();
        self.encode(method, &mut encoder);
        self.timer.resolve(&mut encoder);
        self.gpu.queue.submit([encoder.finish()]);
        self.timer.after_submit();
        self.gpu.wait_idle().map_err(RunError::Gpu)?;
        Ok(self.timer.latest().first().map_or(f64::NAN, |(_, ms)| *ms))
    }

    fn encode(&mut self, method: &mut Method<'_>, encoder: &mut wgpu::CommandEncoder) {
        let gpu = PassGpu {
            device: &self.gpu.device,
            queue: &self.gpu.queue,
        };
        match method {
            Method::Chain(pass) => {
                let inputs = PassInputs {
                    scene: &self.scene,
                    ui: None,
                    data: &self.data,
                };
                pass.prepare(&gpu, &self.frame, &inputs);
                let timer = Some(&mut self.timer);
                let mut ctx = Encode::new(encoder, &self.frame, &self.target.output, gpu, timer);
                pass.encode(&mut ctx, &inputs);
            }
            Method::Gauss(gauss) => gauss.encode(encoder, &self.frame, Some((&mut self.timer, 0))),
            Method::Seed(seed, passes) => {
                seed.encode(encoder, &self.frame, *passes, Some((&mut self.timer, 0)));
            }
        }
    }

    /// The HDR image after the last run.
    fn read(&self) -> Result<Vec<[f32; 3]>, RunError> {
        read_hdr(&self.gpu.device, &self.gpu.queue, &self.frame.hdr.texture).map_err(RunError::Io)
    }

    /// `method`'s response to the point in the middle of the frame: its r50, its L1
    /// distance from a Gaussian of that r50, and its light over the point's above the
    /// threshold.
    pub fn point_response(&mut self, method: &mut Method<'_>) -> Result<PointResponse, RunError> {
        self.run(method, Input::Point)?;
        let after = self.read()?;
        let point = &self.pixels[Input::Point as usize];
        let added = added_light(&after, point);
        let (w, h) = self.frame.size;
        let centre = (f64::from(w / 2) + 0.5, f64::from(h / 2) + 0.5);
        let r50 = r50(&added, w, centre);
        let gaussian = gaussian_image((w, h), centre, r50 / R50_PER_SIGMA);
        let above = light_above_threshold(point, f64::from(THRESHOLD), f64::from(KNEE));
        Ok(PointResponse {
            r50,
            psf_l1: l1_distance(&added, &gaussian),
            energy: added.iter().sum::<f64>() / above,
        })
    }
}

/// The blocks of every method on the scene, and what the first round showed.
pub(super) struct Timed {
    /// GPU ms per method and block.
    pub blocks: Blocks<f64>,
    /// Warm-up rounds, the one by hand included.
    pub warmup: usize,
    /// Wall time of the first round, s.
    pub round_s: f64,
    /// Per method: added light over the light above the threshold, on the scene.
    pub energy: Vec<f64>,
}

/// Times `methods` on the scene on one [`Harness`]. The first warm-up round runs by
/// hand: each result is read back for its energy (after its timestamps, so the time
/// is not touched), and the round's wall time picks the blocks: `runs` after one more
/// warm-up round, or `slow_blocks` right after it when the round took over
/// [`SLOW_ROUND_S`].
pub(super) fn time_methods(
    bench: &mut Bench,
    methods: &mut [Method<'_>],
    (runs, slow_blocks): (u32, u32),
) -> Result<Timed, RunError> {
    let scene = Input::Scene as usize;
    let above = light_above_threshold(&bench.pixels[scene], f64::from(THRESHOLD), f64::from(KNEE));
    let (mut round_s, mut energy) = (0.0, Vec::new());
    for method in methods.iter_mut() {
        let start = Instant::now();
        bench.run(method, Input::Scene)?;
        round_s += start.elapsed().as_secs_f64();
        let added = added_light(&bench.read()?, &bench.pixels[scene]);
        energy.push(added.iter().sum::<f64>() / above);
    }
    let slow = round_s > SLOW_ROUND_S;
    let runs = runs.max(1);
    let harness = Harness {
        warmup: usize::from(!slow),
        blocks: if slow {
            slow_blocks.clamp(1, runs)
        } else {
            runs
        } as usize,
    };
    let blocks = harness.run(methods.len(), |k| bench.run(&mut methods[k], Input::Scene))?;
    Ok(Timed {
        blocks,
        warmup: harness.warmup + 1,
        round_s,
        energy,
    })
}
