//! Instance, adapter and device setup, the device's error reports, and the window
//! surface wrapper.

use std::fmt;
use std::sync::{Arc, Mutex, PoisonError};

/// Why no GPU could be used, or why it stopped; the message says what to do.
#[derive(Debug, Clone, PartialEq)]
pub enum GpuError {
    /// No adapter matched.
    NoAdapter(String),
    /// The adapter refused to create a device.
    Device(String),
    /// The window surface could not be created or configured.
    Surface(String),
    /// The device was lost: a driver reset, a removed GPU, or `Device::destroy`.
    Lost(String),
    /// wgpu rejected a call (validation or out of memory): a bug in vidda, or an
    /// adapter that cannot run one of its passes.
    Rejected(String),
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
            Self::Surface(why) => write!(f, "cannot use the window surface: {why}"),
            Self::Lost(why) => write!(
                f,
                "the GPU device was lost ({why}).\n  The driver may have reset or the GPU \
                 was removed; start vidda again"
            ),
            Self::Rejected(why) => write!(
                f,
                "the GPU rejected vidda's work: {why}\n  Where the adapter lacks what a \
                 pass needs, another backend may have it: WGPU_BACKEND=vulkan or gl"
            ),
        }
    }
}

impl std::error::Error for GpuError {}

/// How many uncaptured errors are logged one by one before they are only counted
/// (a broken pipeline fails again every frame).
const LOGGED_ERRORS: u64 = 8;

#[derive(Debug, Default)]
struct Reports {
    /// Why the device was lost, once it was.
    lost: Option<String>,
    /// The first uncaptured error not yet taken by [`GpuErrors::check`].
    pending: Option<String>,
    /// Uncaptured errors so far.
    count: u64,
}

/// What the device reported outside any error scope: errors wgpu would otherwise
/// turn into panics, and device loss. Shared with wgpu's callbacks.
#[derive(Clone, Debug, Default)]
pub struct GpuErrors(Arc<Mutex<Reports>>);

impl GpuErrors {
    /// Routes `device`'s uncaptured errors and its loss here instead of a panic.
    pub fn watch(device: &wgpu::Device) -> Self {
        let errors = Self::default();
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| sink.report(&e.to_string())));
        let sink = errors.clone();
        device.set_device_lost_callback(move |reason, message| sink.lose(reason, &message));
        errors
    }

    fn reports(&self) -> std::sync::MutexGuard<'_, Reports> {
        // A panic elsewhere while holding the lock leaves plain data: keep using it.
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Records an uncaptured error; the first few are logged in full.
    pub fn report(&self, message: &str) {
        let message = message.trim().to_string();
        let mut reports = self.reports();
        reports.count += 1;
        if reports.count <= LOGGED_ERRORS {
            log::error!("GPU error: {message}");
        } else if reports.count == LOGGED_ERRORS + 1 {
            log::error!("more GPU errors follow; they are counted, not logged");
        }
        reports.pending.get_or_insert(message);
    }

    fn lose(&self, reason: wgpu::DeviceLostReason, message: &str) {
        let why = match (reason, message.trim()) {
            (wgpu::DeviceLostReason::Destroyed, "") => "destroyed".to_string(),
            (wgpu::DeviceLostReason::Destroyed, m) => format!("destroyed: {m}"),
            (_, "") => "no reason given".to_string(),
            (_, m) => m.to_string(),
        };
        log::error!("GPU device lost: {why}");
        self.reports().lost.get_or_insert(why);
    }

    /// Whether the device was lost.
    pub fn is_lost(&self) -> bool {
        self.reports().lost.is_some()
    }

    /// Uncaptured errors reported so far.
    pub fn count(&self) -> u64 {
        self.reports().count
    }

    /// `Err` once the device is lost, or with the first error since the last check.
    pub fn check(&self) -> Result<(), GpuError> {
        let mut reports = self.reports();
        if let Some(why) = &reports.lost {
            return Err(GpuError::Lost(why.clone()));
        }
        reports
            .pending
            .take()
            .map_or(Ok(()), |e| Err(GpuError::Rejected(e)))
    }
}

/// Variables the Vulkan loader must see before vidda creates an instance, for
/// [`std::env::set_var`] at start-up; `get` reads the environment.
///
/// Mesa's device-select layer (an implicit layer, on by default) decides which GPU
/// drives the desktop by connecting to Wayland and X on every
/// `vkEnumeratePhysicalDevices` whenever the instance enables their surface extensions,
/// and wgpu enables every one the loader offers (wgpu 30 has no switch for it). Where
/// no Wayland session runs, libwayland prints "error: XDG_RUNTIME_DIR is invalid or
/// not set in the environment." once per call (twice per run), and a headless render
/// talks to displays it never draws to. wgpu orders adapters itself (power preference,
/// and for the window, the surface), so the layer is switched off with its documented
/// `NODEVICE_SELECT=1` — unless the user steers it (`MESA_VK_DEVICE_SELECT`,
/// `DRI_PRIME`) or set `NODEVICE_SELECT` already.
pub fn loader_environment(
    get: impl Fn(&str) -> Option<std::ffi::OsString>,
) -> Vec<(&'static str, &'static str)> {
    let steered = ["MESA_VK_DEVICE_SELECT", "DRI_PRIME", "NODEVICE_SELECT"]
        .iter()
        .any(|key| get(key).is_some());
    if steered {
        Vec::new()
    } else {
        vec![("NODEVICE_SELECT", "1")]
    }
}

/// Applies [`loader_environment`] once per process, before its first instance.
///
/// The binary does so first thing in `main`, so this finds `NODEVICE_SELECT` set and
/// changes nothing there. It is for the processes that never run vidda's `main` — the
/// test harnesses, whose GPU tests (through [`Gpu::headless`]) otherwise print
/// libwayland's "XDG_RUNTIME_DIR is invalid" line twice each — and for other programs
/// using the library. A variable the user set, or a device choice they steer, is never
/// overridden.
pub fn quiet_vulkan_loader() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for (key, value) in loader_environment(|key| std::env::var_os(key)) {
            // SAFETY: `set_var` races only with a read of the environment on another
            // thread outside Rust's environment lock, i.e. from C. In vidda's processes
            // the C code that reads it is the Vulkan loader and its drivers, and they
            // first run inside an instance, which every thread creates through
            // `Gpu::create_instance` and so after this `call_once` has returned.
            unsafe { std::env::set_var(key, value) };
        }
    });
}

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
    /// Errors and loss the device reported outside error scopes.
    pub errors: GpuErrors,
}

impl Gpu {
    /// Waits for everything submitted, then reports device loss or rejected work with
    /// what wgpu said: how every offscreen frame ends, so none goes on after an error.
    pub fn wait_idle(&self) -> Result<(), GpuError> {
        let polled = self.device.poll(wgpu::PollType::wait_indefinitely());
        self.errors.check()?;
        polled
            .map(|_| ())
            .map_err(|e| GpuError::Device(e.to_string()))
    }

    /// An instance configured from the environment (`WGPU_BACKEND` etc.), the Vulkan
    /// loader quieted first (see [`quiet_vulkan_loader`]).
    pub fn create_instance() -> wgpu::Instance {
        quiet_vulkan_loader();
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
        // Before anything else runs on the device: wgpu's default handler panics.
        let errors = GpuErrors::watch(&device);
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            errors,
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

    /// Runs `f` inside validation, out-of-memory and internal error scopes: what wgpu
    /// rejects in it comes back as [`GpuError::Rejected`] naming `what`, never a panic.
    pub fn scoped<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T, GpuError> {
        scoped(&self.device, what, f)
    }
}

/// [`Gpu::scoped`] for a bare device.
pub fn scoped<T>(device: &wgpu::Device, what: &str, f: impl FnOnce() -> T) -> Result<T, GpuError> {
    match scoped_with(device, what, f) {
        (value, None) => Ok(value),
        (_, Some(e)) => Err(e),
    }
}

/// Runs `f` inside error scopes and returns its value together with what wgpu
/// rejected in it (for calls whose value says "failed" by itself).
fn scoped_with<T>(
    device: &wgpu::Device,
    what: &str,
    f: impl FnOnce() -> T,
) -> (T, Option<GpuError>) {
    let internal = device.push_error_scope(wgpu::ErrorFilter::Internal);
    let memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let value = f();
    // Popped innermost first, as scopes nest; native wgpu resolves them at once.
    let invalid = pollster::block_on(validation.pop());
    let oom = pollster::block_on(memory.pop());
    let failed = pollster::block_on(internal.pop());
    let error = invalid
        .or(oom)
        .or(failed)
        .map(|e| GpuError::Rejected(format!("{what}: {}", e.to_string().trim())));
    (value, error)
}

/// Result of asking the surface for a frame.
pub enum Acquired {
    /// Draw into this texture and present it.
    Frame(wgpu::SurfaceTexture),
    /// Skip this frame (minimized, occluded, timed out or reconfigured).
    Skip,
    /// The surface cannot be drawn to any more (its window was destroyed, or it
    /// keeps failing): recreate it or stop.
    Lost(GpuError),
}

/// Consecutive frames whose acquire failed validation before the surface counts as
/// lost (two seconds at 60 fps: long enough for a resize storm to settle).
pub const MAX_FAILED_ACQUIRES: u32 = 120;

/// What to do about one more failed acquire.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// The first of a run: log it.
    Log,
    /// Already logged: stay quiet, try again.
    Quiet,
    /// [`MAX_FAILED_ACQUIRES`] in a row: give up.
    GiveUp,
}

/// Consecutive failed acquires: the first is logged, a long run ends drawing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FailureStreak(u32);

impl FailureStreak {
    /// One more failure.
    pub fn fail(&mut self) -> Failure {
        self.0 = self.0.saturating_add(1);
        match self.0 {
            1 => Failure::Log,
            n if n >= MAX_FAILED_ACQUIRES => Failure::GiveUp,
            _ => Failure::Quiet,
        }
    }

    /// A frame came through: the run is over (and says how long it was).
    pub fn succeed(&mut self) -> u32 {
        std::mem::take(&mut self.0)
    }
}

/// The surface format and its view formats, from the formats the surface offers
/// (`default` is wgpu's pick) and whether views may reinterpret it.
///
/// The passes draw through a plain view and encode sRGB themselves (see `Output`). An
/// sRGB format with a plain view still tells the compositor what the bytes are; where
/// views cannot change the format (some GL and older drivers), the plain format is
/// configured directly: the same bytes reach the screen.
pub fn surface_formats(
    offered: &[wgpu::TextureFormat],
    default: wgpu::TextureFormat,
    view_formats_ok: bool,
) -> (wgpu::TextureFormat, Vec<wgpu::TextureFormat>) {
    let format = offered
        .iter()
        .copied()
        .find(|f| f.is_srgb())
        .unwrap_or(default);
    let plain = format.remove_srgb_suffix();
    if plain == format {
        (format, Vec::new())
    } else if view_formats_ok || !offered.contains(&plain) {
        // Without the plain format on offer, configuring the view is the only way; a
        // driver that refuses says so in a clear error.
        (format, vec![plain])
    } else {
        (plain, Vec::new())
    }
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
    /// Largest width or height the device can draw (a window may be larger).
    max_size: u32,
    failures: FailureStreak,
}

impl SurfaceTarget {
    /// Configures `surface` for `gpu` at `width × height` (clamped to ≥ 1 and to the
    /// device's texture limit).
    pub fn new(
        surface: wgpu::Surface<'static>,
        gpu: &Gpu,
        width: u32,
        height: u32,
    ) -> Result<Self, GpuError> {
        let max_size = gpu.device.limits().max_texture_dimension_2d.max(1);
        let mut config = surface
            .get_default_config(
                &gpu.adapter,
                width.clamp(1, max_size),
                height.clamp(1, max_size),
            )
            .ok_or_else(|| GpuError::Surface("adapter cannot present to it".into()))?;
        let caps = surface.get_capabilities(&gpu.adapter);
        let view_formats_ok = gpu
            .adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::SURFACE_VIEW_FORMATS);
        (config.format, config.view_formats) =
            surface_formats(&caps.formats, config.format, view_formats_ok);
        config.present_mode = wgpu::PresentMode::AutoVsync;
        let mut target = Self {
            surface,
            config,
            visible: width > 0 && height > 0,
            stale: false,
            max_size,
            failures: FailureStreak::default(),
        };
        target.configure(&gpu.device)?;
        Ok(target)
    }

    /// Configures the surface; what wgpu rejects (a window destroyed from outside:
    /// "Surface does not support the adapter's queue family") comes back as an error.
    fn configure(&mut self, device: &wgpu::Device) -> Result<(), GpuError> {
        if !self.visible {
            return Ok(());
        }
        scoped(device, "configuring the window surface", || {
            self.surface.configure(device, &self.config)
        })
        .map_err(|e| GpuError::Surface(e.to_string()))
    }

    /// The surface's texture format.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.config.format
    }

    /// Current size in pixels (≥ 1×1, at most the device's texture limit).
    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// Whether there is anything to draw to (false while the window is 0×0).
    pub fn visible(&self) -> bool {
        self.visible
    }

    /// Follows a window resize; a 0×0 size (minimized) pauses drawing. A size beyond
    /// the device's limit is clamped to it (the compositor scales the frame).
    pub fn resize(
        &mut self,
        device: &wgpu::Device,
        width: u32,
        height: u32,
    ) -> Result<(), GpuError> {
        self.visible = width > 0 && height > 0;
        if width > self.max_size || height > self.max_size {
            log::warn!(
                "window {width}x{height} is larger than the GPU can draw ({} px); drawing \
                 at most {0}x{0} and letting the window system scale it",
                self.max_size
            );
        }
        self.config.width = width.clamp(1, self.max_size);
        self.config.height = height.clamp(1, self.max_size);
        self.configure(device)
    }

    /// The next frame, reconfiguring and skipping on `Outdated`; repeated validation
    /// failures are logged once and end in [`Acquired::Lost`].
    pub fn acquire(&mut self, device: &wgpu::Device) -> Acquired {
        if !self.visible {
            return Acquired::Skip;
        }
        if std::mem::take(&mut self.stale)
            && let Err(e) = self.configure(device)
        {
            return Acquired::Lost(e);
        }
        let (current, error) = scoped_with(device, "acquiring a frame", || {
            self.surface.get_current_texture()
        });
        match current {
            wgpu::CurrentSurfaceTexture::Success(frame) => {
                self.recovered();
                Acquired::Frame(frame)
            }
            wgpu::CurrentSurfaceTexture::Suboptimal(frame) => {
                // Draw this one; the next acquire gets a matching configuration.
                self.recovered();
                self.stale = true;
                Acquired::Frame(frame)
            }
            wgpu::CurrentSurfaceTexture::Outdated => match self.configure(device) {
                Ok(()) => Acquired::Skip,
                Err(e) => Acquired::Lost(e),
            },
            wgpu::CurrentSurfaceTexture::Lost => {
                Acquired::Lost(GpuError::Surface("the window surface was lost".into()))
            }
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                Acquired::Skip
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                let why = error.map_or_else(|| "no details".to_string(), |e| e.to_string());
                match self.failures.fail() {
                    Failure::Log => log::warn!("{why}; skipping frames and reconfiguring"),
                    Failure::Quiet => {}
                    Failure::GiveUp => {
                        return Acquired::Lost(GpuError::Surface(format!(
                            "{MAX_FAILED_ACQUIRES} frames in a row failed: {why}"
                        )));
                    }
                }
                match self.configure(device) {
                    Ok(()) => Acquired::Skip,
                    Err(e) => Acquired::Lost(e),
                }
            }
        }
    }

    fn recovered(&mut self) {
        let failed = self.failures.succeed();
        if failed > 0 {
            log::info!("the window surface works again after {failed} skipped frames");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_view_formats_the_plain_format_is_configured_directly() {
        use wgpu::TextureFormat::{Bgra8Unorm, Bgra8UnormSrgb, Rgba16Float};
        let offered = [Rgba16Float, Bgra8Unorm, Bgra8UnormSrgb];
        assert_eq!(
            surface_formats(&offered, Bgra8Unorm, true),
            (Bgra8UnormSrgb, vec![Bgra8Unorm]),
            "sRGB for the compositor, drawn through a plain view"
        );
        assert_eq!(
            surface_formats(&offered, Bgra8UnormSrgb, false),
            (Bgra8Unorm, vec![]),
            "no view formats: the plain format itself, never a float one"
        );
        assert_eq!(
            surface_formats(&[Bgra8Unorm], Bgra8Unorm, false),
            (Bgra8Unorm, vec![])
        );
        assert_eq!(
            surface_formats(&[Bgra8UnormSrgb], Bgra8UnormSrgb, false),
            (Bgra8UnormSrgb, vec![Bgra8Unorm]),
            "no plain format offered: the view is the only way"
        );
    }

    #[test]
    fn the_device_select_layer_is_off_unless_the_user_steers_it() {
        assert_eq!(loader_environment(|_| None), [("NODEVICE_SELECT", "1")]);
        for key in ["MESA_VK_DEVICE_SELECT", "DRI_PRIME", "NODEVICE_SELECT"] {
            let env = |k: &str| (k == key).then(|| std::ffi::OsString::from("1"));
            assert!(
                loader_environment(env).is_empty(),
                "{key} is the user's choice"
            );
        }
    }

    #[test]
    fn a_failed_acquire_is_logged_once_and_a_long_run_gives_up() {
        let mut streak = FailureStreak::default();
        assert_eq!(streak.fail(), Failure::Log, "the first failure is logged");
        for _ in 2..MAX_FAILED_ACQUIRES {
            assert_eq!(
                streak.fail(),
                Failure::Quiet,
                "repeats are not logged again"
            );
        }
        assert_eq!(streak.fail(), Failure::GiveUp, "not skipped forever");
        assert_eq!(streak.succeed(), MAX_FAILED_ACQUIRES);
        assert_eq!(streak.fail(), Failure::Log, "a new run is logged again");
    }

    #[test]
    fn reports_keep_the_first_error_and_loss_wins() {
        let errors = GpuErrors::default();
        assert_eq!(errors.check(), Ok(()));
        errors.report("first\n");
        errors.report("second");
        assert_eq!(errors.check(), Err(GpuError::Rejected("first".into())));
        assert_eq!(
            errors.check(),
            Ok(()),
            "a checked error is not reported twice"
        );
        assert_eq!(errors.count(), 2);
        errors.lose(wgpu::DeviceLostReason::Unknown, "");
        errors.report("after");
        let lost = errors.check().unwrap_err();
        assert_eq!(lost, GpuError::Lost("no reason given".into()));
        assert!(lost.to_string().contains("device was lost"), "{lost}");
        assert!(errors.is_lost());
    }
}
