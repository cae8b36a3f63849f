//! The trials' worlds: for each kind, a random obstacle, the player's start and speed.

use glam::Vec3;

use super::{Trial, TrialKind, YAW_PLUS_X};
use crate::bench::broad::SplitMix;

/// One random trial of `kind`.
pub(super) fn make_trial(kind: TrialKind, rng: &mut SplitMix) -> Trial {
    use glam::Quat;
    let hz = if rng.range(0.0, 1.0) < 0.5 {
        30.0
    } else {
        64.0
    };
    let off = rng.range(-50.0, 50.0).to_radians();
    let (fast, moderate) = (rng.range(20.0, 200.0), rng.range(20.0, 100.0));
    let feet = Vec3::ZERO;
    let still = Vec3::ZERO;
    match kind {
        TrialKind::ThinWall => {
            let mut t = Trial::new(hz, fast, feet, YAW_PLUS_X + off);
            t.floor();
            let (th, d) = (rng.range(0.01, 0.05), rng.range(1.0, 8.0));
            let center = Vec3::new(0.3 + d + 0.5 * th, 1.5, 0.0);
            t.solid(
                center,
                Vec3::new(th, 3.0, 400.0),
                Quat::IDENTITY,
                still,
                true,
            );
            t
        }
        TrialKind::Rotated => {
            let (th, d) = (rng.range(0.02, 0.1), rng.range(2.0, 8.0));
            let center = Vec3::new(0.3 + d, 1.6, rng.range(-1.0, 1.0));
            let turn = rng.range(15.0, 75.0).to_radians()
                * if rng.range(0.0, 1.0) < 0.5 { -1.0 } else { 1.0 };
            let tilt = rng.range(-20.0, 20.0).to_radians();
            let aim = YAW_PLUS_X - (center.z / center.x).atan();
            let mut t = Trial::new(hz, fast, feet, aim);
            t.floor();
            let rotation = Quat::from_rotation_y(turn) * Quat::from_rotation_z(tilt);
            t.solid(center, Vec3::new(th, 3.0, 4.0), rotation, still, true);
            t
        }
        TrialKind::Stacked => {
            let mut t = Trial::new(hz, fast, feet, YAW_PLUS_X + 0.5 * off);
            t.floor();
            let (th, d) = (rng.range(0.02, 0.05), rng.range(1.0, 8.0));
            let mut y = 0.0f32;
            let blocks = 3 + (rng.range(0.0, 4.0) as usize).min(3);
            for i in 0..blocks {
                // The last block tops the wall out above any jump (2 m and more).
                let h = if i + 1 == blocks {
                    (2.2 - y).max(0.3)
                } else {
                    rng.range(0.3, 0.6)
                };
                let x = 0.3 + d + 0.5 * th + rng.range(-0.01, 0.01);
                let center = Vec3::new(x, y + 0.5 * h, 0.0);
                t.solid(center, Vec3::new(th, h, 400.0), Quat::IDENTITY, still, true);
                y += h;
            }
            if rng.range(0.0, 1.0) < 0.5 {
                t.jump_at = Some(rng.range(0.0, 12.0) as usize);
            }
            t
        }
        TrialKind::MovingWall => {
            let mut t = Trial::new(hz, moderate, feet, YAW_PLUS_X + 0.5 * off);
            t.floor();
            let (th, d, v) = (
                rng.range(0.03, 0.1),
                rng.range(4.0, 10.0),
                rng.range(1.0, 6.0),
            );
            let center = Vec3::new(0.3 + d, 1.5, 0.0);
            t.solid(
                center,
                Vec3::new(th, 3.0, 400.0),
                Quat::IDENTITY,
                Vec3::X * -v,
                true,
            );
            t
        }
        TrialKind::Pusher => {
            let v = rng.range(1.0, 4.0);
            let mut t = Trial::new(hz, 0.0, feet, YAW_PLUS_X);
            t.speed = v;
            t.retreat_yaw = std::f32::consts::PI;
            t.floor();
            let (th, gap) = (rng.range(0.02, 0.05), rng.range(0.0, 0.2));
            let wall = Vec3::new(0.3 + gap + 0.5 * th, 1.5, 0.0);
            t.solid(
                wall,
                Vec3::new(th, 3.0, 400.0),
                Quat::IDENTITY,
                still,
                false,
            );
            let size = Vec3::new(
                rng.range(0.5, 1.5),
                rng.range(0.5, 2.5),
                rng.range(0.8, 3.0),
            );
            let center = Vec3::new(-0.5 - 0.5 * size.x, 0.5 * size.y, rng.range(-0.5, 0.5));
            t.solid(center, size, Quat::IDENTITY, Vec3::X * v, true);
            t
        }
        TrialKind::Fall => {
            let speed = rng.range(20.0, 2000.0);
            let spawn = Vec3::new(0.0, rng.range(2.0, 50.0), 0.0);
            let mut t = Trial::new(hz, 4.0, spawn, rng.range(-3.1, 3.1));
            t.speed = speed;
            t.retreat_yaw = std::f32::consts::PI;
            let th = rng.range(0.01, 0.05);
            let size = Vec3::new(200.0, th, 200.0);
            t.solid(
                Vec3::new(0.0, -0.5 * th, 0.0),
                size,
                Quat::IDENTITY,
                still,
                true,
            );
            t
        }
    }
}
