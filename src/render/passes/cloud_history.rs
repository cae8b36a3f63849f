//! Temporal accumulation for the clouds (`fs_resolve` in `shaders/clouds.wgsl`): the
//! march covers one pixel of each 4×4 block per frame and the other pixels reproject
//! last frame's result (camera and wind motion undone), so a still view converges to
//! a full-resolution image in 16 frames for the cost of a quarter-resolution march.

use glam::{DVec2, Mat4};

use super::cloud_rows::{NO_CLOUD, draw_rows};
use super::clouds::{CLOUD_FORMAT, OVER};
use super::{Encode, FrameResources, HDR_FORMAT, Target};
use crate::render::util;

/// The 4×4 Bayer matrix: frame k marches the pixel whose entry is k mod 16, so
/// consecutive frames spread over the block instead of sweeping it.
const BAYER4: [u32; 16] = [0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5];

/// The pixel of each `divisor`-sized block that frame `frame` marches.
pub fn block_offset(frame: u32, divisor: u32) -> [u32; 2] {
    let d = divisor.clamp(1, 4);
    if d == 1 {
        return [0, 0];
    }
    // Entries of the Bayer matrix below d² are a Bayer order for the d × d corner.
    let order: Vec<usize> = (0..16)
        .filter(|&i| (i % 4) < d as usize && (i / 4) < d as usize)
        .collect();
    let k = frame % (d * d);
    let cell = order
        .iter()
        .copied()
        .min_by_key(|&i| (BAYER4[i] + 16 - k * (16 / (d * d))) % 16)
        .unwrap_or(0);
    [(cell % 4) as u32, (cell / 4) as u32]
}

/// History targets at one size and the groups that read and write them.
struct Targets {
    history: [Target; 2],
    resolve: [wgpu::BindGroup; 2],
    composite: [wgpu::BindGroup; 2],
}

/// Pipelines, history and state of the accumulation.
pub struct CloudHistory {
    resolve: wgpu::RenderPipeline,
    composite: wgpu::RenderPipeline,
    resolve_layout: wgpu::BindGroupLayout,
    composite_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    targets: Option<Targets>,
    /// Which history this frame writes.
    current: usize,
    /// Whether last frame's history can be reprojected.
    pub valid: bool,
    /// Frames accumulated since the history became valid (the offset sequence).
    pub frame: u32,
    /// Last frame's world → clip transform.
    pub prev_view_proj: Mat4,
    /// Last frame's wind offset of the noise (x, z in m).
    pub prev_wind: DVec2,
}

fn entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty,
        count: None,
    }
}

fn texture(sample_type: wgpu::TextureSampleType) -> wgpu::BindingType {
    wgpu::BindingType::Texture {
        sample_type,
        view_dimension: wgpu::TextureViewDimension::D2,
        multisampled: false,
    }
}

impl CloudHistory {
    /// The resolve and composite pipelines from the clouds' `shader`.
    pub fn pipelines(
        device: &wgpu::Device,
        shader: &wgpu::ShaderModule,
        resolve_layout: &wgpu::BindGroupLayout,
        composite_layout: &wgpu::BindGroupLayout,
    ) -> [wgpu::RenderPipeline; 2] {
        let composite_target = wgpu::ColorTargetState {
            format: HDR_FORMAT,
            blend: Some(OVER),
            write_mask: wgpu::ColorWrites::ALL,
        };
        [
            util::fullscreen_pipeline_into(
                device,
                "cloud resolve",
                resolve_layout,
                shader,
                "fs_resolve",
                &[Some(CLOUD_FORMAT.into())],
            ),
            util::fullscreen_pipeline_into(
                device,
                "cloud resolved composite",
                composite_layout,
                shader,
                "fs_composite_resolved",
                &[Some(composite_target)],
            ),
        ]
    }

    /// [`CloudHistory::pipelines`] on this history's layouts, for a reloaded shader.
    pub fn pipelines_from(
        &self,
        device: &wgpu::Device,
        shader: &wgpu::ShaderModule,
    ) -> [wgpu::RenderPipeline; 2] {
        Self::pipelines(device, shader, &self.resolve_layout, &self.composite_layout)
    }

    /// Draws with `pipelines` (resolve, composite) from now on.
    pub fn use_pipelines(&mut self, [resolve, composite]: [wgpu::RenderPipeline; 2]) {
        (self.resolve, self.composite) = (resolve, composite);
    }

    /// Builds the resolve and composite pipelines from the clouds' `shader`.
    pub fn new(device: &wgpu::Device, shader: &wgpu::ShaderModule) -> Self {
        let unfiltered = wgpu::TextureSampleType::Float { filterable: false };
        let filtered = wgpu::TextureSampleType::Float { filterable: true };
        let resolve_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cloud resolve layout"),
            entries: &[
                crate::render::util::uniform_entry(0, false, wgpu::ShaderStages::FRAGMENT),
                entry(1, texture(wgpu::TextureSampleType::Depth)),
                entry(5, texture(unfiltered)),
                entry(6, texture(unfiltered)),
                entry(7, texture(filtered)),
                entry(
                    8,
                    wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                ),
            ],
        });
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("cloud resolved composite layout"),
            entries: &[
                crate::render::util::uniform_entry(0, false, wgpu::ShaderStages::FRAGMENT),
                entry(1, texture(wgpu::TextureSampleType::Depth)),
                entry(7, texture(filtered)),
            ],
        });
        let [resolve, composite] =
            Self::pipelines(device, shader, &resolve_layout, &composite_layout);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("cloud history sampler"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        Self {
            resolve,
            composite,
            resolve_layout,
            composite_layout,
            sampler,
            targets: None,
            current: 0,
            valid: false,
            frame: 0,
            prev_view_proj: Mat4::IDENTITY,
            prev_wind: DVec2::ZERO,
        }
    }

    /// Makes full-size histories reading the march's `color` and `depth`; the old
    /// history is dropped (the next frame starts fresh).
    pub fn rebuild(
        &mut self,
        device: &wgpu::Device,
        frame: &FrameResources,
        uniform: &wgpu::Buffer,
        (color, depth): (&wgpu::TextureView, &wgpu::TextureView),
    ) {
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let history =
            [0, 1].map(|_| Target::new(device, "cloud history", frame.size, CLOUD_FORMAT, usage));
        let bind = |binding, resource| wgpu::BindGroupEntry { binding, resource };
        // Group i writes history i and reads the other one.
        let resolve = [0, 1].map(|i: usize| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("cloud resolve group"),
                layout: &self.resolve_layout,
                entries: &[
                    bind(0, uniform.as_entire_binding()),
                    bind(1, wgpu::BindingResource::TextureView(&frame.depth.view)),
                    bind(5, wgpu::BindingResource::TextureView(color)),
                    bind(6, wgpu::BindingResource::TextureView(depth)),
                    bind(7, wgpu::BindingResource::TextureView(&history[1 - i].view)),
                    bind(8, wgpu::BindingResource::Sampler(&self.sampler)),
                ],
            })
        });
        let composite = [0, 1].map(|i: usize| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("cloud resolved composite group"),
                layout: &self.composite_layout,
                entries: &[
                    bind(0, uniform.as_entire_binding()),
                    bind(1, wgpu::BindingResource::TextureView(&frame.depth.view)),
                    bind(7, wgpu::BindingResource::TextureView(&history[i].view)),
                ],
            })
        });
        self.targets = Some(Targets {
            history,
            resolve,
            composite,
        });
        self.valid = false;
    }

    /// Whether histories exist for the current size.
    pub fn is_built(&self) -> bool {
        self.targets.is_some()
    }

    /// Drops the history so the next frame starts fresh (settings or view changed).
    pub fn invalidate(&mut self) {
        self.valid = false;
    }

    /// Resolves this frame's `resolved` rows into the current history (the rest is
    /// no cloud) and composites its `shown` rows onto HDR.
    pub fn encode(
        &mut self,
        ctx: &mut Encode<'_>,
        resolved: Option<(u32, u32)>,
        shown: Option<(u32, u32)>,
    ) {
        let Some(targets) = &self.targets else {
            return;
        };
        let i = self.current;
        let width = ctx.frame.size.0;
        {
            let color = super::color_attachment(&targets.history[i].view, Some(NO_CLOUD));
            let mut pass = ctx.render_pass("cloud resolve", color, None, (false, false));
            if let Some(span) = resolved {
                draw_rows(&mut pass, width, span);
                pass.set_pipeline(&self.resolve);
                pass.set_bind_group(0, &targets.resolve[i], &[]);
                pass.draw(0..3, 0..1);
            }
        }
        let frame = ctx.frame;
        let color = super::color_attachment(&frame.hdr.view, None);
        let mut pass = ctx.render_pass("cloud composite", color, None, (false, true));
        if let Some(span) = shown {
            draw_rows(&mut pass, width, span);
            pass.set_pipeline(&self.composite);
            pass.set_bind_group(0, &targets.composite[i], &[]);
            pass.draw(0..3, 0..1);
        }
        self.current = 1 - i;
        self.valid = true;
        self.frame = self.frame.wrapping_add(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_pixel_of_a_block_is_marched_once_per_cycle() {
        for d in [2u32, 4] {
            let mut seen: Vec<[u32; 2]> = (0..d * d).map(|k| block_offset(k, d)).collect();
            seen.sort();
            seen.dedup();
            assert_eq!(seen.len() as u32, d * d, "divisor {d}: {seen:?}");
            assert_eq!(
                block_offset(d * d, d),
                block_offset(0, d),
                "the cycle repeats"
            );
        }
        assert_eq!(block_offset(7, 1), [0, 0]);
        // Consecutive frames are far apart in the block (no sweep).
        let (a, b) = (block_offset(0, 4), block_offset(1, 4));
        assert!(
            a[0].abs_diff(b[0]) + a[1].abs_diff(b[1]) >= 2,
            "{a:?} then {b:?}"
        );
    }
}
