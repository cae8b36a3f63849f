//! Closing: the GPU's window resources go first, while the window and its event loop
//! still exist, and a watchdog ends the process if a driver never lets them go.
//!
//! Some Vulkan drivers' X11 presentation threads wait for a "present complete" event
//! that never comes once a window is going away (Mesa's FIFO swapchain, AMDVLK: see
//! bevyengine/bevy#839 and #10260), so `vkDestroySwapchainKHR` can block forever. By
//! then the settings are saved and nothing is left to lose: a close button must close.

use std::sync::mpsc::{self, RecvTimeoutError, Sender};
use std::time::Duration;

use super::Running;

/// How long releasing the surface, the renderer and the window may take before the
/// process ends without them (a release takes milliseconds when the driver is well).
pub(super) const RELEASE_LIMIT: Duration = Duration::from_secs(5);

/// Runs `on_timeout` on a thread of its own unless disarmed (dropped) within a limit.
pub(super) struct Watchdog {
    /// Dropping it wakes the thread early, which then does nothing.
    _disarm: Sender<()>,
}

impl Watchdog {
    /// Starts the countdown.
    pub(super) fn arm(limit: Duration, on_timeout: impl FnOnce() + Send + 'static) -> Self {
        let (disarm, wait) = mpsc::channel::<()>();
        let spawned = std::thread::Builder::new()
            .name("vidda-close-watchdog".into())
            .spawn(move || {
                if let Err(RecvTimeoutError::Timeout) = wait.recv_timeout(limit) {
                    on_timeout();
                }
            });
        if let Err(e) = spawned {
            log::debug!("no watchdog for the close ({e}); the release is waited for");
        }
        Self { _disarm: disarm }
    }
}

/// Ends the process after a release that did not finish: the exit is clean from the
/// player's side (settings were saved before), so its status is success.
fn exit_without_release() {
    log::warn!(
        "the graphics driver did not release the window within {} s; \
         exiting without waiting for it",
        RELEASE_LIMIT.as_secs()
    );
    std::process::exit(0);
}

impl Running {
    /// Releases everything in the order the GPU needs: the swapchain before the
    /// window it presents to (wgpu's rule), then the renderer and the device, then the
    /// window itself, under a [`Watchdog`].
    pub(super) fn release(self) {
        let _watchdog = Watchdog::arm(RELEASE_LIMIT, exit_without_release);
        let Running {
            window,
            gpu,
            surface,
            driver,
            overlay,
            egui_input,
            reload,
            ..
        } = self;
        drop(surface);
        drop(overlay);
        drop(driver);
        drop(gpu);
        drop(egui_input);
        drop(reload);
        drop(window);
        log::debug!("window and GPU released");
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};

    use super::*;

    fn flag() -> (Arc<AtomicBool>, impl FnOnce() + Send + 'static) {
        let fired = Arc::new(AtomicBool::new(false));
        let set = fired.clone();
        (fired, move || set.store(true, Ordering::SeqCst))
    }

    #[test]
    fn a_release_that_never_ends_fires_the_watchdog() {
        let (fired, on_timeout) = flag();
        let _armed = Watchdog::arm(Duration::from_millis(20), on_timeout);
        // A release stuck far past the limit: the watchdog acts while it is still armed.
        let start = std::time::Instant::now();
        while !fired.load(Ordering::SeqCst) && start.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(fired.load(Ordering::SeqCst), "not fired within 10 s");
    }

    #[test]
    fn a_release_that_ends_in_time_never_fires_it() {
        let (fired, on_timeout) = flag();
        drop(Watchdog::arm(Duration::from_millis(200), on_timeout));
        std::thread::sleep(Duration::from_millis(400));
        assert!(!fired.load(Ordering::SeqCst), "fired after being disarmed");
    }
}
