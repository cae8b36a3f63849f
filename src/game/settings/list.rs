//! The one list of settings: each setting's field, name, kind and range, default,
//! docs and panel group are written here once. The [`Settings`] struct and its
//! `Default`, the [`SETTINGS`] registry (`--set`, the settings file, the panel's
//! groups) and the table in `docs/settings.md` all come from it.

use bevy_ecs::prelude::*;

use super::{CloudResolution, LightCulling, SettingInfo, SettingKind, Tonemapper};

/// The Rust type of a setting's field, from its kind.
macro_rules! setting_type {
    (number($($range:tt)*)) => {
        f32
    };
    (power_of_two($($range:tt)*)) => {
        f32
    };
    (toggle) => {
        bool
    };
    (choice($choice:ty)) => {
        $choice
    };
}

/// The name `--set` takes: the field's, unless the list gives another.
macro_rules! setting_name {
    ($field:ident) => {
        stringify!($field)
    };
    ($field:ident, $name:literal) => {
        $name
    };
}

/// The last line of a field's doc: its default and range.
macro_rules! setting_doc {
    (number($min:literal, $max:literal) = $default:expr) => {
        concat!(
            "Default ",
            stringify!($default),
            ", range ",
            stringify!($min),
            "..=",
            stringify!($max),
            "."
        )
    };
    (power_of_two($min:literal, $max:literal) = $default:expr) => {
        concat!(
            "Default ",
            stringify!($default),
            ", powers of two in ",
            stringify!($min),
            "..=",
            stringify!($max),
            "."
        )
    };
    (toggle = $default:expr) => {
        concat!("Default ", stringify!($default), ".")
    };
    (choice($choice:ty) = $default:expr) => {
        concat!("Default [`", stringify!($default), "`].")
    };
}

/// How the registry reaches a setting's field.
macro_rules! setting_kind {
    ($field:ident, number($min:literal, $max:literal)) => {
        SettingKind::Number {
            min: $min,
            max: $max,
            field: |s| &mut s.$field,
            powers_of_two: false,
        }
    };
    ($field:ident, power_of_two($min:literal, $max:literal)) => {
        SettingKind::Number {
            min: $min,
            max: $max,
            field: |s| &mut s.$field,
            powers_of_two: true,
        }
    };
    ($field:ident, toggle) => {
        SettingKind::Toggle {
            field: |s| &mut s.$field,
        }
    };
    ($field:ident, choice($choice:ident)) => {
        SettingKind::Choice {
            names: $choice::NAMES,
            get: |s| s.$field as usize,
            set: |s, i| s.$field = $choice::ALL[i.min($choice::ALL.len() - 1)],
        }
    };
}

/// Writes the struct, its `Default` and the registry from one list of groups.
macro_rules! settings {
    ($(
        $group:literal {
            $(
                $(#[doc = $doc:literal])*
                $field:ident $(as $name:literal)?: $kind:ident $(($($arg:tt)*))? = $default:expr, $short:literal;
            )*
        }
    )*) => {
        /// Everything a user may tweak while the game runs, each field settable by name
        /// (`--set key=value`); see [`SETTINGS`] for names and ranges.
        #[derive(Resource, Clone, Debug, PartialEq)]
        pub struct Settings {
            $($(
                $(#[doc = $doc])*
                #[doc = ""]
                #[doc = setting_doc!($kind $(($($arg)*))? = $default)]
                pub $field: setting_type!($kind $(($($arg)*))?),
            )*)*
        }

        impl Default for Settings {
            fn default() -> Self {
                Self { $($($field: $default,)*)* }
            }
        }

        /// Every runtime setting, by panel group, in the order they are listed to users.
        pub const SETTINGS: &[SettingInfo] = &[
            $($(
                SettingInfo {
                    name: setting_name!($field $(, $name)?),
                    doc: $short,
                    group: $group,
                    kind: setting_kind!($field, $kind $(($($arg)*))?),
                },
            )*)*
        ];
    };
}

settings! {
    "Image" {
        /// Tone-mapping exposure in `1 − exp(−hdr · exposure)`.
        exposure: number(0.0, 100.0) = 1.0, "tone-mapping exposure";
        /// Factor per Q/E press.
        exposure_step: number(1.0, 4.0) = 1.1, "exposure factor per Q/E press";
        /// The tone curve.
        tonemapper: choice(Tonemapper) = Tonemapper::Exponential, "tone curve";
        /// ±1 LSB noise before the 8-bit write, against banding in skies.
        dither: toggle = true, "dither before the 8-bit write";
        /// Vertical field of view, degrees.
        fov_degrees as "fov": number(20.0, 120.0) = 70.0, "vertical field of view, degrees";
    }
    "Bloom" {
        /// HDR bloom around bright light.
        bloom: toggle = true, "HDR bloom";
        /// Brightest-channel level where bloom starts.
        bloom_threshold: number(0.0, 100.0) = 1.5, "brightness where bloom starts";
        /// Width of the soft knee around the threshold, as a fraction of it.
        bloom_knee: number(0.0, 1.0) = 0.5, "soft knee width, fraction of the threshold";
        /// How much of the blurred light is added to the image (1: the light above the
        /// threshold once more, spread out).
        bloom_intensity: number(0.0, 4.0) = 1.0, "how much bloom is added";
    }
    "Clouds" {
        /// Volumetric clouds.
        clouds: toggle = true, "volumetric clouds";
        /// Clouds darken the sun's light on the ground and objects.
        cloud_shadows: toggle = true, "clouds shade the sun's light";
        /// How far the clouds are ray-marched, metres.
        cloud_range: number(0.0, 50000.0) = 4000.0, "how far clouds are ray-marched, m (keys 1/2)";
        /// Factor per 1/2 press on the cloud range.
        cloud_range_step: number(1.0, 4.0) = 1.25, "cloud range factor per 1/2 press";
        /// Share of the sky the clouds cover.
        cloud_coverage: number(0.0, 1.0) = 0.45, "share of the sky covered";
        /// Extinction per metre inside a full cloud.
        cloud_density: number(0.0, 0.2) = 0.01, "extinction per metre in a cloud";
        /// Altitude of the layer's bottom, m.
        cloud_bottom: number(0.0, 10000.0) = 900.0, "altitude of the cloud layer's bottom, m";
        /// Altitude of the layer's top, m (above the bottom).
        cloud_top: number(1.0, 20000.0) = 2000.0, "altitude of the cloud layer's top, m";
        /// Wind speed moving the clouds, m/s.
        wind_speed: number(0.0, 100.0) = 10.0, "wind speed, m/s";
        /// Direction the wind blows towards, degrees from +X towards +Z.
        wind_direction: number(0.0, 360.0) = 45.0, "wind direction, degrees";
        /// Primary ray-march steps through the layer.
        cloud_steps: number(1.0, 256.0) = 32.0, "cloud ray-march steps";
        /// Steps of each march towards the sun.
        cloud_light_steps: number(0.0, 16.0) = 8.0, "cloud steps towards the sun";
        /// Resolution of the cloud march.
        cloud_resolution: choice(CloudResolution) = CloudResolution::Temporal, "pixels per cloud ray";
    }
    "Materials" {
        /// Draw the skybox (off: a flat clear colour).
        skybox: toggle = true, "draw the skybox";
        /// Use normal maps (off: the mesh normal).
        normal_maps: toggle = true, "use normal maps";
        /// Use specular maps (off: the material's specular colour everywhere).
        specular_maps: toggle = true, "use specular maps";
        /// Parallax-occlusion mapping from height maps.
        parallax: toggle = true, "parallax-occlusion mapping from height maps";
        /// Most ray-march layers per pixel for parallax (a quarter of it when seen head
        /// on).
        parallax_steps: number(1.0, 256.0) = 32.0, "most parallax ray-march layers per pixel";
        /// Ambient-occlusion maps darken the ambient term.
        ao_maps: toggle = true, "ambient-occlusion maps";
    }
    "Physics" {
        /// Walking speed, m/s.
        walk_speed: number(0.0, 50.0) = 4.0, "walking speed, m/s";
        /// Mouse look, radians per device unit.
        mouse_sensitivity: number(0.0, 0.1) = 0.0025, "mouse look, radians per device unit";
        /// Fixed simulation rate, Hz.
        fixed_hz: number(1.0, 1000.0) = 64.0, "fixed simulation rate, Hz";
        /// Downward acceleration, m/s².
        gravity: number(0.0, 100.0) = 9.81, "downward acceleration, m/s²";
        /// Upward speed a jump starts with, m/s.
        jump_speed: number(0.0, 50.0) = 5.0, "upward speed a jump starts with, m/s";
        /// Seconds after walking off a ledge that a jump still works.
        coyote_time: number(0.0, 1.0) = 0.1, "seconds after leaving the ground a jump still works";
        /// Seconds a jump press waits for the ground.
        jump_buffer: number(0.0, 1.0) = 0.1, "seconds a jump press waits for the ground";
        /// Falling below this height respawns the player, m. Where the spawn is not above
        /// it, the player respawns 10 m below the spawn instead.
        kill_height: number(-1.0e6, 0.0) = -50.0, "falling below this height respawns (10 m below a spawn under it), m";
        /// Tallest ledge the player walks up without jumping, m.
        step_height: number(0.0, 1.0) = 0.3, "tallest ledge walked up without jumping, m";
    }
    "Culling" {
        /// Draw the scene's depth first, so each pixel is shaded once however many surfaces
        /// cover it.
        depth_prepass: toggle = true, "draw depth first, shade each pixel once";
        /// Leave out of each view (the camera, every shadow cascade and spot map) the
        /// instances whose box is outside it; off draws everything everywhere.
        frustum_culling: toggle = true, "draw only what each view can see";
        /// How pixels find their lights.
        light_culling: choice(LightCulling) = LightCulling::Clustered, "lights per pixel: its cluster's, or every one";
        /// Colour pixels by how many point and spot lights they test (their cluster's list;
        /// with culling off, all): black 0, blue 1, cyan 2–3, green 4–7, yellow 8–15,
        /// orange 16–31, red 32–63, magenta 64–127, white more.
        light_debug: toggle = false, "colour pixels by light count";
    }
    "Shadows" {
        /// Shadows from the sun (cascaded maps) and spot lights.
        shadows: toggle = true, "sun and spot light shadows";
        /// Texels along each side of a shadow map.
        shadow_resolution: power_of_two(256.0, 4096.0) = 2048.0, "texels along a shadow map's side (a power of two)";
        /// How far from the camera the sun's shadows reach, metres.
        shadow_distance: number(1.0, 1000.0) = 50.0, "how far the sun's shadows reach, m";
        /// Cascades the sun's shadow distance is split into.
        shadow_cascades: number(1.0, 4.0) = 3.0, "cascades of the sun's shadow";
        /// Filter taps per shadow lookup, rounded to a square grid (1, 4, 9, 16), each a
        /// 2×2 hardware comparison.
        shadow_pcf: number(1.0, 16.0) = 1.0, "filter taps per shadow lookup (1, 4, 9, 16)";
        /// Show the sun's shadow instead of the colour: red = light reaching the surface,
        /// green = cascade (0, ⅓, ⅔, 1), blue = the face turned to the sun.
        shadow_debug: toggle = false, "show the sun's shadow and cascades";
    }
    "Overlay" {
        /// The settings panel is open (F1).
        ui: toggle = false, "settings panel (F1)";
        /// The HUD (frame times, player state) is shown (F3).
        hud: toggle = false, "HUD: frame times, player (F3)";
    }
}
