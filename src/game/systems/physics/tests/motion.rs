//! Free fall, jumps, landing, coyote time, respawns and the drawn interpolation.

use super::*;

#[test]
fn free_fall_matches_the_closed_form_at_any_rate() {
    for hz in [30.0, 64.0, 240.0] {
        let mut sim = Sim::new(hz, Vec3::new(0.0, 100.0, 0.0));
        let n = (2.0 * hz) as usize;
        sim.steps(n);
        let t = n as f64 * sim.dt;
        let exact = 100.0 - 0.5 * G * t * t;
        let y = sim.body().position.y;
        assert!(
            (y - exact).abs() < 1e-5,
            "{hz} Hz: y {y}, closed form {exact}"
        );
        assert!((sim.velocity().y + G * t).abs() < 1e-4, "{hz} Hz: v");
    }
}

#[test]
fn jump_follows_the_parabola_and_lands_on_time_at_any_rate() {
    // 1–3 Hz: a step longer than the jump's rise (the velocity after it points down).
    for hz in [1.0, 2.0, 3.0, 30.0, 60.0, 64.0, 144.0, 240.0, 1000.0] {
        let mut sim = Sim::new(hz, Vec3::new(0.0, SKIN, 0.0));
        let (lo, hi) = floor();
        sim.solid(lo, hi);
        sim.steps(2);
        assert!(sim.grounded(), "{hz} Hz: standing");
        sim.press(Key::Space);
        let v0 = 5.0f64;
        let y0 = sim.body().position.y;
        let airtime = 2.0 * v0 / G;
        let mut t = 0.0;
        let mut apex: f64 = 0.0;
        loop {
            let before = sim.body();
            // The first step starts with the jump's speed (Space is read inside it).
            let vy = if t == 0.0 { v0 } else { sim.velocity().y };
            sim.step();
            t += sim.dt;
            if t == sim.dt {
                assert!(!sim.grounded(), "{hz} Hz: the jump leaves the floor");
            }
            if vy > 0.0 && vy - G * sim.dt <= 0.0 {
                // The step that passes the top: its exact apex, from the state before it.
                apex = before.position.y + vy * vy / (2.0 * G) - y0;
            }
            let exact = y0 + v0 * t - 0.5 * G * t * t;
            if exact <= y0 {
                // The step that reaches the ground: the closed form lands inside it.
                break;
            }
            let y = sim.body().position.y;
            assert!(
                (y - exact).abs() < 1e-4,
                "{hz} Hz at {t:.3}s: {y} vs {exact}"
            );
            assert!(t < 5.0, "{hz} Hz: never landed");
        }
        assert!(
            (apex - v0 * v0 / (2.0 * G)).abs() < 1e-4,
            "{hz} Hz: apex {apex}"
        );
        assert!(
            t >= airtime - 1e-9 && t < airtime + sim.dt + 1e-9,
            "{hz} Hz: landed at {t}, airtime {airtime}"
        );
        assert!(sim.grounded(), "{hz} Hz: grounded on landing");
        assert!(
            (sim.body().position.y - y0).abs() < 1e-5,
            "{hz} Hz: back at the same height"
        );
    }
}

#[test]
fn lands_on_a_box_and_bumps_a_ceiling() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, 5.0, 0.0));
    sim.solid(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 1.0, 1.0));
    sim.steps(128);
    assert!(sim.grounded());
    assert!(
        (sim.body().position.y - (1.0 + SKIN as f64)).abs() < 1e-4,
        "{}",
        sim.body().position
    );
    assert_eq!(sim.velocity().y, 0.0);
    // A ceiling 2.2 m above the box top: the head (1.8 m) hits it on the way up.
    sim.solid(Vec3::new(-1.0, 3.2, -1.0), Vec3::new(1.0, 3.5, 1.0));
    sim.press(Key::Space);
    let mut highest: f64 = 0.0;
    for _ in 0..64 {
        sim.step();
        highest = highest.max(sim.body().position.y);
    }
    assert!(
        highest + 1.8 <= 3.2 - SKIN as f64 + 1e-4,
        "head stays under: {highest}"
    );
    assert!(sim.grounded(), "fell back onto the box");
}

#[test]
fn falling_below_the_kill_height_respawns() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, 1.0, 0.0));
    sim.settings().kill_height = -5.0;
    let mut respawned = false;
    for _ in 0..200 {
        sim.step();
        if sim.body().position.y > 0.5 && sim.velocity() == DVec3::ZERO {
            respawned = true;
        }
    }
    assert!(respawned, "came back to the spawn point");
    assert!(sim.body().position.y > -5.0);
}

#[test]
fn coyote_time_and_jump_buffer() {
    // Walk off a ledge and jump 3 steps later (47 ms < 100 ms coyote time): it jumps.
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
    sim.solid(Vec3::new(-5.0, -1.0, -5.0), Vec3::new(5.0, 0.0, 5.0));
    sim.steps(2);
    sim.set_yaw(-std::f32::consts::FRAC_PI_2);
    sim.hold(Key::W, true);
    while sim.grounded() {
        sim.step();
    }
    sim.steps(2);
    sim.press(Key::Space);
    sim.step();
    assert!(sim.velocity().y > 4.0, "coyote jump: {}", sim.velocity());
    sim.press(Key::Space);
    sim.step();
    assert!(sim.velocity().y < 5.0 - 0.1, "no second jump in the air");

    // Press Space 4 steps (62 ms < 100 ms buffer) before landing: jumps on landing.
    let mut sim = Sim::new(64.0, Vec3::new(0.0, 1.0, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    let mut history = Vec::new();
    for _ in 0..64 {
        history.push(sim.body().position.y);
        sim.step();
        if sim.grounded() {
            break;
        }
    }
    let landing_steps = history.len();
    let mut sim = Sim::new(64.0, Vec3::new(0.0, 1.0, 0.0));
    sim.solid(lo, hi);
    sim.steps(landing_steps - 4);
    sim.press(Key::Space);
    let mut jumped = false;
    for _ in 0..8 {
        sim.step();
        jumped |= sim.velocity().y > 4.0;
    }
    assert!(jumped, "buffered press jumps on landing");
}

#[test]
fn drawn_transform_is_interpolated_between_fixed_steps() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    sim.hold(Key::W, true);
    sim.steps(4);
    // Half a step: no fixed step runs, the drawn position is halfway between states.
    assert_eq!(sim.game.frame(0.5 / 64.0).fixed_steps, 0);
    let body = sim.body();
    let drawn = sim
        .game
        .world
        .get::<Transform>(sim.player)
        .unwrap()
        .translation
        .as_dvec3();
    let halfway = body.previous.lerp(body.position, 0.5);
    assert!(
        (drawn - halfway).length() < 1e-5,
        "drawn {drawn}, halfway {halfway}"
    );
}

#[test]
fn a_tap_between_fixed_steps_is_not_lost() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    sim.steps(2);
    sim.press(Key::Space);
    // A short frame runs no fixed step; the tap must wait for the next one.
    assert_eq!(sim.game.frame(0.2 / 64.0).fixed_steps, 0);
    assert_eq!(sim.game.frame(0.8 / 64.0).fixed_steps, 1);
    assert!(sim.velocity().y > 4.0, "jumped: {}", sim.velocity());
}

#[test]
fn a_spawn_in_the_air_gets_no_coyote_jump() {
    // Never on the ground yet: Space right after spawning is buffered, not a jump.
    let mut sim = Sim::new(64.0, Vec3::new(0.0, 5.0, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    sim.step();
    sim.press(Key::Space);
    for _ in 0..6 {
        sim.step();
        assert!(
            sim.velocity().y <= 0.0,
            "jumped in mid-air: {}",
            sim.velocity()
        );
    }
    // After a respawn in the air, the same.
    let mut sim = Sim::new(64.0, Vec3::new(0.0, 5.0, 0.0));
    sim.settings().kill_height = 0.0;
    for _ in 0..128 {
        let before = sim.body().position.y;
        sim.step();
        if sim.body().position.y > before {
            break;
        }
    }
    assert_eq!(sim.body().position.y, 5.0, "respawned");
    sim.press(Key::Space);
    for _ in 0..6 {
        sim.step();
        assert!(
            sim.velocity().y <= 0.0,
            "jumped after respawning: {}",
            sim.velocity()
        );
    }
}

#[test]
fn a_spawn_under_the_kill_height_falls_and_respawns_rather_than_freezing() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, -60.0, 0.0));
    assert!(sim.settings().kill_height > -60.0);
    let mut lowest = f64::INFINITY;
    let mut respawns = 0;
    let mut last = sim.body().position.y;
    for _ in 0..256 {
        sim.step();
        let y = sim.body().position.y;
        lowest = lowest.min(y);
        respawns += usize::from(y > last + 1.0);
        last = y;
    }
    // Free fall of 10 m takes 1.43 s: 4 s of steps hold 2 or 3 respawns, not 256.
    assert!((-70.0..-69.0).contains(&lowest), "fell to {lowest}");
    assert!((2..=3).contains(&respawns), "{respawns} respawns");
}
