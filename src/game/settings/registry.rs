//! The settings registry: every setting's name, kind, range and doc, how its field is
//! reached, and the errors setting one by name can give.

use std::fmt;

use super::{CloudResolution, LightCulling, Settings, Tonemapper};

/// What kind of value a setting holds, and how to reach its field.
#[derive(Clone, Copy)]
pub enum SettingKind {
    /// A number in `min..=max`.
    Number {
        /// Smallest valid value.
        min: f32,
        /// Largest valid value.
        max: f32,
        /// The field.
        field: fn(&mut Settings) -> &mut f32,
        /// Only powers of two are valid (a texture size): the panel's slider steps
        /// through them and a value between two is rounded to the nearer.
        powers_of_two: bool,
    },
    /// On or off (`true`/`false`, `on`/`off`, `1`/`0`).
    Toggle {
        /// The field.
        field: fn(&mut Settings) -> &mut bool,
    },
    /// One of a list of names.
    Choice {
        /// The valid names, in menu order.
        names: &'static [&'static str],
        /// The index of the current one.
        get: fn(&Settings) -> usize,
        /// Selects by index (always < `names.len()`).
        set: fn(&mut Settings, usize),
    },
}

/// One named setting: what it does and its valid values.
pub struct SettingInfo {
    /// The name used by `--set`.
    pub name: &'static str,
    /// What it does, for error messages and `--help`.
    pub doc: &'static str,
    /// Its kind and range.
    pub kind: SettingKind,
}

/// A setting's effective value, as reports show it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum SettingValue {
    /// A number.
    Number(f32),
    /// A toggle.
    Toggle(bool),
    /// A choice, by name.
    Choice(&'static str),
}

impl fmt::Display for SettingValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Number(v) => write!(f, "{v}"),
            Self::Toggle(v) => write!(f, "{v}"),
            Self::Choice(v) => f.write_str(v),
        }
    }
}

const fn number(
    name: &'static str,
    min: f32,
    max: f32,
    doc: &'static str,
    field: fn(&mut Settings) -> &mut f32,
) -> SettingInfo {
    SettingInfo {
        name,
        doc,
        kind: SettingKind::Number {
            min,
            max,
            field,
            powers_of_two: false,
        },
    }
}

/// A number setting whose valid values are the powers of two in `min..=max`.
const fn power_of_two(
    name: &'static str,
    min: f32,
    max: f32,
    doc: &'static str,
    field: fn(&mut Settings) -> &mut f32,
) -> SettingInfo {
    SettingInfo {
        name,
        doc,
        kind: SettingKind::Number {
            min,
            max,
            field,
            powers_of_two: true,
        },
    }
}

const fn toggle(
    name: &'static str,
    doc: &'static str,
    field: fn(&mut Settings) -> &mut bool,
) -> SettingInfo {
    SettingInfo {
        name,
        doc,
        kind: SettingKind::Toggle { field },
    }
}

/// Every runtime setting, in the order they are listed to users.
pub const SETTINGS: &[SettingInfo] = &[
    number("exposure", 0.0, 100.0, "tone-mapping exposure", |s| {
        &mut s.exposure
    }),
    number(
        "exposure_step",
        1.0,
        4.0,
        "exposure factor per Q/E press",
        |s| &mut s.exposure_step,
    ),
    number("walk_speed", 0.0, 50.0, "walking speed, m/s", |s| {
        &mut s.walk_speed
    }),
    number(
        "mouse_sensitivity",
        0.0,
        0.1,
        "mouse look, radians per device unit",
        |s| &mut s.mouse_sensitivity,
    ),
    number("fov", 20.0, 120.0, "vertical field of view, degrees", |s| {
        &mut s.fov_degrees
    }),
    number("fixed_hz", 1.0, 1000.0, "fixed simulation rate, Hz", |s| {
        &mut s.fixed_hz
    }),
    number("gravity", 0.0, 100.0, "downward acceleration, m/s²", |s| {
        &mut s.gravity
    }),
    number(
        "jump_speed",
        0.0,
        50.0,
        "upward speed a jump starts with, m/s",
        |s| &mut s.jump_speed,
    ),
    number(
        "coyote_time",
        0.0,
        1.0,
        "seconds after leaving the ground a jump still works",
        |s| &mut s.coyote_time,
    ),
    number(
        "jump_buffer",
        0.0,
        1.0,
        "seconds a jump press waits for the ground",
        |s| &mut s.jump_buffer,
    ),
    number(
        "kill_height",
        -1.0e6,
        0.0,
        "falling below this height respawns (10 m below a spawn under it), m",
        |s| &mut s.kill_height,
    ),
    number(
        "step_height",
        0.0,
        1.0,
        "tallest ledge walked up without jumping, m",
        |s| &mut s.step_height,
    ),
    toggle("skybox", "draw the skybox", |s| &mut s.skybox),
    toggle("normal_maps", "use normal maps", |s| &mut s.normal_maps),
    toggle("specular_maps", "use specular maps", |s| {
        &mut s.specular_maps
    }),
    toggle(
        "parallax",
        "parallax-occlusion mapping from height maps",
        |s| &mut s.parallax,
    ),
    number(
        "parallax_steps",
        1.0,
        256.0,
        "most parallax ray-march layers per pixel",
        |s| &mut s.parallax_steps,
    ),
    toggle("ao_maps", "ambient-occlusion maps", |s| &mut s.ao_maps),
    SettingInfo {
        name: "tonemapper",
        doc: "tone curve",
        kind: SettingKind::Choice {
            names: &["exponential", "aces", "agx"],
            get: |s| s.tonemapper as usize,
            set: |s, i| s.tonemapper = Tonemapper::ALL[i.min(Tonemapper::ALL.len() - 1)],
        },
    },
    toggle("dither", "dither before the 8-bit write", |s| &mut s.dither),
    toggle("bloom", "HDR bloom", |s| &mut s.bloom),
    number(
        "bloom_threshold",
        0.0,
        100.0,
        "brightness where bloom starts",
        |s| &mut s.bloom_threshold,
    ),
    number(
        "bloom_knee",
        0.0,
        1.0,
        "soft knee width, fraction of the threshold",
        |s| &mut s.bloom_knee,
    ),
    number(
        "bloom_intensity",
        0.0,
        4.0,
        "how much bloom is added",
        |s| &mut s.bloom_intensity,
    ),
    number(
        "cloud_range",
        0.0,
        50000.0,
        "how far clouds are ray-marched, m (keys 1/2)",
        |s| &mut s.cloud_range,
    ),
    number(
        "cloud_range_step",
        1.0,
        4.0,
        "cloud range factor per 1/2 press",
        |s| &mut s.cloud_range_step,
    ),
    toggle("clouds", "volumetric clouds", |s| &mut s.clouds),
    toggle("cloud_shadows", "clouds shade the sun's light", |s| {
        &mut s.cloud_shadows
    }),
    number("cloud_steps", 1.0, 256.0, "cloud ray-march steps", |s| {
        &mut s.cloud_steps
    }),
    number(
        "cloud_light_steps",
        0.0,
        16.0,
        "cloud steps towards the sun",
        |s| &mut s.cloud_light_steps,
    ),
    SettingInfo {
        name: "cloud_resolution",
        doc: "pixels per cloud ray",
        kind: SettingKind::Choice {
            names: &["full", "half", "quarter", "temporal"],
            get: |s| s.cloud_resolution as usize,
            set: |s, i| {
                s.cloud_resolution = CloudResolution::ALL[i.min(CloudResolution::ALL.len() - 1)]
            },
        },
    },
    number(
        "cloud_coverage",
        0.0,
        1.0,
        "share of the sky covered",
        |s| &mut s.cloud_coverage,
    ),
    number(
        "cloud_density",
        0.0,
        0.2,
        "extinction per metre in a cloud",
        |s| &mut s.cloud_density,
    ),
    number(
        "cloud_bottom",
        0.0,
        10000.0,
        "altitude of the cloud layer's bottom, m",
        |s| &mut s.cloud_bottom,
    ),
    number(
        "cloud_top",
        1.0,
        20000.0,
        "altitude of the cloud layer's top, m",
        |s| &mut s.cloud_top,
    ),
    number("wind_speed", 0.0, 100.0, "wind speed, m/s", |s| {
        &mut s.wind_speed
    }),
    number(
        "wind_direction",
        0.0,
        360.0,
        "wind direction, degrees",
        |s| &mut s.wind_direction,
    ),
    SettingInfo {
        name: "light_culling",
        doc: "lights per pixel: its cluster's, or every one",
        kind: SettingKind::Choice {
            names: &["clustered", "off"],
            get: |s| s.light_culling as usize,
            set: |s, i| s.light_culling = LightCulling::ALL[i.min(LightCulling::ALL.len() - 1)],
        },
    },
    toggle(
        "depth_prepass",
        "draw depth first, shade each pixel once",
        |s| &mut s.depth_prepass,
    ),
    toggle("light_debug", "colour pixels by light count", |s| {
        &mut s.light_debug
    }),
    toggle("shadows", "sun and spot light shadows", |s| &mut s.shadows),
    power_of_two(
        "shadow_resolution",
        256.0,
        4096.0,
        "texels along a shadow map's side (a power of two)",
        |s| &mut s.shadow_resolution,
    ),
    number(
        "shadow_distance",
        1.0,
        1000.0,
        "how far the sun's shadows reach, m",
        |s| &mut s.shadow_distance,
    ),
    number(
        "shadow_cascades",
        1.0,
        4.0,
        "cascades of the sun's shadow",
        |s| &mut s.shadow_cascades,
    ),
    number(
        "shadow_pcf",
        1.0,
        16.0,
        "filter taps per shadow lookup (1, 4, 9, 16)",
        |s| &mut s.shadow_pcf,
    ),
    toggle("shadow_debug", "show the sun's shadow and cascades", |s| {
        &mut s.shadow_debug
    }),
    toggle("ui", "settings panel (F1)", |s| &mut s.ui),
    toggle("hud", "HUD: frame times, player (F3)", |s| &mut s.hud),
];

/// Why a `key=value` could not be applied.
#[derive(Debug, Clone, PartialEq)]
pub enum SettingError {
    /// The text had no `=`.
    Malformed(String),
    /// No setting has that name.
    UnknownKey(String),
    /// The value did not parse or is out of range.
    BadValue {
        /// The setting.
        key: String,
        /// The offending text.
        value: String,
        /// Why it was rejected.
        reason: String,
    },
}

impl fmt::Display for SettingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Malformed(s) => write!(f, "expected key=value, got '{s}'"),
            Self::UnknownKey(k) => {
                write!(f, "unknown setting '{}'", crate::suggest::shown_name(k))?;
                let names = super::SETTINGS.iter().map(|i| i.name);
                match crate::suggest::closest_name(k, names) {
                    Some(near) => write!(f, "; did you mean '{near}'?"),
                    None => Ok(()),
                }
            }
            Self::BadValue { key, value, reason } => {
                write!(f, "bad value '{value}' for setting '{key}': {reason}")
            }
        }?;
        write!(f, "\nvalid settings:")?;
        for info in SETTINGS {
            let range = match info.kind {
                SettingKind::Number { min, max, .. } => format!("{min}..={max}"),
                SettingKind::Toggle { .. } => "true/false".to_string(),
                SettingKind::Choice { names, .. } => names.join("/"),
            };
            write!(f, "\n  {:<18} {} ({range})", info.name, info.doc)?;
        }
        Ok(())
    }
}

impl std::error::Error for SettingError {}
