//! The cluster lists against the definition: every light that reaches a point is in
//! the point's cluster, and culling culls.

use super::*;
use crate::render::lights::{RenderLight, RenderLightKind};

/// SplitMix64: a small deterministic generator, so failures replay.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }

    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    fn direction(&mut self) -> Vec3 {
        Vec3::new(
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
        )
        .normalize_or(Vec3::Y)
    }
}

fn view(rng: &mut Rng) -> ClusterView {
    let forward = rng.direction();
    let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
    let tan = (rng.range(30.0, 110.0).to_radians() * 0.5).tan();
    ClusterView {
        position: Vec3::new(rng.range(-5.0, 5.0), rng.range(0.0, 3.0), 0.0),
        forward,
        right,
        up: right.cross(forward),
        tan_half: Vec2::new(tan * rng.range(0.5, 2.5), tan),
        near: 0.05,
    }
}

/// A random point or spot light near the view: some straddle the near plane or
/// hold the eye, a few cover the whole screen.
fn light(rng: &mut Rng, view: &ClusterView) -> RenderLight {
    let along = rng.range(-10.0, 60.0);
    let position = view.position
        + view.forward * along
        + view.right * rng.range(-30.0, 30.0)
        + view.up * rng.range(-10.0, 10.0);
    let range = if rng.unit() < 0.05 {
        500.0
    } else {
        rng.range(0.2, 12.0)
    };
    let kind = if rng.unit() < 0.5 {
        RenderLightKind::Point
    } else {
        let outer = rng.range(1.0, 85.0).to_radians();
        RenderLightKind::Spot {
            cos_inner: 1.0,
            cos_outer: outer.cos(),
        }
    };
    RenderLight {
        shadows: true,
        kind,
        position,
        direction: rng.direction(),
        ambient: Vec3::ZERO,
        diffuse: Vec3::ONE,
        specular: Vec3::ONE,
        attenuation: Vec3::X,
        range,
    }
}

/// Whether `light` shines on `p` at all (inside its range and its cone).
fn reaches(light: &RenderLight, p: Vec3) -> bool {
    let d = p - light.position;
    let inside_cone = match light.kind {
        RenderLightKind::Spot { cos_outer, .. } => {
            d.normalize_or_zero().dot(light.direction) > cos_outer
        }
        _ => true,
    };
    d.length() < light.range && inside_cone
}

#[test]
fn every_light_that_reaches_a_point_is_in_its_cluster() {
    let mut rng = Rng(9);
    let mut lists = ClusterLists::default();
    let (mut checked, mut listed) = (0, 0usize);
    for _ in 0..40 {
        let view = view(&mut rng);
        let lights: Vec<RenderLight> = (0..60).map(|_| light(&mut rng, &view)).collect();
        let bounds: Vec<LightBounds> = lights.iter().filter_map(|l| l.bounds()).collect();
        lists.build(&view, &bounds, 3, MAX_INDICES);
        assert!(!lists.overflowed());
        listed += lists.total();
        for _ in 0..4000 {
            let ndc = Vec2::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
            // Depths spread over every slice, nearest first.
            let z = view.near * (3000.0f32).powf(rng.unit());
            let p = view.position
                + view.forward * z
                + view.right * (ndc.x * view.tan_half.x * z)
                + view.up * (ndc.y * view.tan_half.y * z);
            let list = lists.list(lists.cluster_at(ndc, z));
            for (i, light) in lights.iter().enumerate() {
                if reaches(light, p) {
                    checked += 1;
                    assert!(
                        list.contains(&(3 + i as u32)),
                        "light {i} {light:?} reaches {p} (ndc {ndc}, depth {z}) but is not \
                         in its cluster"
                    );
                }
            }
        }
    }
    assert!(checked > 10_000, "the test hits lights: {checked}");
    // Culling must cull: far fewer entries than every light in every cluster.
    assert!(listed < 40 * 60 * CLUSTERS / 8, "{listed} entries");
}

#[test]
fn a_small_far_light_is_in_few_clusters_and_one_behind_in_none() {
    let view = ClusterView {
        position: Vec3::ZERO,
        forward: Vec3::NEG_Z,
        right: Vec3::X,
        up: Vec3::Y,
        tan_half: Vec2::new(0.7 * 16.0 / 9.0, 0.7),
        near: 0.05,
    };
    let sphere = |z: f32, radius| LightBounds {
        center: Vec3::new(0.0, 0.0, z),
        radius,
        cone: None,
    };
    let mut lists = ClusterLists::default();
    lists.build(
        &view,
        &[sphere(-30.0, 0.5), sphere(10.0, 5.0)],
        0,
        MAX_INDICES,
    );
    let clusters = (0..CLUSTERS).filter(|&c| !lists.list(c).is_empty()).count();
    assert!((1..=8).contains(&clusters), "{clusters} clusters");
    assert_eq!(
        lists.total(),
        clusters,
        "the light behind the eye is nowhere"
    );
    lists.build(&view, &[], 0, MAX_INDICES);
    assert_eq!(lists.total(), 0, "no lights, empty lists");
    assert_eq!(lists.data().len(), 2 * CLUSTERS);
}

#[test]
fn too_many_entries_overflow_to_empty_lists() {
    let view = ClusterView {
        position: Vec3::ZERO,
        forward: Vec3::NEG_Z,
        right: Vec3::X,
        up: Vec3::Y,
        tan_half: Vec2::ONE,
        near: 0.05,
    };
    let everywhere = LightBounds {
        center: Vec3::ZERO,
        radius: 1e5,
        cone: None,
    };
    let mut lists = ClusterLists::default();
    lists.build(&view, &[everywhere; 4], 0, CLUSTERS * 4);
    assert!(!lists.overflowed(), "exactly at the budget is fine");
    assert_eq!(lists.max_count(), 4);
    assert_eq!(lists.list(CLUSTERS - 1), &[0, 1, 2, 3], "in light order");
    lists.build(&view, &[everywhere; 5], 0, CLUSTERS * 4);
    assert!(lists.overflowed());
    assert_eq!(lists.total(), 0);
}

#[test]
fn slices_cover_every_depth_once() {
    let slicing = Slicing::new(100.0);
    assert_eq!(slicing.slice(0.0), 0);
    assert_eq!(slicing.slice(f32::NAN), 0);
    assert_eq!(slicing.slice(1e9), SLICES - 1);
    for k in 0..SLICES {
        let (za, zb) = slicing.depths(k);
        assert!(za < zb, "slice {k}: {za}..{zb}");
        let inside = if zb.is_finite() {
            (za + zb) * 0.5
        } else {
            za * 2.0
        };
        assert_eq!(slicing.slice(inside), k, "middle of slice {k}");
        if k + 1 < SLICES {
            assert_eq!(zb, slicing.depths(k + 1).0, "no gap after slice {k}");
        }
    }
    assert!((slicing.depths(SLICES - 1).0 - 100.0 / slicing.first).abs() < 100.0);
    assert_eq!(Slicing::new(f32::INFINITY), Slicing::new(MAX_DEPTH));
}

/// `span` plane by plane: the definition the closed form must cover.
fn span_by_planes(c: f32, rr: f32, (za, zb): (f32, f32), t: f32, n: u32) -> Option<(u32, u32)> {
    let most = |a: f32| c + rr - a * t * if a >= 0.0 { za } else { zb };
    let least = |a: f32| c - rr - a * t * if a >= 0.0 { zb } else { za };
    let edge = |m: u32| -1.0 + 2.0 * m as f32 / n as f32;
    let first = (0..n).find(|&m| least(edge(m + 1)) <= 0.0)?;
    let last = (0..n).rev().find(|&m| most(edge(m)) >= 0.0)?;
    (first <= last).then_some((first, last))
}

#[test]
fn the_closed_form_tile_span_covers_every_touched_tile() {
    let mut rng = Rng(3);
    let mut wider = 0;
    for i in 0..200_000 {
        let za = 0.05 * 4000f32.powf(rng.unit());
        let zb = za * rng.range(1.0, 3.0);
        let t = rng.range(0.2, 3.0);
        let c = rng.range(-3.0, 3.0) * t * zb;
        let rr = rng.range(0.0, 2.0) * zb * if i % 10 == 0 { 0.001 } else { 1.0 };
        let n = if i % 2 == 0 { TILES_X } else { TILES_Y };
        let planes = span_by_planes(c, rr, (za, zb), t, n);
        let closed = span(c, rr, (za, zb), t, n);
        match (planes, closed) {
            (None, _) => {}
            (Some((a, b)), Some((x, y))) => {
                assert!(
                    x <= a && y >= b,
                    "{c} {rr} {za} {zb} {t}: {x}..{y} ⊉ {a}..{b}"
                );
                wider += usize::from(x < a || y > b);
            }
            (Some(p), None) => panic!("{c} {rr} {za} {zb} {t}: lost {p:?}"),
        }
    }
    assert!(
        wider < 200,
        "only rounding widens the span: {wider} of 200000"
    );
}
