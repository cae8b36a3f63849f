//! The render settings: the game's [`Settings`] turned into the plain values the
//! passes read (tone curve, bloom, shadows, map toggles), and game lights into
//! [`RenderLight`]s.

use glam::Vec3;

use super::{BloomParams, RenderScene};
use crate::game::settings::{LightCulling, Tonemapper, nearest_power_of_two};
use crate::game::{Attenuation, Light, LightKind, Settings};
use crate::render::lights::{RenderLight, RenderLightKind, derived_range};
use crate::render::passes::tonemap::ToneCurve;
use crate::render::shadows::{MAX_CASCADES, ShadowSettings};

/// Copies the render settings: exposure, tone curve, bloom, sky, map toggles and
/// parallax steps.
pub(super) fn apply_settings(scene: &mut RenderScene, settings: &Settings) {
    scene.exposure = settings.exposure;
    scene.tone_curve = tone_curve(settings.tonemapper);
    scene.dither = settings.dither;
    scene.bloom = BloomParams {
        enabled: settings.bloom,
        threshold: settings.bloom_threshold,
        knee: settings.bloom_knee,
        intensity: settings.bloom_intensity,
    };
    scene.skybox = settings.skybox;
    scene.clustered = settings.light_culling == LightCulling::Clustered;
    scene.depth_prepass = settings.depth_prepass;
    scene.frustum_culling = settings.frustum_culling;
    scene.light_debug = settings.light_debug;
    scene.shadows = shadow_settings(settings);
    scene.parallax_steps = settings.parallax_steps.clamp(1.0, 256.0) as u32;
    let toggles = [
        settings.normal_maps,
        settings.specular_maps,
        settings.parallax,
        settings.ao_maps,
    ];
    scene.toggles = toggles
        .iter()
        .enumerate()
        .map(|(i, on)| (*on as u32) << i)
        .sum();
}

/// The render form of a game light at `position`: the renderer only ever sees this.
/// A zero direction falls back to straight down; a light without a range gets the
/// one its fall-off and colours give (`lights::derived_range`).
pub fn render_light(light: &Light, position: Vec3) -> RenderLight {
    let no_att = Attenuation {
        constant: 1.0,
        linear: 0.0,
        quadratic: 0.0,
    };
    let (kind, direction, att, range) = match light.kind {
        LightKind::Directional { direction } => {
            (RenderLightKind::Directional, direction, no_att, None)
        }
        LightKind::Point { attenuation, range } => {
            (RenderLightKind::Point, Vec3::NEG_Y, attenuation, range)
        }
        LightKind::Spot {
            direction,
            attenuation,
            inner_angle,
            outer_angle,
            range,
        } => (
            RenderLightKind::Spot {
                cos_inner: inner_angle.cos(),
                cos_outer: outer_angle.cos(),
            },
            direction,
            attenuation,
            range,
        ),
    };
    let c = &light.colors;
    let mut out = RenderLight {
        kind,
        position,
        direction: direction.normalize_or(Vec3::NEG_Y),
        ambient: c.ambient,
        diffuse: c.diffuse,
        specular: c.specular,
        attenuation: Vec3::new(att.constant, att.linear, att.quadratic),
        range: f32::INFINITY,
        shadows: true,
    };
    if kind != RenderLightKind::Directional {
        out.range = range.unwrap_or_else(|| derived_range(out.attenuation, out.brightness()));
    }
    out
}

/// The shader's curve for the game's tone-mapper setting.
pub fn tone_curve(tonemapper: Tonemapper) -> ToneCurve {
    match tonemapper {
        Tonemapper::Exponential => ToneCurve::Exponential,
        Tonemapper::Aces => ToneCurve::Aces,
        Tonemapper::Agx => ToneCurve::Agx,
    }
}

/// The settings' shadow fields, rounded and clamped (NaN takes the low end).
pub fn shadow_settings(s: &Settings) -> ShadowSettings {
    let round = |v: f32, lo: f32, hi: f32| {
        if v.is_nan() {
            lo
        } else {
            v.round().clamp(lo, hi)
        }
    };
    let taps = if s.shadow_pcf.is_nan() {
        1.0
    } else {
        s.shadow_pcf.clamp(1.0, 16.0)
    };
    ShadowSettings {
        enabled: s.shadows,
        // Powers of two only, as the setting itself: a value set in code between two
        // sizes never allocates a third.
        resolution: nearest_power_of_two(round(s.shadow_resolution, 256.0, 4096.0)) as u32,
        distance: if s.shadow_distance.is_nan() {
            1.0
        } else {
            s.shadow_distance.clamp(1.0, 1000.0)
        },
        cascades: round(s.shadow_cascades, 1.0, MAX_CASCADES as f32) as u32,
        pcf_grid: taps.sqrt().round().clamp(1.0, 4.0) as u32,
        debug: s.shadow_debug,
    }
}

impl Default for ShadowSettings {
    fn default() -> Self {
        shadow_settings(&Settings::default())
    }
}
