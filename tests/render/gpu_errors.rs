//! What the device rejects never panics: textures over the device's size limit are
//! downscaled, validation errors come back as errors, a lost device ends a run with
//! a clear message.

use vidda::render::texture::{self, ColorSpace};

/// A device that allows textures of at most `max` texels a side (standing in for an
/// adapter limited to 8192 and a 16384² texture).
fn limited_device(max: u32) -> (wgpu::Device, wgpu::Queue) {
    let instance = vidda::render::Gpu::create_instance();
    let adapter = pollster::block_on(instance.request_adapter(&Default::default()))
        .expect("a GPU adapter (install mesa-vulkan-drivers)");
    let limits = wgpu::Limits {
        max_texture_dimension_2d: max,
        ..wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits())
    };
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_limits: limits,
        ..Default::default()
    }))
    .expect("a device")
}

#[test]
fn a_texture_over_the_device_limit_is_downscaled_not_rejected() {
    let (device, queue) = limited_device(64);
    let image = image::RgbaImage::from_fn(256, 128, |x, y| image::Rgba([x as u8, y as u8, 0, 255]));
    let chain = texture::build_mips(image, ColorSpace::Srgb);
    let view = texture::upload(&device, &queue, &chain, ColorSpace::Srgb, "too wide");
    let uploaded = view.texture();
    assert_eq!(
        (uploaded.width(), uploaded.height()),
        (64, 32),
        "the first mip level that fits"
    );
    assert_eq!(uploaded.mip_level_count() as usize, chain.levels.len() - 2);
}

#[test]
fn rejected_work_is_an_error_that_says_what_was_rejected() {
    use vidda::render::{Gpu, GpuError};
    let gpu = Gpu::headless().expect("a GPU adapter");
    let too_big = || wgpu::TextureDescriptor {
        label: Some("too big"),
        size: wgpu::Extent3d {
            width: gpu.device.limits().max_texture_dimension_2d + 1,
            height: 1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    };
    // Inside a scope: an error naming the step.
    let Err(err) = gpu.scoped("making a texture", || gpu.device.create_texture(&too_big())) else {
        panic!("a texture over the limit is rejected");
    };
    assert!(
        matches!(&err, GpuError::Rejected(m) if m.starts_with("making a texture:")),
        "{err:?}"
    );
    assert_eq!(
        gpu.errors.check(),
        Ok(()),
        "a scoped error is not also uncaptured"
    );
    // Outside any scope wgpu's default handler panicked; now it is recorded.
    let _ = gpu.device.create_texture(&too_big());
    let err = gpu.errors.check().expect_err("recorded");
    assert!(err.to_string().contains("GPU rejected"), "{err}");
    assert!(!gpu.errors.is_lost());
}

#[test]
fn a_lost_device_ends_a_frame_with_a_clear_error() {
    use vidda::render::{Gpu, GpuError};
    let gpu = Gpu::headless().expect("a GPU adapter");
    let mut offscreen = crate::bare::bare(&gpu, (16, 16));
    assert_eq!(gpu.errors.check(), Ok(()));
    // What a driver reset looks like to wgpu.
    gpu.device.destroy();
    // The window's frame: it never waits for assets.
    offscreen.driver.step(1.0 / 60.0);
    offscreen.driver.prepare(None, false);
    offscreen.driver.draw(None, &offscreen.target.output);
    let _ = gpu.device.poll(wgpu::PollType::wait_indefinitely());
    assert!(gpu.errors.is_lost());
    let err = gpu.errors.check().expect_err("lost");
    assert!(matches!(err, GpuError::Lost(_)), "{err:?}");
    assert!(err.to_string().contains("device was lost"), "{err}");
}
