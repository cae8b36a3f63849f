//! The passes of a frame and what they share: named frame resources, the frame's
//! inputs, and the [`Pass`] interface the ordered list in [`super::Renderer`] drives.

pub mod bloom;
pub mod cloud_history;
pub mod cloud_rows;
pub mod cloud_shadow;
mod cloud_uniform;
pub mod clouds;
pub mod mesh;
pub mod selection;
pub mod shadow_layers;
pub mod shadows;
pub mod skybox;
pub mod tonemap;
pub mod ui;

use super::extract::RenderScene;
use super::shaders::ShaderError;
use super::timing::GpuTimer;

/// Format of the HDR scene colour.
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Format of the depth buffer (32-bit float: reversed-Z needs the precision near 0).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A texture and its default view.
pub struct Target {
    /// The texture (for copies and read-back).
    pub texture: wgpu::Texture,
    /// Its whole-texture view.
    pub view: wgpu::TextureView,
}

impl Target {
    /// A 2D texture of `size` (clamped to ≥ 1×1) with one mip level.
    pub fn new(
        device: &wgpu::Device,
        label: &str,
        size: (u32, u32),
        format: wgpu::TextureFormat,
        usage: wgpu::TextureUsages,
    ) -> Self {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: size.0.max(1),
                height: size.1.max(1),
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        Self { texture, view }
    }
}

/// The textures every pass may read or write, by name; rebuilt on resize.
pub struct FrameResources {
    /// HDR scene colour: drawn by the mesh and sky passes, added to by bloom, read by
    /// the tonemap pass.
    pub hdr: Target,
    /// Reversed-Z depth of the opaque scene, kept for later passes (sky, clouds).
    pub depth: Target,
    /// Size in pixels (≥ 1×1).
    pub size: (u32, u32),
}

impl FrameResources {
    /// Creates the targets at `width × height`, clamped to at least 1×1.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let size = (width.max(1), height.max(1));
        let sampled = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST;
        Self {
            hdr: Target::new(device, "hdr colour", size, HDR_FORMAT, sampled),
            depth: Target::new(device, "depth", size, DEPTH_FORMAT, sampled),
            size,
        }
    }

    /// Width over height.
    pub fn aspect(&self) -> f32 {
        self.size.0 as f32 / self.size.1 as f32
    }
}

/// The texture a frame ends in, viewed without its sRGB suffix: the tone pass encodes
/// sRGB itself (with the hardware's encode it had to decode its dithered value again,
/// two `pow` per channel at every pixel on a CPU rasterizer), and egui blends in gamma
/// space. An sRGB texture must list the plain format in its `view_formats`.
pub struct Output {
    /// View without sRGB encoding (the texture's own format if it has none).
    pub view: wgpu::TextureView,
}

impl Output {
    /// The plain view of `texture`.
    pub fn of(texture: &wgpu::Texture) -> Self {
        Self {
            view: texture.create_view(&wgpu::TextureViewDescriptor {
                format: Some(texture.format().remove_srgb_suffix()),
                ..Default::default()
            }),
        }
    }
}

/// What one frame draws: the extracted scene and, if shown, the UI's output.
pub struct FrameInputs<'a> {
    /// The scene, as plain data.
    pub scene: &'a RenderScene,
    /// The overlay's triangles and texture changes, if the UI is drawn.
    pub ui: Option<&'a super::UiFrame>,
}

/// What each pass reads in `prepare` and `encode`: the frame's inputs and the scene's
/// GPU data, prepared before any pass.
pub struct PassInputs<'a> {
    /// The scene, as plain data.
    pub scene: &'a RenderScene,
    /// The overlay's triangles and texture changes, if the UI is drawn.
    pub ui: Option<&'a super::UiFrame>,
    /// Meshes, materials, instances, lights, clusters and the shadow maps.
    pub data: &'a crate::render::scene_gpu::SceneGpu,
}

impl<'a> PassInputs<'a> {
    /// The frame's `inputs` with the scene's GPU data.
    pub fn new(inputs: &FrameInputs<'a>, data: &'a crate::render::scene_gpu::SceneGpu) -> Self {
        Self {
            scene: inputs.scene,
            ui: inputs.ui,
            data,
        }
    }
}

/// The device and queue, for `prepare` and `resize`.
pub struct Gpu<'a> {
    /// The device.
    pub device: &'a wgpu::Device,
    /// Its queue.
    pub queue: &'a wgpu::Queue,
}

/// Where a pass records: the encoder, the shared targets, the output and its timer.
pub struct Encode<'a> {
    /// The frame's command encoder.
    pub encoder: &'a mut wgpu::CommandEncoder,
    /// Shared targets.
    pub frame: &'a FrameResources,
    /// The output (window surface or offscreen texture).
    pub output: &'a Output,
    /// The device (for per-frame resources such as egui's buffers).
    pub device: &'a wgpu::Device,
    /// Its queue.
    pub queue: &'a wgpu::Queue,
    timer: Option<&'a mut GpuTimer>,
    slot: usize,
}

impl<'a> Encode<'a> {
    /// Context for the pass in list position `slot`.
    pub fn new(
        encoder: &'a mut wgpu::CommandEncoder,
        frame: &'a FrameResources,
        output: &'a Output,
        gpu: Gpu<'a>,
        timer: Option<&'a mut GpuTimer>,
    ) -> Self {
        Self {
            encoder,
            frame,
            output,
            device: gpu.device,
            queue: gpu.queue,
            timer,
            slot: 0,
        }
    }

    /// Moves on to the pass in list position `slot`.
    pub fn set_slot(&mut self, slot: usize) {
        self.slot = slot;
    }

    /// Begins a render pass with this pass's timestamps: `first` marks the pass's
    /// first render pass (start time), `last` its last (end time).
    pub fn render_pass(
        &mut self,
        label: &str,
        color: wgpu::RenderPassColorAttachment<'_>,
        depth: Option<wgpu::RenderPassDepthStencilAttachment<'_>>,
        times: (bool, bool),
    ) -> wgpu::RenderPass<'_> {
        self.render_pass_into(label, &[Some(color)], depth, times)
    }

    /// [`Encode::render_pass`] with several colour attachments.
    pub fn render_pass_into(
        &mut self,
        label: &str,
        colors: &[Option<wgpu::RenderPassColorAttachment<'_>>],
        depth: Option<wgpu::RenderPassDepthStencilAttachment<'_>>,
        (first, last): (bool, bool),
    ) -> wgpu::RenderPass<'_> {
        let timestamp_writes = match self.timer.as_deref_mut() {
            Some(timer) => timer.writes(self.slot, first, last),
            None => None,
        };
        self.encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: colors,
            depth_stencil_attachment: depth,
            timestamp_writes,
            occlusion_query_set: None,
            multiview_mask: None,
        })
    }
}

/// A colour attachment that loads (or clears) `view` and stores the result.
pub fn color_attachment(
    view: &wgpu::TextureView,
    clear: Option<wgpu::Color>,
) -> wgpu::RenderPassColorAttachment<'_> {
    wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: clear.map_or(wgpu::LoadOp::Load, wgpu::LoadOp::Clear),
            store: wgpu::StoreOp::Store,
        },
    }
}

/// One effect of the frame. The renderer calls `resize` when the frame resources are
/// rebuilt, `prepare` every frame before encoding, and `encode` if `enabled`.
pub trait Pass {
    /// Name in reports and the HUD.
    fn name(&self) -> &'static str;

    /// Whether the pass runs this frame (a disabled pass costs nothing).
    fn enabled(&self, _inputs: &PassInputs<'_>) -> bool {
        true
    }

    /// Rebuilds what depends on the frame resources (its own targets, bind groups).
    fn resize(&mut self, _gpu: &Gpu<'_>, _frame: &FrameResources) {}

    /// Uploads this frame's uniforms and data.
    fn prepare(&mut self, _gpu: &Gpu<'_>, _frame: &FrameResources, _inputs: &PassInputs<'_>) {}

    /// Records the pass.
    fn encode(&mut self, ctx: &mut Encode<'_>, inputs: &PassInputs<'_>);

    /// Rebuilds the pipelines made from `shader` if this pass uses it; `Ok(false)`
    /// when it does not. On `Err` the pass keeps the pipelines it had.
    fn reload_shader(
        &mut self,
        _device: &wgpu::Device,
        _shader: &NewShader<'_>,
    ) -> Result<bool, ShaderError> {
        Ok(false)
    }
}

/// A shader of `shaders/` compiled anew, for [`Pass::reload_shader`].
pub struct NewShader<'a> {
    /// Its file name in `shaders/` (`tonemap.wgsl`), which passes match on.
    pub name: &'a str,
    /// The path errors name.
    pub shown_as: &'a str,
    /// The compiled module.
    pub module: &'a wgpu::ShaderModule,
}
