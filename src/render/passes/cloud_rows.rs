//! Which image rows can show clouds at all: the cloud passes draw only those.
//!
//! A ray meets the layer within `cloud_range` only if it climbs (from below) or falls
//! (from above) steeply enough; standing on the ground and looking at the horizon, that
//! is the upper third of the image. A CPU rasterizer pays for every pixel a pass
//! covers, so the march, the resolve and the composite are scissored to these rows
//! (everything outside them is "no cloud", exactly what those pixels would compute).

use glam::{Mat4, Vec3, Vec4};

/// Slack on the steepness test, in units of the ray's unit direction (about a tenth of
/// a pixel at 720 rows and 70°): the shader decides in f32, so the rows err on the
/// side of drawing.
const SLOPE_SLACK: f32 = 2e-4;

/// Rows `[first, end)` of an image `height` pixels high whose rays can meet the slab
/// `bottom..top` within `range` of an eye at height `eye_y`, or `None` when no row
/// can. `inv_view_proj` maps clip space to directions from the eye (the clouds'
/// uniform matrix, camera at the origin). Rows are whole pixels, one row of margin
/// either side.
pub fn cloud_rows(
    inv_view_proj: Mat4,
    eye_y: f32,
    (bottom, top, range): (f32, f32, f32),
    height: u32,
) -> Option<(u32, u32)> {
    let height = height.max(1);
    // NaN anywhere fails one of these, and then no row can see the layer.
    let sane = range > 0.0 && top > bottom && eye_y.is_finite();
    if !sane {
        return None;
    }
    if (bottom..=top).contains(&eye_y) {
        return Some((0, height));
    }
    // Below the layer a ray must climb at least `slope`, above it fall as steeply.
    let (slope, sign) = if eye_y < bottom {
        ((bottom - eye_y) / range, 1.0)
    } else {
        ((eye_y - top) / range, -1.0)
    };
    // Row boundary k is the top edge of row k. The direction's height is smooth and
    // monotonic across one row, so a row can see the layer if one of its two edges can.
    let edge_reaches = |k: u32| {
        let y_ndc = 1.0 - 2.0 * k as f32 / height as f32;
        steepest_climb(inv_view_proj, y_ndc, sign) > slope - SLOPE_SLACK
    };
    let mut reaching = (0..=height).filter(|&k| edge_reaches(k));
    let first_edge = reaching.next()?;
    let last_edge = reaching.next_back().unwrap_or(first_edge);
    let (first, last) = (first_edge.saturating_sub(1), last_edge.min(height - 1));
    Some((first.saturating_sub(1), (last + 2).min(height)))
}

/// Along the image row at `y_ndc`, the largest `sign · dir.y` of a unit ray
/// direction. The row's unnormalised directions are `a + x·b`, x in [−1, 1]; with no
/// roll `b` is level, so `dir.y = a.y / |a + x·b|` is most extreme where that length is
/// least; the row's ends are checked too, for any frustum.
fn steepest_climb(inv_view_proj: Mat4, y_ndc: f32, sign: f32) -> f32 {
    let unproject = |x: f32| -> Vec3 {
        let p = inv_view_proj * Vec4::new(x, y_ndc, 1.0, 1.0);
        p.truncate() / p.w
    };
    let a = unproject(0.0);
    let b = unproject(1.0) - a;
    let nearest = if b.length_squared() > 0.0 {
        (-a.dot(b) / b.length_squared()).clamp(-1.0, 1.0)
    } else {
        0.0
    };
    [-1.0, nearest, 1.0]
        .iter()
        .map(|&x| sign * (a + x * b).normalize_or_zero().y)
        .fold(f32::NEG_INFINITY, f32::max)
}

/// `rows` of the full image as rows of a target `divisor` times smaller (`rows` of
/// `size` pixels), widened by `margin` rows of that target: what a pass reading the
/// target around those rows needs drawn.
pub fn target_rows(rows: (u32, u32), divisor: u32, margin: u32, height: u32) -> (u32, u32) {
    let d = divisor.max(1);
    let low_height = height.max(1).div_ceil(d);
    let first = (rows.0 / d).saturating_sub(margin);
    let end = (rows.1.div_ceil(d) + margin).min(low_height);
    (first.min(end), end)
}

/// The march's clear value, and what every pixel outside the drawn rows holds: no
/// light, full transmittance.
pub const NO_CLOUD: wgpu::Color = wgpu::Color {
    r: 0.0,
    g: 0.0,
    b: 0.0,
    a: 1.0,
};

/// The ray-distance target's clear value: the ray went on for ever and met no cloud.
pub const NOTHING_MET: wgpu::Color = wgpu::Color {
    r: 1e30,
    g: 1e30,
    b: 0.0,
    a: 0.0,
};

/// Limits `pass` to rows `[first, end)` of a target `width` pixels wide.
pub fn draw_rows(pass: &mut wgpu::RenderPass<'_>, width: u32, (first, end): (u32, u32)) {
    pass.set_scissor_rect(0, first, width.max(1), end.saturating_sub(first).max(1));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::extract::{CameraView, view_projection};

    fn inverse_at_origin(forward: Vec3, fov_degrees: f32, aspect: f32) -> Mat4 {
        let camera = CameraView {
            position: Vec3::ZERO,
            forward: forward.normalize(),
            fov_y: fov_degrees.to_radians(),
            near: 0.05,
        };
        view_projection(&camera, aspect).inverse()
    }

    /// Whether the ray through pixel centre (x, y) meets the slab within range, as
    /// the shader decides it (f64 here).
    fn pixel_meets(
        inv: Mat4,
        eye_y: f32,
        slab: (f32, f32, f32),
        size: (u32, u32),
        x: u32,
        y: u32,
    ) -> bool {
        let ndc = Vec4::new(
            (x as f32 + 0.5) / size.0 as f32 * 2.0 - 1.0,
            1.0 - (y as f32 + 0.5) / size.1 as f32 * 2.0,
            1.0,
            1.0,
        );
        let p = inv * ndc;
        let d = (p.truncate() / p.w).normalize().as_dvec3();
        let origin = glam::DVec3::new(0.0, f64::from(eye_y), 0.0);
        match crate::clouds::model::slab_interval(f64::from(slab.0), f64::from(slab.1), origin, d) {
            Some((t0, _)) => t0 < f64::from(slab.2),
            None => false,
        }
    }

    #[test]
    fn every_pixel_that_can_see_the_layer_is_in_the_rows() {
        let size = (96, 54);
        let slab = (900.0, 2000.0, 4000.0);
        let mut seen_partial = false;
        for eye_y in [1.7f32, 500.0, 899.0, 2001.0, 2600.0, -50.0] {
            for pitch in [-89.0f32, -60.0, -20.0, -2.9, 0.0, 10.0, 25.0, 60.0, 89.0] {
                for yaw in [0.0f32, 37.0, 200.0] {
                    let (p, w) = (pitch.to_radians(), yaw.to_radians());
                    let forward = Vec3::new(p.cos() * w.sin(), p.sin(), -p.cos() * w.cos());
                    let inv = inverse_at_origin(forward, 70.0, 16.0 / 9.0);
                    let rows = cloud_rows(inv, eye_y, slab, size.1);
                    for y in 0..size.1 {
                        let inside = rows.is_some_and(|(a, b)| (a..b).contains(&y));
                        for x in 0..size.0 {
                            if pixel_meets(inv, eye_y, slab, size, x, y) {
                                assert!(
                                    inside,
                                    "eye {eye_y} m, pitch {pitch}°, yaw {yaw}°: pixel ({x}, {y}) sees the layer, rows {rows:?}"
                                );
                            }
                        }
                    }
                    if let Some((a, b)) = rows {
                        // Tight: within 3 rows of either end (the margin, and a row
                        // that qualifies by its edge only) a pixel sees the layer.
                        let hit =
                            |y: u32| (0..size.0).any(|x| pixel_meets(inv, eye_y, slab, size, x, y));
                        assert!(
                            (a..b).take(3).any(hit),
                            "eye {eye_y}, pitch {pitch}: loose top {rows:?}"
                        );
                        assert!(
                            (a..b).rev().take(3).any(hit),
                            "eye {eye_y}, pitch {pitch}: loose bottom {rows:?}"
                        );
                        seen_partial |= b - a < size.1;
                    }
                }
            }
        }
        assert!(
            seen_partial,
            "some views must cut rows, or this test proves nothing"
        );
    }

    #[test]
    fn the_default_view_draws_clouds_in_its_upper_third_only() {
        let pitch = -2.864789f32.to_radians();
        let inv = inverse_at_origin(Vec3::new(0.0, pitch.sin(), -pitch.cos()), 70.0, 16.0 / 9.0);
        let (first, end) = cloud_rows(inv, 1.7, (900.0, 2000.0, 4000.0), 720).unwrap();
        assert_eq!(first, 0);
        assert!((180..260).contains(&end), "rows 0..{end}");
    }

    #[test]
    fn inside_the_layer_every_row_and_with_no_range_none() {
        let inv = inverse_at_origin(Vec3::NEG_Z, 70.0, 1.0);
        assert_eq!(
            cloud_rows(inv, 1000.0, (900.0, 2000.0, 10.0), 8),
            Some((0, 8))
        );
        assert_eq!(cloud_rows(inv, 1.7, (900.0, 2000.0, 0.0), 8), None);
        assert_eq!(cloud_rows(inv, f32::NAN, (900.0, 2000.0, 4000.0), 8), None);
        assert_eq!(cloud_rows(inv, 1.7, (900.0, 2000.0, f32::NAN), 8), None);
        // Looking level from the ground with a short range: the layer is out of reach.
        assert_eq!(cloud_rows(inv, 1.7, (900.0, 2000.0, 100.0), 8), None);
    }

    #[test]
    fn target_rows_cover_the_texels_the_rows_read() {
        assert_eq!(target_rows((0, 720), 4, 1, 720), (0, 180));
        assert_eq!(target_rows((10, 13), 4, 1, 720), (1, 5));
        assert_eq!(target_rows((10, 13), 1, 2, 720), (8, 15));
        assert_eq!(target_rows((700, 720), 4, 3, 719), (172, 180));
        let (a, b) = target_rows((5, 5), 2, 0, 9);
        assert!(a <= b);
    }
}
