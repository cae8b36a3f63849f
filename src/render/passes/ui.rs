//! The egui overlay: drawn last, over the tone-mapped output, by egui-wgpu.

use super::{Encode, FrameInputs, FrameResources, Gpu, Pass};

/// What the UI produced this frame, ready to draw.
#[derive(Default)]
pub struct UiFrame {
    /// Tessellated shapes, in points.
    pub primitives: Vec<egui::ClippedPrimitive>,
    /// Font and image textures to create, update or free.
    pub textures: egui::TexturesDelta,
    /// Physical pixels per point (the window's scale factor).
    pub pixels_per_point: f32,
}

/// egui's renderer for the output format, and textures waiting to be freed.
pub struct UiPass {
    renderer: egui_wgpu::Renderer,
    /// Freed only after the frame that last drew them was submitted.
    to_free: Vec<egui::TextureId>,
}

impl UiPass {
    /// A renderer for `output_format`, a format without sRGB encoding (egui blends in
    /// gamma space, as its colours are specified).
    pub fn new(device: &wgpu::Device, output_format: wgpu::TextureFormat) -> Self {
        Self {
            renderer: egui_wgpu::Renderer::new(
                device,
                output_format,
                egui_wgpu::RendererOptions::default(),
            ),
            to_free: Vec::new(),
        }
    }
}

impl Pass for UiPass {
    fn name(&self) -> &'static str {
        "ui"
    }

    fn enabled(&self, inputs: &FrameInputs<'_>) -> bool {
        inputs.ui.is_some_and(|ui| !ui.primitives.is_empty())
    }

    /// Frees last frame's released textures (that frame has been submitted), then
    /// uploads this frame's new ones.
    fn prepare(&mut self, gpu: &Gpu<'_>, _frame: &FrameResources, inputs: &FrameInputs<'_>) {
        for id in self.to_free.drain(..) {
            self.renderer.free_texture(&id);
        }
        let Some(ui) = inputs.ui else {
            return;
        };
        for (id, deltas) in &ui.textures.set {
            for delta in deltas {
                self.renderer
                    .update_texture(gpu.device, gpu.queue, *id, delta);
            }
        }
        self.to_free.extend(ui.textures.free.iter().copied());
    }

    fn encode(&mut self, ctx: &mut Encode<'_>, inputs: &FrameInputs<'_>) {
        let Some(ui) = inputs.ui else {
            return;
        };
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [ctx.frame.size.0, ctx.frame.size.1],
            pixels_per_point: ui.pixels_per_point.max(0.1),
        };
        // No paint callbacks are used, so there are no extra command buffers.
        let _ = self.renderer.update_buffers(
            ctx.device,
            ctx.queue,
            ctx.encoder,
            &ui.primitives,
            &screen,
        );
        let output = ctx.output;
        let color = super::color_attachment(&output.ui_view, None);
        let pass = ctx.render_pass("ui pass", color, None, (true, true));
        self.renderer
            .render(&mut pass.forget_lifetime(), &ui.primitives, &screen);
    }
}
