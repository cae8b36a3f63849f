use super::*;
use crate::bench::broad::SplitMix as Rng;

fn settings() -> ShadowSettings {
    ShadowSettings::default()
}

fn camera(position: Vec3, yaw: f32, pitch: f32) -> CameraView {
    let forward = Vec3::new(
        -yaw.sin() * pitch.cos(),
        pitch.sin(),
        -yaw.cos() * pitch.cos(),
    );
    CameraView {
        position,
        forward,
        ..CameraView::default()
    }
}

const SUN: Vec3 = Vec3::new(0.8, -0.9, -0.5);

#[test]
fn splits_grow_to_the_shadow_distance() {
    for count in 1..=4 {
        for distance in [1.0, 50.0, 1000.0] {
            let splits = cascade_splits(distance, count);
            assert_eq!(splits.len(), count as usize);
            assert!((splits[splits.len() - 1] - distance).abs() < distance * 1e-5);
            assert!(splits.windows(2).all(|w| w[0] < w[1]), "{splits:?}");
            assert!(splits[0] > 0.0);
        }
    }
}

#[test]
fn every_cascade_holds_its_whole_frustum_slice() {
    let mut rng = Rng(7);
    let s = settings();
    for _ in 0..200 {
        let cam = camera(
            Vec3::new(rng.range(-500.0, 500.0), rng.range(0.0, 30.0), 0.0),
            rng.range(-3.2, 3.2),
            rng.range(-1.5, 1.5),
        );
        let aspect = rng.range(0.3, 3.0);
        let cascades = fit_cascades(&cam, aspect, SUN, &s);
        let (forward, right, up) = super::super::extract::view_basis(&cam);
        let tan = (cam.fov_y * 0.5).tan();
        let mut start = 0.0;
        for c in &cascades {
            for depth in [start, c.far] {
                for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
                    let p = cam.position
                        + forward * depth
                        + right * (sx * tan * aspect * depth)
                        + up * (sy * tan * depth);
                    let q = c.view_proj.project_point3(p);
                    assert!(
                        q.x.abs() <= 1.0001 && q.y.abs() <= 1.0001,
                        "corner {p} at {q} outside the cascade"
                    );
                    assert!((0.0..=1.0).contains(&q.z), "depth {}", q.z);
                }
            }
            start = c.far;
        }
    }
}

/// Texel snapping: moving or turning the camera by less than a texel shifts where a
/// world point lands in the map by whole texels only, so an edge stays where it was.
#[test]
fn a_camera_move_shifts_the_maps_by_whole_texels_only() {
    let mut rng = Rng(11);
    let s = settings();
    for _ in 0..100 {
        let base = camera(
            Vec3::new(rng.range(-100.0, 100.0), 1.7, rng.range(-100.0, 100.0)),
            rng.range(-3.2, 3.2),
            rng.range(-0.8, 0.8),
        );
        let a = fit_cascades(&base, 16.0 / 9.0, SUN, &s);
        let moved = CameraView {
            position: base.position
                + Vec3::new(
                    rng.range(-0.3, 0.3),
                    rng.range(-0.3, 0.3),
                    rng.range(-0.3, 0.3),
                ),
            forward: (base.forward + Vec3::new(rng.range(-0.2, 0.2), 0.0, 0.0)).normalize(),
            ..base
        };
        let b = fit_cascades(&moved, 16.0 / 9.0, SUN, &s);
        for (ca, cb) in a.iter().zip(&b) {
            assert_eq!(ca.radius, cb.radius, "the size does not depend on the view");
            for _ in 0..8 {
                let p = base.position
                    + Vec3::new(
                        rng.range(-5.0, 5.0),
                        rng.range(-1.0, 3.0),
                        rng.range(-5.0, 5.0),
                    );
                let ta = texel_of(&ca.view_proj, p, s.resolution);
                let tb = texel_of(&cb.view_proj, p, s.resolution);
                let shift = tb - ta;
                for d in [shift.x, shift.y] {
                    assert!(
                        (d - d.round()).abs() < 0.02,
                        "shift {d} texels is not whole (cascade texel {} m)",
                        ca.texel
                    );
                }
            }
        }
    }
}

#[test]
fn degenerate_views_and_lights_still_give_finite_maps() {
    let s = settings();
    let odd = [
        (Vec3::ZERO, Vec3::NEG_Y),
        (Vec3::Y, Vec3::ZERO),
        (Vec3::new(f32::NAN, 0.0, 0.0), Vec3::NEG_Y),
        (Vec3::NEG_Y, Vec3::new(0.0, -1.0, 1e-9)),
    ];
    for (forward, sun) in odd {
        let cam = CameraView {
            forward,
            ..CameraView::default()
        };
        for aspect in [0.0, f32::NAN, 1e6] {
            for c in fit_cascades(&cam, aspect, sun, &s) {
                assert!(
                    c.view_proj.is_finite() || !forward.is_finite(),
                    "{forward} {sun} {aspect}"
                );
            }
        }
    }
}

fn spot(position: Vec3, direction: Vec3, outer_degrees: f32, range: f32) -> RenderLight {
    let cos = outer_degrees.to_radians().cos();
    RenderLight {
        kind: RenderLightKind::Spot {
            cos_inner: cos,
            cos_outer: cos,
        },
        position,
        direction,
        ambient: Vec3::ZERO,
        diffuse: Vec3::ONE,
        specular: Vec3::ONE,
        attenuation: Vec3::new(1.0, 0.0, 0.0),
        range,
        shadows: true,
    }
}

#[test]
fn a_spot_map_holds_its_cone_out_to_its_range() {
    let light = spot(Vec3::new(1.0, 6.0, -2.0), Vec3::NEG_Y, 30.0, 10.0);
    let (view_proj, tan) = spot_view_proj(&light).expect("a spot light has a map");
    assert!(
        tan > 30f32.to_radians().tan(),
        "a little wider than the cone"
    );
    let axis = view_proj.project_point3(light.position + Vec3::NEG_Y * 5.0);
    assert!(axis.x.abs() < 1e-4 && axis.y.abs() < 1e-4, "{axis}");
    assert!((0.0..1.0).contains(&axis.z));
    // A point on the outer cone, just inside the range, is inside the map.
    let edge_dir = Vec3::new(30f32.to_radians().sin(), -30f32.to_radians().cos(), 0.0);
    let edge = view_proj.project_point3(light.position + edge_dir * 9.9);
    assert!(
        edge.x.abs() < 1.0 && edge.y.abs() < 1.0 && edge.z < 1.0,
        "{edge}"
    );
    // Nearer is smaller in depth (the comparison is "less or equal").
    let near = view_proj.project_point3(light.position + Vec3::NEG_Y * 1.0);
    assert!(near.z < axis.z);
    // A point light, or a spot light without a finite range, has none.
    let mut point = light;
    point.kind = RenderLightKind::Point;
    assert!(spot_view_proj(&point).is_none());
    let mut unbounded = light;
    unbounded.range = f32::INFINITY;
    assert!(spot_view_proj(&unbounded).is_none());
    let mut wide = light;
    wide.kind = RenderLightKind::Spot {
        cos_inner: -1.0,
        cos_outer: -1.0,
    };
    let (m, _) = spot_view_proj(&wide).expect("clamped to 170°");
    assert!(m.is_finite());
}

#[test]
fn the_widest_shadowed_spot_a_scene_allows_fits_its_map() {
    // 80°: the scenes' MAX_SHADOWED_SPOT_ANGLE. Points on its outer cone, in every
    // direction round the axis, lie inside the map, short of its edge.
    for outer in [60.0f32, 75.0, 80.0] {
        let light = spot(Vec3::new(0.0, 3.0, 0.0), Vec3::NEG_Y, outer, 10.0);
        let (view_proj, _) = spot_view_proj(&light).expect("a spot light has a map");
        for k in 0..16 {
            let around = k as f32 / 16.0 * std::f32::consts::TAU;
            let (sin, cos) = outer.to_radians().sin_cos();
            let dir = Vec3::new(sin * around.cos(), -cos, sin * around.sin());
            let p = view_proj.project_point3(light.position + dir * 5.0);
            assert!(
                p.x.abs() < 0.999 && p.y.abs() < 0.999 && (0.0..1.0).contains(&p.z),
                "{outer}° cone, {k}/16 round: {p}"
            );
        }
    }
}

#[test]
fn the_nearest_shadowed_spots_get_the_maps() {
    let mut lights: Vec<RenderLight> = (0..8)
        .map(|i| spot(Vec3::new(i as f32 * 10.0, 3.0, 0.0), Vec3::NEG_Y, 30.0, 5.0))
        .collect();
    lights[1].shadows = false;
    lights.push(RenderLight {
        kind: RenderLightKind::Point,
        ..lights[0]
    });
    let chosen = choose_spots(&lights, Vec3::new(31.0, 0.0, 0.0));
    assert_eq!(chosen.len(), MAX_SPOT_SHADOWS);
    assert_eq!(chosen[0], 3, "the one over the camera first: {chosen:?}");
    assert!(!chosen.contains(&1), "shadows off");
    assert!(!chosen.contains(&8), "a point light");
    assert!(choose_spots(&[], Vec3::ZERO).is_empty());
}

#[test]
fn the_plan_finds_the_sun_and_the_spots_in_shader_order() {
    let sun = RenderLight {
        kind: RenderLightKind::Directional,
        direction: SUN.normalize(),
        range: f32::INFINITY,
        ..spot(Vec3::ZERO, Vec3::NEG_Y, 30.0, 5.0)
    };
    // A bounded spot first in the scene: the shader puts the sun (a global) first.
    let lights = vec![spot(Vec3::new(0.0, 4.0, 0.0), Vec3::NEG_Y, 30.0, 8.0), sun];
    let mut order = ShaderOrder::default();
    order.sort(&lights);
    let cam = CameraView::default();
    let plan = ShadowFrame::plan(&settings(), &cam, 1.5, (&lights, Some(1), &order));
    assert_eq!(plan.cascades, 3);
    assert_eq!(plan.layers.len(), 4);
    assert_eq!(plan.uniform.counts, [3, 0, 1, 0]);
    assert_eq!(plan.uniform.spot_slots[0], 1);
    assert_eq!(plan.uniform.spot_slots[1], u32::MAX);
    // The sun with shadows off: no cascades, and no sun slot.
    let mut dark = lights.clone();
    dark[1].shadows = false;
    let plan = ShadowFrame::plan(&settings(), &cam, 1.5, (&dark, Some(1), &order));
    assert_eq!((plan.cascades, plan.uniform.counts[1]), (0, u32::MAX));
    // Shadows off: nothing at all.
    let off = ShadowSettings {
        enabled: false,
        ..settings()
    };
    let plan = ShadowFrame::plan(&off, &cam, 1.5, (&lights, Some(1), &order));
    assert!(plan.layers.is_empty());
    assert_eq!(plan.uniform, ShadowUniform::none());
    assert_eq!(std::mem::size_of::<ShadowUniform>(), 608);
}

#[test]
fn any_spot_maps_agrees_with_the_plan() {
    let sun = RenderLight {
        kind: RenderLightKind::Directional,
        direction: SUN.normalize(),
        range: f32::INFINITY,
        ..spot(Vec3::ZERO, Vec3::NEG_Y, 30.0, 5.0)
    };
    let shadowed = spot(Vec3::new(0.0, 4.0, 0.0), Vec3::NEG_Y, 30.0, 8.0);
    let unlit = RenderLight {
        shadows: false,
        ..shadowed
    };
    let unbounded = RenderLight {
        range: f32::INFINITY,
        ..shadowed
    };
    let point = RenderLight {
        kind: RenderLightKind::Point,
        ..shadowed
    };
    let off = ShadowSettings {
        enabled: false,
        ..settings()
    };
    let cases: [(&[RenderLight], bool); 6] = [
        (&[], false),
        (&[sun], false),
        (&[sun, unlit, unbounded, point], false),
        (&[sun, shadowed], true),
        (&[point, unlit, shadowed], true),
        (&[shadowed; 9], true),
    ];
    for (lights, expected) in cases {
        let mut order = ShaderOrder::default();
        order.sort(lights);
        for (s, on) in [(settings(), true), (off, false)] {
            let plan = ShadowFrame::plan(&s, &CameraView::default(), 1.5, (lights, None, &order));
            let planned = plan.uniform.counts[2] > 0;
            assert_eq!(any_spot_maps(&s, lights), planned, "{lights:?}");
            assert_eq!(planned, expected && on, "{lights:?}");
        }
    }
}

/// Whether a sample of `b` (corners and centre) carried `t ∈ [0, 300]` m along
/// `travel` lands in the view between depths `a..b` (widened by `margin`): a shadow
/// it throws could be read there. Sampled, so it may miss a hit but never invents one.
fn sampled_shadow_reaches(
    eye: &Mat4,
    cam: &CameraView,
    slice: Slice,
    travel: Vec3,
    b: &crate::render::culling::WorldBox,
) -> bool {
    let (forward, ..) = super::super::extract::view_basis(cam);
    let (near, far) = slice.depths;
    let inside = |p: Vec3| {
        let depth = forward.dot(p - cam.position);
        let ndc = eye.project_point3(p);
        depth >= near
            && depth <= far
            && depth > cam.near
            && ndc.x.abs() <= 1.0
            && ndc.y.abs() <= 1.0
    };
    (0..9).any(|corner| {
        let sign = match corner {
            8 => Vec3::ZERO,
            c => Vec3::new(
                if c & 1 == 0 { -1.0 } else { 1.0 },
                if c & 2 == 0 { -1.0 } else { 1.0 },
                if c & 4 == 0 { -1.0 } else { 1.0 },
            ),
        };
        let p = b.center + b.half * sign;
        (0..1200).any(|i| inside(p + travel * (i as f32 * 0.25)))
    })
}

#[test]
fn a_caster_is_culled_from_a_cascade_only_where_its_shadow_cannot_reach_the_view() {
    use crate::render::culling::WorldBox;
    let mut rng = Rng(23);
    let (mut culled, mut kept) = (0, 0);
    for _ in 0..300 {
        let cam = camera(
            Vec3::new(0.0, rng.range(0.5, 10.0), 0.0),
            rng.range(-3.2, 3.2),
            rng.range(-1.2, 1.2),
        );
        let aspect = rng.range(0.5, 2.5);
        let travel = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, -0.05),
            rng.range(-1.0, 1.0),
        )
        .normalize();
        let clip = super::super::extract::view_projection(&cam, aspect);
        let eye = Frustum::from_clip(clip);
        let near = rng.range(0.0, 20.0);
        let slice = Slice {
            depths: (near, near + rng.range(1.0, 30.0)),
            margin: 0.0,
        };
        let volume = Frustum::everything().and(receiver_planes(&eye, &cam, slice, travel));
        for _ in 0..20 {
            let b = WorldBox {
                center: Vec3::new(
                    rng.range(-60.0, 60.0),
                    rng.range(0.0, 20.0),
                    rng.range(-60.0, 60.0),
                ),
                half: Vec3::new(
                    rng.range(0.1, 3.0),
                    rng.range(0.1, 3.0),
                    rng.range(0.1, 3.0),
                ),
            };
            if volume.meets(&b) {
                kept += 1;
            } else {
                culled += 1;
                assert!(
                    !sampled_shadow_reaches(&clip, &cam, slice, travel, &b),
                    "culled {b:?}, yet its shadow along {travel} reaches the view {slice:?}"
                );
            }
        }
    }
    assert!(
        culled > 500 && kept > 500,
        "both cases met: {culled} culled, {kept} kept"
    );
}

#[test]
fn a_tower_behind_the_camera_casts_into_the_first_cascade_only_in_a_sun_behind_it() {
    use crate::render::culling::WorldBox;
    // Looking down −Z from the origin; a tall box 6 m behind, on the ground.
    let cam = camera(Vec3::new(0.0, 1.7, 0.0), 0.0, 0.0);
    let eye = Frustum::from_clip(super::super::extract::view_projection(&cam, 16.0 / 9.0));
    let tower = WorldBox {
        center: Vec3::new(0.0, 5.0, 6.0),
        half: Vec3::new(0.5, 5.0, 0.5),
    };
    let slice = Slice {
        depths: (0.0, 8.0),
        margin: read_margin(0.01, 2),
    };
    let culls = |travel: Vec3| {
        let planes = receiver_planes(&eye, &cam, slice, travel.normalize());
        !Frustum::everything().and(planes).meets(&tower)
    };
    // A low sun behind the tower throws its shadow forward into the view.
    assert!(
        !culls(Vec3::new(0.0, -0.4, -1.0)),
        "the shadow falls in view"
    );
    // The sun ahead: its shadow falls behind, where nothing reads this cascade.
    assert!(culls(Vec3::new(0.0, -0.4, 1.0)), "the shadow falls behind");
    // Straight down: only the ground under it, behind the camera.
    assert!(culls(Vec3::NEG_Y), "the shadow falls at its foot");
}

#[test]
fn the_read_margin_covers_every_lookup_a_pixel_makes() {
    // shaders/mesh/shadows.wgsl: the point is lifted up to (grid/2 + 1) texels along the
    // face's normal, then grid² taps (grid − 1)/2 texels either way of it, each a
    // bilinear 2×2 footprint one texel wide; diagonally that is √2 times as far.
    for grid in 1..=4u32 {
        let g = grid as f32;
        let lift = 0.5 * g + 1.0;
        let taps = std::f32::consts::SQRT_2 * (0.5 * (g - 1.0) + 1.0);
        for texel in [0.001, 0.02, 0.5] {
            let reach = (lift + taps) * texel;
            assert!(
                read_margin(texel, grid) >= reach,
                "grid {grid}, texel {texel}: margin {} under the reach {reach}",
                read_margin(texel, grid)
            );
        }
    }
}
