//! Sliding, seams, steps up and down, corners, tunnelling, push-out and moving solids.

use super::*;

#[test]
fn slides_along_a_wall_at_45_degrees() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    sim.solid(Vec3::new(-20.0, 0.0, -1.0), Vec3::new(20.0, 3.0, -0.5));
    sim.set_yaw(std::f32::consts::FRAC_PI_4);
    sim.hold(Key::W, true);
    sim.steps(64);
    let v = sim.velocity();
    let along = 4.0 * std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (v.x + along).abs() < 1e-4 && v.z.abs() < 1e-6,
        "slides at 4·cos 45°: {v}"
    );
    let z = sim.body().position.z;
    assert!(
        z >= -0.5 + 0.3 + SKIN as f64 - 1e-4,
        "outside the wall: {z}"
    );
}

#[test]
fn walks_across_a_seam_without_bump_or_flicker() {
    let mut sim = Sim::new(64.0, Vec3::new(-3.0, SKIN, 0.0));
    sim.solid(Vec3::new(-10.0, -1.0, -5.0), Vec3::new(0.0, 0.0, 5.0));
    sim.solid(Vec3::new(0.0, -1.0, -5.0), Vec3::new(10.0, 0.0, 5.0));
    sim.steps(2);
    sim.set_yaw(-std::f32::consts::FRAC_PI_2);
    sim.hold(Key::W, true);
    let y0 = sim.body().position.y;
    for step in 0..128 {
        sim.step();
        assert!(sim.grounded(), "step {step}: grounded never flickers");
        assert!(
            (sim.body().position.y - y0).abs() < 1e-6,
            "step {step}: no bump"
        );
    }
    assert!(
        (sim.body().position.x - 5.0).abs() < 1e-3,
        "walked 8 m: {}",
        sim.body().position
    );
}

#[test]
fn slides_along_a_wall_of_blocks_without_snagging() {
    let mut sim = Sim::new(64.0, Vec3::new(-6.0, SKIN, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    // Eight 1 m blocks side by side along x form the wall at z < −0.5.
    for i in -8..0 {
        let x = i as f32;
        sim.solid(Vec3::new(x, 0.0, -1.5), Vec3::new(x + 1.0, 2.0, -0.5));
    }
    for i in 0..8 {
        let x = i as f32;
        sim.solid(Vec3::new(x, 0.0, -1.5), Vec3::new(x + 1.0, 2.0, -0.5));
    }
    // Walk diagonally into the wall: the x part slides along it across every seam.
    sim.set_yaw(-std::f32::consts::FRAC_PI_4);
    sim.hold(Key::W, true);
    sim.steps(16);
    let x0 = sim.body().position.x;
    sim.steps(128);
    let along = 4.0 * std::f64::consts::FRAC_1_SQRT_2 * 2.0;
    let walked = sim.body().position.x - x0;
    assert!(
        (walked - along).abs() < 1e-3,
        "slid {walked} m of {along} in 2 s"
    );
    assert!(sim.body().position.z >= -0.5 + 0.3 + SKIN as f64 - 1e-4);
}

#[test]
fn walks_up_a_kerb_within_step_height_only() {
    for (height, climbs) in [(0.25f32, true), (0.45, false)] {
        let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
        let (lo, hi) = floor();
        sim.solid(lo, hi);
        sim.solid(Vec3::new(-5.0, 0.0, -6.0), Vec3::new(5.0, height, -1.0));
        sim.steps(2);
        sim.hold(Key::W, true);
        sim.steps(64);
        let p = sim.body().position;
        if climbs {
            assert!(
                (p.y - (height + SKIN) as f64).abs() < 1e-3,
                "on the {height} m kerb: {p}"
            );
            assert!(p.z < -2.0 && sim.grounded(), "walked on: {p}");
        } else {
            assert!(p.y < 0.02 && p.z > -1.0, "a {height} m ledge blocks: {p}");
        }
    }
}

#[test]
fn a_step_that_carries_the_body_over_a_whole_kerb_is_kept() {
    // A 0.2 m sill 0.1 m deep. Against its face, one step (0.78 m at 50 m/s, 64 Hz, or
    // 6 m at 6 m/s, 1 Hz) goes up, over all of it and down to the floor beyond: that
    // is a step too, not a wall.
    for (hz, speed, starts) in [
        (64.0, 50.0, [0.0, 0.03, 0.3, 0.5]),
        (1.0, 6.0, [0.0, 0.5, 1.0, 2.0]),
    ] {
        for z in starts {
            let mut sim = Sim::new(hz, Vec3::new(0.0, SKIN, z));
            sim.settings().walk_speed = speed;
            let (lo, hi) = floor();
            sim.solid(lo, hi);
            sim.solid(Vec3::new(-5.0, 0.0, -3.1), Vec3::new(5.0, 0.2, -3.0));
            sim.steps(1);
            sim.hold(Key::W, true);
            let steps = if hz > 2.0 { 32 } else { 3 };
            sim.steps(steps);
            let p = sim.body().position;
            assert!(
                p.z < -3.6,
                "{hz} Hz, {speed} m/s from z = {z}: stopped at {p}"
            );
        }
    }
}

#[test]
fn walking_down_a_step_stays_grounded_and_off_a_ledge_falls() {
    for (drop, stays) in [(0.3f32, true), (0.2, true), (1.0, false)] {
        let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
        // The upper floor ends at z = −1; the lower one continues `drop` below it.
        sim.solid(Vec3::new(-5.0, -2.0, -1.0), Vec3::new(5.0, 0.0, 5.0));
        sim.solid(Vec3::new(-5.0, -3.0, -12.0), Vec3::new(5.0, -drop, -1.0));
        sim.steps(2);
        sim.hold(Key::W, true);
        let mut airborne = 0;
        for _ in 0..64 {
            sim.step();
            airborne += usize::from(!sim.grounded());
        }
        let p = sim.body().position;
        assert!(p.z < -3.0, "{drop} m: walked down and on: {p}");
        assert!(
            (p.y - (SKIN - drop) as f64).abs() < 1e-4,
            "{drop} m: stands on the lower floor: {p}"
        );
        if stays {
            assert_eq!(airborne, 0, "{drop} m: a step down is walked, not fallen");
        } else {
            assert!(
                airborne > 10,
                "{drop} m: a ledge is fallen off ({airborne} steps)"
            );
        }
    }
}

#[test]
fn a_jump_off_a_step_edge_is_not_snapped_down() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, -0.9));
    sim.solid(Vec3::new(-5.0, -2.0, -1.0), Vec3::new(5.0, 0.0, 5.0));
    sim.solid(Vec3::new(-5.0, -3.0, -12.0), Vec3::new(5.0, -0.3, -1.0));
    sim.steps(2);
    sim.hold(Key::W, true);
    sim.press(Key::Space);
    sim.step();
    assert!(sim.velocity().y > 4.0 && !sim.grounded(), "jumped");
    for _ in 0..8 {
        sim.step();
        assert!(
            sim.body().position.y > 0.1,
            "rising, not snapped: {}",
            sim.body().position
        );
    }
}

#[test]
fn no_step_up_into_a_low_ceiling() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    sim.solid(Vec3::new(-5.0, 0.0, -6.0), Vec3::new(5.0, 0.25, -1.0));
    // A ceiling 0.19 m above the head: too low to stand on the kerb under it.
    sim.solid(Vec3::new(-5.0, 2.0, -6.0), Vec3::new(5.0, 2.5, 3.0));
    sim.steps(2);
    sim.hold(Key::W, true);
    sim.steps(64);
    let p = sim.body().position;
    assert!(
        p.y < 0.02 && p.z > -1.0,
        "stays below, in front of the kerb: {p}"
    );
    assert!(
        p.y + 1.8 <= 2.0 - SKIN as f64 + 1e-4,
        "head under the ceiling: {p}"
    );
}

#[test]
fn corner_stops_without_penetration() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    sim.solid(Vec3::new(1.0, 0.0, -5.0), Vec3::new(2.0, 3.0, 5.0));
    sim.solid(Vec3::new(-5.0, 0.0, -2.0), Vec3::new(5.0, 3.0, -1.0));
    sim.set_yaw(-std::f32::consts::FRAC_PI_4);
    sim.hold(Key::W, true);
    sim.steps(128);
    let p = sim.body().position;
    assert!(
        p.x <= 1.0 - 0.3 - SKIN as f64 + 1e-4 && p.z >= -1.0 + 0.3 + SKIN as f64 - 1e-4,
        "{p}"
    );
    assert!(sim.grounded());
}

#[test]
fn a_one_second_spike_does_not_tunnel() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    sim.solid(Vec3::new(-5.0, 0.0, -0.6), Vec3::new(5.0, 3.0, -0.55));
    sim.settings().walk_speed = 50.0;
    sim.hold(Key::W, true);
    assert_eq!(sim.game.frame(1.0).fixed_steps, 16, "backlog capped");
    assert!(
        sim.body().position.z >= -0.55 + 0.3 + SKIN as f64 - 1e-4,
        "{}",
        sim.body().position
    );
}

#[test]
fn bullet_speed_fall_onto_a_thin_floor_and_exact_touch() {
    let mut sim = Sim::new(30.0, Vec3::new(0.0, 0.0, 0.0));
    sim.solid(Vec3::new(-5.0, -0.05, -5.0), Vec3::new(5.0, 0.0, 5.0));
    sim.steps(3);
    assert!(sim.grounded(), "feet exactly on the top (distance 0) stand");
    assert!(!sim.body().warned_inside, "touching is not inside");
    sim.game
        .world
        .get_mut::<Body>(sim.player)
        .unwrap()
        .position
        .y = 500.0;
    sim.game.world.get_mut::<Velocity>(sim.player).unwrap().0.y = -2000.0;
    sim.steps(30);
    let y = sim.body().position.y;
    assert!(
        (-1e-4..0.02).contains(&y),
        "caught by a 5 cm floor at 2000 m/s: {y}"
    );
}

#[test]
fn far_from_the_origin_walking_stays_smooth() {
    let far = Vec3::new(1e5, 0.0, 1e5);
    let mut sim = Sim::new(64.0, far + Vec3::new(0.0, SKIN, 0.0));
    sim.solid(
        far + Vec3::new(-20.0, -1.0, -20.0),
        far + Vec3::new(0.0, 0.0, 20.0),
    );
    sim.solid(
        far + Vec3::new(0.0, -1.0, -20.0),
        far + Vec3::new(20.0, 0.0, 20.0),
    );
    sim.steps(2);
    sim.set_yaw(-std::f32::consts::FRAC_PI_2);
    sim.hold(Key::W, true);
    let start = sim.body().position;
    for _ in 0..64 {
        sim.step();
        assert!(sim.grounded());
    }
    let walked = sim.body().position - start;
    assert!(
        (walked.x - 4.0).abs() < 1e-3 && walked.y.abs() < 1e-3,
        "{walked}"
    );
}

#[test]
fn starting_inside_a_solid_pushes_out_the_short_way_and_warns_once() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, -0.3, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    sim.step();
    let body = sim.body();
    assert!(body.warned_inside);
    assert!(
        body.position.y >= 0.0 && body.position.y < 0.05,
        "pushed up: {}",
        body.position
    );
    assert!(
        body.position.x.abs() < 1e-9 && body.position.z.abs() < 1e-9,
        "only up"
    );
}

#[test]
fn a_large_push_out_sees_the_box_it_would_end_in() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, 1.0, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    // Spawned inside a 1 m wide pillar; the shortest way out (+x, 0.81 m) ends in a
    // thin wall beside it, farther away than the step's own reach.
    let pillar = (Vec3::new(-0.5, 0.0, -5.0), Vec3::new(0.5, 3.0, 5.0));
    let wall = (Vec3::new(0.5, 0.0, -5.0), Vec3::new(0.9, 3.0, 5.0));
    sim.solid(pillar.0, pillar.1);
    sim.solid(wall.0, wall.1);
    sim.step();
    let me = sim.body().local_box();
    let origin = sim.body().position;
    for (lo, hi) in [pillar, wall] {
        let local = crate::game::physics::colliders::to_local(&Aabb::new(lo, hi), origin);
        let depth = me.penetration(&local).map_or(0.0, |p| p.length());
        assert!(depth < 1e-3, "inside {lo}..{hi} by {depth} at {origin}");
    }
    assert!(
        origin.x < -0.5,
        "out on the free side, not through the wall: {origin}"
    );
}

#[test]
fn a_moving_box_never_pushes_the_player_through_a_wall() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    // A thin wall just ahead in +x, and a 2 m tall box driven at the player from −x.
    let wall = (Vec3::new(0.4, 0.0, -20.0), Vec3::new(0.45, 3.0, 20.0));
    sim.solid(wall.0, wall.1);
    let (mut lo, mut hi) = (Vec3::new(-2.0, 0.0, -0.75), Vec3::new(-0.5, 2.0, 0.75));
    let pusher = sim.solid(lo, hi);
    let by = Vec3::X * 3.0 / 64.0;
    for frame in 0..64 {
        shift(&mut sim, pusher, by);
        (lo, hi) = (lo + by, hi + by);
        sim.step();
        let p = sim.body().position;
        assert!(
            p.x + 0.3 < 0.45,
            "frame {frame}: pushed through the wall: {p}"
        );
        let depth = depth_in(&sim, wall.0, wall.1);
        assert!(
            depth <= SKIN,
            "frame {frame}: {depth} m into the wall at {p}"
        );
    }
    assert!(
        depth_in(&sim, lo, hi) <= SKIN,
        "squeezed out of the box's way, not left inside it: {}",
        sim.body().position
    );
}

#[test]
fn a_rising_platform_never_carries_the_player_through_a_ceiling() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
    let platform = sim.solid(Vec3::new(-2.0, -1.0, -2.0), Vec3::new(2.0, 0.0, 2.0));
    let ceiling = (Vec3::new(-20.0, 3.0, -20.0), Vec3::new(20.0, 3.05, 20.0));
    sim.solid(ceiling.0, ceiling.1);
    sim.steps(2);
    assert!(sim.grounded(), "rides the platform");
    // 2 m/s up for 2.5 s: the platform's top ends 2 m above the ceiling.
    for frame in 0..160 {
        shift(&mut sim, platform, Vec3::Y * 2.0 / 64.0);
        sim.step();
        let p = sim.body().position;
        assert!(p.y < 3.0, "frame {frame}: carried through the ceiling: {p}");
        let depth = depth_in(&sim, ceiling.0, ceiling.1);
        assert!(
            depth <= SKIN,
            "frame {frame}: {depth} m into the ceiling at {p}"
        );
    }
}
