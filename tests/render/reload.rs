//! Live reload of a shader on the GPU: a broken file keeps the old pipeline drawing
//! and says where it is wrong; the fixed file's change shows in the next frame.

use vidda::render::extract::RenderScene;
use vidda::render::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget};
use vidda::render::shaders::{Builtin, Edited, Folder, ShaderError};
use vidda::render::{FrameInputs, Gpu, Renderer};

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

/// Mean red and blue of a frame of the empty scene (the clear colour, a daytime blue).
fn red_blue(gpu: &Gpu, renderer: &mut Renderer, target: &OffscreenTarget) -> (f64, f64) {
    let scene = RenderScene {
        exposure: 1.0,
        ..Default::default()
    };
    let inputs = FrameInputs {
        scene: &scene,
        ui: None,
    };
    renderer.prepare(&inputs);
    let (commands, _) = renderer.encode(&inputs, &target.output);
    renderer.submit(commands);
    let image = target.read(&gpu.device, &gpu.queue).expect("read back");
    let n = f64::from(image.width() * image.height());
    let sum = |c: usize| image.pixels().map(|p| f64::from(p[c])).sum::<f64>() / n;
    (sum(0), sum(2))
}

#[test]
fn a_broken_shader_keeps_the_last_good_one_and_the_fixed_one_shows() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let mut renderer = Renderer::new(&gpu, OFFSCREEN_FORMAT, 16, 16);
    let target = OffscreenTarget::new(&gpu.device, 16, 16);
    let (red, blue) = red_blue(&gpu, &mut renderer, &target);
    assert!(
        blue > red + 40.0,
        "the sky is blue: red {red:.0}, blue {blue:.0}"
    );

    // A syntax error on a known line: the message names file, line and column.
    let broken = format!("{TONEMAP}\nfn broken() {{ let x = ; }}\n");
    let line = broken.lines().count() as u32;
    let column = "fn broken() { let x = ".len() as u32 + 1;
    // Its line in tonemap.wgsl, although the fullscreen part comes before it.
    let err = reload_edited(&mut renderer, "tonemap.wgsl", &broken)
        .expect_err("a syntax error is refused");
    assert_eq!(err.location, Some((line, column)), "{err}");
    assert!(
        err.to_string()
            .starts_with(&format!("shaders/tonemap.wgsl:{line}:{column}: ")),
        "{err}"
    );
    // Valid WGSL the pipeline cannot use (its entry point is gone): refused too.
    let renamed = TONEMAP.replace("fn fs_tonemap(", "fn fs_renamed(");
    let err = reload_edited(&mut renderer, "tonemap.wgsl", &renamed)
        .expect_err("a missing entry point is refused");
    assert!(
        err.to_string().starts_with("shaders/tonemap.wgsl: "),
        "{err}"
    );
    assert_eq!(
        red_blue(&gpu, &mut renderer, &target),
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
        reload_edited(&mut renderer, "tonemap.wgsl", &fixed),
        Ok(true)
    );
    let (new_red, new_blue) = red_blue(&gpu, &mut renderer, &target);
    assert!(
        (new_red - blue).abs() < 2.0 && (new_blue - red).abs() < 2.0,
        "red and blue swapped: ({red:.0}, {blue:.0}) → ({new_red:.0}, {new_blue:.0})"
    );
    assert_eq!(
        reload_edited(&mut renderer, "seed_bloom.wgsl", "not wgsl"),
        Ok(false),
        "a shader the frame does not use is not compiled"
    );
    assert_eq!(gpu.errors.count(), 0);
}

/// The default scene's frames `0..frames` (clouds, bloom, sky, parallax), drawn by
/// each renderer from the same extracted scene; the last frame of each.
pub fn default_scene_frames(
    gpu: &Gpu,
    renderers: &mut [Renderer],
    target: &OffscreenTarget,
    frames: u32,
) -> Vec<image::RgbaImage> {
    let mut game = vidda::game::Game::new(vidda::game::Settings::default());
    vidda::scene::spawn_scene(&mut game.world, &vidda::scene::default_scene())
        .expect("the default scene");
    let mut extractor = vidda::render::Extractor::new(&mut game.world);
    let mut images = Vec::new();
    for frame in 0..frames {
        game.frame(1.0 / 60.0);
        let scene = extractor.extract(&game.world);
        let inputs = FrameInputs { scene, ui: None };
        images.clear();
        for renderer in renderers.iter_mut() {
            renderer.draw_loaded(&inputs, &target.output);
            if frame + 1 == frames {
                images.push(target.read(&gpu.device, &gpu.queue).expect("read back"));
            }
        }
    }
    images
}

#[test]
fn every_reloadable_shader_rebuilds_its_pipelines_from_its_file() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let (w, h) = (64, 36);
    let mut renderers = [
        Renderer::new(&gpu, OFFSCREEN_FORMAT, w, h),
        Renderer::new(&gpu, OFFSCREEN_FORMAT, w, h),
    ];
    let target = OffscreenTarget::new(&gpu.device, w, h);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    for name in vidda::render::RELOADABLE_SHADERS {
        assert_eq!(
            renderers[1].reload_shader(&Folder::new(&dir), name),
            Ok(true),
            "{name}: a pass rebuilt its pipelines"
        );
    }
    // Every pass of the frame draws with the reloaded pipelines in the second renderer.
    let images = default_scene_frames(&gpu, &mut renderers, &target, 3);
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
