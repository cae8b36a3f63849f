//! The forward pass's three pipelines (plain, vertex-coloured, textured), specialised
//! on the switches that hold for a whole frame.

use super::super::{DEPTH_FORMAT, HDR_FORMAT};
use crate::render::extract::{BatchKind, InstanceRaw, RenderScene};
use crate::render::lights::lights_fit_uniform;
use crate::render::shadows::any_spot_maps;

/// Frames a more general variant than needed is kept (see [`MeshVariant::settle`]).
pub const RELAX_FRAMES: u32 = 60;

/// What `mesh.wgsl` is compiled for: its `override` constants. Code a switch turns
/// off is compiled out instead of skipped per pixel, which matters on a CPU rasterizer:
/// llvmpipe runs both sides of a branch under a mask, so a debug view that is off, or
/// the spot-map lookup of a scene without spot maps, still costs its full price in
/// every pixel unless the compiler removes it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct MeshVariant {
    /// Pixels show how many lights they loop over instead of their colour.
    pub light_debug: bool,
    /// Pixels loop over every light with no cluster lookup compiled in (light culling
    /// off): brute force is then the plain loop, not the clustered shader with its
    /// lists switched off by a uniform, whose lookups llvmpipe would still run.
    pub all_lights: bool,
    /// Pixels show the sun's shadow and cascades instead of their colour.
    pub shadow_debug: bool,
    /// Some spot light has a shadow map (see [`any_spot_maps`]).
    pub spot_maps: bool,
    /// A depth prepass ran: the lit pass tests depth for equality (≥ on reversed-Z)
    /// and writes none.
    pub prepass: bool,
    /// Lookups along each side of the shadow filter grid (1..=4): a loop bound known
    /// when the pipeline is built unrolls, where one read from a uniform costs every
    /// lookup the loop's overhead (3–5 % of the default scene pass on llvmpipe).
    pub pcf_grid: u32,
    /// The lights are read from their uniform copy (see [`LightBuffer`]), not the
    /// texture.
    ///
    /// [`LightBuffer`]: crate::render::lights::LightBuffer
    pub uniform_lights: bool,
}

impl MeshVariant {
    /// The variant a frame of `scene` needs.
    pub fn of(scene: &RenderScene) -> Self {
        Self {
            light_debug: scene.light_debug,
            all_lights: !scene.clustered,
            shadow_debug: scene.shadows.debug,
            spot_maps: any_spot_maps(&scene.shadows, &scene.lights),
            prepass: scene.depth_prepass,
            pcf_grid: scene.shadows.pcf_grid.clamp(1, 4),
            uniform_lights: lights_fit_uniform(scene.lights.len()),
        }
    }

    /// The variant to draw this frame with, when `self` is built and the frame needs
    /// `wanted`; `calm` counts the frames since a more general build stopped being
    /// needed.
    ///
    /// Two switches have a side that draws every frame right: spot maps compiled in
    /// (a frame without maps skips them) and lights read from the texture (always
    /// written). Moving to that side happens at once; moving back only after
    /// [`RELAX_FRAMES`] frames without need, so a spot light dimmed to nothing and back,
    /// or a light count going over and under [`UNIFORM_LIGHTS`], rebuilds the pipelines
    /// once, not on every frame it crosses.
    ///
    /// [`UNIFORM_LIGHTS`]: crate::render::lights::UNIFORM_LIGHTS
    pub fn settle(self, wanted: Self, calm: &mut u32) -> Self {
        let general = Self {
            spot_maps: self.spot_maps || wanted.spot_maps,
            uniform_lights: self.uniform_lights && wanted.uniform_lights,
            ..wanted
        };
        if general == wanted || *calm >= RELAX_FRAMES {
            *calm = 0;
            return wanted;
        }
        *calm += 1;
        general
    }

    /// The pipeline constants, by their names in `mesh.wgsl` (the prepass is
    /// pipeline state, not a constant).
    fn constants(self) -> [(&'static str, f64); 6] {
        let flag = |on: bool| f64::from(u8::from(on));
        [
            ("LIGHT_DEBUG", flag(self.light_debug)),
            ("ALL_LIGHTS", flag(self.all_lights)),
            ("SHADOW_DEBUG", flag(self.shadow_debug)),
            ("SPOT_MAPS", flag(self.spot_maps)),
            ("PCF_GRID", f64::from(self.pcf_grid)),
            ("UNIFORM_LIGHTS", flag(self.uniform_lights)),
        ]
    }
}

/// The forward pass's pipelines for one variant.
pub struct MeshPipelines {
    /// Untextured materials.
    pub plain: wgpu::RenderPipeline,
    /// Untextured materials with vertex colours.
    pub colored: wgpu::RenderPipeline,
    /// Materials with maps.
    pub textured: wgpu::RenderPipeline,
    /// The depth prepass: every batch, positions only, no colour.
    pub depth: wgpu::RenderPipeline,
    /// What they were compiled for; after a failed rebuild, what was asked for, so the
    /// rebuild is not retried every frame (a shader reload tries it again).
    pub variant: MeshVariant,
    /// Whether the lit pipelines test against a prepass's depth (what they were built
    /// for, which `variant` may not say after a failed rebuild).
    pub prepass: bool,
}

const POSITION_ATTRIBUTE: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![0 => Float32x3];
const NORMAL_ATTRIBUTE: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![1 => Float32x3];
const COLOR_ATTRIBUTE: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![2 => Float32x4];
const UV_ATTRIBUTE: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![2 => Float32x2];
const TANGENT_ATTRIBUTE: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![3 => Float32x4];
const INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
    4 => Float32x4, 5 => Float32x4, 6 => Float32x4, 7 => Float32x4, 8 => Float32x4
];

impl MeshPipelines {
    /// Compiles the pipelines of `shader` for `variant`: the lit ones on `layout`,
    /// the prepass on `depth_layout` (the frame group only).
    pub fn new(
        device: &wgpu::Device,
        (layout, depth_layout): (&wgpu::PipelineLayout, &wgpu::PipelineLayout),
        shader: &wgpu::ShaderModule,
        variant: MeshVariant,
    ) -> Self {
        let [plain, colored, textured] =
            [BatchKind::Plain, BatchKind::Colored, BatchKind::Textured]
                .map(|kind| pipeline(device, layout, shader, kind, variant));
        Self {
            plain,
            colored,
            textured,
            depth: depth_pipeline(device, depth_layout, shader),
            variant,
            prepass: variant.prepass,
        }
    }
}

/// Reversed-Z depth: nearer is larger. After a prepass the depth buffer already holds
/// the nearest surface, so the lit pass shades only fragments at exactly that depth.
fn depth_state(prepass: bool) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(!prepass),
        depth_compare: Some(if prepass {
            wgpu::CompareFunction::GreaterEqual
        } else {
            wgpu::CompareFunction::Greater
        }),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

fn instance_stream() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<InstanceRaw>() as u64,
        step_mode: wgpu::VertexStepMode::Instance,
        attributes: &INSTANCE_ATTRIBUTES,
    }
}

fn depth_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
) -> wgpu::RenderPipeline {
    let position = wgpu::VertexBufferLayout {
        array_stride: 12,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &POSITION_ATTRIBUTE,
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("mesh depth prepass"),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_depth"),
            compilation_options: Default::default(),
            buffers: &[Some(position), Some(instance_stream())],
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(depth_state(false)),
        multisample: Default::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    })
}

fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    kind: BatchKind,
    variant: MeshVariant,
) -> wgpu::RenderPipeline {
    let stream = |stride, attributes| wgpu::VertexBufferLayout {
        array_stride: stride,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes,
    };
    let (position, normal) = (
        stream(12, &POSITION_ATTRIBUTE[..]),
        stream(12, &NORMAL_ATTRIBUTE[..]),
    );
    let instance = instance_stream();
    let mut buffers = vec![Some(position), Some(normal)];
    let (label, vs, fs) = match kind {
        BatchKind::Plain => ("mesh plain", "vs_main", "fs_main"),
        BatchKind::Colored => {
            buffers.push(Some(stream(16, &COLOR_ATTRIBUTE[..])));
            ("mesh colored", "vs_colored", "fs_main")
        }
        BatchKind::Textured => {
            buffers.push(Some(stream(8, &UV_ATTRIBUTE[..])));
            buffers.push(Some(stream(16, &TANGENT_ATTRIBUTE[..])));
            ("mesh textured", "vs_textured", "fs_textured")
        }
    };
    buffers.push(Some(instance));
    let constants = variant.constants();
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers: &buffers,
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: Some(wgpu::Face::Back),
            ..Default::default()
        },
        depth_stencil: Some(depth_state(variant.prepass)),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(fs),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            },
            targets: &[Some(HDR_FORMAT.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_switch_crossed_every_frame_rebuilds_once() {
        let lean = MeshVariant {
            spot_maps: false,
            uniform_lights: true,
            pcf_grid: 2,
            ..Default::default()
        };
        let general = MeshVariant {
            spot_maps: true,
            uniform_lights: false,
            ..lean
        };
        let (mut built, mut calm, mut builds) = (lean, 0, 0);
        // A spot light dimmed to nothing and back, and a 129th light coming and going,
        // on alternate frames.
        for frame in 0..200 {
            let wanted = if frame % 2 == 0 { general } else { lean };
            let next = built.settle(wanted, &mut calm);
            builds += u32::from(next != built);
            built = next;
        }
        assert_eq!(builds, 1, "one rebuild to the general variant, then none");
        // Once nothing needs it for long enough, the lean variant comes back.
        for _ in 0..=RELAX_FRAMES {
            built = built.settle(lean, &mut calm);
        }
        assert_eq!(built, lean);
        // Any other switch is followed at once, keeping the general side.
        let debug = MeshVariant {
            light_debug: true,
            ..lean
        };
        let mut calm = 0;
        assert_eq!(
            general.settle(debug, &mut calm),
            MeshVariant {
                light_debug: true,
                ..general
            }
        );
    }
}
