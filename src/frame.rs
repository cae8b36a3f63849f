//! The frame driver: the one place a frame runs, for the window, `vidda render`, the
//! benches and the GPU tests.
//!
//! A frame is: game step → (the caller's overlay) → extract → prepare → encode →
//! submit. The window adds acquire and present around [`FrameDriver::draw`]; an
//! offscreen run ([`Offscreen`]) draws into a texture it can read back.

use crate::game::{FrameSim, Game, Settings};
use crate::render::extract::RenderScene;
use crate::render::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget, read_hdr};
use crate::render::{DrawStats, Extractor, FrameInputs, Gpu, GpuError, Output, Renderer, UiFrame};
use crate::scene::{SceneDesc, spawn_scene};

/// The game, its extractor and the renderer, stepped and drawn together.
pub struct FrameDriver {
    /// The simulation.
    pub game: Game,
    extractor: Extractor,
    /// The passes.
    pub renderer: Renderer,
}

impl FrameDriver {
    /// Drives `game` with a renderer drawing `width × height` into `format`; a pass the
    /// adapter cannot build is an error that names it.
    pub fn new(
        gpu: &Gpu,
        mut game: Game,
        format: wgpu::TextureFormat,
        (width, height): (u32, u32),
    ) -> Result<Self, GpuError> {
        let renderer = gpu.scoped("building the passes", || {
            Renderer::new(gpu, format, width, height)
        })?;
        Ok(Self {
            extractor: Extractor::new(&mut game.world),
            game,
            renderer,
        })
    }

    /// Advances the game by `dt` seconds (input already in its `Input` resource).
    pub fn step(&mut self, dt: f64) -> FrameSim {
        self.game.frame(dt)
    }

    /// Reads the world and prepares every pass for it (uploads what changed). With
    /// `wait_for_assets`, textures and meshes still loading are waited for, so the
    /// frame draws everything (offscreen runs; the window never waits). Returns the
    /// milliseconds waited.
    pub fn prepare(&mut self, ui: Option<&UiFrame>, wait_for_assets: bool) -> f64 {
        self.extract();
        self.upload(ui);
        if wait_for_assets {
            self.renderer.wait_for_assets()
        } else {
            0.0
        }
    }

    /// Encodes the prepared frame into `output` and submits it.
    pub fn draw(&mut self, ui: Option<&UiFrame>, output: &Output) -> DrawStats {
        let (commands, stats) = self.encode(ui, output);
        self.renderer.submit(commands);
        stats
    }

    /// The first half of [`FrameDriver::prepare`], apart for benches that time it:
    /// the world read into the render scene.
    pub fn extract(&mut self) -> &RenderScene {
        self.extractor.extract(&self.game.world)
    }

    /// The second half: every pass prepared for the extracted scene.
    pub fn upload(&mut self, ui: Option<&UiFrame>) {
        let scene = self.extractor.scene();
        self.renderer.prepare(&FrameInputs { scene, ui });
    }

    /// [`FrameDriver::draw`] without the submit, for benches that time the two apart
    /// (submit with [`Renderer::submit`]).
    pub fn encode(
        &mut self,
        ui: Option<&UiFrame>,
        output: &Output,
    ) -> (wgpu::CommandBuffer, DrawStats) {
        let scene = self.extractor.scene();
        self.renderer.encode(&FrameInputs { scene, ui }, output)
    }

    /// The scene the last [`FrameDriver::prepare`] extracted.
    pub fn scene(&self) -> &RenderScene {
        self.extractor.scene()
    }
}

/// A [`FrameDriver`] drawing into an offscreen texture: `vidda render`, benches, tests.
pub struct Offscreen {
    /// The driver.
    pub driver: FrameDriver,
    /// What it draws into, and reads back from.
    pub target: OffscreenTarget,
}

impl Offscreen {
    /// Spawns `scene` into a game with `settings` and a renderer of `size`.
    pub fn new(
        gpu: &Gpu,
        scene: &SceneDesc,
        settings: Settings,
        size: (u32, u32),
    ) -> Result<Self, String> {
        let mut game = Game::new(settings);
        spawn_scene(&mut game.world, scene)?;
        Self::with_game(gpu, game, size).map_err(|e| e.to_string())
    }

    /// Drives `game` at `size`.
    pub fn with_game(gpu: &Gpu, game: Game, size: (u32, u32)) -> Result<Self, GpuError> {
        let driver = FrameDriver::new(gpu, game, OFFSCREEN_FORMAT, size)?;
        let target = gpu.scoped("building the output", || {
            OffscreenTarget::new(&gpu.device, size.0, size.1)
        })?;
        Ok(Self { driver, target })
    }

    /// One whole frame without an overlay: `dt` of game time, then everything it asked
    /// for drawn (assets waited for).
    pub fn frame(&mut self, dt: f64) -> DrawStats {
        self.frame_with(dt, None)
    }

    /// [`Offscreen::frame`] with `ui` drawn over it by the frame's last pass.
    pub fn frame_with(&mut self, dt: f64, ui: Option<&UiFrame>) -> DrawStats {
        self.driver.step(dt);
        self.driver.prepare(ui, true);
        self.driver.draw(ui, &self.target.output)
    }

    /// The game.
    pub fn game(&mut self) -> &mut Game {
        &mut self.driver.game
    }

    /// The last frame's HDR image, row-major.
    pub fn hdr(&self, gpu: &Gpu) -> Result<Vec<[f32; 3]>, String> {
        let hdr = &self.driver.renderer.frame_resources().hdr.texture;
        read_hdr(&gpu.device, &gpu.queue, hdr)
    }

    /// The last frame's output, as a person sees it.
    pub fn image(&self, gpu: &Gpu) -> Result<image::RgbaImage, String> {
        self.target.read(&gpu.device, &gpu.queue)
    }
}
