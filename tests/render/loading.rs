//! Assets load off the render thread: a frame never reads a file or waits for one,
//! shows the stand-in meanwhile, and the real texture replaces it once a worker has
//! decoded it; `wait_for_assets` is the one call that blocks, for offscreen renders.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use glam::Vec3;
use vidda::frame::Offscreen;
use vidda::game::{Light, LightColors, LightKind, MaterialDesc, Settings, Shape, Transform};
use vidda::render::Gpu;
use vidda::scene::{EntityDesc, SceneDesc};

/// A wall filling the view whose diffuse map is `texture`, lit by ambient light only.
fn wall_scene(texture: &std::path::Path) -> SceneDesc {
    let mut material = MaterialDesc::flat("slow", Vec3::ONE);
    material.maps.diffuse = Some(texture.display().to_string());
    let wall = EntityDesc {
        casts_shadow: true,
        light_shadows: true,
        transform: Transform::from_translation(Vec3::new(0.0, 1.7, -2.0))
            .with_scale(Vec3::new(8.0, 8.0, 0.2)),
        shape: Some(Shape::Cube),
        material: Some(0),
        hitbox: None,
        light: None,
    };
    let sun = EntityDesc {
        casts_shadow: true,
        light_shadows: true,
        transform: Transform::default(),
        shape: None,
        material: None,
        hitbox: None,
        light: Some(Light {
            kind: LightKind::Directional {
                direction: Vec3::new(0.0, 0.0, -1.0),
            },
            colors: LightColors {
                ambient: Vec3::splat(0.6),
                diffuse: Vec3::ZERO,
                specular: Vec3::ZERO,
            },
        }),
    };
    SceneDesc {
        materials: vec![material],
        entities: vec![wall, sun],
        spawn: Vec3::ZERO,
        spawn_yaw: 0.0,
        spawn_pitch: 0.0,
    }
}

/// A red PNG, as bytes.
fn red_png() -> Vec<u8> {
    let image = image::RgbaImage::from_pixel(8, 8, image::Rgba([255, 0, 0, 255]));
    let mut bytes = Vec::new();
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .expect("encode");
    bytes
}

#[test]
#[cfg(unix)]
fn a_frame_never_waits_for_a_texture_and_shows_it_once_it_is_ready() {
    // The texture is a pipe: reading it blocks until the test writes the PNG into it.
    let dir = tempfile::tempdir().expect("temporary folder");
    let pipe = dir.path().join("slow.png");
    let made = std::process::Command::new("mkfifo").arg(&pipe).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo");
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let settings = Settings {
        skybox: false,
        bloom: false,
        clouds: false,
        ..Settings::default()
    };
    let mut offscreen =
        Offscreen::new(&gpu, &wall_scene(&pipe), settings, (32, 18)).expect("scene");
    let frame = |offscreen: &mut Offscreen, wait: bool| {
        offscreen.driver.step(1.0 / 60.0);
        let start = Instant::now();
        offscreen.driver.prepare(None, false);
        let prepare = start.elapsed();
        if wait {
            offscreen.driver.renderer.wait_for_assets();
        }
        let stats = offscreen.driver.draw(None, &offscreen.target.output);
        let image = offscreen.image(&gpu).expect("read back");
        (prepare, stats.draw_calls, image)
    };

    let (release, released) = mpsc::channel::<()>();
    let writer = {
        let pipe = pipe.clone();
        std::thread::spawn(move || {
            // Without a release within 10 s (before the fix: `prepare` itself read the
            // file, so nothing could release it) the writer goes ahead anyway, so the
            // test fails on the time instead of hanging.
            let _ = released.recv_timeout(Duration::from_secs(10));
            std::fs::write(pipe, red_png()).expect("write into the pipe");
        })
    };

    // Frames until the cube's mesh (built on a worker too) is drawn; none may wait.
    let start = Instant::now();
    let standin = loop {
        let (prepare, draws, image) = frame(&mut offscreen, false);
        assert!(
            prepare < Duration::from_secs(2),
            "prepare waited {prepare:?} for the texture"
        );
        if draws > 0 {
            break image;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the mesh never came"
        );
    };
    assert!(
        offscreen.driver.renderer.is_loading(),
        "the texture is still in the pipe"
    );
    let centre = |image: &image::RgbaImage| image.get_pixel(16, 9).0;
    let [r, g, b, _] = centre(&standin);
    assert!(
        r > 60 && (r as i32 - g as i32).abs() < 8 && (r as i32 - b as i32).abs() < 8,
        "the white stand-in shows while the texture loads: {:?}",
        centre(&standin)
    );

    release.send(()).expect("the writer waits");
    let (_, _, loaded) = frame(&mut offscreen, true);
    writer.join().expect("writer");
    assert!(!offscreen.driver.renderer.is_loading());
    let [r, g, b, _] = centre(&loaded);
    assert!(
        r > 60 && g < r / 4 && b < r / 4,
        "the red texture replaced the stand-in: {:?}",
        centre(&loaded)
    );
}
