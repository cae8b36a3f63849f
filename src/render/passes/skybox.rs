//! The skybox pass: a cubemap drawn behind everything at the far plane, in HDR.

use std::path::Path;

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use super::{DEPTH_FORMAT, Encode, FrameResources, Gpu, HDR_FORMAT, NewShader, Pass, PassInputs};
use crate::render::extract::CameraView;
use crate::render::shaders::{self, ShaderError};
use crate::render::texture::{self, ColorSpace, MipChain, TextureLoad};
use crate::render::util;

/// Face files in wgpu's layer order: +X, −X, +Y, −Y, +Z, −Z.
pub const FACES: [&str; 6] = ["px", "nx", "py", "ny", "pz", "nz"];

/// Radiance scale of sky texels: with `1 − exp(−x)` tone mapping at exposure 1, a texel
/// of value c shows as about c when scaled by ≈1.6 in the mid-tones the sky uses.
pub const SKY_RADIANCE: f32 = 1.6;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct SkyUniform {
    inv_view_proj: [[f32; 4]; 4],
    params: [f32; 4],
}

/// Pipeline, cubemap and uniform of the sky.
pub struct SkyboxPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    group: wgpu::BindGroup,
    /// How the six faces loaded.
    pub loads: Vec<TextureLoad>,
}

/// The six faces of a cubemap at one size, with their mips, and how each loaded.
pub struct CubeFaces {
    /// Width and height of every face's level 0.
    pub size: u32,
    /// Each face's mip chain, in [`FACES`] order; all of `size`.
    pub chains: Vec<MipChain>,
    /// How each face loaded, in the same order.
    pub loads: Vec<TextureLoad>,
}

/// The face size most loaded faces share (the larger one on a tie), so one bad face
/// cannot decide the size of the others; `None` if no face loaded.
fn common_size(sizes: &[Option<(u32, u32)>]) -> Option<u32> {
    let square: Vec<u32> = sizes
        .iter()
        .flatten()
        .filter(|(w, h)| w == h)
        .map(|(w, _)| *w)
        .collect();
    square
        .iter()
        .copied()
        .max_by_key(|&size| (square.iter().filter(|&&s| s == size).count(), size))
}

/// Loads the six faces of `dir`, each on its own: a missing, corrupt or mismatched
/// face becomes a checker at the size the other faces share, and the rest keep
/// their images. Faces larger than `max_size` keep the first mip level that fits.
pub fn load_faces(dir: &Path, max_size: u32) -> CubeFaces {
    let mut faces: Vec<_> = FACES
        .iter()
        .map(|f| {
            texture::load_or_fallback(&dir.join(format!("{f}.png")), ColorSpace::Srgb, max_size)
        })
        .collect();
    let sizes: Vec<Option<(u32, u32)>> = faces
        .iter()
        .map(|(chain, load)| {
            load.fallback
                .is_none()
                .then_some((chain.width, chain.height))
        })
        .collect();
    let size = common_size(&sizes).unwrap_or(texture::checker().width());
    for (chain, load) in &mut faces {
        if (chain.width, chain.height) == (size, size) && load.fallback.is_none() {
            continue;
        }
        if load.fallback.is_none() {
            let why = format!(
                "{}: face is {}x{}, the others are {size}x{size}",
                load.path, chain.width, chain.height
            );
            log::warn!("skybox {why}; using the checker for this face");
            load.fallback = Some(why);
        }
        let checker = image::imageops::resize(
            &texture::checker(),
            size,
            size,
            image::imageops::FilterType::Nearest,
        );
        *chain = texture::build_mips(checker, ColorSpace::Srgb);
    }
    let (chains, loads) = faces.into_iter().unzip();
    CubeFaces {
        size,
        chains,
        loads,
    }
}

/// Uploads six faces with every mip level as one cube texture.
fn upload_cubemap(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    faces: &CubeFaces,
) -> wgpu::TextureView {
    let levels = texture::level_count(faces.size, faces.size);
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("skybox"),
        size: wgpu::Extent3d {
            width: faces.size,
            height: faces.size,
            depth_or_array_layers: 6,
        },
        mip_level_count: levels as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: ColorSpace::Srgb.format(),
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (layer, chain) in faces.chains.iter().enumerate() {
        for (level, data) in chain.levels.iter().enumerate().take(levels) {
            let (w, h) = texture::level_size(faces.size, faces.size, level);
            texture::write_level(queue, &texture, level as u32, layer as u32, w, h, data);
        }
    }
    texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::Cube),
        ..Default::default()
    })
}

impl SkyboxPass {
    fn pipeline(
        device: &wgpu::Device,
        shader: &wgpu::ShaderModule,
        layout: &wgpu::BindGroupLayout,
    ) -> wgpu::RenderPipeline {
        util::fullscreen_pipeline(
            device,
            &util::Fullscreen {
                label: "skybox",
                shader,
                entry_points: ("vs_sky", "fs_sky"),
                layout,
                format: HDR_FORMAT,
                depth: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(false),
                    // Cleared depth is 0 (far); the sky at 0 passes only where it still is.
                    depth_compare: Some(wgpu::CompareFunction::GreaterEqual),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                blend: None,
                constants: &[],
            },
        )
    }

    /// Builds the pipeline and loads the cubemap from `dir`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, dir: &Path) -> Self {
        let shader = shaders::builtin_module(device, "skybox.wgsl");
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("skybox layout"),
            entries: &[
                util::uniform_entry(0, false, wgpu::ShaderStages::FRAGMENT),
                util::texture_entry(1, wgpu::TextureViewDimension::Cube, true),
                util::sampler_entry(2),
            ],
        });
        let pipeline = Self::pipeline(device, &shader, &layout);
        let uniform = util::writable_buffer(
            device,
            "skybox uniform",
            std::mem::size_of::<SkyUniform>(),
            wgpu::BufferUsages::UNIFORM,
        );
        let faces = load_faces(dir, device.limits().max_texture_dimension_2d);
        let view = upload_cubemap(device, queue, &faces);
        let loads = faces.loads;
        // Trilinear: a small or distant view of the sky reads the mips, not aliased
        // level-0 texels.
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("skybox sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("skybox group"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
            ],
        });
        Self {
            pipeline,
            layout,
            uniform,
            group,
            loads,
        }
    }
}

impl Pass for SkyboxPass {
    fn name(&self) -> &'static str {
        "sky"
    }

    fn enabled(&self, inputs: &PassInputs<'_>) -> bool {
        inputs.scene.skybox
    }

    /// Writes this frame's camera rotation and projection.
    fn prepare(&mut self, gpu: &Gpu<'_>, frame: &FrameResources, inputs: &PassInputs<'_>) {
        let at_origin = CameraView {
            position: Vec3::ZERO,
            ..inputs.scene.camera
        };
        let inv: Mat4 =
            crate::render::extract::view_projection(&at_origin, frame.aspect()).inverse();
        let uniform = SkyUniform {
            inv_view_proj: inv.to_cols_array_2d(),
            params: [SKY_RADIANCE, 0.0, 0.0, 0.0],
        };
        gpu.queue
            .write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
    }

    /// Draws the sky where the scene pass left the far plane (depth is loaded).
    fn encode(&mut self, ctx: &mut Encode<'_>, _inputs: &PassInputs<'_>) {
        let frame = ctx.frame;
        let depth = wgpu::RenderPassDepthStencilAttachment {
            view: &frame.depth.view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        };
        let color = super::color_attachment(&frame.hdr.view, None);
        let mut pass = ctx.render_pass("sky pass", color, Some(depth), (true, true));
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.group, &[]);
        pass.draw(0..3, 0..1);
    }

    fn reload_shader(
        &mut self,
        device: &wgpu::Device,
        shader: &NewShader<'_>,
    ) -> Result<bool, ShaderError> {
        if shader.name != "skybox.wgsl" {
            return Ok(false);
        }
        self.pipeline = shaders::build(device, shader.shown_as, || {
            Self::pipeline(device, shader.module, &self.layout)
        })?;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_face(dir: &Path, name: &str, size: u32, rgb: [u8; 3]) {
        image::RgbImage::from_pixel(size, size, image::Rgb(rgb))
            .save(dir.join(format!("{name}.png")))
            .expect("write face");
    }

    #[test]
    fn one_missing_face_falls_back_alone() {
        let scratch = tempfile::tempdir().expect("temporary folder");
        let dir = scratch.path();
        // The first face (+X) is the one missing: it used to set the size of all six.
        for (i, name) in FACES.iter().enumerate().skip(1) {
            write_face(dir, name, 8, [40 * i as u8, 100, 200]);
        }
        let faces = load_faces(dir, 8192);
        assert_eq!(faces.size, 8, "the size the loaded faces share");
        assert!(faces.loads[0].fallback.is_some(), "+X is the checker");
        for (i, chain) in faces.chains.iter().enumerate().skip(1) {
            assert_eq!(
                faces.loads[i].fallback, None,
                "{} keeps its image",
                FACES[i]
            );
            assert_eq!(
                &chain.levels[0][..3],
                &[40 * i as u8, 100, 200],
                "{}",
                FACES[i]
            );
            assert_eq!(chain.levels.len(), 4, "8 → 4 → 2 → 1");
        }
        assert_eq!(
            (faces.chains[0].width, faces.chains[0].levels.len()),
            (8, 4)
        );
    }

    #[test]
    fn a_face_of_another_size_is_the_odd_one_out() {
        let scratch = tempfile::tempdir().expect("temporary folder");
        let dir = scratch.path();
        for name in FACES {
            write_face(dir, name, 16, [90, 90, 90]);
        }
        write_face(dir, "px", 4, [90, 90, 90]);
        let faces = load_faces(dir, 8192);
        assert_eq!(faces.size, 16);
        let fallbacks: Vec<bool> = faces.loads.iter().map(|l| l.fallback.is_some()).collect();
        assert_eq!(fallbacks, [true, false, false, false, false, false]);
        assert_eq!(
            common_size(&[None, Some((4, 4)), Some((8, 8))]),
            Some(8),
            "tie: larger"
        );
        assert_eq!(
            common_size(&[None, Some((4, 2))]),
            None,
            "non-square faces never count"
        );
    }
}
