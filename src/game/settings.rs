//! Runtime settings: one resource, every field settable by name (`--set key=value`).

use std::collections::BTreeMap;
use std::fmt;

use bevy_ecs::prelude::*;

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
        kind: SettingKind::Number { min, max, field },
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
        "falling below this height respawns, m",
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
    toggle("light_debug", "colour pixels by light count", |s| {
        &mut s.light_debug
    }),
    toggle("shadows", "sun and spot light shadows", |s| &mut s.shadows),
    number(
        "shadow_resolution",
        256.0,
        4096.0,
        "texels along a shadow map's side",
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
            Self::UnknownKey(k) => write!(f, "unknown setting '{k}'"),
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
            SettingKind::Number { min, max, field } => {
                let parsed: f32 = value
                    .trim()
                    .parse()
                    .map_err(|_| bad("not a number".to_string()))?;
                if !(min..=max).contains(&parsed) {
                    return Err(bad(format!("must be in {min}..={max}")));
                }
                *field(self) = parsed;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_by_name() {
        let mut s = Settings::default();
        s.apply_assignment("exposure=2.5").expect("valid");
        assert_eq!(s.exposure, 2.5);
        s.apply_assignment(" fov = 90 ").expect("spaces are fine");
        assert_eq!(s.fov_degrees, 90.0);
    }

    #[test]
    fn bad_input_is_named_and_lists_keys() {
        let mut s = Settings::default();
        let err = s.apply_assignment("exposur=2").unwrap_err();
        assert_eq!(err, SettingError::UnknownKey("exposur".into()));
        let text = err.to_string();
        assert!(
            text.contains("exposur") && text.contains("walk_speed"),
            "{text}"
        );
        for bad in [
            "exposure=NaN",
            "exposure=-1",
            "exposure=abc",
            "exposure=inf",
        ] {
            let err = s.apply_assignment(bad).unwrap_err();
            assert!(matches!(err, SettingError::BadValue { .. }), "{bad}: {err}");
        }
        assert!(matches!(
            s.apply_assignment("exposure"),
            Err(SettingError::Malformed(_))
        ));
        assert_eq!(s, Settings::default(), "rejected values change nothing");
    }

    #[test]
    fn toggles_take_words_and_digits() {
        let mut s = Settings::default();
        s.apply_assignment("skybox=false").expect("valid");
        s.apply_assignment("parallax=off").expect("valid");
        s.apply_assignment("ao_maps=0").expect("valid");
        assert!(!s.skybox && !s.parallax && !s.ao_maps);
        let err = s.apply_assignment("normal_maps=maybe").unwrap_err();
        assert!(err.to_string().contains("true or false"), "{err}");
    }

    #[test]
    fn map_lists_every_setting() {
        let map = Settings::default().to_map();
        assert_eq!(map.len(), SETTINGS.len());
        assert_eq!(map["exposure"], SettingValue::Number(1.0));
        assert_eq!(map["skybox"], SettingValue::Toggle(true));
        assert_eq!(map["tonemapper"], SettingValue::Choice("exponential"));
    }

    #[test]
    fn choices_take_their_names_only() {
        let mut s = Settings::default();
        s.apply_assignment("tonemapper=agx").expect("valid");
        assert_eq!(s.tonemapper, Tonemapper::Agx);
        let err = s.apply_assignment("tonemapper=filmic").unwrap_err();
        assert!(err.to_string().contains("exponential, aces, agx"), "{err}");
        assert_eq!(s.tonemapper, Tonemapper::Agx, "a bad name changes nothing");
        let info = SETTINGS.iter().find(|i| i.name == "tonemapper");
        let Some(SettingKind::Choice { names, .. }) = info.map(|i| i.kind) else {
            panic!("tonemapper is a choice");
        };
        for (name, tm) in names.iter().zip(Tonemapper::ALL) {
            assert_eq!(*name, tm.name(), "menu order matches the enum");
        }
    }
}
