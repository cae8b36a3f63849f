//! Textures: decoding, mip chains (filtered in linear light), fallbacks, GPU upload.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

/// How a texture's bytes are to be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    /// Colour (diffuse, sky): sRGB-encoded; filtered and sampled as linear light.
    Srgb,
    /// Data (specular, height, AO): used as stored.
    Linear,
    /// Tangent-space normals: linear, re-normalized after each downsampling.
    Normal,
}

impl ColorSpace {
    /// The GPU format that decodes this space on sampling.
    pub fn format(self) -> wgpu::TextureFormat {
        match self {
            Self::Srgb => wgpu::TextureFormat::Rgba8UnormSrgb,
            Self::Linear | Self::Normal => wgpu::TextureFormat::Rgba8Unorm,
        }
    }
}

/// An RGBA8 image and its full mip chain down to 1×1.
#[derive(Clone, Debug, PartialEq)]
pub struct MipChain {
    /// Width of level 0.
    pub width: u32,
    /// Height of level 0.
    pub height: u32,
    /// Level 0 first; each level is tightly packed RGBA8.
    pub levels: Vec<Vec<u8>>,
}

/// Size of mip `level` of a `width × height` texture.
pub fn level_size(width: u32, height: u32, level: usize) -> (u32, u32) {
    ((width >> level).max(1), (height >> level).max(1))
}

/// Number of levels in a full chain down to 1×1.
pub fn level_count(width: u32, height: u32) -> usize {
    32 - width.max(height).max(1).leading_zeros() as usize
}

fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.0031308 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// One byte → the value filtering averages (linear light for sRGB colour).
fn decode_table(space: ColorSpace) -> [f32; 256] {
    std::array::from_fn(|i| {
        let v = i as f32 / 255.0;
        if space == ColorSpace::Srgb {
            srgb_to_linear(v)
        } else {
            v
        }
    })
}

fn encode(space: ColorSpace, v: f32) -> u8 {
    let v = if space == ColorSpace::Srgb {
        linear_to_srgb(v.clamp(0.0, 1.0))
    } else {
        v
    };
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// Builds every mip level of `image` with a 2×2 box filter (odd edges clamp), in linear
/// light for sRGB colour so dark and bright texels average as light does; alpha is
/// always linear; normal maps are re-normalized per level.
pub fn build_mips(image: image::RgbaImage, space: ColorSpace) -> MipChain {
    let (width, height) = image.dimensions();
    let table = decode_table(space);
    let mut levels = vec![image.into_raw()];
    for level in 1..level_count(width, height) {
        let (pw, ph) = level_size(width, height, level - 1);
        let (w, h) = level_size(width, height, level);
        let prev = &levels[level - 1];
        let mut next = vec![0u8; (w * h * 4) as usize];
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0.0f32; 4];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let sx = (2 * x + dx).min(pw - 1);
                    let sy = (2 * y + dy).min(ph - 1);
                    let i = ((sy * pw + sx) * 4) as usize;
                    for c in 0..3 {
                        sum[c] += table[prev[i + c] as usize];
                    }
                    sum[3] += prev[i + 3] as f32 / 255.0;
                }
                let mut rgb = [sum[0] * 0.25, sum[1] * 0.25, sum[2] * 0.25];
                if space == ColorSpace::Normal {
                    rgb = renormalize(rgb);
                }
                let o = ((y * w + x) * 4) as usize;
                for c in 0..3 {
                    next[o + c] = encode(space, rgb[c]);
                }
                next[o + 3] = encode(ColorSpace::Linear, sum[3] * 0.25);
            }
        }
        levels.push(next);
    }
    MipChain {
        width,
        height,
        levels,
    }
}

/// Re-normalizes an encoded normal (`n·0.5 + 0.5`); a zero average points straight out.
fn renormalize(rgb: [f32; 3]) -> [f32; 3] {
    let n = glam::Vec3::new(rgb[0], rgb[1], rgb[2]) * 2.0 - 1.0;
    let n = n.try_normalize().unwrap_or(glam::Vec3::Z);
    (n * 0.5 + 0.5).to_array()
}

/// A visible "texture missing" pattern: 8×8 magenta and black squares.
pub fn checker() -> image::RgbaImage {
    image::RgbaImage::from_fn(64, 64, |x, y| {
        if ((x / 8) + (y / 8)) % 2 == 0 {
            image::Rgba([255, 0, 255, 255])
        } else {
            image::Rgba([0, 0, 0, 255])
        }
    })
}

/// How one texture load went (for `--report`).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct TextureLoad {
    /// The file.
    pub path: String,
    /// Decode + mips, milliseconds.
    pub ms: f64,
    /// Why the fallback checker was used instead, if it was.
    pub fallback: Option<String>,
    /// Why a smaller mip level stands in for the image (larger than the GPU allows).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub downscaled: Option<String>,
}

impl MipChain {
    /// Levels to skip so that level 0 fits `max_size` on both axes (never the last).
    fn levels_over(&self, max_size: u32) -> usize {
        let max_size = max_size.max(1);
        (0..self.levels.len())
            .find(|&l| {
                let (w, h) = level_size(self.width, self.height, l);
                w <= max_size && h <= max_size
            })
            .unwrap_or(self.levels.len().saturating_sub(1))
    }

    /// Drops the top levels until level 0 fits `max_size` (the device's
    /// `max_texture_dimension_2d`): the image is downscaled by the same linear-light box
    /// filter as its mips. Returns why, when it did.
    pub fn fit(&mut self, max_size: u32) -> Option<String> {
        let skip = self.levels_over(max_size);
        if skip == 0 {
            return None;
        }
        let (w, h) = level_size(self.width, self.height, skip);
        let why = format!(
            "{}x{} is larger than the GPU allows ({max_size} px); using its {w}x{h} mip level",
            self.width, self.height
        );
        self.levels.drain(..skip);
        (self.width, self.height) = (w, h);
        Some(why)
    }
}

/// Decodes `path` (PNG or JPEG); the error names the file and the reason.
pub fn decode(path: &Path) -> Result<image::RgbaImage, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let image = image::load_from_memory(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    if image.width() == 0 || image.height() == 0 || image.width() > 16384 || image.height() > 16384
    {
        return Err(format!(
            "{}: size {}x{} is not usable",
            path.display(),
            image.width(),
            image.height()
        ));
    }
    Ok(image.to_rgba8())
}

/// Loads `path` with mips, at most `max_size` texels wide or high (larger images keep
/// the first mip level that fits, with a warning); a missing or corrupt file logs a
/// warning and gives the checker, never a panic.
pub fn load_or_fallback(path: &Path, space: ColorSpace, max_size: u32) -> (MipChain, TextureLoad) {
    let start = Instant::now();
    let (image, fallback) = match decode(path) {
        Ok(image) => (image, None),
        Err(why) => {
            log::warn!("texture {why}; using the checker fallback");
            (checker(), Some(why))
        }
    };
    let mut chain = build_mips(image, space);
    let downscaled = chain
        .fit(max_size)
        .map(|why| format!("{}: {why}", path.display()));
    if let Some(why) = &downscaled {
        log::warn!("texture {why}");
    }
    let load = TextureLoad {
        path: path.display().to_string(),
        ms: start.elapsed().as_secs_f64() * 1e3,
        fallback,
        downscaled,
    };
    (chain, load)
}

/// The checker fallback for `path`, with `why` (a load that could not even run).
pub fn fallback(path: &Path, space: ColorSpace, why: String) -> (MipChain, TextureLoad) {
    log::warn!("texture {why}; using the checker fallback");
    let load = TextureLoad {
        path: path.display().to_string(),
        ms: 0.0,
        fallback: Some(why),
        downscaled: None,
    };
    (build_mips(checker(), space), load)
}

/// Uploads a mip chain as a 2D texture and returns its view. Levels larger than the
/// device allows are left out (with a warning), so the texture is never rejected for
/// its size.
pub fn upload(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    chain: &MipChain,
    space: ColorSpace,
    label: &str,
) -> wgpu::TextureView {
    let max_size = device.limits().max_texture_dimension_2d;
    if chain.levels_over(max_size) > 0 {
        let mut fitted = chain.clone();
        if let Some(why) = fitted.fit(max_size) {
            log::warn!("texture {label}: {why}");
        }
        return upload(device, queue, &fitted, space, label);
    }
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: chain.width,
            height: chain.height,
            depth_or_array_layers: 1,
        },
        mip_level_count: chain.levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: space.format(),
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (level, data) in chain.levels.iter().enumerate() {
        let (w, h) = level_size(chain.width, chain.height, level);
        write_level(queue, &texture, level as u32, 0, w, h, data);
    }
    texture.create_view(&wgpu::TextureViewDescriptor::default())
}

/// Writes one tightly packed RGBA8 level (or cube face `layer`) of `texture`.
pub fn write_level(
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    level: u32,
    layer: u32,
    w: u32,
    h: u32,
    data: &[u8],
) {
    queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: level,
            origin: wgpu::Origin3d {
                x: 0,
                y: 0,
                z: layer,
            },
            aspect: wgpu::TextureAspect::All,
        },
        data,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(w * 4),
            rows_per_image: Some(h),
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
}

/// A 1×1 texture of one colour: the stand-in for a map a material does not have.
pub fn solid(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    rgba: [u8; 4],
    space: ColorSpace,
) -> wgpu::TextureView {
    let chain = MipChain {
        width: 1,
        height: 1,
        levels: vec![rgba.to_vec()],
    };
    upload(device, queue, &chain, space, "solid")
}

/// The trilinear, repeating sampler all material maps use; anisotropic where the
/// adapter allows it.
pub fn material_sampler(device: &wgpu::Device, anisotropic: bool) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("material sampler"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        address_mode_w: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        mipmap_filter: wgpu::MipmapFilterMode::Linear,
        anisotropy_clamp: if anisotropic { 16 } else { 1 },
        ..Default::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noise(w: u32, h: u32) -> image::RgbaImage {
        image::RgbaImage::from_fn(w, h, |x, y| {
            let v = (x.wrapping_mul(73) ^ y.wrapping_mul(151)).wrapping_mul(2_654_435_761) >> 24;
            image::Rgba([v as u8, (255 - v) as u8, (v / 2) as u8, 255])
        })
    }

    fn mean_linear(data: &[u8], space: ColorSpace) -> [f64; 3] {
        let table = decode_table(space);
        let n = (data.len() / 4) as f64;
        let mut m = [0.0; 3];
        for px in data.chunks(4) {
            for c in 0..3 {
                m[c] += table[px[c] as usize] as f64 / n;
            }
        }
        m
    }

    #[test]
    fn chain_sizes_go_down_to_one_including_odd_sizes() {
        let chain = build_mips(noise(64, 16), ColorSpace::Linear);
        let sizes: Vec<_> = (0..chain.levels.len())
            .map(|l| level_size(64, 16, l))
            .collect();
        assert_eq!(
            sizes,
            vec![(64, 16), (32, 8), (16, 4), (8, 2), (4, 1), (2, 1), (1, 1)]
        );
        for (l, data) in chain.levels.iter().enumerate() {
            let (w, h) = sizes[l];
            assert_eq!(data.len(), (w * h * 4) as usize, "level {l}");
        }
        assert_eq!(
            build_mips(noise(5, 3), ColorSpace::Srgb).levels.len(),
            3,
            "5×3 → 2×1 → 1×1"
        );
        assert_eq!(level_count(1, 1), 1);
    }

    #[test]
    fn average_colour_is_preserved_per_level_in_linear_light() {
        for space in [ColorSpace::Srgb, ColorSpace::Linear] {
            let chain = build_mips(noise(64, 64), space);
            let base = mean_linear(&chain.levels[0], space);
            for (l, data) in chain.levels.iter().enumerate() {
                let m = mean_linear(data, space);
                for c in 0..3 {
                    // Each level re-quantizes to 8 bits: allow a couple of steps.
                    assert!(
                        (m[c] - base[c]).abs() < 0.01,
                        "{space:?} level {l} channel {c}: {} vs {}",
                        m[c],
                        base[c]
                    );
                }
            }
        }
    }

    #[test]
    fn srgb_averages_light_not_bytes() {
        // Black and white texels: the linear-light average is 0.5, i.e. sRGB byte 188,
        // not the naive byte average 128 (which is far too dark).
        let image = image::RgbaImage::from_fn(2, 1, |x, _| {
            let v = if x == 0 { 0 } else { 255 };
            image::Rgba([v, v, v, 255])
        });
        let srgb = build_mips(image.clone(), ColorSpace::Srgb);
        assert_eq!(srgb.levels[1][0], 188);
        let linear = build_mips(image, ColorSpace::Linear);
        assert_eq!(linear.levels[1][0], 128);
    }

    #[test]
    fn normal_mips_stay_unit_length() {
        let image = image::RgbaImage::from_fn(2, 1, |x, _| {
            // +X and +Y tilted normals average to a shorter vector; it must be renormalized.
            if x == 0 {
                image::Rgba([255, 128, 128, 255])
            } else {
                image::Rgba([128, 255, 128, 255])
            }
        });
        let chain = build_mips(image, ColorSpace::Normal);
        let px = &chain.levels[1];
        let n = glam::Vec3::new(px[0] as f32, px[1] as f32, px[2] as f32) / 255.0 * 2.0 - 1.0;
        assert!((n.length() - 1.0).abs() < 0.02, "{n}");
    }

    #[test]
    fn missing_and_truncated_files_fall_back_to_the_checker() {
        let (chain, load) =
            load_or_fallback(Path::new("/nonexistent/tile.png"), ColorSpace::Srgb, 8192);
        assert!(
            load.fallback
                .as_deref()
                .is_some_and(|w| w.contains("tile.png")),
            "{load:?}"
        );
        assert_eq!((chain.width, chain.height), (64, 64));
        let scratch = tempfile::tempdir().unwrap();
        let dir = scratch.path();
        let good = dir.join("good.png");
        noise(16, 16).save(&good).unwrap();
        let bytes = std::fs::read(&good).unwrap();
        let cut = dir.join("cut.png");
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        let (_, load) = load_or_fallback(&cut, ColorSpace::Linear, 8192);
        assert!(
            load.fallback.is_some(),
            "truncated PNG is rejected: {load:?}"
        );
        let (chain, load) = load_or_fallback(&good, ColorSpace::Linear, 8192);
        assert_eq!((chain.width, load.fallback), (16, None));
    }

    #[test]
    fn an_image_over_the_limit_keeps_the_first_mip_level_that_fits() {
        // A 256×64 image on a device limited to 64 px stands in for 16384² on 8192.
        let full = build_mips(noise(256, 64), ColorSpace::Srgb);
        let mut chain = full.clone();
        let why = chain.fit(64).expect("too wide: downscaled");
        assert!(why.contains("256x64") && why.contains("64x16"), "{why}");
        assert_eq!((chain.width, chain.height), (64, 16));
        assert_eq!(
            chain.levels,
            full.levels[2..],
            "the box-filtered mips, not a resample"
        );
        assert_eq!(chain.fit(64), None, "fits now: unchanged");
        let mut tiny = build_mips(noise(3, 1), ColorSpace::Linear);
        assert_eq!(tiny.fit(1).map(|_| (tiny.width, tiny.height)), Some((1, 1)));

        let scratch = tempfile::tempdir().unwrap();
        let path = scratch.path().join("wide.png");
        noise(256, 64).save(&path).unwrap();
        let (chain, load) = load_or_fallback(&path, ColorSpace::Srgb, 64);
        assert_eq!((chain.width, chain.height), (64, 16));
        assert_eq!(
            load.fallback, None,
            "downscaled, not replaced by the checker"
        );
        assert!(load.downscaled.is_some_and(|w| w.contains("wide.png")));
    }

    #[test]
    fn srgb_transfer_round_trips() {
        for i in 0..=255u8 {
            let v = i as f32 / 255.0;
            assert_eq!(encode(ColorSpace::Srgb, srgb_to_linear(v)), i);
        }
        assert!(
            (srgb_to_linear(0.5) - 0.214).abs() < 1e-3,
            "sRGB mid-grey is 21 % light"
        );
    }
}
