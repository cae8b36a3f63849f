//! Thin objects against the clouds: where every low-resolution ray went past an
//! object, the upsampling must not paint the cloud behind it over it.

use glam::Vec3;
use vidda::game::Settings;
use vidda::game::settings::CloudResolution;
use vidda::scene::SceneDesc;

use crate::clouds::{open_sky, render, render_frames, tall_box};

/// Largest channel difference of two images at `pixels`, in 8-bit levels, and how
/// many of those pixels differ at all.
fn worst_difference(
    a: &image::RgbaImage,
    b: &image::RgbaImage,
    pixels: &[(u32, u32)],
) -> (u8, usize) {
    let diff = |&(x, y): &(u32, u32)| {
        let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
        (0..3).map(|c| p[c].abs_diff(q[c])).max().unwrap_or(0)
    };
    let worst = pixels.iter().map(diff).max().unwrap_or(0);
    (worst, pixels.iter().filter(|p| diff(p) > 0).count())
}

/// How a 0.3 m pole 20 m ahead of `sky`'s camera fares at each of `resolutions`,
/// 320x180 (about 2 px wide): thin enough that the quarter- and half-resolution
/// marches' rays can all miss it. One line per resolution that changed any of its
/// pixels against the same frame without clouds, in 8-bit levels.
fn cloud_on_a_thin_pole(sky: &SceneDesc, resolutions: &[CloudResolution]) -> Vec<String> {
    let size = (320, 180);
    let mut scene = sky.clone();
    let pole = tall_box(
        sky.spawn + Vec3::new(1.0, 0.0, -20.0),
        Vec3::new(0.3, 160.0, 0.3),
    );
    scene.entities.push(pole);
    let dense = Settings {
        cloud_coverage: 0.8,
        cloud_shadows: false,
        ..Settings::default()
    };
    let clear = Settings {
        clouds: false,
        ..dense.clone()
    };
    let empty = render(sky.clone(), clear.clone(), size);
    let plain = render(scene.clone(), clear.clone(), size);
    let pole: Vec<(u32, u32)> = plain
        .enumerate_pixels()
        .filter(|&(x, y, p)| p != empty.get_pixel(x, y))
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(
        (150..1500).contains(&pole.len()),
        "the pole covers {} pixels",
        pole.len()
    );
    // The sky 4 px left of the pole, where it is not the pole itself.
    let beside: Vec<(u32, u32)> = pole
        .iter()
        .map(|&(x, y)| (x.saturating_sub(4), y))
        .filter(|p| !pole.contains(p))
        .collect();
    let mut clouded = Vec::new();
    for &resolution in resolutions {
        // Temporal: a few frames, so the pole's pixels are reprojected from history too.
        let frames = if resolution == CloudResolution::Temporal {
            4
        } else {
            1
        };
        let cloudy = Settings {
            cloud_resolution: resolution,
            ..dense.clone()
        };
        let with = render_frames(scene.clone(), cloudy, size, frames);
        let without = render_frames(scene.clone(), clear.clone(), size, frames);
        let (_, sky_changed) = worst_difference(&with, &without, &beside);
        assert!(
            2 * sky_changed > beside.len(),
            "{resolution:?}: the pole stands against cloud ({sky_changed} of {} beside it)",
            beside.len()
        );
        let (worst, changed) = worst_difference(&with, &without, &pole);
        if changed > 0 {
            clouded.push(format!(
                "{resolution:?}: {changed} of {} pixels, by up to {worst} levels",
                pole.len()
            ));
        }
    }
    clouded
}

/// The pole's surface is in front of the layer, so its pixels must be what they are
/// without clouds: the composite writes hdr · 1 + 0 there, so not one 8-bit level may
/// change (dither is off). Quarter resolution used to renormalise the depth weights of
/// rays that all went past the pole and paint their cloud over it.
#[test]
fn a_thin_pole_in_front_of_the_layer_gets_no_cloud_at_any_resolution() {
    let clouded = cloud_on_a_thin_pole(
        &open_sky(35.0),
        &[
            CloudResolution::Quarter,
            CloudResolution::Half,
            CloudResolution::Full,
            CloudResolution::Temporal,
        ],
    );
    assert!(
        clouded.is_empty(),
        "cloud drawn over the pole: {}",
        clouded.join("; ")
    );
}

/// Inside the layer, in clear air: no ray near the pole meets cloud within its 20 m,
/// so at full resolution its pixels keep their colour, and the low resolutions, whose
/// rays went past it to the cloud behind, must not paint that cloud over it either.
#[test]
fn a_thin_pole_in_clear_air_inside_the_layer_gets_no_cloud() {
    let settings = Settings::default();
    let mut inside = open_sky(-20.0);
    inside.spawn = Vec3::new(0.0, 0.5 * (settings.cloud_bottom + settings.cloud_top), 0.0);
    let clouded = cloud_on_a_thin_pole(
        &inside,
        &[
            CloudResolution::Full,
            CloudResolution::Quarter,
            CloudResolution::Half,
            CloudResolution::Temporal,
        ],
    );
    assert!(
        clouded.is_empty(),
        "cloud drawn over the pole: {}",
        clouded.join("; ")
    );
}
