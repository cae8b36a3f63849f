//! An offscreen output texture and its read-back to an RGBA8 image.

/// Format of offscreen output: sRGB, like a window surface (the passes draw through
/// its plain view and encode themselves, see `Output`).
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// An output texture that can be copied back to the CPU.
pub struct OffscreenTarget {
    texture: wgpu::Texture,
    /// Views to render into.
    pub output: super::Output,
    readback: wgpu::Buffer,
    padded_row: u32,
    /// Size in pixels.
    pub size: (u32, u32),
}

impl OffscreenTarget {
    /// Creates a `width × height` target (clamped to ≥ 1×1).
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        Self::with_format(device, width, height, OFFSCREEN_FORMAT)
    }

    /// [`OffscreenTarget::new`] in `format`, an RGBA8 format with or without sRGB:
    /// what a window on a driver without surface view formats draws into.
    pub fn with_format(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
    ) -> Self {
        let size = (width.max(1), height.max(1));
        let plain = format.remove_srgb_suffix();
        let view_formats: &[wgpu::TextureFormat] = if plain == format { &[] } else { &[plain] };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen output"),
            size: wgpu::Extent3d {
                width: size.0,
                height: size.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats,
        });
        let output = super::Output::of(&texture);
        let padded_row = (size.0 * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("offscreen readback"),
            size: padded_row as u64 * size.1 as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Self {
            texture,
            output,
            readback,
            padded_row,
            size,
        }
    }

    /// Copies the texture back and returns it as an RGBA8 (sRGB-encoded) image.
    pub fn read(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Result<image::RgbaImage, String> {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.size.1),
                },
            },
            wgpu::Extent3d {
                width: self.size.0,
                height: self.size.1,
                depth_or_array_layers: 1,
            },
        );
        queue.submit([encoder.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        self.readback
            .map_async(wgpu::MapMode::Read, .., move |r| drop(tx.send(r)));
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| format!("GPU poll failed: {e}"))?;
        rx.recv()
            .map_err(|e| format!("readback never completed: {e}"))?
            .map_err(|e| format!("readback failed: {e}"))?;
        let pixels = {
            let view = self
                .readback
                .get_mapped_range(..)
                .map_err(|e| format!("readback mapping: {e:?}"))?;
            let row = (self.size.0 * 4) as usize;
            let mut pixels = Vec::with_capacity(row * self.size.1 as usize);
            for chunk in view.chunks(self.padded_row as usize) {
                pixels.extend_from_slice(&chunk[..row]);
            }
            pixels
        };
        self.readback.unmap();
        image::RgbaImage::from_raw(self.size.0, self.size.1, pixels)
            .ok_or_else(|| "readback has the wrong size".to_string())
    }
}

/// Uploads RGB pixels (row-major, alpha 1) into an `Rgba16Float` texture of their size.
pub fn write_hdr(queue: &wgpu::Queue, texture: &wgpu::Texture, pixels: &[[f32; 3]]) {
    let (w, h) = (texture.width(), texture.height());
    let bytes: Vec<u8> = pixels
        .iter()
        .take((w * h) as usize)
        .flat_map(|p| [p[0], p[1], p[2], 1.0])
        .flat_map(|v| half::f16::from_f32(v).to_le_bytes())
        .collect();
    queue.write_texture(
        texture.as_image_copy(),
        &bytes,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(w * 8),
            rows_per_image: Some(h),
        },
        texture.size(),
    );
}

/// Reads an `Rgba16Float` texture back as RGB pixels, row-major.
pub fn read_hdr(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<Vec<[f32; 3]>, String> {
    Ok(read_rgba16f(device, queue, texture)?
        .into_iter()
        .map(|p| [p[0], p[1], p[2]])
        .collect())
}

/// Reads an `Rgba16Float` texture back as RGBA pixels, row-major.
pub fn read_rgba16f(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<Vec<[f32; 4]>, String> {
    if texture.format() != wgpu::TextureFormat::Rgba16Float {
        return Err(format!(
            "read_hdr needs Rgba16Float, not {:?}",
            texture.format()
        ));
    }
    let bytes = read_texels(device, queue, texture, 8, wgpu::TextureAspect::All)?;
    Ok(bytes
        .chunks_exact(8)
        .map(|px| {
            let c = |i: usize| half::f16::from_le_bytes([px[i], px[i + 1]]).to_f32();
            [c(0), c(2), c(4), c(6)]
        })
        .collect())
}

/// Reads a `Depth32Float` texture (layer 0) back as depths, row-major.
pub fn read_depth(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
) -> Result<Vec<f32>, String> {
    if texture.format() != wgpu::TextureFormat::Depth32Float {
        return Err(format!(
            "read_depth needs Depth32Float, not {:?}",
            texture.format()
        ));
    }
    let bytes = read_texels(device, queue, texture, 4, wgpu::TextureAspect::DepthOnly)?;
    Ok(bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

/// Copies layer 0 of `texture` to the CPU: `texel` bytes per texel, rows packed tight.
fn read_texels(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &wgpu::Texture,
    texel: u32,
    aspect: wgpu::TextureAspect,
) -> Result<Vec<u8>, String> {
    let (w, h) = (texture.width(), texture.height());
    let row = (w * texel).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("texture readback"),
        size: u64::from(row) * u64::from(h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| drop(tx.send(r)));
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| format!("GPU poll failed: {e}"))?;
    rx.recv()
        .map_err(|e| format!("readback never completed: {e}"))?
        .map_err(|e| format!("readback failed: {e}"))?;
    let view = buffer
        .get_mapped_range(..)
        .map_err(|e| format!("readback mapping: {e:?}"))?;
    let mut bytes = Vec::with_capacity((w * h * texel) as usize);
    for line in view.chunks(row as usize) {
        bytes.extend_from_slice(&line[..(w * texel) as usize]);
    }
    Ok(bytes)
}
