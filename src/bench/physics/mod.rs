//! `vidda bench physics`: integrator accuracy measured through the collision code, the
//! broad phase against two BVHs and a linear scan, tunnelling trials, a long random
//! soak and the editor's per-edit cost in a big level. Tables for people, `--json` for scripts.

use std::path::PathBuf;
use std::time::Instant;

use glam::{DVec3, Vec3};
use serde::Serialize;

mod edits;
mod integrators;
mod tunnel;

pub use edits::EditReport;
use edits::{measure_edits, print_edits};
pub use integrators::IntegratorRow;
use integrators::{integrator_table, print_integrators};
pub use tunnel::{TrialRow, TunnelReport};
use tunnel::{print_tunnel, tunnel_trials};

use super::broad::{DEFAULT_COUNTS, SplitMix, measure, print_table as print_broad};
use super::headline::{Headline, write_json};
use super::verdict::Verdict;
use crate::game::physics::aabb::Aabb;
use crate::game::physics::colliders::to_local;
use crate::game::physics::controller::SKIN;
use crate::game::player_bundle;
use crate::game::{Body, Game, Hitbox, Key, Look, Settings, Transform, Velocity};

/// Options of `vidda bench physics`.
#[derive(clap::Args, Clone, Debug)]
pub struct PhysicsBenchArgs {
    /// Fixed steps of the random soak.
    #[arg(long, default_value_t = 1_000_000)]
    pub soak_steps: u64,
    /// Tunnelling trials through the whole controller (six kinds, taking turns).
    #[arg(long, default_value_t = 12_000)]
    pub tunnel_trials: u32,
    /// Largest world of the broad-phase table (10k, 100k, 1M boxes up to this; the
    /// large-piece world has a tenth as many).
    #[arg(long, default_value_t = 100_000)]
    pub max_boxes: usize,
    /// Cubes of the level the editor's per-edit cost is measured in (0: skipped).
    #[arg(long, default_value_t = 10_000)]
    pub edit_cubes: usize,
    /// Also write every table as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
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
    print_tunnel(&tunnel);
    let soak = soak(args.soak_steps);
    println!(
        "Soak: {} steps of random input in a random world ({:.1} s): {} NaN steps, \
         max penetration {:.2e} m (skin {:.0e} m)",
        soak.steps, soak.seconds, soak.nan_steps, soak.max_penetration_m, soak.skin_m
    );
    let editing = (args.edit_cubes > 0).then(|| measure_edits(args.edit_cubes, 5));
    if let Some(editing) = &editing {
        print_edits(editing);
    }
    if let Some(path) = &args.json {
        let headline = headline(&integrators, &queries, &tunnel);
        let json = serde_json::json!({
            "integrators": integrators, "broad_phase": queries,
            "tunnelling": tunnel, "soak": soak, "editing": editing,
        });
        write_json(path, &json, &headline)?;
    }
    Ok(())
}

/// The README's row: the shipped integrator's apex error beside explicit Euler's at
/// the default step, the penetrations over every tunnelling trial, and the grid against
/// our BVH (the goal: query and build no slower, in every world).
fn headline(
    integrators: &[IntegratorRow],
    broad: &[super::broad::BroadRow],
    tunnel: &TunnelReport,
) -> Headline {
    let dt = 1.0 / 64.0;
    let apex = |name: &str| {
        integrators
            .iter()
            .find(|r| r.integrator.starts_with(name) && (r.dt - dt).abs() < 1e-12)
            .map_or(f64::NAN, |r| r.apex_error_m)
    };
    let trials: u32 = tunnel.rows.iter().map(|r| r.trials).sum();
    let penetrations: u32 = tunnel.rows.iter().map(|r| r.penetrations).sum();
    let grid: Vec<_> = broad.iter().filter_map(|r| r.vs_bvh).collect();
    let verdict = grid.iter().fold(Verdict::Met, |v, c| v.and(c.verdict));
    let (lo, hi) = grid.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), c| {
        (lo.min(c.query.min), hi.max(c.query.max))
    });
    Headline {
        figure: format!(
            "apex error {:.2e} m at 1/64 s (explicit Euler {:.2e} m); {penetrations} \
             penetrations in {trials} tunnelling trials; grid query {lo:.2}–{hi:.2}× our BVH's",
            apex("exact"),
            apex("explicit")
        ),
        against: "closed-form jump; our BVH, parry3d's BVH and a linear scan".into(),
        spread: format!("grid/BVH query {lo:.2}–{hi:.2}× over blocks and worlds"),
        verdict: format!("{verdict} (grid ≤ 1× the BVH, query and build)"),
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
