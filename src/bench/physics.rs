//! `vidda bench physics`: integrator accuracy, step cost against world size,
//! tunnelling trials and a long random soak. Tables for people, `--json` for scripts.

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

/// Jump apex and airtime error of one integrator at one step.
#[derive(Clone, Debug, Serialize)]
pub struct IntegratorRow {
    /// `explicit Euler`, `semi-implicit Euler` or `exact (shipped)`.
    pub integrator: &'static str,
    /// Step, seconds.
    pub dt: f64,
    /// |apex − v²/2g|, metres.
    pub apex_error_m: f64,
    /// |airtime − 2v/g|, seconds.
    pub airtime_error_s: f64,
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

/// A 5 m/s jump under 9.81 m/s², simulated by each integrator; apex and landing are
/// read off the path each integrator implies between samples (straight segments for
/// the Euler methods, parabolic arcs for the exact update).
fn integrator_table() -> Vec<IntegratorRow> {
    let (v0, g) = (5.0f64, 9.81f64);
    let mut rows = Vec::new();
    for dt in [1.0 / 30.0, 1.0 / 60.0, 1.0 / 64.0, 1.0 / 144.0, 1.0 / 240.0] {
        for integrator in ["explicit Euler", "semi-implicit Euler", "exact (shipped)"] {
            let (apex, airtime) = flight(integrator, v0, g, dt);
            rows.push(IntegratorRow {
                integrator,
                dt,
                apex_error_m: (apex - v0 * v0 / (2.0 * g)).abs(),
                airtime_error_s: (airtime - 2.0 * v0 / g).abs(),
            });
        }
    }
    rows
}

fn flight(integrator: &str, v0: f64, g: f64, dt: f64) -> (f64, f64) {
    let (mut y, mut v, mut t, mut apex) = (0.0f64, v0, 0.0f64, 0.0f64);
    loop {
        let (y1, v1) = match integrator {
            "explicit Euler" => (y + v * dt, v - g * dt),
            "semi-implicit Euler" => (y + (v - g * dt) * dt, v - g * dt),
            _ => (y + v * dt - 0.5 * g * dt * dt, v - g * dt),
        };
        let exact = !integrator.contains("Euler");
        if exact && v > 0.0 && v1 <= 0.0 {
            apex = apex.max(y + v * v / (2.0 * g));
        }
        apex = apex.max(y1);
        if y1 < 0.0 {
            // Where this step's path crosses the ground.
            let s = if exact {
                // y + v·s − ½g·s² = 0, the positive root.
                (v + (v * v + 2.0 * g * y).sqrt()) / g
            } else {
                dt * y / (y - y1)
            };
            return (apex, t + s);
        }
        (y, v, t) = (y1, v1, t + dt);
    }
}

fn print_integrators(rows: &[IntegratorRow]) {
    println!("Integrators: a 5 m/s jump under 9.81 m/s² (apex 1.2742 m, airtime 1.0194 s)");
    println!(
        "{:<22} {:>9} {:>14} {:>16}",
        "integrator", "dt", "apex error m", "airtime error s"
    );
    for r in rows {
        println!(
            "{:<22} {:>9} {:>14.3e} {:>16.3e}",
            r.integrator,
            format!("1/{:.0}", 1.0 / r.dt),
            r.apex_error_m,
            r.airtime_error_s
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
