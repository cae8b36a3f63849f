//! Shadow maps on the GPU against an f64 ray test: shadows fall where the casters' own
//! triangles say, a lit floor does not shadow itself (acne), an edge stays put when
//! the camera moves by less than a texel, and spot lights shadow too.

use bevy_ecs::query::With;
use glam::Vec3;
use vidda::bench::shadow_reference::{DebugFrame, Occluders, count_mistakes, surface_points};
use vidda::bench::shadows::{ReadBack, Shot, to_sun};
use vidda::game::{
    Attenuation, Body, Light, LightColors, LightKind, MaterialDesc, Player, Settings, Shape,
    Transform,
};
use vidda::render::Gpu;
use vidda::render::extract::view_projection;
use vidda::scene::{EntityDesc, SceneDesc};

const SIZE: (u32, u32) = (320, 180);

fn gpu() -> Gpu {
    Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)")
}

fn solid(shape: Shape, at: Vec3, size: Vec3) -> EntityDesc {
    EntityDesc::mesh(shape, 0, at, size)
}

fn light(kind: LightKind, ambient: f32, at: Vec3) -> EntityDesc {
    let colors = LightColors {
        ambient: Vec3::splat(ambient),
        diffuse: Vec3::splat(1.0),
        specular: Vec3::ZERO,
    };
    EntityDesc::lamp(Light { kind, colors }, at)
}

fn sun(direction: Vec3) -> EntityDesc {
    light(LightKind::Directional { direction }, 0.05, Vec3::ZERO)
}

/// A grey floor (a caster too: it must not shadow itself) and `entities`, seen from
/// `eye` looking `pitch` degrees down −Z.
fn scene(entities: Vec<EntityDesc>, eye: Vec3, pitch: f32) -> SceneDesc {
    let mut all = vec![solid(
        Shape::Cube,
        Vec3::new(0.0, -0.1, 0.0),
        Vec3::new(200.0, 0.2, 200.0),
    )];
    all.extend(entities);
    SceneDesc {
        materials: vec![MaterialDesc::flat("grey", Vec3::splat(0.7))],
        entities: all,
        spawn: eye - Vec3::Y * 1.7,
        spawn_yaw: 0.0,
        spawn_pitch: pitch.to_radians(),
    }
}

/// The settings of these tests: no clouds or bloom (they would add to the HDR target).
fn plain(overrides: impl FnOnce(&mut Settings)) -> Settings {
    let mut s = Settings {
        clouds: false,
        bloom: false,
        skybox: false,
        ..Settings::default()
    };
    overrides(&mut s);
    s
}

/// Renders the shadow debug view of `scene` and returns what the ray test thinks of it.
fn debug_view(gpu: &Gpu, scene: &SceneDesc, settings: Settings) -> ReadBack {
    let settings = Settings {
        shadow_debug: true,
        ..settings
    };
    let mut shot = Shot::new(gpu, scene, settings, SIZE).expect("renderer");
    shot.frame(gpu, 0.0).expect("frame");
    shot.read_back(gpu).expect("read back")
}

/// Saves an HDR view (clamped to 0..1) to target/tmp/failures/shadows-`name`.png, so a
/// failing check can be looked at.
fn save(name: &str, hdr: &[[f32; 3]]) {
    let bytes = hdr
        .iter()
        .flat_map(|c| [c[0], c[1], c[2], 1.0].map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8))
        .collect();
    if let Some(image) = image::RgbaImage::from_raw(SIZE.0, SIZE.1, bytes) {
        let path = crate::compare::output_dir().join(format!("shadows-{name}.png"));
        let _ = image.save(&path);
        eprintln!("saved {}", path.display());
    }
}

fn tower_scene() -> SceneDesc {
    scene(
        vec![
            // From behind on the right: the shadows fall towards the camera, to the left.
            sun(Vec3::new(-0.6, -0.7, 0.5)),
            solid(Shape::Cube, Vec3::new(0.0, 0.5, -4.0), Vec3::ONE),
            solid(
                Shape::Cube,
                Vec3::new(2.0, 1.5, -7.0),
                Vec3::new(0.5, 3.0, 0.5),
            ),
            solid(
                Shape::Sphere { subdivisions: 4 },
                Vec3::new(-2.0, 1.0, -6.0),
                Vec3::splat(1.5),
            ),
            solid(Shape::Diamond, Vec3::new(-1.0, 1.2, -12.0), Vec3::ONE),
        ],
        Vec3::new(0.0, 3.0, -0.5),
        -32.0,
    )
}

#[test]
fn shadows_fall_where_a_ray_test_against_the_casters_says() {
    let gpu = gpu();
    let scene = tower_scene();
    let occluders = Occluders::of(&scene);
    let to_sun = to_sun(&scene).expect("a sun");
    for (resolution, pcf) in [(2048.0, 4.0), (512.0, 16.0), (4096.0, 1.0)] {
        let settings = plain(|s| {
            s.shadow_resolution = resolution;
            s.shadow_pcf = pcf;
        });
        let (hdr, depth, camera) = debug_view(&gpu, &scene, settings);
        let frame = DebugFrame {
            hdr: &hdr,
            depth: &depth,
            camera: &camera,
            size: SIZE,
        };
        let m = count_mistakes(&frame, &occluders, to_sun, (10.0, 45.0), |_, _| true);
        // The test means something only if a good share of what it counts is in shadow.
        let points = surface_points(&depth, &camera, SIZE);
        let shadowed = points
            .iter()
            .zip(&hdr)
            .filter(|(p, c)| {
                p.is_some_and(|p| {
                    c[2] > 0.05 && occluders.blocked(p + to_sun * 1e-3, to_sun, f64::INFINITY)
                })
            })
            .count();
        eprintln!(
            "{resolution}² × {pcf}: {m:?}, {:.2} % wrong, {shadowed} in shadow",
            m.percent()
        );
        assert!(m.near > 5000 && m.far > 500, "{m:?}");
        assert!(shadowed > 1500, "{shadowed} in shadow");
        // Peter-panning: on the floor within 10 cm of the cube's foot, where the ray
        // test says shadow, the map must say so too (a shadow pushed off by the bias
        // leaves a lit gap there).
        let (contact, attached) = points
            .iter()
            .zip(&hdr)
            .filter_map(|(p, c)| {
                let p = (*p)?;
                let (dx, dz) = (
                    (p.x.abs() - 0.5).max(0.0),
                    ((p.z + 4.0).abs() - 0.5).max(0.0),
                );
                let near_foot = p.y.abs() < 0.01 && dx.max(dz) > 0.0 && dx.hypot(dz) < 0.1;
                let dark = occluders.blocked(p + to_sun * 1e-3, to_sun, f64::INFINITY);
                (near_foot && dark && c[2] > 0.05).then_some(c[0] < 0.5)
            })
            .fold((0, 0), |(n, k), ok| (n + 1, k + usize::from(ok)));
        eprintln!("contact: {attached} of {contact} floor pixels by the foot in shadow");
        assert!(contact > 20, "the cube's foot is in view: {contact}");
        // Measured: 82–83 of 83 here; a depth offset of 0.002 (about 20 cm) loses 5–7.
        assert!(
            attached * 100 >= contact * 96,
            "{resolution}² × {pcf}: the shadow leaves the cube's foot ({attached}/{contact})"
        );
        let good = m.near_percent() <= 1.0 && m.far_percent() <= 1.5;
        if !good {
            save(&format!("towers-{resolution}-{pcf}"), &hdr);
        }
        assert!(
            good,
            "{resolution}² × {pcf} taps: {:.2} % near, {:.2} % far wrong",
            m.near_percent(),
            m.far_percent()
        );
    }
}

#[test]
fn a_lit_floor_does_not_shadow_itself_even_under_a_low_sun() {
    let gpu = gpu();
    for elevation in [70.0f32, 30.0, 12.0] {
        for (resolution, pcf) in [(2048.0, 4.0), (512.0, 1.0), (4096.0, 16.0)] {
            let e = elevation.to_radians();
            let direction = Vec3::new(e.cos() * 0.6, -e.sin(), -e.cos() * 0.8);
            let floor_only = scene(vec![sun(direction)], Vec3::new(0.0, 1.7, 0.0), -30.0);
            let settings = plain(|s| {
                s.shadow_resolution = resolution;
                s.shadow_pcf = pcf;
            });
            let (hdr, depth, _) = debug_view(&gpu, &floor_only, settings);
            let lit: Vec<f64> = hdr
                .iter()
                .zip(&depth)
                .filter(|(_, z)| **z > 0.0)
                .map(|(c, _)| f64::from(c[0]))
                .collect();
            let n = lit.len() as f64;
            let mean = lit.iter().sum::<f64>() / n;
            let variance = lit.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
            let darkest = lit.iter().copied().fold(1.0, f64::min);
            eprintln!(
                "sun {elevation}°, {resolution}² × {pcf}: mean {mean:.5}, variance {variance:.2e}, \
                 darkest {darkest:.3} over {n} pixels"
            );
            assert!(n > 20_000.0, "the floor fills the view: {n}");
            assert!(
                variance < 1e-4 && darkest > 0.9,
                "acne at sun {elevation}°, {resolution}² × {pcf}: variance {variance:.2e}, \
                 darkest {darkest}"
            );
        }
    }
}

/// The shadow debug view's visibility of `b` against `a` at the same world points:
/// mean and largest difference over the pixels of `b` on a's shadow edge.
fn edge_shift(a: &ReadBack, b: &ReadBack) -> (f64, f64, usize) {
    let (w, h) = SIZE;
    let a_view = view_projection(&a.2, w as f32 / h as f32).as_dmat4();
    let at = |x: usize, y: usize| {
        (a.1[y * w as usize + x] > 0.0).then(|| f64::from(a.0[y * w as usize + x][0]))
    };
    let (mut sum, mut most, mut n) = (0.0, 0.0f64, 0);
    for (i, p) in surface_points(&b.1, &b.2, SIZE).iter().enumerate() {
        let Some(p) = p else { continue };
        let q = a_view.project_point3(*p);
        let fx = (q.x * 0.5 + 0.5) * f64::from(w) - 0.5;
        let fy = (0.5 - q.y * 0.5) * f64::from(h) - 0.5;
        let (x0, y0) = (fx.floor(), fy.floor());
        if x0 < 0.0 || y0 < 0.0 || x0 + 1.0 >= f64::from(w) || y0 + 1.0 >= f64::from(h) {
            continue;
        }
        let (x, y, tx, ty) = (x0 as usize, y0 as usize, fx - x0, fy - y0);
        let (Some(c00), Some(c10), Some(c01), Some(c11)) =
            (at(x, y), at(x + 1, y), at(x, y + 1), at(x + 1, y + 1))
        else {
            continue;
        };
        let va = (c00 * (1.0 - tx) + c10 * tx) * (1.0 - ty) + (c01 * (1.0 - tx) + c11 * tx) * ty;
        if !(0.05..=0.95).contains(&va) {
            continue;
        }
        let d = (f64::from(b.0[i][0]) - va).abs();
        sum += d;
        most = most.max(d);
        n += 1;
    }
    (sum / f64::from(n.max(1) as u32), most, n)
}

/// A long wall under the sun, seen from above: its shadow's edge crosses the whole view.
fn long_wall() -> SceneDesc {
    let wall = solid(
        Shape::Cube,
        Vec3::new(0.0, 1.0, -5.0),
        Vec3::new(12.0, 2.0, 0.3),
    );
    scene(
        vec![sun(Vec3::new(0.3, -0.6, 0.8)), wall],
        Vec3::new(0.0, 3.0, 0.0),
        -45.0,
    )
}

#[test]
fn a_camera_move_smaller_than_a_texel_leaves_shadow_edges_in_place() {
    let gpu = gpu();
    // Coarse maps and the widest filter make the wall's shadow edge a ramp many pixels
    // wide, so resampling the view does not hide a shift of the map.
    let scene = long_wall();
    let settings = plain(|s| {
        s.shadow_resolution = 256.0;
        s.shadow_pcf = 16.0;
        s.shadow_cascades = 1.0;
        s.shadow_distance = 20.0;
        s.shadow_debug = true;
    });
    let mut shot = Shot::new(&gpu, &scene, settings, SIZE).expect("renderer");
    shot.frame(&gpu, 0.0).expect("frame");
    let before = shot.read_back(&gpu).expect("read back");
    let texel = f64::from(shot.renderer().shadow_plan().uniform.texels[0]);
    let step = 0.3 * texel as f32;
    {
        let world = &mut shot.game_mut().world;
        // The body is the player's state; its transform is only the drawn copy.
        let shift = Vec3::new(step, 0.0, step);
        let mut players = world.query_filtered::<(&mut Transform, &mut Body), With<Player>>();
        for (mut t, mut body) in players.iter_mut(world) {
            t.translation += shift;
            body.position += shift.as_dvec3();
            body.previous += shift.as_dvec3();
        }
    }
    shot.frame(&gpu, 0.0).expect("frame");
    let after = shot.read_back(&gpu).expect("read back");
    assert!(
        (after.2.position - before.2.position).length() > 0.2 * texel as f32,
        "the camera moved"
    );
    let (mean, most, n) = edge_shift(&before, &after);
    eprintln!(
        "texel {texel:.4} m, moved {step:.4} m: edge changed {mean:.4} on average, {most:.4} at most over {n} pixels"
    );
    assert!(n > 300, "the edge is in view: {n} pixels");
    // Measured: 0.0034 on average with snapping, 0.027 with the centre left unsnapped.
    assert!(
        mean < 0.01 && most < 0.5,
        "the edge moved: mean {mean:.4}, most {most:.4}"
    );
}

fn spot_scene(light_shadows: bool, box_casts: bool) -> SceneDesc {
    let mut spot = light(
        LightKind::Spot {
            direction: Vec3::new(0.9, -1.0, 0.0),
            attenuation: Attenuation {
                constant: 1.0,
                linear: 0.0,
                quadratic: 0.05,
            },
            inner_angle: 35f32.to_radians(),
            outer_angle: 45f32.to_radians(),
            range: Some(12.0),
        },
        0.0,
        Vec3::new(-2.5, 3.0, -5.0),
    );
    spot.light_shadows = light_shadows;
    let mut block = solid(Shape::Cube, Vec3::new(0.0, 0.6, -5.0), Vec3::splat(1.2));
    block.casts_shadow = box_casts;
    scene(vec![spot, block], Vec3::new(0.0, 3.0, 1.0), -35.0)
}

fn luminance(c: [f32; 3]) -> f64 {
    0.2126 * f64::from(c[0]) + 0.7152 * f64::from(c[1]) + 0.0722 * f64::from(c[2])
}

#[test]
fn a_spot_light_shadows_what_its_ray_test_says_and_the_switches_turn_it_off() {
    let gpu = gpu();
    let render = |scene: &SceneDesc, shadows: bool| {
        let mut shot =
            Shot::new(&gpu, scene, plain(|s| s.shadows = shadows), SIZE).expect("renderer");
        shot.frame(&gpu, 0.0).expect("frame");
        shot.read_back(&gpu).expect("read back")
    };
    let scene = spot_scene(true, true);
    let (with, depth, camera) = render(&scene, true);
    let (without, ..) = render(&scene, false);
    let occluders = Occluders::of(&scene);
    let source = scene.entities[1].transform.translation.as_dvec3();
    let (mut counted, mut dark, mut wrong) = (0, 0, 0);
    for (i, p) in surface_points(&depth, &camera, SIZE).iter().enumerate() {
        let Some(p) = p else { continue };
        let lit_without = luminance(without[i]);
        // Only the floor inside the cone, where the light adds something visible.
        if p.y > 0.01 || lit_without < 0.02 {
            continue;
        }
        let to_light = source - *p;
        let distance = to_light.length();
        let dir = to_light / distance;
        let blocked = occluders.blocked(*p + dir * 1e-3, dir, distance);
        let ratio = luminance(with[i]) / lit_without;
        counted += 1;
        dark += usize::from(blocked);
        wrong += usize::from(if blocked { ratio > 0.5 } else { ratio < 0.5 });
    }
    let share = 100.0 * wrong as f64 / f64::from(counted.max(1) as u32);
    if share >= 1.5 || dark <= 500 {
        save("spot", &with);
    }
    eprintln!(
        "spot: {counted} floor pixels lit, {dark} in the box's shadow, {wrong} wrong ({share:.2} %)"
    );
    assert!(
        counted > 5000 && dark > 500,
        "{counted} lit, {dark} shadowed"
    );
    assert!(share < 1.5, "{share:.2} % of the spot's floor pixels wrong");

    // A light with shadows off, and a box that casts none: the image is as without.
    for (light_shadows, box_casts) in [(false, true), (true, false)] {
        let scene = spot_scene(light_shadows, box_casts);
        let (on, ..) = render(&scene, true);
        let most = on
            .iter()
            .zip(&without)
            .map(|(a, b)| (luminance(*a) - luminance(*b)).abs())
            .fold(0.0, f64::max);
        assert!(
            most < 2e-3,
            "light shadows {light_shadows}, box casts {box_casts}: differs by {most}"
        );
    }
}

#[test]
fn shadows_off_and_a_sunless_scene_render_as_before() {
    let gpu = gpu();
    let scene = tower_scene();
    let (off, ..) = {
        let mut shot =
            Shot::new(&gpu, &scene, plain(|s| s.shadows = false), SIZE).expect("renderer");
        shot.frame(&gpu, 0.0).expect("frame");
        shot.read_back(&gpu).expect("read back")
    };
    let mut shot = Shot::new(&gpu, &scene, plain(|_| ()), SIZE).expect("renderer");
    shot.frame(&gpu, 0.0).expect("frame");
    let plan = shot.renderer().shadow_plan();
    assert_eq!((plan.cascades, plan.layers.len()), (3, 3));
    let (on, ..) = shot.read_back(&gpu).expect("read back");
    let darker = on
        .iter()
        .zip(&off)
        .filter(|(a, b)| luminance(**a) < luminance(**b) - 0.05)
        .count();
    let brighter = on
        .iter()
        .zip(&off)
        .filter(|(a, b)| luminance(**a) > luminance(**b) + 1e-3)
        .count();
    assert!(darker > 1000, "shadows darken the image: {darker} pixels");
    assert_eq!(brighter, 0, "shadows never brighten a pixel");

    // No light that casts: no map is rendered.
    let mut sunless = tower_scene();
    sunless.entities.retain(|e| e.light.is_none());
    let mut shot = Shot::new(&gpu, &sunless, plain(|_| ()), SIZE).expect("renderer");
    shot.frame(&gpu, 0.0).expect("frame");
    assert!(shot.renderer().shadow_plan().layers.is_empty());
}

/// The debug views are pipeline constants (`MeshVariant`): turning one on or off while
/// running recompiles the pipelines, and the frame then equals one rendered with that
/// setting from the start.
#[test]
fn debug_views_switched_while_running_match_a_fresh_start() {
    let gpu = gpu();
    let scene = tower_scene();
    let render_fresh = |settings: Settings| {
        let mut shot = Shot::new(&gpu, &scene, settings, SIZE).expect("renderer");
        shot.frame(&gpu, 0.0).expect("frame");
        shot.read_back(&gpu).expect("read back").0
    };
    let lit = render_fresh(plain(|_| {}));
    let shadow_view = render_fresh(plain(|s| s.shadow_debug = true));
    let light_view = render_fresh(plain(|s| s.light_debug = true));
    assert_ne!(lit, shadow_view, "the shadow view shows something else");
    assert_ne!(lit, light_view, "the light-count view shows something else");
    assert_ne!(shadow_view, light_view);
    let mut shot = Shot::new(&gpu, &scene, plain(|_| {}), SIZE).expect("renderer");
    // (what, shadow view, light view, the frame it should give)
    let steps = [
        ("shadow view on", true, false, &shadow_view),
        ("shadow view off", false, false, &lit),
        ("light view on", false, true, &light_view),
        ("light view off", false, false, &lit),
    ];
    for (what, shadow_debug, light_debug, expected) in steps {
        let mut settings = shot.game_mut().world.resource_mut::<Settings>();
        (settings.shadow_debug, settings.light_debug) = (shadow_debug, light_debug);
        shot.frame(&gpu, 0.0).expect("frame");
        let hdr = shot.read_back(&gpu).expect("read back").0;
        assert!(
            &hdr == expected,
            "{what}: the frame differs from a fresh start"
        );
    }
}

#[test]
fn the_filter_size_switches_while_running() {
    // The filter grid is a constant of the mesh pipelines: changing `shadow_pcf` in a
    // running game must rebuild them, so the frame is the one a fresh start draws.
    let gpu = gpu();
    let scene = long_wall();
    let with = |pcf: f32| {
        plain(|s| {
            s.shadow_resolution = 256.0;
            s.shadow_pcf = pcf;
            s.shadow_cascades = 1.0;
            s.shadow_distance = 20.0;
        })
    };
    let frame = |shot: &mut Shot| {
        shot.frame(&gpu, 0.0).expect("frame");
        shot.read_back(&gpu).expect("read back").0
    };
    let mut shot = Shot::new(&gpu, &scene, with(1.0), SIZE).expect("renderer");
    let one_tap = frame(&mut shot);
    shot.game_mut().world.resource_mut::<Settings>().shadow_pcf = 16.0;
    let switched = frame(&mut shot);
    let mut fresh = Shot::new(&gpu, &scene, with(16.0), SIZE).expect("renderer");
    let sixteen = frame(&mut fresh);
    let differing =
        |a: &[[f32; 3]], b: &[[f32; 3]]| a.iter().zip(b).filter(|(x, y)| x != y).count();
    assert!(
        differing(&one_tap, &sixteen) > 100,
        "16 taps soften the wall's shadow edge: {} pixels differ",
        differing(&one_tap, &sixteen)
    );
    assert_eq!(
        differing(&switched, &sixteen),
        0,
        "switched while running, the frame is a fresh start's"
    );
    assert_eq!(gpu.errors.count(), 0);
}
