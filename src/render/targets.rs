//! The offscreen textures the scene is drawn into: HDR colour and reversed-Z depth.

/// Format of the HDR scene colour.
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Format of the depth buffer (32-bit float: reversed-Z needs the precision near 0).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// HDR colour and depth at the output size.
pub struct SceneTargets {
    /// HDR colour view (render target, then sampled by the tonemap pass).
    pub hdr: wgpu::TextureView,
    /// Depth view.
    pub depth: wgpu::TextureView,
    /// Size in pixels (≥ 1×1).
    pub size: (u32, u32),
}

impl SceneTargets {
    /// Creates both targets at `width × height`, clamped to at least 1×1.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let size = (width.max(1), height.max(1));
        let make = |label, format, usage| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d {
                        width: size.0,
                        height: size.1,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
                .create_view(&wgpu::TextureViewDescriptor::default())
        };
        Self {
            hdr: make(
                "hdr colour",
                HDR_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            ),
            depth: make(
                "depth",
                DEPTH_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            ),
            size,
        }
    }
}
