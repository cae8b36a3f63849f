//! Solids despawned or moved between fixed steps, as the broad phase sees them.

use super::*;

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
