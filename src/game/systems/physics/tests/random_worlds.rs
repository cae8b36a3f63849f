//! Property tests over random worlds and inputs.

use super::*;
use crate::game::physics::colliders::to_local;
use proptest::prelude::*;

fn arb_box() -> impl Strategy<Value = Aabb> {
    (
        -8.0f32..8.0,
        0.0f32..3.0,
        -8.0f32..8.0,
        0.05f32..3.0,
        0.05f32..2.0,
        0.05f32..3.0,
    )
        .prop_map(|(x, y, z, w, h, d)| {
            Aabb::new(Vec3::new(x, y, z), Vec3::new(x + w, y + h, z + d))
        })
}

/// One input change: held keys (W A S D), a jump tap, a yaw delta, for `steps` steps.
fn arb_input() -> impl Strategy<Value = ([bool; 4], bool, f32, usize)> {
    (any::<[bool; 4]>(), any::<bool>(), -1.0f32..1.0, 1usize..20)
}

proptest! {
    // No regression files written into the source tree; a failure prints its case.
    #![proptest_config(ProptestConfig {
        cases: 48,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// After any step the player overlaps no solid box by more than the skin, and
    /// its state stays finite.
    #[test]
    fn never_sinks_deeper_than_the_skin(
        boxes in proptest::collection::vec(arb_box(), 1..30),
        inputs in proptest::collection::vec(arb_input(), 1..20),
        speed in 1.0f32..50.0,
        hz in prop_oneof![Just(30.0f32), Just(64.0), Just(240.0)],
    ) {
        let mut sim = Sim::new(hz, Vec3::new(0.0, 6.0, 0.0));
        sim.settings().walk_speed = speed;
        let mut solids = vec![Aabb::new(Vec3::new(-10.0, -1.0, -10.0), Vec3::new(10.0, 0.0, 10.0))];
        // Keep the spawn column free so the test is about motion, not push-out.
        solids.extend(boxes.into_iter().filter(|b| {
            !b.intersects_or_touches(&Aabb::new(Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 8.0, 0.5)))
        }));
        for b in &solids {
            sim.solid(b.min, b.max);
        }
        for (keys, jump, yaw, steps) in inputs {
            for (key, down) in [Key::W, Key::A, Key::S, Key::D].into_iter().zip(keys) {
                sim.hold(key, down);
            }
            if jump {
                sim.press(Key::Space);
            }
            let look = sim.game.world.get::<Look>(sim.player).unwrap().yaw;
            sim.set_yaw(look + yaw);
            for _ in 0..steps {
                sim.step();
                let body = sim.body();
                prop_assert!(body.position.is_finite() && sim.velocity().is_finite());
                let me = body.local_box();
                for s in &solids {
                    if let Some(p) = me.penetration(&to_local(s, body.position)) {
                        prop_assert!(p.length() <= SKIN, "sank {} into {s:?} at {}", p.length(), body.position);
                    }
                }
            }
        }
    }
}

proptest! {
    // Cheap cases (one column, 48 steps): enough of them to hit the rare large push.
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Spawned anywhere in or around a column of stacked boxes (gaps, overhangs,
    /// boxes taller than the player), the player is out of every solid after the
    /// first step and stays out while it falls and lands.
    #[test]
    fn spawning_in_a_column_of_boxes_never_ends_inside_one(
        column in proptest::collection::vec(
            (-1.0f32..1.0, -1.0f32..1.0, 0.3f32..4.0, 0.3f32..4.0, 0.05f32..3.0, 0.0f32..2.0),
            1..8,
        ),
        spawn in (-2.5f32..2.5, 0.0f32..16.0, -2.5f32..2.5),
    ) {
        let mut sim = Sim::new(64.0, Vec3::from(spawn));
        let mut solids = vec![Aabb::new(Vec3::new(-20.0, -1.0, -20.0), Vec3::new(20.0, 0.0, 20.0))];
        let mut top = 0.0;
        for (x, z, w, d, h, gap) in column {
            let min = Vec3::new(x - 0.5 * w, top + gap, z - 0.5 * d);
            let b = Aabb::new(min, min + Vec3::new(w, h, d));
            top = b.max.y;
            solids.push(b);
        }
        for b in &solids {
            sim.solid(b.min, b.max);
        }
        for step in 0..48 {
            sim.step();
            let body = sim.body();
            let me = body.local_box();
            for s in &solids {
                let depth = me.penetration(&to_local(s, body.position)).map_or(0.0, |p| p.length());
                prop_assert!(depth < 1e-3, "step {step}: inside {s:?} by {depth} at {}", body.position);
            }
        }
    }
}
