//! Runtime settings: one resource, every field settable by name (`--set key=value`).

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;

mod registry;
pub use registry::*;

/// Least thickness [`Settings::keep_cloud_layer`] leaves the cloud layer, m.
pub const MIN_CLOUD_THICKNESS: f32 = 1.0;

/// Everything a user may tweak while the game runs. See [`SETTINGS`] for ranges.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct Settings {
    /// Tone-mapping exposure in `1 − exp(−hdr · exposure)`; default 1.0, range 0..=100.
    pub exposure: f32,
    /// Factor per Q/E press; default 1.1, range 1..=4.
    pub exposure_step: f32,
    /// Walking speed, m/s; default 4.0, range 0..=50.
    pub walk_speed: f32,
    /// Mouse look, radians per device unit; default 0.0025, range 0..=0.1.
    pub mouse_sensitivity: f32,
    /// Vertical field of view, degrees; default 70, range 20..=120.
    pub fov_degrees: f32,
    /// Fixed simulation rate, Hz; default 64, range 1..=1000.
    pub fixed_hz: f32,
    /// Downward acceleration, m/s²; default 9.81, range 0..=100.
    pub gravity: f32,
    /// Upward speed a jump starts with, m/s; default 5.0 (apex ≈ 1.27 m), range 0..=50.
    pub jump_speed: f32,
    /// Seconds after walking off a ledge that a jump still works; default 0.1, range 0..=1.
    pub coyote_time: f32,
    /// Seconds a jump press waits for the ground; default 0.1, range 0..=1.
    pub jump_buffer: f32,
    /// Falling below this height respawns the player, m; default −50, range −1e6..=0.
    /// Where the spawn is not above it, the player respawns 10 m below the spawn instead.
    pub kill_height: f32,
    /// Tallest ledge the player walks up without jumping, m; default 0.3, range 0..=1.
    pub step_height: f32,
    /// Draw the skybox (off: a flat clear colour); default on.
    pub skybox: bool,
    /// Use normal maps (off: the mesh normal); default on.
    pub normal_maps: bool,
    /// Use specular maps (off: the material's specular colour everywhere); default on.
    pub specular_maps: bool,
    /// Parallax-occlusion mapping from height maps; default on.
    pub parallax: bool,
    /// Most ray-march layers per pixel for parallax (a quarter of it when seen head
    /// on); default 32, range 1..=256.
    pub parallax_steps: f32,
    /// Ambient-occlusion maps darken the ambient term; default on.
    pub ao_maps: bool,
    /// The tone curve; default [`Tonemapper::Exponential`] (the seed's).
    pub tonemapper: Tonemapper,
    /// ±1 LSB noise before the 8-bit write, against banding in skies; default on.
    pub dither: bool,
    /// HDR bloom around bright light; default on.
    pub bloom: bool,
    /// Brightest-channel level where bloom starts; default 1.5, range 0..=100.
    pub bloom_threshold: f32,
    /// Width of the soft knee around the threshold, as a fraction of it; default 0.5,
    /// range 0..=1.
    pub bloom_knee: f32,
    /// How much of the blurred light is added to the image (1: the light above the
    /// threshold once more, spread out); default 1.0, range 0..=4.
    pub bloom_intensity: f32,
    /// How far the clouds are ray-marched, metres; default 4000, range 0..=50000.
    pub cloud_range: f32,
    /// Factor per 1/2 press on the cloud range; default 1.25, range 1..=4.
    pub cloud_range_step: f32,
    /// Volumetric clouds; default on.
    pub clouds: bool,
    /// Clouds darken the sun's light on the ground and objects; default on.
    pub cloud_shadows: bool,
    /// Primary ray-march steps through the layer; default 32, range 1..=256.
    pub cloud_steps: f32,
    /// Steps of each march towards the sun; default 6, range 0..=16.
    pub cloud_light_steps: f32,
    /// Resolution of the cloud march; default [`CloudResolution::Temporal`].
    pub cloud_resolution: CloudResolution,
    /// Share of the sky the clouds cover; default 0.45, range 0..=1.
    pub cloud_coverage: f32,
    /// Extinction per metre inside a full cloud; default 0.01, range 0..=0.2.
    pub cloud_density: f32,
    /// Altitude of the layer's bottom, m; default 900, range 0..=10000.
    pub cloud_bottom: f32,
    /// Altitude of the layer's top, m (above the bottom); default 2000, range 1..=20000.
    pub cloud_top: f32,
    /// Wind speed moving the clouds, m/s; default 10, range 0..=100.
    pub wind_speed: f32,
    /// Direction the wind blows towards, degrees from +X towards +Z; default 45.
    pub wind_direction: f32,
    /// How pixels find their lights; default [`LightCulling::Clustered`].
    pub light_culling: LightCulling,
    /// Draw the scene's depth first, so each pixel is shaded once however many
    /// surfaces cover it; default on.
    pub depth_prepass: bool,
    /// Colour pixels by how many point and spot lights they test (their cluster's
    /// list; with culling off, all): black 0, blue 1, cyan 2–3, green 4–7, yellow
    /// 8–15, orange 16–31, red 32–63, magenta 64–127, white more; default off.
    pub light_debug: bool,
    /// Shadows from the sun (cascaded maps) and spot lights; default on.
    pub shadows: bool,
    /// Texels along each side of a shadow map; default 2048, range 256..=4096.
    pub shadow_resolution: f32,
    /// How far from the camera the sun's shadows reach, metres; default 50, range
    /// 1..=1000.
    pub shadow_distance: f32,
    /// Cascades the sun's shadow distance is split into; default 3, range 1..=4.
    pub shadow_cascades: f32,
    /// Filter taps per shadow lookup, rounded to a square grid (1, 4, 9, 16), each a
    /// 2×2 hardware comparison; default 1 (each tap costs this CPU rasterizer about 4 %
    /// of a 1280×720 frame), range 1..=16.
    pub shadow_pcf: f32,
    /// Show the sun's shadow instead of the colour: red = light reaching the surface,
    /// green = cascade (0, ⅓, ⅔, 1), blue = the face turned to the sun; default off.
    pub shadow_debug: bool,
    /// The settings panel is open (F1); default off.
    pub ui: bool,
    /// The HUD (frame times, player state) is shown (F3); default off.
    pub hud: bool,
}

/// How many pixels share one cloud ray (the rest is upsampled with depth awareness).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CloudResolution {
    /// One ray per pixel.
    Full,
    /// One ray per 2×2 pixels.
    Half,
    /// One ray per 4×4 pixels.
    Quarter,
    /// One ray per 4×4 pixels each frame, a different pixel of the block every frame,
    /// the others reprojected from the last frames: full resolution when still.
    #[default]
    Temporal,
}

impl CloudResolution {
    /// Every choice, in menu order.
    pub const ALL: [CloudResolution; 4] = [Self::Full, Self::Half, Self::Quarter, Self::Temporal];

    /// Pixels per ray along each axis.
    pub fn divisor(self) -> u32 {
        match self {
            Self::Full => 1,
            Self::Half => 2,
            Self::Quarter | Self::Temporal => 4,
        }
    }
}

/// Which lights a pixel loops over.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LightCulling {
    /// The lights listed for its cluster of the view (tiles × depth slices).
    #[default]
    Clustered,
    /// Every light (brute force; the reference the clusters are tested against).
    Off,
}

impl LightCulling {
    /// Every choice, in menu order.
    pub const ALL: [LightCulling; 2] = [Self::Clustered, Self::Off];
}

/// The tone curve that maps HDR light to the display's 0..1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Tonemapper {
    /// `1 − exp(−x)`, the seed's operator.
    #[default]
    Exponential,
    /// Narkowicz's fit of the ACES filmic curve.
    Aces,
    /// AgX (Sobotka), with Wrensch's polynomial fit; desaturates bright colours.
    Agx,
}

impl Tonemapper {
    /// Every curve, in the order menus list them.
    pub const ALL: [Tonemapper; 3] = [Self::Exponential, Self::Aces, Self::Agx];

    /// The name `--set tonemapper=` takes.
    pub fn name(self) -> &'static str {
        match self {
            Self::Exponential => "exponential",
            Self::Aces => "aces",
            Self::Agx => "agx",
        }
    }
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            exposure: 1.0,
            exposure_step: 1.1,
            walk_speed: 4.0,
            mouse_sensitivity: 0.0025,
            fov_degrees: 70.0,
            fixed_hz: 64.0,
            gravity: 9.81,
            jump_speed: 5.0,
            coyote_time: 0.1,
            jump_buffer: 0.1,
            kill_height: -50.0,
            step_height: 0.3,
            skybox: true,
            normal_maps: true,
            specular_maps: true,
            parallax: true,
            parallax_steps: 32.0,
            ao_maps: true,
            tonemapper: Tonemapper::Exponential,
            dither: true,
            bloom: true,
            bloom_threshold: 1.5,
            bloom_knee: 0.5,
            bloom_intensity: 1.0,
            cloud_range: 4000.0,
            cloud_range_step: 1.25,
            clouds: true,
            cloud_shadows: true,
            cloud_steps: 32.0,
            cloud_light_steps: 8.0,
            cloud_resolution: CloudResolution::Temporal,
            cloud_coverage: 0.45,
            cloud_density: 0.01,
            cloud_bottom: 900.0,
            cloud_top: 2000.0,
            wind_speed: 10.0,
            wind_direction: 45.0,
            light_culling: LightCulling::Clustered,
            depth_prepass: true,
            light_debug: false,
            shadows: true,
            shadow_resolution: 2048.0,
            shadow_distance: 50.0,
            shadow_cascades: 3.0,
            shadow_pcf: 1.0,
            shadow_debug: false,
            ui: false,
            hud: false,
        }
    }
}

impl Settings {
    /// Sets `key` from text; rejects unknown keys, non-numbers, NaN and out-of-range values.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), SettingError> {
        let info = SETTINGS
            .iter()
            .find(|i| i.name == key)
            .ok_or_else(|| SettingError::UnknownKey(key.to_string()))?;
        let bad = |reason: String| SettingError::BadValue {
            key: key.to_string(),
            value: value.to_string(),
            reason,
        };
        match info.kind {
            SettingKind::Number {
                min,
                max,
                field,
                powers_of_two,
            } => {
                let parsed: f32 = value
                    .trim()
                    .parse()
                    .map_err(|_| bad("not a number".to_string()))?;
                if !(min..=max).contains(&parsed) {
                    return Err(bad(format!("must be in {min}..={max}")));
                }
                *field(self) = if powers_of_two {
                    nearest_power_of_two(parsed)
                } else {
                    parsed
                };
            }
            SettingKind::Toggle { field } => {
                *field(self) = match value.trim() {
                    "true" | "on" | "1" => true,
                    "false" | "off" | "0" => false,
                    _ => return Err(bad("must be true or false".to_string())),
                };
            }
            SettingKind::Choice { names, set, .. } => {
                let index = names
                    .iter()
                    .position(|n| *n == value.trim())
                    .ok_or_else(|| bad(format!("must be one of {}", names.join(", "))))?;
                set(self, index);
            }
        }
        Ok(())
    }

    /// Whether the cloud layer has a thickness: `cloud_bottom` below `cloud_top` (an
    /// empty layer draws no clouds at all, with no other sign of why); the error
    /// names both.
    pub fn check_cloud_layer(&self) -> Result<(), String> {
        if self.cloud_bottom < self.cloud_top {
            Ok(())
        } else {
            Err(format!(
                "cloud_bottom {} must be below cloud_top {}: the layer would be empty",
                self.cloud_bottom, self.cloud_top
            ))
        }
    }

    /// After `moved` (`cloud_bottom` or `cloud_top`) was dragged past the other end of
    /// the cloud layer, moves that end along, [`MIN_CLOUD_THICKNESS`] away, so the
    /// panel's sliders never leave the layer empty; any other name changes nothing.
    pub fn keep_cloud_layer(&mut self, moved: &str) {
        if self.check_cloud_layer().is_ok() {
            return;
        }
        match moved {
            "cloud_bottom" => self.cloud_top = self.cloud_bottom + MIN_CLOUD_THICKNESS,
            "cloud_top" => {
                self.cloud_bottom = (self.cloud_top - MIN_CLOUD_THICKNESS).max(0.0);
            }
            _ => {}
        }
    }

    /// Applies `key=value`.
    pub fn apply_assignment(&mut self, assignment: &str) -> Result<(), SettingError> {
        let (key, value) = assignment
            .split_once('=')
            .ok_or_else(|| SettingError::Malformed(assignment.to_string()))?;
        self.set(key.trim(), value)
    }

    /// Every setting by name with its effective value (for reports).
    pub fn to_map(&self) -> BTreeMap<&'static str, SettingValue> {
        let mut copy = self.clone();
        SETTINGS
            .iter()
            .map(|info| {
                let value = match info.kind {
                    SettingKind::Number { field, .. } => SettingValue::Number(*field(&mut copy)),
                    SettingKind::Toggle { field } => SettingValue::Toggle(*field(&mut copy)),
                    SettingKind::Choice { names, get, .. } => {
                        SettingValue::Choice(names[get(&copy).min(names.len() - 1)])
                    }
                };
                (info.name, value)
            })
            .collect()
    }

    /// The range of the number setting `name` (`None` for unknown or toggle settings).
    pub fn range_of(name: &str) -> Option<(f32, f32)> {
        SETTINGS
            .iter()
            .find(|i| i.name == name)
            .and_then(|i| match i.kind {
                SettingKind::Number { min, max, .. } => Some((min, max)),
                SettingKind::Toggle { .. } | SettingKind::Choice { .. } => None,
            })
    }
}

/// The power of two nearest `v` on a log scale (1400 → 1024, 1500 → 2048); at least 1.
pub fn nearest_power_of_two(v: f32) -> f32 {
    if !(v >= 1.0) {
        return 1.0;
    }
    v.log2().round().exp2()
}

#[cfg(test)]
mod tests;
