//! The daytime sky cubemap: a pale horizon deepening to a blue zenith, a dark ground below
//! the horizon, faint cirrus, a soft glow and a bright disc where the scene's sun is.
//!
//! The sky is a function of direction only, so adjacent faces agree along their shared
//! edges by construction; what must be right is the face/texel → direction mapping, which
//! follows the cube-map convention wgpu, Vulkan and OpenGL sample with (tested below).

use glam::Vec3;

use crate::noise::{gradient, hash3, unit};
use crate::tiles::smoothstep;

/// Face file stems in cube-array layer order: +X, −X, +Y, −Y, +Z, −Z.
pub const FACES: [&str; 6] = ["px", "nx", "py", "ny", "pz", "nz"];

/// Direction the default scene's sunlight travels (`src/scene/builtin.rs`).
const LIGHT_TRAVELS: Vec3 = Vec3::new(0.8, -0.9, -0.5);
/// Angular radius of the sun disc. The real sun's 0.27° would be ~3 texels wide at 512²;
/// 1.2° makes a disc that reads as the sun.
const SUN_RADIUS_DEG: f32 = 1.2;
/// Linear colour of the sun disc: far above 1 so it saturates to white after encoding.
const SUN: Vec3 = Vec3::new(4.0, 3.8, 3.4);
/// Tint of the glow around the sun (linear).
const GLOW: Vec3 = Vec3::new(1.0, 0.82, 0.58);
/// Sky straight up (linear).
const ZENITH: Vec3 = Vec3::new(0.09, 0.24, 0.62);
/// Sky at the horizon (linear).
const HORIZON: Vec3 = Vec3::new(0.60, 0.73, 0.88);
/// Ground just below the horizon, hazy (linear).
const GROUND_NEAR: Vec3 = Vec3::new(0.13, 0.12, 0.10);
/// Ground straight down (linear).
const GROUND_FAR: Vec3 = Vec3::new(0.045, 0.042, 0.037);
/// Seed of the cirrus noise.
const SEED: u32 = 0x5c1e_5000;

/// Unit vector toward the sun: where the scene's sunlight comes *from*.
pub fn sun_direction() -> Vec3 {
    -LIGHT_TRAVELS.normalize()
}

/// The (unnormalised) direction through face coordinates `(s, t)` in `[0, 1]` of `face`
/// (index into [`FACES`]): the inverse of [`direction_to_face`].
pub fn face_direction(face: usize, s: f32, t: f32) -> Vec3 {
    let (sc, tc) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    match face {
        0 => Vec3::new(1.0, -tc, -sc),
        1 => Vec3::new(-1.0, -tc, sc),
        2 => Vec3::new(sc, 1.0, tc),
        3 => Vec3::new(sc, -1.0, -tc),
        4 => Vec3::new(sc, -tc, 1.0),
        _ => Vec3::new(-sc, -tc, -1.0),
    }
}

/// Which face a direction samples and where, per the cube-map table: the major axis picks
/// the face, `(sc, tc)` come from the table, `s = (sc/|ma| + 1)/2`, `t = (tc/|ma| + 1)/2`.
#[cfg_attr(
    not(test),
    expect(
        dead_code,
        reason = "the sampler does this mapping; here only the tests need it"
    )
)]
pub fn direction_to_face(d: Vec3) -> (usize, f32, f32) {
    let a = d.abs();
    let (face, ma, sc, tc) = if a.x >= a.y && a.x >= a.z {
        if d.x > 0.0 {
            (0, a.x, -d.z, -d.y)
        } else {
            (1, a.x, d.z, -d.y)
        }
    } else if a.y >= a.z {
        if d.y > 0.0 {
            (2, a.y, d.x, d.z)
        } else {
            (3, a.y, d.x, -d.z)
        }
    } else if d.z > 0.0 {
        (4, a.z, d.x, -d.y)
    } else {
        (5, a.z, -d.x, -d.y)
    };
    (face, (sc / ma + 1.0) * 0.5, (tc / ma + 1.0) * 0.5)
}

/// Faint cirrus streaks: noise on a cloud deck projected over the sky, stretched along one
/// axis. Returns coverage in `[0, 1]`.
fn cirrus(d: Vec3) -> f32 {
    if d.y <= 0.02 {
        return 0.0;
    }
    let (x, z) = (d.x / d.y, d.z / d.y);
    // Rotate so the streaks do not line up with the world axes, then stretch.
    let (a, b) = (0.8 * x + 0.6 * z, -0.6 * x + 0.8 * z);
    let (mut a, mut b) = (a * 0.6, b * 3.0);
    let (mut sum, mut weight) = (0.0, 0.5);
    for o in 0..5 {
        sum += weight * gradient(a, b, 1 << 16, SEED + o);
        a *= 2.0;
        b *= 2.0;
        weight *= 0.5;
    }
    // Fade out toward the horizon, where the projected deck compresses the streaks below
    // a texel and they would alias.
    smoothstep(0.12, 0.4, sum) * smoothstep(0.1, 0.45, d.y)
}

/// Linear radiance of the sky in unit direction `d`.
pub fn radiance(d: Vec3) -> Vec3 {
    let up = d.y;
    let sky = {
        let haze = (1.0 - up.max(0.0)).powi(5);
        ZENITH.lerp(HORIZON, haze)
    };
    let ground = GROUND_NEAR.lerp(GROUND_FAR, (-up).max(0.0).powf(0.5));
    // A thin band where the hazy horizon fades into the ground.
    let mut colour = sky.lerp(ground, smoothstep(0.0, 0.04, -up));
    colour = colour.lerp(Vec3::splat(0.9), 0.3 * cirrus(d));

    let sun = sun_direction();
    let angle = d.dot(sun).clamp(-1.0, 1.0).acos();
    colour += GLOW * (0.35 * (-angle / 0.04).exp() + 0.22 * (-angle / 0.3).exp());
    let r = SUN_RADIUS_DEG.to_radians();
    let disc = smoothstep(r + 0.0025, r - 0.0025, angle);
    colour.lerp(SUN, disc)
}

/// The sRGB transfer function applied to one linear component in `[0, 1]`.
pub fn srgb_encode(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Renders one `size`×`size` face as sRGB RGB8, row 0 at `t = 0`, column 0 at `s = 0`,
/// each texel sampled at its centre. A ±½-step hash dither breaks up banding in the
/// smooth gradient; it is per texel, so it cannot open a seam.
pub fn render_face(face: usize, size: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(size * size * 3);
    for y in 0..size {
        for x in 0..size {
            let s = (x as f32 + 0.5) / size as f32;
            let t = (y as f32 + 0.5) / size as f32;
            let c = radiance(face_direction(face, s, t).normalize());
            for (k, v) in c.to_array().into_iter().enumerate() {
                let dither = unit(hash3(x as u32, y as u32, (face * 3 + k) as u32)) - 0.5;
                out.push((srgb_encode(v) * 255.0 + dither).round().clamp(0.0, 255.0) as u8);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::{hash, unit};

    /// Directions spread over the sphere, from the hash (uniform in a cube, then
    /// normalised: not uniform on the sphere, but covering every face and edge).
    fn directions(count: u32) -> impl Iterator<Item = Vec3> {
        (0..count).filter_map(|i| {
            let c = |k: u32| 2.0 * unit(hash(i * 3 + k)) - 1.0;
            let d = Vec3::new(c(0), c(1), c(2));
            (d.length() > 1e-3).then(|| d.normalize())
        })
    }

    #[test]
    fn face_mapping_round_trips() {
        for d in directions(10_000) {
            let (face, s, t) = direction_to_face(d);
            assert!(
                (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t),
                "{d} → {s}, {t}"
            );
            let back = face_direction(face, s, t).normalize();
            assert!(
                back.angle_between(d) < 1e-3,
                "{d} → face {face} ({s}, {t}) → {back}"
            );
        }
    }

    #[test]
    fn face_centres_look_along_their_axes() {
        let axes = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
        for (face, axis) in axes.into_iter().enumerate() {
            assert_eq!(face_direction(face, 0.5, 0.5), axis, "face {}", FACES[face]);
        }
        // +Z's row 0 is at t = 0, i.e. tc = −1, i.e. y = +1: the top of the image is up.
        assert!(face_direction(4, 0.5, 0.0).y > 0.0);
    }

    #[test]
    fn brightest_texels_are_on_the_sun() {
        let size = crate::SKY_SIZE;
        let sun = sun_direction();
        let mut best = (0u32, Vec::new());
        for face in 0..6 {
            let pixels = render_face(face, size);
            for (i, px) in pixels.chunks_exact(3).enumerate() {
                let sum: u32 = px.iter().map(|&c| u32::from(c)).sum();
                let (s, t) = ((i % size) as f32 + 0.5, (i / size) as f32 + 0.5);
                let d = face_direction(face, s / size as f32, t / size as f32).normalize();
                if sum > best.0 {
                    best = (sum, vec![d]);
                } else if sum == best.0 {
                    best.1.push(d);
                }
            }
        }
        for d in &best.1 {
            let deg = d.angle_between(sun).to_degrees();
            assert!(deg < 2.0, "a brightest texel is {deg}° from the sun");
        }
        assert!(!best.1.is_empty());
    }

    #[test]
    fn looking_down_is_dark_ground_and_up_is_blue() {
        let down = radiance(-Vec3::Y);
        let up = radiance(Vec3::Y);
        assert!(down.max_element() < 0.15, "ground, not sky: {down}");
        assert!(up.z > up.x && up.z > 0.4, "zenith blue: {up}");
    }
}
