//! The cloud model in f64: density, phase, and the in-scattering integral along a ray.
//! The GPU pass (`shaders/clouds.wgsl`) evaluates the same model with few steps; this
//! is the ground truth it is tested and benchmarked against (very many steps, no
//! early exit, no jitter, f64 throughout).

use glam::{DVec2, DVec3};

use super::noise::CloudNoise;

/// Everything that shapes and lights the layer, as plain numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudParams {
    /// Altitude of the layer's bottom, m.
    pub bottom: f64,
    /// Altitude of its top, m (> bottom).
    pub top: f64,
    /// Share of the sky covered, 0..1.
    pub coverage: f64,
    /// Extinction per metre where the density field is 1.
    pub extinction: f64,
    /// Horizontal offset of the noise by the wind so far, m.
    pub wind: DVec2,
    /// Metres per tile of the base noise.
    pub base_scale: f64,
    /// Metres per tile of the detail noise.
    pub detail_scale: f64,
    /// How much the detail erodes the edges, 0..1.
    pub detail_strength: f64,
    /// Henyey-Greenstein asymmetry of the forward lobe.
    pub g_forward: f64,
    /// Asymmetry of the backward lobe.
    pub g_back: f64,
    /// Weight of the backward lobe, 0..1.
    pub back_weight: f64,
    /// Unit direction towards the sun.
    pub sun_dir: DVec3,
    /// Sun radiance reaching the layer.
    pub sun_color: DVec3,
    /// Sky light scattered isotropically (the ambient term).
    pub ambient: DVec3,
    /// How far rays are marched, m.
    pub range: f64,
}

impl Default for CloudParams {
    fn default() -> Self {
        Self {
            bottom: 900.0,
            top: 2000.0,
            coverage: 0.45,
            extinction: 0.01,
            wind: DVec2::ZERO,
            base_scale: 3000.0,
            detail_scale: 500.0,
            detail_strength: 0.35,
            g_forward: 0.6,
            g_back: -0.3,
            back_weight: 0.3,
            sun_dir: DVec3::new(-0.8, 0.9, 0.5).normalize(),
            sun_color: DVec3::new(1.6, 1.5, 1.3),
            ambient: DVec3::new(0.32, 0.52, 0.86) * 0.7,
            range: 4000.0,
        }
    }
}

/// The peak of `(1 − e^(−50h)) · e^(−4h)` (at h = ln(13.5)/50), to normalise it to 1.
const HEIGHT_PEAK: f64 = 0.751_881_749_071_954_6;

/// The seed's height profile `HD(h) = (1 − e^(−50h)) · e^(−4h)` over the layer's
/// relative height h ∈ [0, 1], scaled to peak at 1: most cloud near the bottom.
pub fn height_profile(h: f64) -> f64 {
    if !(0.0..=1.0).contains(&h) {
        return 0.0;
    }
    (1.0 - (-50.0 * h).exp()) * (-4.0 * h).exp() / HEIGHT_PEAK
}

/// Henyey-Greenstein phase `(1 − g²) / (4π (1 + g² − 2g·cosθ)^(3/2))`, per steradian.
pub fn henyey_greenstein(g: f64, cos_theta: f64) -> f64 {
    let g = g.clamp(-0.9999, 0.9999);
    let denom = (1.0 + g * g - 2.0 * g * cos_theta.clamp(-1.0, 1.0)).max(1e-12);
    (1.0 - g * g) / (4.0 * std::f64::consts::PI * denom * denom.sqrt())
}

/// Two HG lobes: forward (silver lining towards the sun) and a weaker backward one.
pub fn phase(p: &CloudParams, cos_theta: f64) -> f64 {
    let w = p.back_weight.clamp(0.0, 1.0);
    (1.0 - w) * henyey_greenstein(p.g_forward, cos_theta)
        + w * henyey_greenstein(p.g_back, cos_theta)
}

fn remap(v: f64, lo: f64, hi: f64) -> f64 {
    ((v - lo) / (hi - lo).max(1e-9)).clamp(0.0, 1.0)
}

/// The density field without the detail erosion, in 0..1: the cloud's shape. The
/// march towards the sun uses it (light sees the bulk, not the wisps), and 0 here
/// means 0 in [`density`].
pub fn coarse_density(noise: &CloudNoise, p: &CloudParams, x: DVec3) -> f64 {
    let h = (x.y - p.bottom) / (p.top - p.bottom);
    let profile = height_profile(h);
    if profile <= 0.0 {
        return 0.0;
    }
    let q = DVec3::new(x.x + p.wind.x, x.y, x.z + p.wind.y);
    let b = noise.base.sample((q / p.base_scale).to_array());
    // Perlin-Worley blobs, their edges eaten by the Worley FBM's cells.
    let worley = 0.625 * b[1] + 0.25 * b[2] + 0.125 * b[3];
    let shape = remap(b[0], 0.3 * (1.0 - worley), 1.0) * profile;
    remap(shape, 1.0 - p.coverage, 1.0) * p.coverage
}

/// The density field in 0..1 at world point `x` (0 outside the layer).
pub fn density(noise: &CloudNoise, p: &CloudParams, x: DVec3) -> f64 {
    let covered = coarse_density(noise, p, x);
    if covered <= 0.0 {
        return 0.0;
    }
    let q = DVec3::new(x.x + p.wind.x, x.y, x.z + p.wind.y);
    let d = noise.detail.sample((q / p.detail_scale).to_array());
    let wisps = 0.625 * d[0] + 0.25 * d[1] + 0.125 * d[2];
    remap(covered, wisps * p.detail_strength, 1.0)
}

/// The interval of `t ≥ 0` where `origin + t·dir` is inside the slab, or `None`.
pub fn slab_interval(bottom: f64, top: f64, origin: DVec3, dir: DVec3) -> Option<(f64, f64)> {
    if dir.y.abs() < 1e-12 {
        // Level ray: inside for ever, or never.
        return (bottom..=top)
            .contains(&origin.y)
            .then_some((0.0, f64::INFINITY));
    }
    let (a, b) = ((bottom - origin.y) / dir.y, (top - origin.y) / dir.y);
    let (near, far) = (a.min(b).max(0.0), a.max(b));
    (far > near).then_some((near, far))
}

/// Light reaching the end of a ray and how much of what lies behind shows through.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayResult {
    /// In-scattered radiance.
    pub light: DVec3,
    /// Transmittance, 0..1.
    pub transmittance: f64,
}

/// Optical depth of the coarse density from `x` towards the sun through the layer,
/// over at most `max_len` metres, in `steps` steps whose lengths grow linearly (step
/// j spans `len·(j/n)²` to `len·((j+1)/n)²`): the nearest cloud shades the most.
pub fn sun_optical_depth(
    noise: &CloudNoise,
    p: &CloudParams,
    x: DVec3,
    steps: u32,
    max_len: f64,
) -> f64 {
    let Some((_, exit)) = slab_interval(p.bottom, p.top, x, p.sun_dir) else {
        return 0.0;
    };
    let len = exit.min(max_len);
    let n = f64::from(steps.max(1));
    (0..steps.max(1))
        .map(|j| {
            let (a, b) = (f64::from(j) / n, f64::from(j + 1) / n);
            let (a, b) = (len * a * a, len * b * b);
            coarse_density(noise, p, x + p.sun_dir * (0.5 * (a + b))) * p.extinction * (b - a)
        })
        .sum()
}

/// Sunlight the layer lets through to the point `p0` on the plane y = 0 (and to
/// everything below the layer on the sun ray through it): Beer-Lambert over the coarse
/// density, `steps` midpoint steps across the layer. 1 with the sun below 0.01 rad.
pub fn shadow_transmittance(noise: &CloudNoise, p: &CloudParams, p0: DVec3, steps: u32) -> f64 {
    let sun = p.sun_dir;
    if sun.y < 0.01 {
        return 1.0;
    }
    let (t0, t1) = ((p.bottom - p0.y) / sun.y, (p.top - p0.y) / sun.y);
    let dt = (t1 - t0) / f64::from(steps.max(1));
    let depth: f64 = (0..steps.max(1))
        .map(|i| coarse_density(noise, p, p0 + sun * (t0 + (f64::from(i) + 0.5) * dt)))
        .sum();
    (-depth * dt * p.extinction).exp()
}

/// Octaves of the multiple-scattering approximation (Wrenninge 2013, as in Hillaire
/// 2016): octave i scatters aⁱ as much, sees bⁱ of the optical depth and a phase of
/// cⁱ·g, standing in for light that bounced inside the cloud before leaving it.
pub const SCATTER_OCTAVES: u32 = 3;
const OCTAVE_A: f64 = 0.5;
const OCTAVE_B: f64 = 0.5;
const OCTAVE_C: f64 = 0.5;

/// Sun light scattered towards the eye per unit σ: single scattering plus the
/// multiple-scattering octaves, given the optical depth towards the sun.
pub fn sun_scattering(p: &CloudParams, optical_depth: f64, cos_theta: f64) -> f64 {
    let w = p.back_weight.clamp(0.0, 1.0);
    (0..SCATTER_OCTAVES)
        .map(|i| {
            let k = f64::from(i);
            let (a, b, c) = (OCTAVE_A.powf(k), OCTAVE_B.powf(k), OCTAVE_C.powf(k));
            let lobes = (1.0 - w) * henyey_greenstein(c * p.g_forward, cos_theta)
                + w * henyey_greenstein(c * p.g_back, cos_theta);
            a * (-b * optical_depth).exp() * lobes
        })
        .sum()
}

/// The density's fade over the last quarter of `range`: the layer ends softly where
/// the march stops instead of in a visible ring.
pub fn range_fade(t: f64, range: f64) -> f64 {
    ((range - t) / (0.25 * range).max(1e-6)).clamp(0.0, 1.0)
}

/// Metres of the light march: longer than the layer is thick is never needed, and the
/// GPU uses the same bound.
pub fn light_march_length(p: &CloudParams) -> f64 {
    (p.top - p.bottom).min(1200.0)
}

/// Marches `origin + t·dir` for `t` in the layer, up to `min(range, scene_t)`, with
/// `steps` steps starting at `jitter` (0..1) of the first, `light_steps` towards the
/// sun at each; energy-conserving integration of each step (Hillaire 2016).
pub fn march(
    noise: &CloudNoise,
    p: &CloudParams,
    origin: DVec3,
    dir: DVec3,
    scene_t: f64,
    (steps, light_steps, jitter): (u32, u32, f64),
) -> RayResult {
    let mut result = RayResult {
        light: DVec3::ZERO,
        transmittance: 1.0,
    };
    let Some((t0, t1)) = slab_interval(p.bottom, p.top, origin, dir) else {
        return result;
    };
    let t1 = t1.min(p.range).min(scene_t);
    if t1.is_nan() || t1 <= t0 || steps == 0 {
        return result;
    }
    let dt = (t1 - t0) / f64::from(steps);
    let cos_theta = dir.dot(p.sun_dir);
    for i in 0..steps {
        let t = t0 + (f64::from(i) + jitter) * dt;
        let x = origin + dir * t;
        let sigma = density(noise, p, x) * p.extinction * range_fade(t, p.range);
        if sigma <= 0.0 {
            continue;
        }
        let depth = sun_optical_depth(noise, p, x, light_steps, light_march_length(p));
        let sun = p.sun_color * sun_scattering(p, depth, cos_theta);
        // Sky light arrives from every direction: ∫ L·p dω = L for any phase p.
        let scattered = (sun + p.ambient) * sigma;
        let step_t = (-sigma * dt).exp();
        // ∫₀^dt S·e^(−σs) ds = S·(1 − e^(−σ·dt))/σ: exact for a constant step.
        result.light += result.transmittance * scattered * (1.0 - step_t) / sigma;
        result.transmittance *= step_t;
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clouds::noise::{NoiseParams, generate};

    fn noise() -> CloudNoise {
        generate(NoiseParams {
            seed: 11,
            base_size: 32,
            detail_size: 16,
        })
    }

    #[test]
    fn henyey_greenstein_integrates_to_one_and_stays_finite() {
        // ∫ p dΩ = 2π ∫₋₁¹ p(μ) dμ. A sharp lobe sits at μ = ±1, so each half is
        // integrated in x with μ = ±(1 − x²), which crowds the points there (Simpson's
        // rule, 20,000 intervals a half).
        let simpson = |f: &dyn Fn(f64) -> f64| {
            let n = 20_000;
            let h = 1.0 / f64::from(n);
            (0..=n)
                .map(|i| {
                    let w = if i == 0 || i == n {
                        1.0
                    } else if i % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    w * f(f64::from(i) * h)
                })
                .sum::<f64>()
                * h
                / 3.0
        };
        for g in [-0.99, -0.9, -0.5, 0.0, 0.3, 0.6, 0.9, 0.99] {
            let upper = simpson(&|x: f64| henyey_greenstein(g, 1.0 - x * x) * 2.0 * x);
            let lower = simpson(&|x: f64| henyey_greenstein(g, x * x - 1.0) * 2.0 * x);
            let integral = 2.0 * std::f64::consts::PI * (upper + lower);
            assert!((integral - 1.0).abs() < 1e-3, "g = {g}: {integral}");
        }
        for g in [-0.999, 0.999, 1.0, -1.0] {
            for mu in [-1.0, 1.0, 0.0] {
                let v = henyey_greenstein(g, mu);
                assert!(v.is_finite() && v >= 0.0, "g {g} μ {mu}: {v}");
            }
        }
        assert!((henyey_greenstein(0.0, 0.3) - 1.0 / (4.0 * std::f64::consts::PI)).abs() < 1e-15);
    }

    #[test]
    fn height_profile_peaks_at_one_near_the_bottom() {
        let peak = height_profile(13.5f64.ln() / 50.0);
        assert!((peak - 1.0).abs() < 1e-12, "{peak}");
        let near = [0.9999, 1.0001].map(|f| height_profile(f * 13.5f64.ln() / 50.0));
        assert!(near.iter().all(|v| *v < 1.0), "it is the maximum: {near:?}");
        assert_eq!(height_profile(-0.1), 0.0);
        assert_eq!(height_profile(1.1), 0.0);
        assert!(height_profile(0.1) > height_profile(0.9));
    }

    #[test]
    fn transmittance_falls_along_a_ray_and_stays_in_zero_one() {
        let noise = noise();
        let p = CloudParams {
            coverage: 1.0,
            extinction: 0.05,
            ..CloudParams::default()
        };
        let dir = DVec3::new(0.3, 0.5, -0.8).normalize();
        let mut last = 1.0;
        for range in [500.0, 1000.0, 2000.0, 3000.0, 4000.0, 8000.0] {
            let r = march(
                &noise,
                &CloudParams { range, ..p },
                DVec3::ZERO,
                dir,
                f64::INFINITY,
                (256, 4, 0.5),
            );
            assert!((0.0..=1.0).contains(&r.transmittance), "{r:?}");
            // Each range is marched in 256 steps of its own length, so two ranges agree
            // only to the discretisation: ≈1e-3 of the optical depth at 256 steps.
            let (depth, before) = (-r.transmittance.ln(), -f64::ln(last));
            assert!(
                depth >= before * (1.0 - 1e-3),
                "monotonic in range: {last} then {}",
                r.transmittance
            );
            assert!(r.light.is_finite() && r.light.min_element() >= 0.0);
            last = r.transmittance;
        }
        assert!(last < 0.9, "this ray meets cloud: {last}");
    }

    #[test]
    fn no_range_no_clouds_and_the_horizon_is_finite() {
        let noise = noise();
        let p = CloudParams::default();
        let up = DVec3::Y;
        let none = march(
            &noise,
            &CloudParams { range: 0.0, ..p },
            DVec3::ZERO,
            up,
            f64::INFINITY,
            (32, 6, 0.5),
        );
        assert_eq!((none.light, none.transmittance), (DVec3::ZERO, 1.0));
        // A ray grazing the layer from inside it, level and just above level.
        let inside = DVec3::new(0.0, 1500.0, 0.0);
        for dir in [
            DVec3::X,
            DVec3::new(1.0, 1e-9, 0.0).normalize(),
            DVec3::new(1.0, -1e-7, 0.0).normalize(),
        ] {
            let far = CloudParams {
                range: 50_000.0,
                coverage: 0.8,
                ..p
            };
            let r = march(&noise, &far, inside, dir, f64::INFINITY, (64, 6, 0.5));
            assert!(
                r.light.is_finite() && (0.0..=1.0).contains(&r.transmittance),
                "{dir}: {r:?}"
            );
        }
        // From above the layer looking down, and from inside it, clouds are seen, and
        // more of them the higher the coverage.
        let seen = |coverage: f64, from: DVec3, dir: DVec3| {
            let cover = CloudParams {
                coverage,
                extinction: 0.05,
                range: 5000.0,
                ..p
            };
            (0..40)
                .filter(|i| {
                    let at = from + DVec3::new(f64::from(*i) * 731.0, 0.0, f64::from(*i) * 277.0);
                    march(&noise, &cover, at, dir, f64::INFINITY, (96, 2, 0.5)).transmittance < 0.99
                })
                .count()
        };
        let above = DVec3::new(0.0, 2500.0, 0.0);
        let (thin, thick) = (
            seen(0.2, above, DVec3::NEG_Y),
            seen(0.95, above, DVec3::NEG_Y),
        );
        assert!(
            thick > 20 && thick > thin,
            "from above: {thin} then {thick} of 40 columns"
        );
        assert_eq!(seen(0.0, above, DVec3::NEG_Y), 0, "no coverage, no cloud");
        // Inside, low in the layer where the seed's profile puts the cloud.
        let low = DVec3::new(0.0, 1000.0, 0.0);
        let sideways = DVec3::new(0.6, 0.02, 0.8).normalize();
        assert!(
            seen(0.95, low, sideways) > 20,
            "from inside: {}",
            seen(0.95, low, sideways)
        );
    }

    #[test]
    fn slab_interval_handles_every_side() {
        let (b, t) = (100.0, 200.0);
        assert_eq!(
            slab_interval(b, t, DVec3::ZERO, DVec3::Y),
            Some((100.0, 200.0))
        );
        assert_eq!(
            slab_interval(b, t, DVec3::ZERO, DVec3::NEG_Y),
            None,
            "looking away"
        );
        assert_eq!(
            slab_interval(b, t, DVec3::new(0.0, 150.0, 0.0), DVec3::Y),
            Some((0.0, 50.0))
        );
        assert_eq!(
            slab_interval(b, t, DVec3::new(0.0, 300.0, 0.0), DVec3::NEG_Y),
            Some((100.0, 200.0))
        );
        assert_eq!(
            slab_interval(b, t, DVec3::new(0.0, 150.0, 0.0), DVec3::X),
            Some((0.0, f64::INFINITY))
        );
        assert_eq!(slab_interval(b, t, DVec3::ZERO, DVec3::X), None);
    }

    #[test]
    fn the_scene_depth_stops_the_ray() {
        let noise = noise();
        let p = CloudParams {
            coverage: 0.95,
            extinction: 0.05,
            ..CloudParams::default()
        };
        let r = march(&noise, &p, DVec3::ZERO, DVec3::Y, 50.0, (32, 6, 0.5));
        assert_eq!(
            r.transmittance, 1.0,
            "an object 50 m away is in front of every cloud"
        );
    }
}
