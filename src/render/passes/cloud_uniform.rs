//! The cloud passes' uniform: the layer, its light, the view and the temporal state,
//! as `shaders/clouds.wgsl` reads them.

use bytemuck::{Pod, Zeroable};

use crate::clouds::model::light_march_length;
use crate::render::extract::{self, CameraView, CloudFrame};

/// The uniform block of `clouds.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(super) struct Uniform {
    pub(super) inv_view_proj: [[f32; 4]; 4],
    pub(super) camera: [f32; 4],
    pub(super) forward: [f32; 4],
    pub(super) sun_dir: [f32; 4],
    pub(super) sun_color: [f32; 4],
    pub(super) ambient: [f32; 4],
    pub(super) layer: [f32; 4],
    pub(super) shape: [f32; 4],
    pub(super) wind: [f32; 4],
    pub(super) counts: [u32; 4],
    pub(super) temporal: [f32; 4],
    pub(super) prev_view_proj: [[f32; 4]; 4],
    pub(super) motion: [f32; 4],
}

/// The widest a pixel may be (radians, vertically) for a full-resolution composite to
/// filter it with its neighbours. Measured at 32 steps against the f64 model (test
/// `the_full_resolution_composite_averages_the_jitter_towards_the_model`'s sky, fov
/// 70°): the filter cut the RMSE 1.60 → 0.92 % at 1280x720 (0.0019 rad a pixel) and
/// 1.50 → 1.30 % at 640x360 (0.0039), but raised it 1.74 → 2.63 % at 320x180 (0.0078),
/// where its blur costs more detail than the noise it removes.
const FILTER_MAX_PIXEL_ANGLE: f32 = 0.005;

/// Whether a full-resolution cloud image `height` pixels high under a vertical field
/// of view `fov_y` is filtered (see [`FILTER_MAX_PIXEL_ANGLE`]).
pub(super) fn filters_rays(fov_y: f32, height: u32) -> bool {
    let pixel = 2.0 * (0.5 * fov_y).tan() / height.max(1) as f32;
    pixel <= FILTER_MAX_PIXEL_ANGLE
}

/// The uniform for `clouds` seen from `camera` at `aspect`.
pub(super) fn uniform(clouds: &CloudFrame, camera: &CameraView, aspect: f32) -> Uniform {
    let p = &clouds.params;
    let at_origin = CameraView {
        position: glam::Vec3::ZERO,
        ..*camera
    };
    let inv = extract::view_projection(&at_origin, aspect).inverse();
    let v4 = |v: glam::DVec3, w: f64| [v.x as f32, v.y as f32, v.z as f32, w as f32];
    Uniform {
        inv_view_proj: inv.to_cols_array_2d(),
        camera: camera.position.extend(camera.near).to_array(),
        forward: camera
            .forward
            .normalize_or(glam::Vec3::NEG_Z)
            // The march's jitter frame, set by the pass: frames drawn, not extracted.
            .extend(0.0)
            .to_array(),
        sun_dir: v4(p.sun_dir, p.g_forward),
        sun_color: v4(p.sun_color, p.g_back),
        ambient: v4(p.ambient, p.back_weight),
        layer: [
            p.bottom as f32,
            p.top as f32,
            p.coverage as f32,
            p.extinction as f32,
        ],
        shape: [
            p.base_scale as f32,
            p.detail_scale as f32,
            p.detail_strength as f32,
            p.range as f32,
        ],
        wind: [
            p.wind.x as f32,
            p.wind.y as f32,
            light_march_length(p) as f32,
            0.0,
        ],
        counts: [clouds.steps, clouds.light_steps, clouds.divisor.max(1), 0],
        temporal: [0.0; 4],
        prev_view_proj: glam::Mat4::IDENTITY.to_cols_array_2d(),
        motion: [0.0; 4],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_narrow_pixels_are_filtered() {
        let fov = 70f32.to_radians();
        assert!(filters_rays(fov, 720) && filters_rays(fov, 360));
        assert!(!filters_rays(fov, 180), "320x180's pixels are too wide");
        assert!(
            !filters_rays(fov, 0),
            "a zero height is one pixel, not a division by 0"
        );
        assert!(
            !filters_rays(f32::NAN, 720),
            "a NaN field of view filters nothing"
        );
    }
}
