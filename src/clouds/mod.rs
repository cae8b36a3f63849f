//! Volumetric clouds on the CPU side: the noise they are made of, its disk cache, and
//! the f64 model of the layer that the GPU pass is tested against.

pub mod cache;
pub mod model;
pub mod noise;

use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

use glam::{DVec2, DVec3, Vec3};

use crate::game::Settings;
use cache::NoiseLoad;
use model::CloudParams;
use noise::{CloudNoise, NoiseParams};

/// Sky light the clouds scatter, as radiance from every direction (the clear sky's
/// blue, dimmed for the darker ground below).
pub const AMBIENT: Vec3 = Vec3::new(0.32 * 0.5, 0.52 * 0.5, 0.86 * 0.5);

/// The scene's sun colour is an irradiance scaled for lit surfaces; as the light a
/// cloud scatters (irradiance × phase per steradian) it is about this much stronger
/// than the sky's radiance — outdoors the sun gives ~10× the sky's light.
pub const SUN_GAIN: f32 = 10.0;

/// The layer as the settings, the sun and the clock make it this frame.
pub fn cloud_params(settings: &Settings, sun: Option<(Vec3, Vec3)>, time: f64) -> CloudParams {
    let (to_sun, color) = sun.unwrap_or((Vec3::Y, Vec3::ZERO));
    let angle = f64::from(settings.wind_direction).to_radians();
    let wind = DVec2::new(angle.cos(), angle.sin()) * f64::from(settings.wind_speed) * time;
    // Wrap the offset so f32 noise coordinates stay exact after hours of wind.
    let period = 3000.0 * 500.0;
    CloudParams {
        bottom: f64::from(settings.cloud_bottom),
        top: f64::from(settings.cloud_top),
        coverage: f64::from(settings.cloud_coverage),
        extinction: f64::from(settings.cloud_density),
        wind: DVec2::new(wind.x.rem_euclid(period), wind.y.rem_euclid(period)),
        sun_dir: to_sun.as_dvec3().normalize_or(DVec3::Y),
        sun_color: (color * SUN_GAIN).as_dvec3(),
        ambient: AMBIENT.as_dvec3(),
        range: f64::from(settings.cloud_range),
        ..CloudParams::default()
    }
}

static CACHE_DIR: OnceLock<Option<PathBuf>> = OnceLock::new();

/// Sets where the noise is cached (the window does; headless runs keep it in memory).
/// Only the first call counts.
pub fn use_cache_dir(dir: Option<PathBuf>) {
    let _ = CACHE_DIR.set(dir);
}

/// The noise for the default parameters, made once per process (from the disk cache
/// when one is set and valid) and shared by every renderer.
pub fn shared_noise() -> (Arc<CloudNoise>, NoiseLoad) {
    static NOISE: Mutex<Option<(Arc<CloudNoise>, NoiseLoad)>> = Mutex::new(None);
    let mut slot = NOISE
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some((noise, load)) = slot.as_ref() {
        let reused = NoiseLoad {
            source: format!("{} (shared)", load.source),
            ms: 0.0,
        };
        return (noise.clone(), reused);
    }
    let dir = CACHE_DIR.get().cloned().flatten();
    let (noise, load) = cache::load_or_generate(NoiseParams::default(), dir.as_deref());
    let noise = Arc::new(noise);
    *slot = Some((noise.clone(), load.clone()));
    (noise, load)
}
