//! Turning a material's per-texel description into the five PNG maps: sampling with
//! supersampling, the normal map and ambient occlusion derived from the height field,
//! and 8-bit encoding.

use std::path::Path;

/// What a material looks like at one point of its texture.
#[derive(Clone, Copy, Debug, Default)]
pub struct Texel {
    /// Relief in `[0, 1]`: 0 the deepest point (grout, mortar), 1 the top surface.
    pub height: f32,
    /// Base colour as sRGB-encoded components in `[0, 1]` (authored the way a painter
    /// picks colours, and written to the PNG as is).
    pub colour: [f32; 3],
    /// Specular intensity in `[0, 1]`, linear.
    pub specular: f32,
}

/// A square single-channel float image that wraps at its borders, as a repeating texture.
pub struct Grey {
    /// Width and height in texels.
    pub size: usize,
    /// Row-major values, row 0 at the top of the image (UV v = 0).
    pub data: Vec<f32>,
}

impl Grey {
    /// The value at `(x, y)`, wrapping out-of-range coordinates to the opposite side.
    pub fn at(&self, x: i64, y: i64) -> f32 {
        let n = self.size as i64;
        self.data[(y.rem_euclid(n) * n + x.rem_euclid(n)) as usize]
    }

    /// Quantises to 8 bits, clamping to `[0, 1]` and rounding to nearest.
    pub fn to_l8(&self) -> Vec<u8> {
        self.data.iter().map(|&v| quantise(v)).collect()
    }
}

/// Rounds `[0, 1]` to the nearest of 256 levels.
pub fn quantise(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// The sampled description of a material, before derived maps are computed.
pub struct Sampled {
    /// Height field.
    pub height: Grey,
    /// Specular intensity.
    pub specular: Grey,
    /// Base colour, sRGB-encoded, row-major.
    pub colour: Vec<[f32; 3]>,
}

/// Evaluates `texel(u, v)` over a `size`×`size` grid, averaging `ss`×`ss` samples per
/// texel so thin features (cracks, chip rims) are antialiased rather than stair-stepped.
/// `(u, v)` are texture coordinates in `[0, 1)`, v growing downward.
pub fn sample(size: usize, ss: usize, texel: impl Fn(f32, f32) -> Texel) -> Sampled {
    let n = size * size;
    let mut out = Sampled {
        height: Grey {
            size,
            data: vec![0.0; n],
        },
        specular: Grey {
            size,
            data: vec![0.0; n],
        },
        colour: vec![[0.0; 3]; n],
    };
    let weight = 1.0 / (ss * ss) as f32;
    for y in 0..size {
        for x in 0..size {
            let mut acc = Texel::default();
            for sy in 0..ss {
                for sx in 0..ss {
                    let u = (x as f32 + (sx as f32 + 0.5) / ss as f32) / size as f32;
                    let v = (y as f32 + (sy as f32 + 0.5) / ss as f32) / size as f32;
                    let t = texel(u, v);
                    acc.height += t.height * weight;
                    acc.specular += t.specular * weight;
                    for c in 0..3 {
                        acc.colour[c] += t.colour[c] * weight;
                    }
                }
            }
            let i = y * size + x;
            out.height.data[i] = acc.height;
            out.specular.data[i] = acc.specular;
            out.colour[i] = acc.colour;
        }
    }
    out
}

/// Tangent-space normal map from a height field, OpenGL/glTF convention: +X red toward
/// increasing u (right), +Y green toward decreasing v (up the image), +Z blue out of the
/// surface; stored as `n · 0.5 + 0.5`.
///
/// `depth_px` is the bump strength: the relief between height 0 and 1, measured in texels,
/// so the surface is `z = depth_px · h(x, y)` in texel units. Slopes come from the Sobel
/// operator divided by 8 (that is the central difference, smoothed across the other axis)
/// on the unquantised heights, since differencing 8-bit heights would show terraces.
pub fn normal_map(height: &Grey, depth_px: f32) -> Vec<u8> {
    let n = height.size as i64;
    let mut out = Vec::with_capacity((n * n * 3) as usize);
    for y in 0..n {
        for x in 0..n {
            let h = |dx: i64, dy: i64| height.at(x + dx, y + dy);
            let dh_dx = ((h(1, -1) + 2.0 * h(1, 0) + h(1, 1))
                - (h(-1, -1) + 2.0 * h(-1, 0) + h(-1, 1)))
                / 8.0;
            // Image rows grow downward, the normal map's +Y points up.
            let dh_drow = ((h(-1, 1) + 2.0 * h(0, 1) + h(1, 1))
                - (h(-1, -1) + 2.0 * h(0, -1) + h(1, -1)))
                / 8.0;
            let dh_dup = -dh_drow;
            let v = glam::Vec3::new(-depth_px * dh_dx, -depth_px * dh_dup, 1.0).normalize();
            for c in v.to_array() {
                out.push(quantise(c * 0.5 + 0.5));
            }
        }
    }
    out
}

/// The eight directions ambient occlusion marches along, as unit steps in texels.
const AO_DIRECTIONS: [(f32, f32); 8] = [
    (1.0, 0.0),
    (-1.0, 0.0),
    (0.0, 1.0),
    (0.0, -1.0),
    (
        std::f32::consts::FRAC_1_SQRT_2,
        std::f32::consts::FRAC_1_SQRT_2,
    ),
    (
        -std::f32::consts::FRAC_1_SQRT_2,
        std::f32::consts::FRAC_1_SQRT_2,
    ),
    (
        std::f32::consts::FRAC_1_SQRT_2,
        -std::f32::consts::FRAC_1_SQRT_2,
    ),
    (
        -std::f32::consts::FRAC_1_SQRT_2,
        -std::f32::consts::FRAC_1_SQRT_2,
    ),
];

/// Ambient occlusion of a height field by horizon search, with the surface
/// `z = depth_px · h` in texel units. Along each of 8 directions, up to `radius_px` texels,
/// find the highest horizon elevation and measure it from the local tangent's elevation
/// in that direction, `θ = max(0, horizon − tangent)`; a slice then sees `cos²θ` of a
/// cosine-weighted sky and the texel's AO is the mean over the slices. Flat tops and
/// convex bevels (whose horizon is their own tangent) give exactly 1; grooves go dark.
pub fn ao_map(height: &Grey, depth_px: f32, radius_px: usize) -> Grey {
    let n = height.size;
    let mut data = vec![0.0; n * n];
    for y in 0..n as i64 {
        for x in 0..n as i64 {
            let visible: f32 = AO_DIRECTIONS
                .iter()
                .map(|&dir| {
                    let theta = slice_occlusion(height, depth_px, radius_px, (x, y), dir);
                    theta.cos().powi(2)
                })
                .sum();
            data[y as usize * n + x as usize] = visible / AO_DIRECTIONS.len() as f32;
        }
    }
    Grey { size: n, data }
}

/// The angle by which the horizon along `dir` rises above the tangent at texel `p`
/// (see [`ao_map`]); 0 where nothing rises above it.
fn slice_occlusion(
    h: &Grey,
    depth_px: f32,
    radius_px: usize,
    p: (i64, i64),
    dir: (f32, f32),
) -> f32 {
    // Rounding moves samples off the ray, so rises are divided by the distance to the
    // texel actually read (a diagonal step of 1 reads one √2 away).
    let texel_at = |s: f32| {
        let sx = (p.0 as f32 + dir.0 * s).round() as i64;
        let sy = (p.1 as f32 + dir.1 * s).round() as i64;
        let dist = (((sx - p.0).pow(2) + (sy - p.1).pow(2)) as f32).sqrt();
        (h.at(sx, sy), dist)
    };
    let h0 = h.at(p.0, p.1);
    let ((ahead, d), (behind, _)) = (texel_at(1.0), texel_at(-1.0));
    let tangent = ((ahead - behind) * depth_px / (2.0 * d)).atan();
    let mut horizon = tangent;
    for s in 1..=radius_px {
        let (hs, dist) = texel_at(s as f32);
        horizon = horizon.max(((hs - h0) * depth_px / dist).atan());
    }
    (horizon - tangent).max(0.0)
}

/// Writes an 8-bit greyscale PNG.
pub fn write_l8(path: &Path, size: usize, pixels: &[u8]) -> image::ImageResult<()> {
    image::save_buffer(
        path,
        pixels,
        size as u32,
        size as u32,
        image::ExtendedColorType::L8,
    )
}

/// Writes an 8-bit RGB PNG.
pub fn write_rgb8(path: &Path, size: usize, pixels: &[u8]) -> image::ImageResult<()> {
    image::save_buffer(
        path,
        pixels,
        size as u32,
        size as u32,
        image::ExtendedColorType::Rgb8,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ramp that rises toward the bottom of the image (increasing v).
    fn ramp_down(size: usize) -> Grey {
        let data = (0..size * size)
            .map(|i| (i / size) as f32 / size as f32)
            .collect();
        Grey { size, data }
    }

    #[test]
    fn slope_rising_toward_the_bottom_faces_up_the_image() {
        let map = normal_map(&ramp_down(16), 8.0);
        // Row 8, column 8: away from the wrap where the ramp drops back to 0.
        let i = (8 * 16 + 8) * 3;
        assert_eq!(map[i], 128, "no slope along u, so red is the 0.5 midpoint");
        assert!(
            map[i + 1] > 128,
            "the surface descends toward the top of the image, so it faces up (+Y green)"
        );
        assert!(map[i + 2] > 128, "normals point out of the surface");
    }

    #[test]
    fn flat_height_has_flat_normals_and_full_ao() {
        let flat = Grey {
            size: 8,
            data: vec![0.7; 64],
        };
        let map = normal_map(&flat, 8.0);
        assert_eq!(&map[..3], &[128, 128, 255]);
        let ao = ao_map(&flat, 8.0, 4);
        assert!(
            ao.data.iter().all(|&a| a == 1.0),
            "nothing above the horizon"
        );
    }

    #[test]
    fn a_groove_is_occluded() {
        // A one-texel-wide groove of depth 1 down column 4.
        let mut g = Grey {
            size: 8,
            data: vec![1.0; 64],
        };
        for y in 0..8 {
            g.data[y * 8 + 4] = 0.0;
        }
        let ao = ao_map(&g, 2.0, 3);
        // The groove's floor is level across it (both neighbours are tile top), so the
        // tangent is flat: horizontal slices see tanθ = 2 (cos²θ = 0.2), the two vertical
        // ones open sky, the diagonals tanθ = 2/√2 (cos²θ = 1/3): (2·0.2 + 2·1 + 4/3) / 8.
        let expected = (2.0 * 0.2 + 2.0 + 4.0 / 3.0) / 8.0;
        assert!(
            (ao.at(4, 3) - expected).abs() < 1e-5,
            "{} vs {expected}",
            ao.at(4, 3)
        );
        assert_eq!(ao.at(1, 1), 1.0);
    }

    #[test]
    fn a_convex_ridge_is_not_occluded_by_itself() {
        // A tent: heights fall off linearly from column 8 in both directions.
        let data = (0..256)
            .map(|i| 1.0 - ((i % 16) as f32 - 8.0).abs() / 16.0)
            .collect();
        let ao = ao_map(&Grey { size: 16, data }, 4.0, 3);
        assert!(
            (ao.at(5, 5) - 1.0).abs() < 1e-5,
            "a slope sees all of its sky: {}",
            ao.at(5, 5)
        );
    }
}
