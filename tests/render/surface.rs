//! A window on a driver without surface view formats is configured in the plain format
//! (see `render::gpu::surface_formats`): the frame's bytes must be the same as through
//! the plain view of an sRGB texture.

use vidda::render::Gpu;
use vidda::render::extract::RenderScene;
use vidda::render::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget, write_hdr};
use vidda::render::passes::tonemap::TonemapPass;
use vidda::render::passes::{Encode, FrameResources, Gpu as PassGpu, Pass, PassInputs};
use vidda::render::scene_gpu::SceneGpu;

/// The tone-mapped output of `hdr` drawn into a target of `format`.
fn tone_map_into(gpu: &Gpu, hdr: &[[f32; 3]], format: wgpu::TextureFormat) -> image::RgbaImage {
    let (w, h) = (64, 36);
    let frame = FrameResources::new(&gpu.device, w, h);
    let mut tonemap = TonemapPass::new(&gpu.device, format, &frame);
    let target = OffscreenTarget::with_format(&gpu.device, w, h, format);
    write_hdr(&gpu.queue, &frame.hdr.texture, hdr);
    // Dither on: the pass's whole output path, noise included.
    let scene = RenderScene {
        exposure: 1.0,
        dither: true,
        ..Default::default()
    };
    let data = SceneGpu::new(gpu);
    let inputs = PassInputs {
        scene: &scene,
        ui: None,
        data: &data,
    };
    let pass_gpu = PassGpu {
        device: &gpu.device,
        queue: &gpu.queue,
    };
    tonemap.prepare(&pass_gpu, &frame, &inputs);
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    {
        let mut ctx = Encode::new(&mut encoder, &frame, &target.output, pass_gpu, None);
        tonemap.encode(&mut ctx, &inputs);
    }
    gpu.queue.submit([encoder.finish()]);
    target
        .read(&gpu.device, &gpu.queue)
        .expect("read the output")
}

#[test]
fn the_plain_surface_format_shows_the_same_bytes_as_the_srgb_one() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    // A ramp from black to beyond white, so every tone and the clip are covered.
    let hdr: Vec<[f32; 3]> = (0..64 * 36)
        .map(|i| {
            let v = (i % 64) as f32 / 16.0;
            [v, v * 0.5, v * 0.25]
        })
        .collect();
    let srgb = tone_map_into(&gpu, &hdr, OFFSCREEN_FORMAT);
    let plain = tone_map_into(&gpu, &hdr, OFFSCREEN_FORMAT.remove_srgb_suffix());
    assert!(
        srgb.pixels().any(|p| p[0] > 200) && srgb.pixels().any(|p| p[0] < 20),
        "the ramp spans dark to bright"
    );
    assert_eq!(
        srgb.as_raw(),
        plain.as_raw(),
        "the same bytes reach the screen"
    );
}
