//! Trigger zones: entered and left once each, whatever moves or is despawned.

use super::*;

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
