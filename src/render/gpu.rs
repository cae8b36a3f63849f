//! Instance, adapter and device setup, and the window surface wrapper.

use std::fmt;

/// Why no GPU could be used; the message says how to get one.
#[derive(Debug, Clone, PartialEq)]
pub enum GpuError {
    /// No adapter matched.
    NoAdapter(String),
    /// The adapter refused to create a device.
    Device(String),
    /// The window surface could not be created.
    Surface(String),
}

impl fmt::Display for GpuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoAdapter(why) => write!(
                f,
                "no GPU adapter found ({why}).\n  Install a GPU driver, or Mesa's CPU \
                 rasterizer: apt-get install mesa-vulkan-drivers"
            ),
            Self::Device(why) => write!(f, "the GPU adapter could not create a device: {why}"),
            Self::Surface(why) => write!(f, "cannot create a window surface: {why}"),
        }
    }
}

impl std::error::Error for GpuError {}

/// The wgpu objects every pass needs.
pub struct Gpu {
    /// The instance (needed to create surfaces).
    pub instance: wgpu::Instance,
    /// The chosen adapter.
    pub adapter: wgpu::Adapter,
    /// The logical device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

impl Gpu {
    /// An instance configured from the environment (`WGPU_BACKEND` etc.).
    pub fn create_instance() -> wgpu::Instance {
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
    }

    /// Picks an adapter (able to present to `surface` if given) and opens a device.
    pub fn new(
        instance: wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Self, GpuError> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            apply_limit_buckets: false,
        }))
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let limits = wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits());
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("vidda device"),
            // Timestamps give the per-pass GPU times where the adapter has them.
            required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
            required_limits: limits,
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| GpuError::Device(e.to_string()))?;
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
        })
    }

    /// A device for offscreen rendering.
    pub fn headless() -> Result<Self, GpuError> {
        Self::new(Self::create_instance(), None)
    }

    /// Adapter name and backend, for reports.
    pub fn adapter_summary(&self) -> (String, String) {
        let info = self.adapter.get_info();
        (info.name, format!("{:?}", info.backend))
    }
}

/// Result of asking the surface for a frame.
pub enum Acquired {
    /// Draw into this texture and present it.
    Frame(wgpu::SurfaceTexture),
    /// Skip this frame (minimized, occluded, timed out or reconfigured).
    Skip,
}

/// Owns the window surface and its configuration; nothing else touches them.
pub struct SurfaceTarget {
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    /// False while the window is 0×0 (minimized): there is nothing to draw to.
    visible: bool,
    /// Set when a frame came back suboptimal: reconfigure before the next acquire
    /// (not while its texture is still held).
    stale: bool,
}

impl SurfaceTarget {
    /// Configures `surface` for `gpu` at `width × height` (clamped to ≥ 1).
    pub fn new(
        surface: wgpu::Surface<'static>,
        gpu: &Gpu,
        width: u32,
        height: u32,
    ) -> Result<Self, GpuError> {
        let mut config = surface
            .get_default_config(&gpu.adapter, width.max(1), height.max(1))
            .ok_or_else(|| GpuError::Surface("adapter cannot present to it".into()))?;
        let caps = surface.get_capabilities(&gpu.adapter);
        // Prefer an sRGB format so the hardware encodes; otherwise the tonemap pass does.
        if let Some(srgb) = caps.formats.iter().find(|f| f.is_srgb()) {
            config.format = *srgb;
        }
        config.present_mode = wgpu::PresentMode::AutoVsync;
        // egui draws through a view without sRGB encoding (see `Output`).
        let plain = config.format.remove_srgb_suffix();
        if plain != config.format {
            config.view_formats = vec![plain];
        }
        let mut target = Self {
            surface,
            config,
            visible: width > 0 && height > 0,
            stale: false,
        };
        target.configure(&gpu.device);
        Ok(target)
    }

    fn configure(&mut self, device: &wgpu::Device) {
        if self.visible {
            self.surface.configure(device, &self.config);
        }
    }

    /// The surface's texture format.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.config.format
    }

    /// Current size in pixels (≥ 1×1).
    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// Follows a window resize; a 0×0 size (minimized) pauses drawing.
    pub fn resize(&mut self, device: &wgpu::Device, width: u32, height: u32) {
        self.visible = width > 0 && height > 0;
        self.config.width = width.max(1);
        self.config.height = height.max(1);
        self.configure(device);
    }

    /// The next frame, reconfiguring and skipping on `Lost`/`Outdated`.
    pub fn acquire(&mut self, device: &wgpu::Device) -> Acquired {
        if !self.visible {
            return Acquired::Skip;
        }
        if std::mem::take(&mut self.stale) {
            self.configure(device);
        }
        match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(frame) => Acquired::Frame(frame),
            wgpu::CurrentSurfaceTexture::Suboptimal(frame) => {
                // Draw this one; the next acquire gets a matching configuration.
                self.stale = true;
                Acquired::Frame(frame)
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.configure(device);
                Acquired::Skip
            }
            wgpu::CurrentSurfaceTexture::Timeout
            | wgpu::CurrentSurfaceTexture::Occluded
            | wgpu::CurrentSurfaceTexture::Validation => Acquired::Skip,
        }
    }
}
