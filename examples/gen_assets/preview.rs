//! Check images for a person to look at (not assets): the skybox as a cross, to inspect
//! the seams, and each material lit from the top of the image and repeated 2×2, to check
//! the normal map's direction and the texture's seamlessness.

use std::path::Path;

use glam::Vec3;

use crate::maps::write_rgb8;

/// Writes the six faces (`size`² RGB8 each, in [`crate::sky::FACES`] order) as a
/// horizontal cross: +Y above, then −X, +Z, +X, −Z in a row, −Y below; with the cube-map
/// convention each face's edges meet its neighbours' in this layout, black elsewhere.
pub fn write_cross(path: &Path, faces: &[Vec<u8>], size: usize) -> image::ImageResult<()> {
    let (w, h) = (4 * size, 3 * size);
    let mut out = vec![0u8; w * h * 3];
    // (face index, column, row) in units of faces.
    let layout = [
        (2, 1, 0),
        (1, 0, 1),
        (4, 1, 1),
        (0, 2, 1),
        (5, 3, 1),
        (3, 1, 2),
    ];
    for (face, col, row) in layout {
        for y in 0..size {
            let src = &faces[face][y * size * 3..(y + 1) * size * 3];
            let dst = ((row * size + y) * w + col * size) * 3;
            out[dst..dst + size * 3].copy_from_slice(src);
        }
    }
    image::save_buffer(
        path,
        &out,
        w as u32,
        h as u32,
        image::ExtendedColorType::Rgb8,
    )
}

/// Writes the material lit by a light from the top of the image (tangent space
/// `(0, 0.6, 0.8)`), repeated 2×2: slopes facing up the image must come out bright, and
/// no seam may show where the copies meet.
pub fn write_lit(
    path: &Path,
    diffuse: &[u8],
    normal: &[u8],
    size: usize,
) -> image::ImageResult<()> {
    let light = Vec3::new(0.0, 0.6, 0.8);
    let lit: Vec<[u8; 3]> = (0..size * size)
        .map(|i| {
            let n = Vec3::from_array([0, 1, 2].map(|k| normal[i * 3 + k] as f32 / 127.5 - 1.0));
            let shade = 0.15 + 0.85 * n.normalize().dot(light).max(0.0) / light.z;
            [0, 1, 2].map(|k| (diffuse[i * 3 + k] as f32 * shade).min(255.0) as u8)
        })
        .collect();
    let w = 2 * size;
    let mut out = vec![0u8; w * w * 3];
    for y in 0..w {
        for x in 0..w {
            let px = lit[(y % size) * size + x % size];
            out[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&px);
        }
    }
    write_rgb8(path, w, &out)
}
