//! A 2D texture read by shaders as an array (`textureLoad`), for data every pixel
//! looks up: the lights and the cluster lists.
//!
//! Why not a storage buffer: llvmpipe (the CPU adapter this project is tuned on) loads
//! a fragment shader's storage-buffer words one lane at a time, while a texel fetch is
//! one SIMD gather. Measured at 1280×720 on the default scene: reading a 96-byte light
//! from a storage buffer cost about 170 ms of scene pass per light, 24 scalar texel
//! fetches about 35 ms, and the 6 RGBA fetches used here less again. On a GPU the two
//! cost the same. A uniform array is cheaper still, but only 16 KiB bind everywhere:
//! the lights use one while they fit (`render::lights::LightBuffer`).

/// A texture of `width` texels per row and as many rows as its data needs, grown by
/// powers of two.
pub struct DataTexture {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    label: &'static str,
    format: wgpu::TextureFormat,
    width: u32,
    rows: u32,
}

impl DataTexture {
    /// Room for `rows` rows (at least one) of `width` texels of `format`.
    pub fn new(
        device: &wgpu::Device,
        label: &'static str,
        format: wgpu::TextureFormat,
        width: u32,
        rows: u32,
    ) -> Self {
        let (texture, view) = Self::create(device, label, format, (width.max(1), rows.max(1)));
        Self {
            texture,
            view,
            label,
            format,
            width: width.max(1),
            rows: rows.max(1),
        }
    }

    fn create(
        device: &wgpu::Device,
        label: &str,
        format: wgpu::TextureFormat,
        (width, rows): (u32, u32),
    ) -> (wgpu::Texture, wgpu::TextureView) {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width,
                height: rows,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        (texture, view)
    }

    /// Texels per row.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// The most rows a texture may have on this device.
    pub fn max_rows(device: &wgpu::Device) -> u32 {
        device.limits().max_texture_dimension_2d
    }

    fn texel_bytes(&self) -> usize {
        self.format.block_copy_size(None).unwrap_or(4) as usize
    }

    /// Writes `data` from the first texel on, row after row (a last partial row is
    /// written as far as it goes), growing the texture when it is too small. Data past
    /// the device's row limit is dropped; callers keep within [`DataTexture::max_rows`].
    /// Returns true when the texture was reallocated (bind groups must be rebuilt).
    pub fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8]) -> bool {
        let row_bytes = self.width as usize * self.texel_bytes();
        let needed = data.len().div_ceil(row_bytes).max(1);
        let limit = Self::max_rows(device) as usize;
        let data = &data[..data.len().min(limit * row_bytes)];
        let needed = needed.min(limit) as u32;
        let grown = needed > self.rows;
        if grown {
            self.rows = needed.next_power_of_two().min(limit as u32);
            (self.texture, self.view) =
                Self::create(device, self.label, self.format, (self.width, self.rows));
        }
        let whole = data.len() / row_bytes;
        let rest = data.len() - whole * row_bytes;
        if whole > 0 {
            self.write_rows(queue, &data[..whole * row_bytes], (0, self.width, whole));
        }
        if rest > 0 {
            let texels = (rest / self.texel_bytes()) as u32;
            if texels > 0 {
                self.write_rows(queue, &data[whole * row_bytes..], (whole, texels, 1));
            }
        }
        grown
    }

    /// Writes `rows` rows of `texels` texels from row `first`.
    fn write_rows(
        &self,
        queue: &wgpu::Queue,
        data: &[u8],
        (first, texels, rows): (usize, u32, usize),
    ) {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d {
                    x: 0,
                    y: first as u32,
                    z: 0,
                },
                aspect: wgpu::TextureAspect::All,
            },
            data,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(self.width * self.texel_bytes() as u32),
                rows_per_image: None,
            },
            wgpu::Extent3d {
                width: texels,
                height: rows as u32,
                depth_or_array_layers: 1,
            },
        );
    }

    /// The view to bind.
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }
}
