//! Everything GPU. The world reaches it only through [`extract::RenderScene`].
//!
//! Frame order: [`Renderer::prepare`] uploads what changed, then
//! [`Renderer::encode`] records the scene pass (HDR) and the tonemap pass.

pub mod extract;
pub mod gpu;
pub mod lights;
pub mod materials;
pub mod mesh_pass;
pub mod meshes;
pub mod offscreen;
pub mod skybox;
pub mod targets;
pub mod texture;
pub mod tonemap;
pub mod util;

pub use extract::{Extractor, RenderScene};
pub use gpu::{Gpu, GpuError};
pub use mesh_pass::DrawStats;

use lights::LightBuffer;
use materials::MaterialBindings;
use mesh_pass::MeshPass;
use skybox::SkyboxPass;
use targets::SceneTargets;
use tonemap::TonemapPass;

/// Colour behind everything when the skybox is off: a clear daytime blue (linear HDR).
pub const CLEAR_COLOR: wgpu::Color = wgpu::Color {
    r: 0.32,
    g: 0.52,
    b: 0.86,
    a: 1.0,
};

/// The scene renderer for one output format.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    targets: SceneTargets,
    lights: LightBuffer,
    mesh_pass: MeshPass,
    skybox: SkyboxPass,
    tonemap: TonemapPass,
}

impl Renderer {
    /// Builds all passes for output in `format` at `width × height`.
    pub fn new(gpu: &Gpu, format: wgpu::TextureFormat, width: u32, height: u32) -> Self {
        let device = gpu.device.clone();
        let targets = SceneTargets::new(&device, width, height);
        let lights = LightBuffer::new(&device, 16);
        // Anisotropic filtering is nearly free on a GPU but costs a CPU rasterizer
        // 6× the frame time (1089 vs 171 ms at 1280x720 on llvmpipe): trilinear there.
        let anisotropic = gpu
            .adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING)
            && gpu.adapter.get_info().device_type != wgpu::DeviceType::Cpu;
        let materials = MaterialBindings::new(
            &device,
            &gpu.queue,
            anisotropic,
            &crate::scene::assets_dir(),
        );
        let mesh_pass = MeshPass::new(&device, &lights, materials);
        let skybox = SkyboxPass::new(
            &device,
            &gpu.queue,
            &crate::scene::assets_dir().join("skybox"),
        );
        let tonemap = TonemapPass::new(&device, format, &targets.hdr);
        Self {
            device,
            queue: gpu.queue.clone(),
            targets,
            lights,
            mesh_pass,
            skybox,
            tonemap,
        }
    }

    /// Follows a new output size (clamped to ≥ 1×1).
    pub fn resize(&mut self, width: u32, height: u32) {
        if (width.max(1), height.max(1)) == self.targets.size {
            return;
        }
        self.targets = SceneTargets::new(&self.device, width, height);
        self.tonemap.set_input(&self.device, &self.targets.hdr);
    }

    /// Uploads this frame's data; only what the scene marks as changed is written.
    pub fn prepare(&mut self, scene: &RenderScene) {
        let (w, h) = self.targets.size;
        let aspect = w as f32 / h as f32;
        let view_proj = extract::view_projection(&scene.camera, aspect);
        self.skybox.prepare(&self.queue, &scene.camera, aspect);
        self.mesh_pass.prepare(
            &self.device,
            &self.queue,
            scene,
            &mut self.lights,
            view_proj,
        );
        self.tonemap.prepare(&self.queue, scene.exposure);
    }

    /// Records the scene and tonemap passes, drawing into `output`.
    pub fn encode(
        &self,
        scene: &RenderScene,
        output: &wgpu::TextureView,
    ) -> (wgpu::CommandBuffer, DrawStats) {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let stats = {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("scene pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.targets.hdr,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(CLEAR_COLOR),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.targets.depth,
                    // Reversed-Z: clear to the far plane, which is 0.
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let stats = self.mesh_pass.draw(&mut pass, scene);
            if scene.skybox {
                self.skybox.draw(&mut pass);
            }
            stats
        };
        self.tonemap.draw(&mut encoder, output);
        (encoder.finish(), stats)
    }

    /// Submits recorded work.
    pub fn submit(&self, commands: wgpu::CommandBuffer) {
        self.queue.submit([commands]);
    }

    /// Every texture loaded so far, with its time and any fallback (for reports).
    pub fn texture_loads(&self) -> Vec<texture::TextureLoad> {
        let mut loads = self.skybox.loads.clone();
        loads.extend(self.mesh_pass.materials.loads.iter().cloned());
        loads
    }

    /// Wall time spent loading textures so far (material maps on two threads, then
    /// the six sky faces one after another), ms.
    pub fn texture_load_ms(&self) -> f64 {
        let sky: f64 = self.skybox.loads.iter().map(|l| l.ms).sum();
        self.mesh_pass.materials.load_ms + sky
    }

    /// How many times lights and instances have been uploaded (for tests and reports).
    pub fn upload_counts(&self) -> (u64, u64) {
        (self.lights.uploads, self.mesh_pass.instance_uploads)
    }
}
