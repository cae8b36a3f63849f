//! The skybox pass alone: each face loads (or falls back) on its own, and a sky seen
//! small reads its mip levels instead of aliasing level 0.

use std::path::Path;
use vidda::render::scene_gpu::SceneGpu;

use glam::Vec3;
use vidda::render::Gpu;
use vidda::render::extract::{CameraView, RenderScene};
use vidda::render::offscreen::{OffscreenTarget, read_hdr};
use vidda::render::passes::skybox::{FACES, SKY_RADIANCE, SkyboxPass};
use vidda::render::passes::{Encode, FrameResources, Gpu as PassGpu, Pass, PassInputs};

fn gpu() -> Gpu {
    Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)")
}

#[test]
fn one_missing_face_falls_back_alone() {
    let scratch = tempfile::tempdir().expect("temporary folder");
    // +X, the first face, is missing: it used to set the size all six must have.
    for name in &FACES[1..] {
        image::RgbImage::from_pixel(16, 16, image::Rgb([90, 140, 200]))
            .save(scratch.path().join(format!("{name}.png")))
            .expect("write face");
    }
    let gpu = gpu();
    let sky = SkyboxPass::new(&gpu.device, &gpu.queue, scratch.path());
    let fallbacks: Vec<&str> = sky
        .loads
        .iter()
        .zip(FACES)
        .filter(|(load, _)| load.fallback.is_some())
        .map(|(_, face)| face)
        .collect();
    assert_eq!(fallbacks, ["px"], "only the missing face is a checker");
}

/// Six faces of a one-texel black and white checker: 50 % light on average.
fn checker_faces(dir: &Path, size: u32) {
    for name in FACES {
        image::RgbImage::from_fn(size, size, |x, y| {
            let v = if (x + y) % 2 == 0 { 255 } else { 0 };
            image::Rgb([v, v, v])
        })
        .save(dir.join(format!("{name}.png")))
        .expect("write face");
    }
}

/// The sky alone in HDR at `w × h`, looking along `forward`.
fn sky_hdr(dir: &Path, w: u32, h: u32, forward: Vec3) -> Vec<[f32; 3]> {
    let gpu = gpu();
    let frame = FrameResources::new(&gpu.device, w, h);
    let target = OffscreenTarget::new(&gpu.device, w, h);
    let mut sky = SkyboxPass::new(&gpu.device, &gpu.queue, dir);
    let scene = RenderScene {
        skybox: true,
        camera: CameraView {
            forward,
            ..CameraView::default()
        },
        ..RenderScene::default()
    };
    let data = SceneGpu::new(&gpu);
    let inputs = PassInputs {
        scene: &scene,
        ui: None,
        data: &data,
    };
    let pass_gpu = || PassGpu {
        device: &gpu.device,
        queue: &gpu.queue,
    };
    sky.prepare(&pass_gpu(), &frame, &inputs);
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    {
        // Depth starts at 0 (the far plane): the sky covers every pixel.
        let mut ctx = Encode::new(&mut encoder, &frame, &target.output, pass_gpu(), None);
        sky.encode(&mut ctx, &inputs);
    }
    gpu.queue.submit([encoder.finish()]);
    read_hdr(&gpu.device, &gpu.queue, &frame.hdr.texture).expect("read HDR")
}

#[test]
fn a_sky_seen_small_reads_its_mips() {
    let scratch = tempfile::tempdir().expect("temporary folder");
    checker_faces(scratch.path(), 256);
    // 90° of sky over 18 pixels: about 14 texels per pixel, so the 32×32 mip (and
    // below) is the right one, where the checker has averaged to 50 % light.
    let hdr = sky_hdr(
        scratch.path(),
        32,
        18,
        Vec3::new(0.3, 0.2, -1.0).normalize(),
    );
    let expected = 0.5 * SKY_RADIANCE;
    let worst = hdr
        .iter()
        .flat_map(|p| p.iter())
        .map(|c| (c - expected).abs() / expected)
        .fold(0.0f32, f32::max);
    assert!(
        worst < 0.05,
        "every pixel is the checker's average {expected:.3} within 5 %; worst off by {:.0} %",
        worst * 100.0
    );
}
