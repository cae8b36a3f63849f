//! The integrator table: a jump measured through the collision code, every row the
//! same way (apex and landing the simulation reaches, against the closed form).

use glam::{DVec3, Vec3};
use serde::Serialize;

use crate::game::Body;
use crate::game::physics::aabb::Aabb;
use crate::game::physics::colliders::to_local;
use crate::game::physics::controller::{Obstacles, SKIN, slide_move};

/// One integrator at one step, measured on a jump the collision code lands.
#[derive(Clone, Debug, Serialize)]
pub struct IntegratorRow {
    /// `explicit Euler`, `semi-implicit Euler` or `exact (shipped)`.
    pub integrator: &'static str,
    /// Step, seconds.
    pub dt: f64,
    /// |highest fixed-step height − v²/2g|, metres: the apex the simulation reaches.
    pub apex_error_m: f64,
    /// |landing − 2v/g|, seconds; landing is where the sweep of the landing step meets
    /// the floor.
    pub landing_error_s: f64,
    /// |apex of the path between steps − v²/2g|, metres; only for an integrator that
    /// defines a path (the exact update: a parabola per step).
    pub path_apex_error_m: Option<f64>,
    /// |landing of that path − 2v/g|, seconds.
    pub path_landing_error_s: Option<f64>,
    /// ½·g·δ², δ the time from the true apex to the nearest step: what reading the apex
    /// off the steps costs an integrator that is exact at every step.
    pub sampling_residual_m: f64,
}

/// Jump speed and gravity of the integrator table (the default settings).
const JUMP: (f64, f64) = (5.0, 9.81);

/// Steps of the integrator table.
const INTEGRATOR_STEPS: [f64; 5] = [1.0 / 30.0, 1.0 / 60.0, 1.0 / 64.0, 1.0 / 144.0, 1.0 / 240.0];

/// A 5 m/s jump under 9.81 m/s² from a floor, simulated by each integrator at each step
/// and measured the same way for all: the highest fixed-step state, and the landing
/// found by the collision code (the slide move's sweep against a real floor box).
pub(super) fn integrator_table() -> Vec<IntegratorRow> {
    let (v0, g) = JUMP;
    let (apex, airtime) = (v0 * v0 / (2.0 * g), 2.0 * v0 / g);
    let mut rows = Vec::new();
    for dt in INTEGRATOR_STEPS {
        let off = (v0 / g / dt - (v0 / g / dt).round()).abs() * dt;
        for integrator in ["explicit Euler", "semi-implicit Euler", "exact (shipped)"] {
            let f = flight(integrator, v0, g, dt);
            rows.push(IntegratorRow {
                integrator,
                dt,
                apex_error_m: (f.apex - apex).abs(),
                landing_error_s: (f.landing - airtime).abs(),
                path_apex_error_m: f.path.map(|(a, _)| (a - apex).abs()),
                path_landing_error_s: f.path.map(|(_, l)| (l - airtime).abs()),
                sampling_residual_m: 0.5 * g * off * off,
            });
        }
    }
    rows
}

/// What one simulated jump reached.
#[derive(Clone, Copy, Debug)]
struct Flight {
    /// Highest fixed-step height above the start, metres.
    apex: f64,
    /// Time the landing step's sweep meets the floor, seconds after the jump.
    landing: f64,
    /// Apex and landing of the path between the steps, where the integrator has one.
    path: Option<(f64, f64)>,
}

/// Jumps at `v0` from standing on a floor box (feet a skin above it, as the game rests)
/// and steps `integrator` at `dt` until the slide move's sweep lands on the floor.
/// Heights are f64 in a frame at the feet, each step's motion f32, as in the game.
fn flight(integrator: &str, v0: f64, g: f64, dt: f64) -> Flight {
    let floor = Aabb::new(Vec3::new(-50.0, -1.0, -50.0), Vec3::new(50.0, 0.0, 50.0));
    let body = Body::new(DVec3::ZERO).local_box();
    let y0 = f64::from(SKIN);
    let (mut y, mut v, mut t) = (y0, v0, 0.0f64);
    let (mut apex, mut path_apex) = (0.0f64, None);
    let exact = !integrator.contains("Euler");
    loop {
        let (dy, v1) = match integrator {
            "explicit Euler" => (v * dt, v - g * dt),
            "semi-implicit Euler" => ((v - g * dt) * dt, v - g * dt),
            _ => (v * dt - 0.5 * g * dt * dt, v - g * dt),
        };
        if exact && v > 0.0 && v1 <= 0.0 {
            // The parabola of this step peaks inside it.
            path_apex = Some(y + v * v / (2.0 * g) - y0);
        }
        let feet = DVec3::new(0.0, y, 0.0);
        let obstacles = Obstacles::from_boxes([to_local(&floor, feet)]);
        let mut velocity = Vec3::new(0.0, v as f32, 0.0);
        let moved = slide_move(
            &obstacles,
            &body,
            Vec3::new(0.0, dy as f32, 0.0),
            &mut velocity,
        );
        let landed = moved.hits > 0 && moved.normals[0].y > 0.0;
        if landed || t > 10.0 {
            let landing = t + f64::from(moved.first_toi) * dt;
            // The parabola from this step's start meets the resting height at s.
            let s = (v + (v * v + 2.0 * g * (y - y0)).sqrt()) / g;
            let path = exact.then(|| (path_apex.unwrap_or(apex), t + s));
            return Flight {
                apex,
                landing,
                path,
            };
        }
        y += f64::from(moved.offset.y);
        (v, t) = (v1, t + dt);
        apex = apex.max(y - y0);
    }
}

pub(super) fn print_integrators(rows: &[IntegratorRow]) {
    let (v0, g) = JUMP;
    println!(
        "Integrators: a {v0} m/s jump under {g} m/s² from a floor box (apex {:.4} m, airtime \
         {:.4} s), each integrator stepped through the collision code",
        v0 * v0 / (2.0 * g),
        2.0 * v0 / g
    );
    println!(
        "  apex: the highest fixed-step state; landing: where the landing step's sweep meets \
         the floor; path: the parabola between steps (only the exact update defines one)"
    );
    println!(
        "  sampling: ½·g·δ², δ = time from the true apex to the nearest step: the apex error \
         of an integrator exact at every step"
    );
    println!(
        "{:<20} {:>6} {:>11} {:>13} {:>11} {:>14} {:>11}",
        "integrator",
        "dt",
        "apex err m",
        "landing err s",
        "path apex m",
        "path landing s",
        "sampling m"
    );
    let or_dash = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.2e}"));
    for r in rows {
        println!(
            "{:<20} {:>6} {:>11.2e} {:>13.2e} {:>11} {:>14} {:>11.2e}",
            r.integrator,
            format!("1/{:.0}", 1.0 / r.dt),
            r.apex_error_m,
            r.landing_error_s,
            or_dash(r.path_apex_error_m),
            or_dash(r.path_landing_error_s),
            r.sampling_residual_m
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::player_bundle;
    use crate::game::{Game, Hitbox, Key, Settings, Transform};

    #[test]
    fn every_row_is_measured_from_the_steps_and_the_exact_one_misses_only_by_sampling() {
        let rows = integrator_table();
        assert_eq!(rows.len(), 15);
        for r in &rows {
            let exact = r.integrator.starts_with("exact");
            assert_eq!(r.path_apex_error_m.is_some(), exact, "{r:?}");
            if exact {
                // Exact at every step: the apex error is the sampling residual, up to
                // the f32 rounding of each step's motion.
                assert!(
                    (r.apex_error_m - r.sampling_residual_m).abs() < 2e-6,
                    "{r:?}"
                );
                assert!(r.path_apex_error_m.is_some_and(|e| e < 1e-5), "{r:?}");
                assert!(r.path_landing_error_s.is_some_and(|e| e < 1e-5), "{r:?}");
                // The sweep of the landing step is a straight chord of the parabola.
                assert!(r.landing_error_s < r.dt, "{r:?}");
            } else {
                assert!(r.apex_error_m > r.sampling_residual_m, "{r:?}");
            }
        }
        let at_64 = rows
            .iter()
            .find(|r| r.integrator.starts_with("exact") && (r.dt - 1.0 / 64.0).abs() < 1e-12)
            .expect("a 64 Hz row");
        assert!(
            (1e-4..3e-4).contains(&at_64.apex_error_m),
            "about 2e-4 m at 64 Hz: {at_64:?}"
        );
    }

    #[test]
    fn the_exact_row_is_what_the_game_does() {
        let dt = 1.0 / 64.0;
        let mut game = Game::new(Settings {
            fixed_hz: 64.0,
            ..Settings::default()
        });
        let floor = Aabb::new(Vec3::new(-50.0, -1.0, -50.0), Vec3::new(50.0, 0.0, 50.0));
        game.world.spawn((
            Transform::from_translation(floor.center()).with_scale(floor.size()),
            Hitbox {
                scale: Vec3::ONE,
                solid: true,
            },
        ));
        game.world
            .spawn(player_bundle(Vec3::new(0.0, SKIN, 0.0), 0.0, 0.0));
        for _ in 0..2 {
            game.frame(dt);
        }
        let (start, ..) = game.player_state().expect("a player");
        game.input_mut().press(Key::Space);
        game.input_mut().release(Key::Space);
        let (mut apex, mut steps) = (0.0f64, 0);
        loop {
            assert_eq!(game.frame(dt).fixed_steps, 1);
            steps += 1;
            let (body, ..) = game.player_state().expect("a player");
            let height = body.position.y - start.position.y;
            apex = apex.max(height);
            // Back at the resting height: the step that met the floor. (The grounded
            // flag turns on up to 2 cm earlier: the ground probe's reach.)
            if height.abs() < 1e-5 && steps > 1 {
                break;
            }
            assert!(steps < 200, "never landed");
        }
        let f = flight("exact (shipped)", JUMP.0, JUMP.1, dt);
        assert!(
            (f.apex - apex).abs() < 1e-6,
            "table {}, game {apex}",
            f.apex
        );
        let landing_step = (f.landing / dt).ceil() as usize;
        assert_eq!(
            landing_step, steps,
            "the game lands in the table's landing step"
        );
    }
}
