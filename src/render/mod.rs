//! Everything GPU. The world reaches it only through [`extract::RenderScene`].
//!
//! A frame is [`Renderer::prepare`] — the scene's GPU data ([`scene_gpu::SceneGpu`])
//! uploads what changed, then each pass prepares; offscreen renders then call
//! [`Renderer::wait_for_assets`] — then [`Renderer::encode`], which records the passes
//! of `Passes::in_order` — cloud shadows, shadows, scene, sky, clouds, bloom, tonemap,
//! selection, ui — each reading the scene data and reading and writing the named
//! [`FrameResources`].

pub mod clusters;
pub mod culling;
pub mod data_texture;
pub mod extract;
pub mod gpu;
pub mod lights;
pub mod loader;
pub mod materials;
pub mod meshes;
pub mod offscreen;
pub mod passes;
pub mod scene_gpu;
pub mod shaders;
pub mod shadow_maps;
pub mod shadows;
pub mod texture;
pub mod timing;
pub mod util;

pub use extract::{Extractor, RenderScene};
pub use gpu::{Gpu, GpuError};
pub use passes::mesh::{CLEAR_COLOR, DrawStats};
pub use passes::ui::UiFrame;
pub use passes::{DEPTH_FORMAT, FrameInputs, FrameResources, HDR_FORMAT, Output, PassInputs};

use std::collections::BTreeMap;
use std::path::Path;

use passes::bloom::BloomPass;
use passes::cloud_shadow::CloudShadowPass;
use passes::clouds::CloudPass;
use passes::mesh::MeshPass;
use passes::selection::SelectionPass;
use passes::shadows::ShadowPass;
use passes::skybox::SkyboxPass;
use passes::tonemap::TonemapPass;
use passes::ui::UiPass;
use passes::{NewShader, Pass};
use scene_gpu::SceneGpu;
use shaders::{Builtin, Folder, ShaderError, ShaderFiles};
use timing::GpuTimer;

/// The passes in frame order, by name (the HUD and reports list them so).
pub const PASS_NAMES: [&str; 9] = [
    "cloud shadows",
    "shadows",
    "scene",
    "sky",
    "clouds",
    "bloom",
    "tonemap",
    "selection",
    "ui",
];

/// The top-level files of `shaders/` that [`Renderer::reload_shader`] rebuilds
/// pipelines from (all the frame's passes use); the parts they include are in folders.
pub const RELOADABLE_SHADERS: [&str; 9] = [
    "bloom.wgsl",
    "cloud_shadow.wgsl",
    "clouds.wgsl",
    "mesh.wgsl",
    "selection.wgsl",
    "shadow.wgsl",
    "skybox.wgsl",
    "tonemap.wgsl",
    "ui.wgsl",
];

/// Every pass of the frame.
struct Passes {
    cloud_shadow: CloudShadowPass,
    shadows: ShadowPass,
    mesh: MeshPass,
    sky: SkyboxPass,
    clouds: CloudPass,
    bloom: BloomPass,
    tonemap: TonemapPass,
    selection: SelectionPass,
    ui: UiPass,
}

impl Passes {
    /// The frame's passes, in the order they run. Adding an effect is a module under
    /// `passes/`, a field above and one entry here (and in [`PASS_NAMES`]).
    fn in_order(&mut self) -> [&mut dyn Pass; 9] {
        [
            &mut self.cloud_shadow,
            &mut self.shadows,
            &mut self.mesh,
            &mut self.sky,
            &mut self.clouds,
            &mut self.bloom,
            &mut self.tonemap,
            &mut self.selection,
            &mut self.ui,
        ]
    }
}

/// The scene renderer for one output format.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    frame: FrameResources,
    /// Meshes, materials, instances, lights, clusters, shadow maps: what the passes
    /// share, prepared before them.
    data: SceneGpu,
    passes: Passes,
    timer: Option<GpuTimer>,
    /// The files each of [`RELOADABLE_SHADERS`] was last composed from (or looked
    /// for), itself first: which shaders a changed part rebuilds.
    sources: BTreeMap<&'static str, Vec<String>>,
}

impl Renderer {
    /// Builds all passes for output in `format` at `width × height`.
    pub fn new(gpu: &Gpu, format: wgpu::TextureFormat, width: u32, height: u32) -> Self {
        let device = gpu.device.clone();
        let frame = FrameResources::new(&device, width, height);
        let assets = crate::scene::assets_dir();
        // Textures decode and meshes build on its workers, off the render thread.
        let data = SceneGpu::new(gpu);
        let (noise, load) = crate::clouds::shared_noise();
        let clouds = CloudPass::new(&device, &gpu.queue, &frame, (&noise, load));
        let cloud_shadow = CloudShadowPass::new(&device, clouds.base_noise());
        let passes = Passes {
            mesh: MeshPass::new(&device, &data, &cloud_shadow.map().view),
            cloud_shadow,
            shadows: ShadowPass::new(&device),
            sky: SkyboxPass::new(&device, &gpu.queue, &assets.join("skybox")),
            clouds,
            bloom: BloomPass::new(&device, &frame),
            tonemap: TonemapPass::new(&device, format, &frame),
            selection: SelectionPass::new(&device, format.remove_srgb_suffix(), &frame),
            ui: UiPass::new(&device, format.remove_srgb_suffix()),
        };
        let mut renderer = Self {
            data,
            passes,
            timer: GpuTimer::new(&device, &gpu.queue, &PASS_NAMES),
            device,
            queue: gpu.queue.clone(),
            frame,
            sources: RELOADABLE_SHADERS
                .into_iter()
                .map(|name| (name, shaders::compose(&Builtin, name).files))
                .collect(),
        };
        if let Some(dir) = std::env::var_os("VIDDA_SHADERS") {
            renderer.load_shaders_from(Path::new(&dir));
        }
        renderer
    }

    /// Replaces the compiled-in shaders with those in `dir` (`$VIDDA_SHADERS`), so a
    /// shader edit can be tried with any headless command or bench without a rebuild.
    /// A shader whose file or parts are missing or rejected keeps the compiled-in
    /// copy, with a warning.
    fn load_shaders_from(&mut self, dir: &Path) {
        let files = Folder::new(dir);
        for name in RELOADABLE_SHADERS {
            if let Err(e) = self.reload_shader(&files, name) {
                log::warn!("{e}; using the built-in {name}");
            }
        }
    }

    /// Follows a new output size (clamped to ≥ 1×1): rebuilds the frame resources and
    /// whatever each pass derived from them.
    pub fn resize(&mut self, width: u32, height: u32) {
        if (width.max(1), height.max(1)) == self.frame.size {
            return;
        }
        self.frame = FrameResources::new(&self.device, width, height);
        let gpu = passes::Gpu {
            device: &self.device,
            queue: &self.queue,
        };
        for pass in self.passes.in_order() {
            pass.resize(&gpu, &self.frame);
        }
    }

    /// Rebuilds the pipelines made from the top-level shader `name` of `shaders/`,
    /// composed from `files`. `Ok(false)` for a file no pass reloads; on `Err` the
    /// passes keep the pipelines they had and the frame draws as before.
    pub fn reload_shader(
        &mut self,
        files: &dyn ShaderFiles,
        name: &str,
    ) -> Result<bool, ShaderError> {
        let Some(name) = RELOADABLE_SHADERS.into_iter().find(|n| *n == name) else {
            return Ok(false);
        };
        let composition = shaders::compose(files, name);
        self.sources.insert(name, composition.files);
        let composed = composition.result?;
        let module = shaders::compile(&self.device, &composed)?;
        let shader = NewShader {
            name,
            shown_as: composed.shown(),
            module: &module,
        };
        let mut used = false;
        for pass in self.passes.in_order() {
            used |= pass.reload_shader(&self.device, &shader)?;
        }
        Ok(used)
    }

    /// The reloadable shaders made from the file `name` of `shaders/` (`mesh.wgsl`
    /// itself, or a part like `mesh/lighting.wgsl`), as last composed: what
    /// [`Renderer::reload_shader`] must rebuild when that file changes.
    pub fn shaders_using(&self, name: &str) -> Vec<&'static str> {
        RELOADABLE_SHADERS
            .into_iter()
            .filter(|shader| {
                self.sources
                    .get(shader)
                    .is_some_and(|files| files.iter().any(|f| f == name))
            })
            .collect()
    }

    /// Uploads this frame's data; only what the scene marks as changed is written:
    /// first the scene data every pass reads, then each pass's own.
    pub fn prepare(&mut self, inputs: &FrameInputs<'_>) {
        let gpu = passes::Gpu {
            device: &self.device,
            queue: &self.queue,
        };
        let aspect = self.frame.aspect();
        self.data
            .prepare((&self.device, &self.queue), aspect, inputs.scene);
        let inputs = PassInputs::new(inputs, &self.data);
        for pass in self.passes.in_order() {
            pass.prepare(&gpu, &self.frame, &inputs);
        }
    }

    /// Blocks until every texture and mesh asked for so far has loaded and is in use.
    /// Offscreen renders call it after [`Renderer::prepare`] so each frame shows the
    /// same thing on every run; the window never does, and shows stand-ins (1×1 maps,
    /// no mesh) for what is still loading. Returns how long it waited, ms.
    pub fn wait_for_assets(&mut self) -> f64 {
        let start = std::time::Instant::now();
        self.data.wait_for_assets(&self.device, &self.queue);
        start.elapsed().as_secs_f64() * 1e3
    }

    /// Whether textures or meshes are still loading (the window shows stand-ins).
    pub fn is_loading(&self) -> bool {
        self.data.is_loading()
    }

    /// Records every enabled pass, drawing into `output`.
    pub fn encode(
        &mut self,
        inputs: &FrameInputs<'_>,
        output: &Output,
    ) -> (wgpu::CommandBuffer, DrawStats) {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let inputs = PassInputs::new(inputs, &self.data);
        let timing = self.timer.as_mut().is_some_and(GpuTimer::begin_frame);
        {
            let gpu = passes::Gpu {
                device: &self.device,
                queue: &self.queue,
            };
            let timer = self.timer.as_mut().filter(|_| timing);
            let mut ctx = passes::Encode::new(&mut encoder, &self.frame, output, gpu, timer);
            for (slot, pass) in self.passes.in_order().into_iter().enumerate() {
                if pass.enabled(&inputs) {
                    ctx.set_slot(slot);
                    pass.encode(&mut ctx, &inputs);
                }
            }
        }
        if let Some(timer) = self.timer.as_ref().filter(|_| timing) {
            timer.resolve(&mut encoder);
        }
        let mut stats = self.passes.mesh.stats;
        stats.shadows = self.passes.shadows.stats;
        (encoder.finish(), stats)
    }

    /// Submits recorded work and starts reading its GPU times back.
    pub fn submit(&mut self, commands: wgpu::CommandBuffer) {
        self.queue.submit([commands]);
        if let Some(timer) = &mut self.timer {
            timer.after_submit();
            // Lets finished map callbacks run without waiting for the GPU.
            let _ = self.device.poll(wgpu::PollType::Poll);
        }
    }

    /// GPU milliseconds per pass from the latest frame whose timestamps came back;
    /// `None` when the adapter has no timestamp queries.
    pub fn gpu_pass_ms(&mut self) -> Option<Vec<(&'static str, f64)>> {
        self.timer.as_mut().map(GpuTimer::latest)
    }

    /// The named frame resources (for tests and benchmarks that inspect them).
    pub fn frame_resources(&self) -> &FrameResources {
        &self.frame
    }

    /// How the cloud noise was obtained this run (cache, generated, shared).
    pub fn cloud_noise_load(&self) -> &crate::clouds::cache::NoiseLoad {
        &self.passes.clouds.noise_load
    }

    /// This frame's shadow plan: map layers and the scene pass's uniform (for tests).
    pub fn shadow_plan(&self) -> &shadows::ShadowFrame {
        self.data.shadow_maps.plan()
    }

    /// The shadow map texture, every layer (for tests that read it).
    pub fn shadow_map_texture(&self) -> &wgpu::Texture {
        self.data.shadow_maps.texture()
    }

    /// The cloud shadow map (sunlight let through, R16Float), for tests.
    pub fn cloud_shadow_map(&self) -> &wgpu::Texture {
        &self.passes.cloud_shadow.map().texture
    }

    /// The cloud march's output (light, transmittance), for tests and benchmarks.
    pub fn cloud_texture(&self) -> &wgpu::Texture {
        self.passes.clouds.cloud_texture()
    }

    /// Mip levels of the bloom chain at the current size.
    pub fn bloom_mips(&self) -> u32 {
        self.passes.bloom.mip_count()
    }

    /// Every texture loaded so far, with its time and any fallback (for reports).
    pub fn texture_loads(&self) -> Vec<texture::TextureLoad> {
        let mut loads = self.passes.sky.loads.clone();
        loads.extend(self.data.materials.loads.iter().cloned());
        loads
    }

    /// Wall time spent loading textures so far (material maps on the worker threads,
    /// from request to arrival, then the six sky faces one after another), ms.
    pub fn texture_load_ms(&self) -> f64 {
        let sky: f64 = self.passes.sky.loads.iter().map(|l| l.ms).sum();
        self.data.materials.load_ms + sky
    }

    /// What the latest frame did with the light clusters (for tests and benchmarks).
    pub fn light_cluster_stats(&self) -> clusters::ClusterStats {
        self.data.clusters.stats()
    }

    /// How many times lights and instances have been uploaded (for tests and reports).
    pub fn upload_counts(&self) -> (u64, u64) {
        (self.data.lights.uploads, self.data.instances.uploads)
    }
}
