//! Live reload of a shader on the GPU: a broken file keeps the old pipeline drawing
//! and says where it is wrong; the fixed file's change shows in the next frame.

use vidda::frame::Offscreen;
use vidda::render::shaders::{Builtin, Edited, Folder, ShaderError};
use vidda::render::{Gpu, Renderer};

const TONEMAP: &str = include_str!("../../shaders/tonemap.wgsl");

/// Rebuilds the shipped shader `name` with its own file's text replaced by `text`.
fn reload_edited(renderer: &mut Renderer, name: &str, text: &str) -> Result<bool, ShaderError> {
    let files = Edited {
        base: &Builtin,
        name,
        text,
    };
    renderer.reload_shader(&files, name)
}

/// Mean red and blue of a frame of nothing (the clear colour, a daytime blue).
fn red_blue(gpu: &Gpu, offscreen: &mut Offscreen) -> (f64, f64) {
    offscreen.frame(1.0 / 60.0);
    let image = offscreen.image(gpu).expect("read back");
    let n = f64::from(image.width() * image.height());
    let sum = |c: usize| image.pixels().map(|p| f64::from(p[c])).sum::<f64>() / n;
    (sum(0), sum(2))
}

#[test]
fn a_broken_shader_keeps_the_last_good_one_and_the_fixed_one_shows() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let mut offscreen = crate::bare::bare(&gpu, (16, 16));
    let (red, blue) = red_blue(&gpu, &mut offscreen);
    assert!(
        blue > red + 40.0,
        "the sky is blue: red {red:.0}, blue {blue:.0}"
    );

    // A syntax error on a known line: the message names file, line and column.
    let broken = format!("{TONEMAP}\nfn broken() {{ let x = ; }}\n");
    let line = broken.lines().count() as u32;
    let column = "fn broken() { let x = ".len() as u32 + 1;
    // Its line in tonemap.wgsl, although the fullscreen part comes before it.
    let err = reload_edited(&mut offscreen.driver.renderer, "tonemap.wgsl", &broken)
        .expect_err("a syntax error is refused");
    assert_eq!(err.location, Some((line, column)), "{err}");
    assert!(
        err.to_string()
            .starts_with(&format!("shaders/tonemap.wgsl:{line}:{column}: ")),
        "{err}"
    );
    // Valid WGSL the pipeline cannot use (its entry point is gone): refused too.
    let renamed = TONEMAP.replace("fn fs_tonemap(", "fn fs_renamed(");
    let err = reload_edited(&mut offscreen.driver.renderer, "tonemap.wgsl", &renamed)
        .expect_err("a missing entry point is refused");
    assert!(
        err.to_string().starts_with("shaders/tonemap.wgsl: "),
        "{err}"
    );
    assert_eq!(
        red_blue(&gpu, &mut offscreen),
        (red, blue),
        "the old pipeline still draws, exactly as before"
    );
    assert_eq!(
        gpu.errors.count(),
        0,
        "nothing reached the uncaptured handler"
    );

    // The fix swaps red and blue, which the next frame shows.
    let fixed = TONEMAP.replace(
        "var encoded = linear_to_srgb(mapped);",
        "var encoded = linear_to_srgb(mapped).bgr;",
    );
    assert_ne!(fixed, TONEMAP, "the line to change is in tonemap.wgsl");
    assert_eq!(
        reload_edited(&mut offscreen.driver.renderer, "tonemap.wgsl", &fixed),
        Ok(true)
    );
    let (new_red, new_blue) = red_blue(&gpu, &mut offscreen);
    assert!(
        (new_red - blue).abs() < 2.0 && (new_blue - red).abs() < 2.0,
        "red and blue swapped: ({red:.0}, {blue:.0}) → ({new_red:.0}, {new_blue:.0})"
    );
    assert_eq!(
        reload_edited(
            &mut offscreen.driver.renderer,
            "seed_bloom.wgsl",
            "not wgsl"
        ),
        Ok(false),
        "a shader the frame does not use is not compiled"
    );
    assert_eq!(gpu.errors.count(), 0);
}

/// The default scene (clouds, bloom, sky, parallax) at `size`, through the frame
/// driver: one [`Offscreen`] per renderer a test compares.
pub fn default_scene_views<const N: usize>(gpu: &Gpu, size: (u32, u32)) -> [Offscreen; N] {
    std::array::from_fn(|_| {
        let scene = vidda::scene::default_scene();
        Offscreen::new(gpu, &scene, vidda::game::Settings::default(), size).expect("the scene")
    })
}

/// Frames `0..frames` of every view (each game steps alike); the last frame of each.
pub fn default_scene_frames(
    gpu: &Gpu,
    views: &mut [Offscreen],
    frames: u32,
) -> Vec<image::RgbaImage> {
    for _ in 0..frames {
        for view in views.iter_mut() {
            view.frame(1.0 / 60.0);
        }
    }
    views
        .iter()
        .map(|view| view.image(gpu).expect("read back"))
        .collect()
}

#[test]
fn every_reloadable_shader_rebuilds_its_pipelines_from_its_file() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let (w, h) = (64, 36);
    let mut views = default_scene_views::<2>(&gpu, (w, h));
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    for name in vidda::render::RELOADABLE_SHADERS {
        assert_eq!(
            views[1]
                .driver
                .renderer
                .reload_shader(&Folder::new(&dir), name),
            Ok(true),
            "{name}: a pass rebuilt its pipelines"
        );
    }
    // Every pass of the frame draws with the reloaded pipelines in the second renderer.
    let images = default_scene_frames(&gpu, &mut views, 3);
    let corner = *images[0].get_pixel(0, 0);
    assert!(
        images[0].pixels().filter(|p| **p != corner).count() > 1000,
        "the frame shows a scene, not a flat colour"
    );
    let d = crate::compare::diff(&images[0], &images[1]);
    assert!(
        d.mean < 1e-4 && d.outliers == 0.0,
        "the same files draw the same frame: mean difference {}",
        d.mean
    );
    assert_eq!(gpu.errors.count(), 0);
}
