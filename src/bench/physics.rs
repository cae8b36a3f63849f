//! `vidda bench physics`: integrator accuracy measured through the collision code, the
//! broad phase against a BVH and a linear scan, tunnelling trials and a long random
//! soak. Tables for people, `--json` for scripts.

use std::path::PathBuf;
use std::time::Instant;

use glam::{DVec3, Vec3};
use serde::Serialize;

use super::broad::{DEFAULT_COUNTS, SplitMix, measure, print_table as print_broad};
use crate::game::physics::aabb::Aabb;
use crate::game::physics::colliders::to_local;
use crate::game::physics::controller::{Obstacles, SKIN, slide_move};
use crate::game::{Body, Game, Hitbox, Key, Look, Settings, Transform, Velocity};
use crate::headless::write_atomically;
use crate::scene::player_bundle;

/// Options of `vidda bench physics`.
#[derive(clap::Args, Clone, Debug)]
pub struct PhysicsBenchArgs {
    /// Fixed steps of the random soak.
    #[arg(long, default_value_t = 1_000_000)]
    pub soak_steps: u64,
    /// Random high-speed moves at thin walls.
    #[arg(long, default_value_t = 10_000)]
    pub tunnel_trials: u32,
    /// Largest world of the broad-phase table (10k, 100k, 1M boxes up to this; the
    /// large-piece world has a tenth as many).
    #[arg(long, default_value_t = 100_000)]
    pub max_boxes: usize,
    /// Also write every table as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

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

/// Outcome of the tunnelling trials.
#[derive(Clone, Debug, Serialize)]
pub struct TunnelReport {
    /// Moves tried.
    pub trials: u32,
    /// Moves that ended past or inside the wall by more than the skin.
    pub penetrations: u32,
    /// Fastest move, m/s.
    pub max_speed: f32,
}

/// Outcome of the soak.
#[derive(Clone, Debug, Serialize)]
pub struct SoakReport {
    /// Fixed steps run.
    pub steps: u64,
    /// Steps that ended with a non-finite position or velocity.
    pub nan_steps: u64,
    /// Deepest overlap of the player with any solid after a step, metres.
    pub max_penetration_m: f64,
    /// Skin the penetration must stay under, metres.
    pub skin_m: f32,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Runs all four parts and prints their tables.
pub fn run(args: &PhysicsBenchArgs) -> Result<(), String> {
    let integrators = integrator_table();
    print_integrators(&integrators);
    let counts: Vec<usize> = DEFAULT_COUNTS
        .into_iter()
        .filter(|&n| n <= args.max_boxes.max(DEFAULT_COUNTS[0]))
        .collect();
    let queries = measure(&counts);
    print_broad(&queries);
    let tunnel = tunnel_trials(args.tunnel_trials);
    println!(
        "\nTunnelling: {} random moves up to {:.0} m/s at dt 1/30 into walls 1–10 cm thick: \
         {} penetrations",
        tunnel.trials, tunnel.max_speed, tunnel.penetrations
    );
    let soak = soak(args.soak_steps);
    println!(
        "Soak: {} steps of random input in a random world ({:.1} s): {} NaN steps, \
         max penetration {:.2e} m (skin {:.0e} m)",
        soak.steps, soak.seconds, soak.nan_steps, soak.max_penetration_m, soak.skin_m
    );
    if let Some(path) = &args.json {
        let json = serde_json::json!({
            "integrators": integrators, "broad_phase": queries,
            "tunnelling": tunnel, "soak": soak,
        });
        let bytes = serde_json::to_vec_pretty(&json).map_err(|e| e.to_string())?;
        write_atomically(path, &bytes)?;
    }
    Ok(())
}

/// Jump speed and gravity of the integrator table (the default settings).
const JUMP: (f64, f64) = (5.0, 9.81);

/// Steps of the integrator table.
const INTEGRATOR_STEPS: [f64; 5] = [1.0 / 30.0, 1.0 / 60.0, 1.0 / 64.0, 1.0 / 144.0, 1.0 / 240.0];

/// A 5 m/s jump under 9.81 m/s² from a floor, simulated by each integrator at each step
/// and measured the same way for all: the highest fixed-step state, and the landing
/// found by the collision code (the slide move's sweep against a real floor box).
fn integrator_table() -> Vec<IntegratorRow> {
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

fn print_integrators(rows: &[IntegratorRow]) {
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

/// Random fast moves at thin walls: the box must end in front of the wall.
fn tunnel_trials(trials: u32) -> TunnelReport {
    let mut rng = SplitMix(99);
    let body = Body::new(DVec3::ZERO).local_box();
    let dt = 1.0 / 30.0;
    let mut penetrations = 0;
    let mut max_speed: f32 = 0.0;
    for _ in 0..trials {
        let thickness = rng.range(0.01, 0.1);
        let distance = rng.range(0.5, 6.0);
        let speed = rng.range(20.0, 200.0);
        max_speed = max_speed.max(speed);
        // A wall across +X ahead of the body, hit at a random angle.
        let wall = Aabb::new(
            Vec3::new(0.3 + distance, -10.0, -10.0),
            Vec3::new(0.3 + distance + thickness, 10.0, 10.0),
        );
        let dir = Vec3::new(1.0, rng.range(-0.3, 0.3), rng.range(-1.0, 1.0)).normalize();
        let obstacles = Obstacles::from_boxes([wall]);
        let mut v = dir * speed;
        let r = slide_move(&obstacles, &body, v * dt, &mut v);
        let end = Aabb {
            min: body.min + r.offset,
            max: body.max + r.offset,
        };
        let crossed = end.min.x > wall.max.x;
        let inside = end.penetration(&wall).is_some_and(|p| p.length() > SKIN);
        if crossed || inside {
            penetrations += 1;
        }
    }
    TunnelReport {
        trials,
        penetrations,
        max_speed,
    }
}

/// A long run of random input through the real game schedules.
fn soak(steps: u64) -> SoakReport {
    let start = Instant::now();
    let mut game = Game::new(Settings::default());
    let mut rng = SplitMix(2026);
    let mut solids = vec![Aabb::new(
        Vec3::new(-40.0, -1.0, -40.0),
        Vec3::new(40.0, 0.0, 40.0),
    )];
    for _ in 0..150 {
        let size = Vec3::new(
            rng.range(0.2, 4.0),
            rng.range(0.05, 3.0),
            rng.range(0.2, 4.0),
        );
        let min = Vec3::new(
            rng.range(-30.0, 30.0),
            rng.range(0.0, 2.0),
            rng.range(-30.0, 30.0),
        );
        solids.push(Aabb::new(min, min + size));
    }
    for b in &solids {
        let t = Transform::from_translation(b.center()).with_scale(b.size());
        game.world.spawn((
            t,
            Hitbox {
                scale: Vec3::ONE,
                solid: true,
            },
        ));
    }
    let player = game
        .world
        .spawn(player_bundle(Vec3::new(0.0, 8.0, 0.0), 0.0, 0.0))
        .id();
    let dt = 1.0 / 64.0;
    let (mut nan_steps, mut max_penetration) = (0u64, 0.0f64);
    let keys = [Key::W, Key::A, Key::S, Key::D];
    for step in 0..steps {
        if step % 16 == 0 {
            let mut input = game.input_mut();
            for key in keys {
                if rng.range(0.0, 1.0) < 0.5 {
                    input.press(key)
                } else {
                    input.release(key)
                }
            }
            if rng.range(0.0, 1.0) < 0.2 {
                input.press(Key::Space);
                input.release(Key::Space);
            }
        }
        if let Some(mut look) = game.world.get_mut::<Look>(player) {
            look.yaw += rng.range(-0.2, 0.2);
        }
        game.frame(dt);
        let Some(body) = game.world.get::<Body>(player).copied() else {
            break;
        };
        let v = game
            .world
            .get::<Velocity>(player)
            .map_or(DVec3::NAN, |v| v.0);
        if !body.position.is_finite() || !v.is_finite() {
            nan_steps += 1;
            continue;
        }
        let me = body.local_box();
        for s in &solids {
            if let Some(p) = me.penetration(&to_local(s, body.position)) {
                max_penetration = max_penetration.max(p.length() as f64);
            }
        }
    }
    SoakReport {
        steps,
        nan_steps,
        max_penetration_m: max_penetration,
        skin_m: SKIN,
        seconds: start.elapsed().as_secs_f64(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
