//! Clouds on the GPU against the f64 CPU model, and against the scene's depth.

use glam::{DVec3, DVec4, Vec3};
use vidda::clouds::model::march;
use vidda::clouds::shared_noise;
use vidda::frame::Offscreen;
use vidda::game::settings::CloudResolution;
use vidda::game::{Settings, Shape, Transform};
use vidda::headless::{RenderOptions, run};
use vidda::render::Gpu;
use vidda::render::extract::{CloudFrame, view_projection};
use vidda::render::offscreen::read_rgba16f;
use vidda::scene::{EntityDesc, SceneDesc, default_scene};

/// The default scene's sun and sky with nothing else in it, looking up at `pitch`.
pub(crate) fn open_sky(pitch_degrees: f32) -> SceneDesc {
    let mut scene = default_scene();
    scene
        .entities
        .retain(|e| e.light.is_some() && e.shape.is_none());
    scene.spawn_pitch = pitch_degrees.to_radians();
    scene
}

/// The march's texels (light, transmittance), the HDR image after the composite, the
/// cloud frame and the camera of one rendered frame.
type Rendered = (
    Vec<[f32; 4]>,
    Vec<[f32; 3]>,
    CloudFrame,
    vidda::render::extract::CameraView,
);

/// Renders `scene` with `settings`; returns the march's texels (light, transmittance),
/// the cloud frame it used and the camera.
fn march_texels(
    scene: &SceneDesc,
    settings: Settings,
    size: (u32, u32),
) -> (
    Vec<[f32; 4]>,
    CloudFrame,
    vidda::render::extract::CameraView,
) {
    let (texels, _, clouds, camera) = render_clouds(scene, settings, size);
    (texels, clouds, camera)
}

/// One frame of `scene` with `settings`, read back (see [`Rendered`]).
/// The frame driver drawing `scene` offscreen, frame by frame, with every asset loaded.
struct Clouds(Offscreen);

impl Clouds {
    fn new(gpu: &Gpu, scene: &SceneDesc, settings: Settings, size: (u32, u32)) -> Self {
        Self(Offscreen::new(gpu, scene, settings, size).expect("scene"))
    }

    /// Runs the game for 1/60 s and draws it; returns what was drawn.
    fn frame(&mut self) -> vidda::render::extract::RenderScene {
        self.0.frame(1.0 / 60.0);
        self.0.driver.scene().clone()
    }

    /// The HDR image of the last frame.
    fn hdr(&self, gpu: &Gpu) -> Vec<[f32; 3]> {
        self.0.hdr(gpu).expect("read the HDR image")
    }

    /// The renderer, for its cloud textures.
    fn renderer(&self) -> &vidda::render::Renderer {
        &self.0.driver.renderer
    }
}

fn render_clouds(scene: &SceneDesc, settings: Settings, size: (u32, u32)) -> Rendered {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let mut offscreen = Clouds::new(&gpu, scene, settings, size);
    let scene = offscreen.frame();
    let clouds = offscreen.renderer().cloud_texture();
    let texels = read_rgba16f(&gpu.device, &gpu.queue, clouds).expect("read");
    (texels, offscreen.hdr(&gpu), scene.clouds, scene.camera)
}

/// The unit view direction through the centre of pixel `(i, j)` of a `w × h` image
/// seen from `camera`, in f64.
fn pixel_directions(
    camera: &vidda::render::extract::CameraView,
    (w, h): (u32, u32),
) -> impl Fn(u32, u32) -> DVec3 {
    let at_origin = vidda::render::extract::CameraView {
        position: Vec3::ZERO,
        ..*camera
    };
    let inv = view_projection(&at_origin, w as f32 / h as f32)
        .inverse()
        .as_dmat4();
    move |i, j| {
        let x = (f64::from(i) + 0.5) / f64::from(w) * 2.0 - 1.0;
        let y = 1.0 - (f64::from(j) + 0.5) / f64::from(h) * 2.0;
        let p = inv * DVec4::new(x, y, 1.0, 1.0);
        (p.truncate() / p.w).normalize()
    }
}

fn luminance(c: DVec3) -> f64 {
    c.dot(DVec3::new(0.2126, 0.7152, 0.0722))
}

/// Cloud light RMSE of the march against the f64 model (as a share of the mean cloud
/// luminance), that mean, and the largest transmittance difference, over a sparse grid
/// of pixels of `scene` rendered with `settings`.
fn error_against_the_model(scene: &SceneDesc, settings: Settings) -> (f64, f64, f64) {
    let (w, h) = (160u32, 90u32);
    let (texels, clouds, camera) = march_texels(scene, settings, (w, h));
    let (noise, _) = shared_noise();
    let direction = pixel_directions(&camera, (w, h));
    let (mut err2, mut lum, mut n, mut t_err) = (0.0, 0.0, 0, 0.0f64);
    for j in (3..h).step_by(7) {
        for i in (5..w).step_by(11) {
            let dir = direction(i, j);
            let reference = march(
                &noise,
                &clouds.params,
                camera.position.as_dvec3(),
                dir,
                f64::INFINITY,
                (2048, clouds.light_steps, 0.5),
            );
            let gpu = texels[(j * w + i) as usize];
            let gpu_light = DVec3::new(gpu[0].into(), gpu[1].into(), gpu[2].into());
            err2 += (luminance(gpu_light) - luminance(reference.light)).powi(2);
            lum += luminance(reference.light);
            t_err = t_err.max((f64::from(gpu[3]) - reference.transmittance).abs());
            n += 1;
        }
    }
    let (rmse, mean) = ((err2 / f64::from(n)).sqrt(), lum / f64::from(n));
    (100.0 * rmse / mean.max(1e-12), mean, t_err)
}

/// Full resolution, 64 steps, more cover than the default: a sky with much cloud.
fn reference_settings() -> Settings {
    Settings {
        cloud_resolution: CloudResolution::Full,
        cloud_steps: 64.0,
        cloud_coverage: 0.6,
        ..Settings::default()
    }
}

#[test]
fn gpu_clouds_match_the_f64_reference() {
    let (rmse, mean, t_err) = error_against_the_model(&open_sky(35.0), reference_settings());
    assert!(
        mean > 0.02,
        "the test sky has clouds: mean luminance {mean}"
    );
    assert!(rmse < 5.0, "RMSE is {rmse:.1} % of the mean {mean:.4}");
    assert!(t_err < 0.08, "largest transmittance difference {t_err}");
}

/// Composited luminance RMSE of the single rays (the march's texels over the clear
/// sky) and of the image the composite drew, both against the f64 model, as % of the
/// mean cloud luminance: one frame of `open_sky(35°)` at `size`, 32 steps.
fn rays_and_drawn_error((w, h): (u32, u32)) -> (f64, f64) {
    let settings = Settings {
        cloud_steps: 32.0,
        bloom: false,
        ..reference_settings()
    };
    let scene = open_sky(35.0);
    let clear = Settings {
        clouds: false,
        ..settings.clone()
    };
    let (_, sky, ..) = render_clouds(&scene, clear, (w, h));
    let (texels, hdr, clouds, camera) = render_clouds(&scene, settings, (w, h));
    let (noise, _) = shared_noise();
    let direction = pixel_directions(&camera, (w, h));
    let rgb = |c: [f32; 3]| DVec3::new(c[0].into(), c[1].into(), c[2].into());
    let (mut rays2, mut drawn2, mut lum, mut n) = (0.0, 0.0, 0.0, 0.0);
    // 36 × 45 sample pixels wherever the size, so both sizes weigh the same sky.
    for j in (2..h).step_by((h / 36) as usize) {
        for i in (3..w).step_by((w / 45) as usize) {
            let dir = direction(i, j);
            let steps = (2048, clouds.light_steps, 0.5);
            let position = camera.position.as_dvec3();
            let model = march(&noise, &clouds.params, position, dir, f64::INFINITY, steps);
            let k = (j * w + i) as usize;
            let behind = rgb(sky[k]);
            let want = luminance(model.light + behind * model.transmittance);
            let ray = texels[k];
            let one_ray = rgb([ray[0], ray[1], ray[2]]) + behind * f64::from(ray[3]);
            rays2 += (luminance(one_ray) - want).powi(2);
            drawn2 += (luminance(rgb(hdr[k])) - want).powi(2);
            lum += luminance(model.light);
            n += 1.0;
        }
    }
    assert!(lum / n > 0.02, "the test sky has clouds: mean {}", lum / n);
    let percent = |e2: f64| 100.0 * (e2 / n).sqrt() / (lum / n);
    (percent(rays2), percent(drawn2))
}

/// At 1280x720 the full-resolution composite filters each pixel with its neighbours,
/// which averages the jitter's offsets: what it draws must be nearer the f64 model
/// than the rays it is made of (measured 1.60 → 0.92 %). At 320x180, where that blur
/// would cost more than it gains (1.74 → 2.63 % measured), it draws the rays as they are.
#[test]
fn the_full_resolution_composite_averages_the_jitter_where_pixels_are_narrow() {
    let (rays, drawn) = rays_and_drawn_error((1280, 720));
    assert!(
        drawn < 0.75 * rays,
        "1280x720: the composite ({drawn:.2} % RMSE) is not nearer the model than its rays ({rays:.2} %)"
    );
    let (rays, drawn) = rays_and_drawn_error((320, 180));
    assert!(
        (drawn - rays).abs() < 0.05,
        "320x180: the composite ({drawn:.2} % RMSE) should draw the rays ({rays:.2} %) unfiltered"
    );
}

#[test]
fn from_inside_and_above_the_layer_the_gpu_still_matches_the_model() {
    let settings = reference_settings();
    let (bottom, top) = (settings.cloud_bottom, settings.cloud_top);
    // Inside: the ray starts in the slab (t0 = 0), looking level and a little up.
    let mut inside = open_sky(-20.0);
    inside.spawn = Vec3::new(0.0, 0.5 * (bottom + top), 0.0);
    // Above: looking down through the layer's top.
    let mut above = open_sky(-40.0);
    above.spawn = Vec3::new(0.0, top + 400.0, 0.0);
    for (name, scene) in [("above", above), ("inside", inside)] {
        let (rmse, mean, t_err) = error_against_the_model(&scene, settings.clone());
        assert!(
            mean > 0.02,
            "{name}: the view has clouds: mean luminance {mean}"
        );
        assert!(
            rmse < 4.0,
            "{name}: RMSE is {rmse:.1} % of the mean {mean:.4}"
        );
        assert!(
            t_err < 0.1,
            "{name}: largest transmittance difference {t_err}"
        );
    }
}

pub(crate) fn tall_box(at: Vec3, size: Vec3) -> EntityDesc {
    EntityDesc {
        casts_shadow: true,
        light_shadows: true,
        transform: Transform::from_translation(at).with_scale(size),
        shape: Some(Shape::Cube),
        material: Some(0),
        hitbox: None,
        light: None,
    }
}

pub(crate) fn render(scene: SceneDesc, settings: Settings, size: (u32, u32)) -> image::RgbaImage {
    render_frames(scene, settings, size, 1)
}

/// The last of `frames` frames of `scene`, without bloom and dither.
pub(crate) fn render_frames(
    scene: SceneDesc,
    settings: Settings,
    (w, h): (u32, u32),
    frames: u32,
) -> image::RgbaImage {
    let opts = RenderOptions {
        width: w,
        height: h,
        frames,
        dt: 1.0 / 60.0,
        scene,
        input: None,
        settings: Settings {
            dither: false,
            bloom: false,
            ..settings
        },
    };
    run(&opts).expect("render").1
}

#[test]
fn an_object_in_front_of_the_clouds_is_untouched_by_them() {
    // A box 20 m away filling the middle of a view full of cloud.
    let mut scene = open_sky(35.0);
    scene.entities.push(tall_box(
        Vec3::new(0.0, 14.0, -14.0),
        Vec3::new(6.0, 6.0, 2.0),
    ));
    // Without cloud shadows: this is about the composite, not the sun on the box.
    let dense = Settings {
        cloud_coverage: 0.8,
        cloud_shadows: false,
        ..Settings::default()
    };
    let with = render(scene.clone(), dense.clone(), (96, 54));
    let without = render(
        scene,
        Settings {
            clouds: false,
            ..dense
        },
        (96, 54),
    );
    let centre = |img: &image::RgbaImage| *img.get_pixel(48, 27);
    assert_eq!(
        centre(&with),
        centre(&without),
        "the box's pixels are the same"
    );
    let sky_differs = (0..96).any(|x| with.get_pixel(x, 2) != without.get_pixel(x, 2));
    assert!(sky_differs, "clouds are drawn around the box");
}

#[test]
fn a_tall_box_through_the_layer_is_hidden_by_the_cloud_in_front_of_it() {
    // A 3 km tower 3 km away: its top half is inside and above the layer, seen
    // through cloud; its foot is in front of the layer and not.
    let mut scene = open_sky(20.0);
    scene.entities.push(tall_box(
        Vec3::new(0.0, 1500.0, -3000.0),
        Vec3::new(400.0, 3000.0, 400.0),
    ));
    let settings = Settings {
        cloud_coverage: 1.0,
        cloud_density: 0.05,
        cloud_range: 8000.0,
        cloud_resolution: CloudResolution::Full,
        ..Settings::default()
    };
    let with = render(scene.clone(), settings.clone(), (96, 54));
    let without = render(
        scene,
        Settings {
            clouds: false,
            ..settings
        },
        (96, 54),
    );
    let changed = |y: u32| with.get_pixel(48, y) != without.get_pixel(48, y);
    assert!(changed(13), "the part inside and above the layer is veiled");
    assert!(!changed(35), "the part below the layer is not");
}

#[test]
fn no_range_means_no_clouds() {
    // The open sky shows the clouds themselves; the default scene's floor also shows
    // their shadows, with a layer dense enough to cast them.
    let dense = Settings {
        cloud_coverage: 1.0,
        cloud_density: 0.2,
        ..Settings::default()
    };
    for (name, scene, base) in [
        ("open sky", open_sky(35.0), Settings::default()),
        ("default scene", default_scene(), dense),
    ] {
        let none = render(
            scene.clone(),
            Settings {
                cloud_range: 0.0,
                ..base.clone()
            },
            (64, 36),
        );
        let off = render(
            scene,
            Settings {
                clouds: false,
                ..base
            },
            (64, 36),
        );
        assert!(
            none == off,
            "{name}: cloud_range 0 draws exactly what clouds=false does"
        );
    }
}

/// Reads an R16Float texture back.
fn read_r16f(gpu: &Gpu, texture: &wgpu::Texture) -> Vec<f32> {
    let (w, h) = (texture.width(), texture.height());
    let row = (w * 2).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: u64::from(row * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        texture.size(),
    );
    gpu.queue.submit([encoder.finish()]);
    buffer.map_async(wgpu::MapMode::Read, .., |r| r.expect("map"));
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("poll");
    let view = buffer.get_mapped_range(..).expect("mapped");
    (0..h as usize)
        .flat_map(|y| {
            let line = &view[y * row as usize..][..w as usize * 2];
            line.chunks(2)
                .map(|b| half::f16::from_le_bytes([b[0], b[1]]).to_f32())
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn the_cloud_shadow_map_matches_the_f64_model_and_darkens_the_ground() {
    use vidda::clouds::model::shadow_transmittance;
    use vidda::render::passes::cloud_shadow::{SHADOW_EXTENT, SHADOW_SIZE};
    let settings = Settings {
        cloud_coverage: 0.6,
        ..Settings::default()
    };
    let gpu = Gpu::headless().expect("a GPU adapter");
    let mut offscreen = Clouds::new(&gpu, &default_scene(), settings, (32, 18));
    let scene = offscreen.frame();
    let map = read_r16f(&gpu, offscreen.renderer().cloud_shadow_map());
    let (noise, _) = shared_noise();
    let centre = vidda::render::passes::cloud_shadow::snapped_centre(
        scene.camera.position.x,
        scene.camera.position.z,
    );
    let n = SHADOW_SIZE as usize;
    let (mut worst, mut shaded, mut lit) = (0.0f64, 0, 0);
    for j in (0..n).step_by(17) {
        for i in (0..n).step_by(13) {
            let u = (i as f64 + 0.5) / n as f64 - 0.5;
            let v = (j as f64 + 0.5) / n as f64 - 0.5;
            let extent = f64::from(SHADOW_EXTENT);
            let p0 = DVec3::new(
                f64::from(centre[0]) + u * extent,
                0.0,
                f64::from(centre[1]) + v * extent,
            );
            let want = shadow_transmittance(&noise, &scene.clouds.params, p0, 512);
            let got = f64::from(map[j * n + i]);
            worst = worst.max((got - want).abs());
            if want < 0.5 { shaded += 1 } else { lit += 1 }
        }
    }
    assert!(
        shaded > 10 && lit > 10,
        "the map has both shade and sun: {shaded} / {lit}"
    );
    assert!(
        worst < 0.05,
        "largest difference from the f64 model: {worst}"
    );
}

#[test]
fn under_full_cover_the_sunlit_floor_darkens_only_with_cloud_shadows() {
    let overcast = Settings {
        cloud_coverage: 1.0,
        cloud_density: 0.05,
        ..Settings::default()
    };
    let shaded = render(default_scene(), overcast.clone(), (64, 36));
    let sunny = render(
        default_scene(),
        Settings {
            cloud_shadows: false,
            ..overcast
        },
        (64, 36),
    );
    // The bottom rows are the tiled floor in front of the player.
    let floor = |img: &image::RgbaImage| {
        (0..64)
            .flat_map(|x| (30..36).map(move |y| (x, y)))
            .map(|(x, y)| f64::from(img.get_pixel(x, y)[1]))
            .sum::<f64>()
    };
    let (a, b) = (floor(&shaded), floor(&sunny));
    assert!(a < 0.85 * b, "shaded floor {a} vs sunlit {b}");
    // The sky and the clouds themselves are the same either way.
    assert_eq!(shaded.get_pixel(32, 1), sunny.get_pixel(32, 1));
}

#[test]
fn a_still_temporal_view_converges_to_the_full_resolution_image() {
    let scene = open_sky(30.0);
    let opts = |resolution, frames| RenderOptions {
        width: 96,
        height: 54,
        frames,
        dt: 1.0 / 60.0,
        scene: scene.clone(),
        input: None,
        settings: Settings {
            cloud_resolution: resolution,
            cloud_coverage: 0.6,
            dither: false,
            bloom: false,
            ..Settings::default()
        },
    };
    let full = run(&opts(CloudResolution::Full, 1)).expect("render").1;
    let first = run(&opts(CloudResolution::Temporal, 1)).expect("render").1;
    let settled = run(&opts(CloudResolution::Temporal, 20)).expect("render").1;
    let error = |img: &image::RgbaImage| crate::compare::diff(img, &full).mean;
    assert!(
        error(&settled) < 0.01,
        "after 20 frames: mean error {}",
        error(&settled)
    );
    assert!(
        error(&settled) < error(&first),
        "it improves: {} then {}",
        error(&first),
        error(&settled)
    );
}

/// Mean absolute difference of two HDR images' colours.
fn hdr_difference(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|c| f64::from((p[c] - q[c]).abs())).sum::<f64>())
        .sum();
    sum / (3 * a.len()) as f64
}

#[test]
fn clouds_switched_off_and_back_on_do_not_reproject_a_stale_history() {
    let (w, h) = (96, 54);
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let settings = |resolution| Settings {
        cloud_resolution: resolution,
        cloud_coverage: 0.6,
        dither: false,
        bloom: false,
        ..Settings::default()
    };
    let turned = std::f32::consts::PI;
    // The HDR image after frames of (clouds on, view yaw), in order.
    let play = |resolution, plan: &[(bool, f32)]| {
        let mut offscreen = Clouds::new(&gpu, &open_sky(30.0), settings(resolution), (w, h));
        for &(clouds, yaw) in plan {
            let world = &mut offscreen.0.game().world;
            world.resource_mut::<Settings>().clouds = clouds;
            let mut looks = world.query::<&mut vidda::game::Look>();
            for mut look in looks.iter_mut(world) {
                look.yaw = yaw;
            }
            offscreen.frame();
        }
        offscreen.hdr(&gpu)
    };
    let reference = play(CloudResolution::Full, &[(true, turned)]);
    // Clouds watched at yaw 0, switched off while the view turns half round, then on.
    let mut plan = vec![(true, 0.0); 8];
    plan.extend([(false, turned); 3]);
    plan.push((true, turned));
    let back = play(CloudResolution::Temporal, &plan);
    let fresh = play(CloudResolution::Temporal, &[(true, turned)]);
    let (back, fresh) = (
        hdr_difference(&back, &reference),
        hdr_difference(&fresh, &reference),
    );
    // Measured: 0.152 against 0.105 with the stale history reprojected, 0.100 without.
    assert!(
        back <= 1.15 * fresh,
        "after the gap {back}, a fresh start {fresh}: the old view's clouds came back"
    );
}
