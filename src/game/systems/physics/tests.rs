//! System tests of the player physics on a full `Game` (World + schedules).

use super::*;
use crate::game::physics::aabb::Aabb;
use crate::game::physics::controller::SKIN;
use crate::game::{FixedTime, Game, Hitbox};
use crate::scene::player_bundle;

const G: f64 = 9.81;

/// A game stepping at `hz` with one frame per fixed step.
struct Sim {
    game: Game,
    player: Entity,
    dt: f64,
}

impl Sim {
    fn new(hz: f32, spawn: Vec3) -> Self {
        let mut game = Game::new(Settings {
            fixed_hz: hz,
            ..Settings::default()
        });
        let player = game.world.spawn(player_bundle(spawn, 0.0, 0.0)).id();
        Self {
            game,
            player,
            dt: 1.0 / hz as f64,
        }
    }

    fn solid(&mut self, min: Vec3, max: Vec3) -> Entity {
        self.block(min, max, true)
    }

    fn block(&mut self, min: Vec3, max: Vec3, solid: bool) -> Entity {
        let center = (min + max) * 0.5;
        let t = Transform::from_translation(center).with_scale(max - min);
        self.game
            .world
            .spawn((
                t,
                Hitbox {
                    scale: Vec3::ONE,
                    solid,
                },
            ))
            .id()
    }

    /// One fixed step, in as few frames as the 0.25 s a frame counts allows (one, but
    /// below 4 Hz several).
    fn step(&mut self) {
        let frames = (self.dt / FixedTime::MAX_BACKLOG).ceil();
        let steps: u32 = (0..frames as u32)
            .map(|_| self.game.frame(self.dt / frames).fixed_steps)
            .sum();
        assert_eq!(steps, 1, "{frames} frames, one step");
    }

    fn steps(&mut self, n: usize) {
        for _ in 0..n {
            self.step();
        }
    }

    /// Runs frames of `dt` (shorter than a fixed step) until each of the next `quiet`
    /// frames will run no fixed step, so a change made now is first seen by a fixed step
    /// `quiet + 1` frames later.
    fn until_quiet_frames(&mut self, dt: f64, quiet: u32) {
        for _ in 0..1000 {
            let clock = *self.game.world.resource::<FixedTime>();
            // `FixedTime::advance` counts a step from `step − 1e-9` on.
            if clock.accumulator + quiet as f64 * dt + 2e-9 < clock.step {
                return;
            }
            self.game.frame(dt);
        }
        panic!("{quiet} frames of {dt} s never fit between two fixed steps");
    }

    /// `frames` frames of `dt`; returns the fixed steps they ran.
    fn frames(&mut self, dt: f64, frames: usize) -> u32 {
        (0..frames).map(|_| self.game.frame(dt).fixed_steps).sum()
    }

    fn body(&self) -> Body {
        *self.game.world.get::<Body>(self.player).unwrap()
    }

    fn velocity(&self) -> DVec3 {
        self.game.world.get::<Velocity>(self.player).unwrap().0
    }

    fn grounded(&self) -> bool {
        self.game.world.get::<Grounded>(self.player).unwrap().0
    }

    fn press(&mut self, key: Key) {
        let mut input = self.game.input_mut();
        input.press(key);
        input.release(key);
    }

    fn hold(&mut self, key: Key, down: bool) {
        let mut input = self.game.input_mut();
        if down {
            input.press(key)
        } else {
            input.release(key)
        }
    }

    fn set_yaw(&mut self, yaw: f32) {
        self.game.world.get_mut::<Look>(self.player).unwrap().yaw = yaw;
    }

    fn settings(&mut self) -> Mut<'_, Settings> {
        self.game.world.resource_mut::<Settings>()
    }
}

/// Every trigger entered and exited since it was made, in order, read after each step.
struct TriggerLog {
    cursors: (
        bevy_ecs::message::MessageCursor<TriggerEntered>,
        bevy_ecs::message::MessageCursor<TriggerExited>,
    ),
    entered: Vec<Entity>,
    exited: Vec<Entity>,
}

impl TriggerLog {
    fn new(sim: &Sim) -> Self {
        let w = &sim.game.world;
        Self {
            cursors: (
                w.resource::<Messages<TriggerEntered>>().get_cursor(),
                w.resource::<Messages<TriggerExited>>().get_cursor(),
            ),
            entered: Vec::new(),
            exited: Vec::new(),
        }
    }

    /// Takes in what the last steps sent; every message names the player as its body.
    fn read(&mut self, sim: &Sim) {
        let w = &sim.game.world;
        let (entered, exited) = &mut self.cursors;
        let entered = entered.read(w.resource::<Messages<TriggerEntered>>());
        let entered: Vec<_> = entered.map(|m| (m.trigger, m.body)).collect();
        let exited = exited.read(w.resource::<Messages<TriggerExited>>());
        let exited: Vec<_> = exited.map(|m| (m.trigger, m.body)).collect();
        for (trigger, body) in entered.iter().chain(&exited) {
            assert_eq!(*body, sim.player, "{trigger:?}: the body is the player");
        }
        self.entered.extend(entered.iter().map(|m| m.0));
        self.exited.extend(exited.iter().map(|m| m.0));
    }
}

fn floor() -> (Vec3, Vec3) {
    (Vec3::new(-50.0, -1.0, -50.0), Vec3::new(50.0, 0.0, 50.0))
}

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
fn a_thin_trigger_crossed_within_one_step_is_entered_and_left() {
    // 0.78 m a step at 50 m/s, 64 Hz: the 0.6 m body passes a 0.1 m zone between two
    // steps, overlapping it at neither.
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.2));
    sim.settings().walk_speed = 50.0;
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    let zone = sim.block(
        Vec3::new(-1.0, 0.0, -1.05),
        Vec3::new(1.0, 2.0, -0.95),
        false,
    );
    // Beside the path: never touched.
    let aside = sim.block(
        Vec3::new(3.0, 0.0, -1.05),
        Vec3::new(4.0, 2.0, -0.95),
        false,
    );
    let mut log = TriggerLog::new(&sim);
    sim.hold(Key::W, true);
    for _ in 0..16 {
        sim.step();
        log.read(&sim);
    }
    assert!(
        sim.body().position.z < -5.0,
        "walked past: {}",
        sim.body().position
    );
    assert_eq!(
        (log.entered, log.exited),
        (vec![zone], vec![zone]),
        "{aside:?} untouched"
    );
}

#[test]
fn trigger_enter_and_leave_are_sent_once_each() {
    let mut sim = Sim::new(64.0, Vec3::new(-3.0, SKIN, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    let zone = sim.block(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0), false);
    sim.set_yaw(-std::f32::consts::FRAC_PI_2);
    sim.hold(Key::W, true);
    let mut log = TriggerLog::new(&sim);
    for _ in 0..128 {
        sim.step();
        log.read(&sim);
    }
    assert_eq!(log.entered, vec![zone], "walked in once");
    assert_eq!(log.exited, vec![zone], "walked out once");
    assert!(sim.body().position.x > 1.5, "triggers do not block");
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

/// Moves `e`'s transform by `by`, as a game script moving a solid would.
fn shift(sim: &mut Sim, e: Entity, by: Vec3) {
    sim.game.world.get_mut::<Transform>(e).unwrap().translation += by;
}

/// How deep the player's box is inside the box `min..max`, metres (0 when outside).
fn depth_in(sim: &Sim, min: Vec3, max: Vec3) -> f32 {
    let body = sim.body();
    let local = crate::game::physics::colliders::to_local(&Aabb::new(min, max), body.position);
    body.local_box()
        .penetration(&local)
        .map_or(0.0, |p| p.length())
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

mod random_worlds {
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

/// A display frame at 144 Hz: shorter than a fixed step, so most frames run none.
const DISPLAY_DT: f64 = 1.0 / 144.0;

/// Fixed rates with the run of step-free 144 Hz frames each can have: two at the default
/// 64 Hz (enough to outlive removal messages), four at 30 Hz.
const QUIET_RUNS: [(f32, u32); 2] = [(64.0, 2), (30.0, 4)];

#[test]
fn solids_despawned_between_fixed_steps_stop_blocking() {
    for (hz, quiet) in QUIET_RUNS {
        let mut sim = Sim::new(hz, Vec3::new(0.0, SKIN, 0.0));
        let ledge = sim.solid(Vec3::new(-20.0, -1.0, -20.0), Vec3::new(20.0, 0.0, 20.0));
        let wall = sim.solid(Vec3::new(-5.0, 0.0, -1.0), Vec3::new(5.0, 3.0, -0.5));
        // Far below, so the fall ends somewhere the test can see.
        sim.solid(Vec3::new(-50.0, -11.0, -50.0), Vec3::new(50.0, -10.0, 50.0));
        sim.hold(Key::W, true);
        sim.frames(DISPLAY_DT, 72);
        let p = sim.body().position;
        assert!(sim.grounded(), "{hz} Hz: stands on the ledge: {p}");
        assert!(p.z > -0.5, "{hz} Hz: the wall stops the walk: {p}");

        sim.until_quiet_frames(DISPLAY_DT, quiet);
        sim.game.world.despawn(ledge);
        sim.game.world.despawn(wall);
        assert_eq!(
            sim.frames(DISPLAY_DT, quiet as usize),
            0,
            "{hz} Hz: the despawn is followed by {quiet} frames without a fixed step"
        );
        sim.frames(DISPLAY_DT, 144);
        let p = sim.body().position;
        assert!(p.y < -1.0, "{hz} Hz: fell through where the ledge was: {p}");
        assert!(
            p.z < -1.0,
            "{hz} Hz: walked through where the wall was: {p}"
        );
        assert_eq!(
            sim.game.world.resource::<Colliders>().len(),
            1,
            "{hz} Hz: only the low floor is left in the broad phase"
        );
    }
}

#[test]
fn triggers_despawned_between_fixed_steps_send_exited_and_stop_firing() {
    for (hz, quiet) in QUIET_RUNS {
        let mut sim = Sim::new(hz, Vec3::new(0.0, SKIN, 0.0));
        let (lo, hi) = floor();
        sim.solid(lo, hi);
        let zone = sim.block(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0), false);
        let mut log = TriggerLog::new(&sim);
        let mut run = |sim: &mut Sim, frames: usize| {
            let mut steps = 0;
            for _ in 0..frames {
                steps += sim.game.frame(DISPLAY_DT).fixed_steps;
                log.read(sim);
            }
            steps
        };
        run(&mut sim, 36);
        sim.until_quiet_frames(DISPLAY_DT, quiet);
        sim.game.world.despawn(zone);
        assert_eq!(run(&mut sim, quiet as usize), 0, "{hz} Hz: no step yet");
        run(&mut sim, 72);
        assert_eq!(
            log.entered,
            vec![zone],
            "{hz} Hz: entered once, never again"
        );
        assert_eq!(log.exited, vec![zone], "{hz} Hz: the despawn is an exit");
        let contacts = sim.game.world.get::<TriggerContacts>(sim.player).unwrap();
        assert!(contacts.0.is_empty(), "{hz} Hz: {contacts:?}");
    }
}

#[test]
fn a_body_despawned_inside_a_trigger_exits_it() {
    let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
    let (lo, hi) = floor();
    sim.solid(lo, hi);
    let zone = sim.block(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0), false);
    let mut log = TriggerLog::new(&sim);
    sim.steps(2);
    log.read(&sim);
    assert_eq!(log.entered, vec![zone], "standing in it");
    sim.game.world.despawn(sim.player);
    log.read(&sim);
    sim.steps(2);
    log.read(&sim);
    assert_eq!(log.exited, vec![zone], "the despawn is an exit, sent once");
}

#[test]
fn a_trigger_moving_across_a_standing_player_is_entered_and_left() {
    // 0.1 m thick, moving along +z: slowly it overlaps the player for a while; fast
    // (0.78 m a step against the 0.6 m body) its steps end at z −0.39 and +0.39,
    // either side of the body, so it passes between two steps.
    for (speed, slow) in [(2.0f32, true), (50.0, false)] {
        let mut sim = Sim::new(64.0, Vec3::new(0.0, SKIN, 0.0));
        let (lo, hi) = floor();
        sim.solid(lo, hi);
        let zone = sim.block(
            Vec3::new(-1.0, 0.0, -2.0025),
            Vec3::new(1.0, 2.0, -1.9025),
            false,
        );
        sim.steps(2);
        let mut log = TriggerLog::new(&sim);
        let mut inside = 0;
        for _ in 0..(4.0 * 64.0 / speed) as usize {
            shift(&mut sim, zone, Vec3::Z * speed / 64.0);
            sim.step();
            log.read(&sim);
            if log.entered.len() > log.exited.len() {
                inside += 1;
            }
        }
        let z = sim.game.world.get::<Transform>(zone).unwrap().translation.z;
        assert!(z > 1.5, "{speed} m/s: moved past the player to z {z}");
        assert!(
            sim.body().position.length() < 0.05,
            "{speed} m/s: the player stood"
        );
        assert_eq!(
            (log.entered, log.exited),
            (vec![zone], vec![zone]),
            "{speed} m/s: entered and left once"
        );
        assert_eq!(inside > 0, slow, "{speed} m/s: inside for {inside} steps");
    }
}

#[test]
fn solids_moved_between_fixed_steps_move_in_the_broad_phase() {
    for (hz, quiet) in QUIET_RUNS {
        let mut sim = Sim::new(hz, Vec3::new(0.0, SKIN, 0.0));
        let ledge = sim.solid(Vec3::new(-5.0, -1.0, -5.0), Vec3::new(5.0, 0.0, 5.0));
        sim.frames(DISPLAY_DT, 36);
        assert!(sim.grounded(), "{hz} Hz: stands on the ledge");
        sim.until_quiet_frames(DISPLAY_DT, quiet);
        let moved_to = Vec3::new(100.0, -0.5, 0.0);
        sim.game
            .world
            .get_mut::<Transform>(ledge)
            .unwrap()
            .translation = moved_to;
        assert_eq!(sim.frames(DISPLAY_DT, quiet as usize), 0, "{hz} Hz");
        sim.frames(DISPLAY_DT, 108);
        let mut at = |center: Vec3| {
            let mut found = Vec::new();
            let region = Aabb::from_center_half_extents(center, Vec3::splat(0.1));
            sim.game.world.resource_mut::<Colliders>().for_each_near(
                DVec3::ZERO,
                &region,
                |e, _| found.push(e),
            );
            found
        };
        assert_eq!(at(moved_to), vec![ledge], "{hz} Hz: found where it went");
        assert!(
            at(Vec3::new(0.0, -0.5, 0.0)).is_empty(),
            "{hz} Hz: not where it was"
        );
        let p = sim.body().position;
        assert!(p.y < -1.0, "{hz} Hz: the player fell: {p}");
    }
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
