//! Tunnelling trials: small worlds run through the whole controller, counting the
//! trials that reach an obstacle, penetrations and trials that got stuck.

mod worlds;

use std::time::Instant;

use glam::Vec3;
use serde::Serialize;

use crate::bench::broad::SplitMix;
use crate::game::physics::aabb::Aabb;
use crate::game::physics::controller::SKIN;
use crate::game::player_bundle;
use crate::game::{Body, Game, Hitbox, Key, Look, Settings, Transform, Velocity};
use worlds::make_trial;

/// What a tunnelling trial aims the player at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TrialKind {
    /// A wall 1–5 cm thick, run at 20–200 m/s from up to 50° off its normal.
    ThinWall,
    /// A thin slab turned 15–75° about y and tilted up to 20° (its collider is the box
    /// around it), run at 20–200 m/s.
    Rotated,
    /// A wall of 3–6 thin blocks stacked on each other (seams, 1 cm ledges), run at and
    /// jumped at, 20–200 m/s.
    Stacked,
    /// A wall 3–10 cm thick coming at the player at 1–6 m/s while it runs at 20–100 m/s.
    MovingWall,
    /// A box driven at 1–4 m/s into a player standing before a thin static wall.
    Pusher,
    /// A fall at 20–2000 m/s onto a floor 1–5 cm thick with nothing below.
    Fall,
}

/// The trial kinds, in the order they take turns.
const TRIAL_KINDS: [TrialKind; 6] = [
    TrialKind::ThinWall,
    TrialKind::Rotated,
    TrialKind::Stacked,
    TrialKind::MovingWall,
    TrialKind::Pusher,
    TrialKind::Fall,
];

impl TrialKind {
    fn name(self) -> &'static str {
        match self {
            TrialKind::ThinWall => "thin wall",
            TrialKind::Rotated => "rotated",
            TrialKind::Stacked => "stacked",
            TrialKind::MovingWall => "moving wall",
            TrialKind::Pusher => "pusher",
            TrialKind::Fall => "fall",
        }
    }
}

/// One kind of tunnelling trial, summed.
#[derive(Clone, Debug, Serialize)]
pub struct TrialRow {
    /// `thin wall`, `rotated`, `stacked`, `moving wall`, `pusher` or `fall`.
    pub kind: &'static str,
    /// Trials run.
    pub trials: u32,
    /// Trials in which the player came within two skins of the obstacle (or got into
    /// or through it): how many of the trials tested it. The counts below are over all
    /// trials, so a trial that missed its obstacle cannot hide a penetration elsewhere.
    pub reached: u32,
    /// Trials in which, after some step, the player was inside a static solid by more
    /// than the skin or had gone through one in a single step.
    pub penetrations: u32,
    /// Trials in which a moving solid went through the player (the crush way out when
    /// every push would cross a static solid: the mover passes the player).
    pub passed_by_mover: u32,
    /// Trials that ended inside a solid, or could not walk 0.5 m away in the steps
    /// after (crushed, wedged).
    pub stuck: u32,
    /// Deepest overlap with a static solid after any step of any trial, metres.
    pub max_depth_m: f64,
    /// Fastest player (or pusher) speed tried, m/s.
    pub max_speed: f32,
}

/// Outcome of the tunnelling trials.
#[derive(Clone, Debug, Serialize)]
pub struct TunnelReport {
    /// One row per trial kind.
    pub rows: Vec<TrialRow>,
    /// Wall time, seconds.
    pub seconds: f64,
}

/// A solid of a trial world.
struct TrialSolid {
    entity: bevy_ecs::entity::Entity,
    transform: Transform,
    /// m/s; zero for static solids.
    velocity: Vec3,
    /// Whether reaching it counts as reaching the obstacle.
    target: bool,
}

/// A trial world in a running game.
struct Trial {
    game: Game,
    player: bevy_ecs::entity::Entity,
    solids: Vec<TrialSolid>,
    dt: f64,
    /// Yaw of the walk away after the approach.
    retreat_yaw: f32,
    /// Speed the row reports, m/s.
    speed: f32,
    /// Frame of the approach at which Space is tapped, if any.
    jump_at: Option<usize>,
}

/// The hitbox of every trial solid: the object's own box, blocking.
const SOLID: Hitbox = Hitbox {
    scale: Vec3::ONE,
    solid: true,
};

/// Steps of each attempt to walk away after a trial's approach.
const RETREAT_STEPS: usize = 16;

/// Yaw that walks along +x (yaw 0 looks down −z).
const YAW_PLUS_X: f32 = -std::f32::consts::FRAC_PI_2;

impl Trial {
    fn new(hz: f32, walk_speed: f32, spawn: Vec3, yaw: f32) -> Self {
        let mut game = Game::new(Settings {
            fixed_hz: hz,
            walk_speed,
            ..Settings::default()
        });
        let player = game.world.spawn(player_bundle(spawn, yaw, 0.0)).id();
        Self {
            game,
            player,
            solids: Vec::new(),
            dt: 1.0 / f64::from(hz),
            retreat_yaw: std::f32::consts::FRAC_PI_2,
            speed: walk_speed,
            jump_at: None,
        }
    }

    /// Adds a solid box of `size` at `center`, turned by `rotation`, moving at `velocity`.
    fn solid(
        &mut self,
        center: Vec3,
        size: Vec3,
        rotation: glam::Quat,
        velocity: Vec3,
        target: bool,
    ) {
        let transform = Transform::from_translation(center)
            .with_scale(size)
            .with_rotation(rotation);
        let entity = self.game.world.spawn((transform, SOLID)).id();
        self.solids.push(TrialSolid {
            entity,
            transform,
            velocity,
            target,
        });
    }

    /// A floor whose top is at y = 0, 400 m square.
    fn floor(&mut self) {
        let size = Vec3::new(400.0, 1.0, 400.0);
        self.solid(
            Vec3::new(0.0, -0.5, 0.0),
            size,
            glam::Quat::IDENTITY,
            Vec3::ZERO,
            false,
        );
    }

    /// The collider boxes of every solid now.
    fn boxes(&self) -> Vec<Aabb> {
        self.solids
            .iter()
            .map(|s| crate::game::physics::colliders::hitbox_aabb(&s.transform, &SOLID, None))
            .collect()
    }

    /// The player's box in world space (f32 is ample within 1 km of the origin).
    fn player_box(&self) -> Aabb {
        let body = self.game.world.get::<Body>(self.player).copied();
        body.map_or(Aabb::new(Vec3::NAN, Vec3::NAN), |b| {
            b.local_box().translated(b.position.as_vec3())
        })
    }

    /// Moves the moving solids by one frame and runs the frame.
    fn frame(&mut self, move_solids: bool) {
        if move_solids {
            for s in &mut self.solids {
                if s.velocity != Vec3::ZERO {
                    s.transform.translation += s.velocity * self.dt as f32;
                    if let Some(mut t) = self.game.world.get_mut::<Transform>(s.entity) {
                        *t = s.transform;
                    }
                }
            }
        }
        self.game.frame(self.dt);
    }
}

/// Whether `now` lies wholly past `solid_now` along some axis from where `prev` lay
/// wholly before `solid_prev`, overlapping it on the two other axes at both times: the
/// step went through the solid rather than around or over it.
fn crossed(prev: &Aabb, now: &Aabb, solid_prev: &Aabb, solid_now: &Aabb) -> bool {
    (0..3).any(|a| {
        let across = |p: &Aabb, s: &Aabb| {
            (0..3)
                .filter(|&o| o != a)
                .all(|o| p.min[o] < s.max[o] && s.min[o] < p.max[o])
        };
        let forward =
            prev.max[a] <= solid_prev.min[a] + SKIN && now.min[a] >= solid_now.max[a] - SKIN;
        let backward =
            prev.min[a] >= solid_prev.max[a] - SKIN && now.max[a] <= solid_now.min[a] + SKIN;
        (forward || backward) && across(prev, solid_prev) && across(now, solid_now)
    })
}

/// What one trial did.
#[derive(Clone, Copy, Debug, Default)]
struct TrialOutcome {
    reached: bool,
    penetrated: bool,
    passed_by_mover: bool,
    stuck: bool,
    max_depth: f64,
}

/// Runs `trial`: 0.75 s of approach (the moving solids moving), then 32 steps of walking
/// away with the solids still; every step checked against every solid.
fn run_trial(mut trial: Trial, kind: TrialKind) -> TrialOutcome {
    let mut out = TrialOutcome::default();
    let approach = (0.75 / trial.dt).ceil() as usize;
    if trial.speed > 0.0 && kind != TrialKind::Pusher {
        trial.game.input_mut().press(Key::W);
    }
    let mut prev = (trial.player_box(), trial.boxes());
    let check = |trial: &Trial, prev: &(Aabb, Vec<Aabb>), out: &mut TrialOutcome| {
        let (me, boxes) = (trial.player_box(), trial.boxes());
        for (i, (s, b)) in trial.solids.iter().zip(&boxes).enumerate() {
            let depth = me.penetration(b).map_or(0.0, |p| f64::from(p.length()));
            let moving = s.velocity != Vec3::ZERO;
            if !moving {
                out.max_depth = out.max_depth.max(depth);
            }
            let through = crossed(&prev.0, &me, &prev.1[i], b);
            if moving && through {
                // A moving solid passed through the player: squeezed out backwards
                // because every other way led through a static solid.
                out.passed_by_mover = true;
            } else if through || (!moving && depth > f64::from(SKIN)) {
                out.penetrated = true;
            }
            if s.target
                && (through
                    || me
                        .expanded(Vec3::splat(2.0 * SKIN))
                        .intersects_or_touches(b))
            {
                out.reached = true;
            }
        }
        (me, boxes)
    };
    for frame in 0..approach {
        if trial.jump_at == Some(frame) {
            let mut input = trial.game.input_mut();
            input.press(Key::Space);
            input.release(Key::Space);
        }
        trial.frame(true);
        // The fall starts after the first frame (whose startup places the player).
        if kind == TrialKind::Fall
            && frame == 0
            && let Some(mut v) = trial.game.world.get_mut::<Velocity>(trial.player)
        {
            v.0.y = -f64::from(trial.speed);
        }
        prev = check(&trial, &prev, &mut out);
    }
    // Walk away at an ordinary speed, the solids stopped: back the way it came first,
    // then to either side, then ahead; free as soon as one direction gives 0.5 m.
    trial.game.world.resource_mut::<Settings>().walk_speed = 4.0;
    trial.game.input_mut().press(Key::W);
    let mut free = false;
    for turn in [0.0, 0.5, -0.5, 1.0] {
        if let Some(mut look) = trial.game.world.get_mut::<Look>(trial.player) {
            look.yaw = trial.retreat_yaw + turn * std::f32::consts::PI;
        }
        let start = trial.player_box().center();
        for _ in 0..RETREAT_STEPS {
            trial.frame(false);
            prev = check(&trial, &prev, &mut out);
        }
        let moved = trial.player_box().center() - start;
        if Vec3::new(moved.x, 0.0, moved.z).length() >= 0.5 {
            free = true;
            break;
        }
    }
    let inside = prev
        .1
        .iter()
        .any(|b| prev.0.penetration(b).is_some_and(|p| p.length() > SKIN));
    out.stuck = inside || !free;
    out
}

/// `trials` random trials through the whole controller (broad phase, push-out, step-up,
/// ground snap, via `Game::frame`), the kinds taking turns.
pub(super) fn tunnel_trials(trials: u32) -> TunnelReport {
    let start = Instant::now();
    // Every pusher trial logs its push-out once; thousands of those lines say nothing.
    let level = log::max_level();
    log::set_max_level(log::LevelFilter::Error.min(level));
    let mut rng = SplitMix(99);
    let mut rows: Vec<TrialRow> = TRIAL_KINDS
        .iter()
        .map(|k| TrialRow {
            kind: k.name(),
            trials: 0,
            reached: 0,
            penetrations: 0,
            passed_by_mover: 0,
            stuck: 0,
            max_depth_m: 0.0,
            max_speed: 0.0,
        })
        .collect();
    for i in 0..trials as usize {
        let k = i % TRIAL_KINDS.len();
        let trial = make_trial(TRIAL_KINDS[k], &mut rng);
        let row = &mut rows[k];
        row.trials += 1;
        row.max_speed = row.max_speed.max(trial.speed);
        let outcome = run_trial(trial, TRIAL_KINDS[k]);
        row.reached += u32::from(outcome.reached);
        row.penetrations += u32::from(outcome.penetrated);
        row.passed_by_mover += u32::from(outcome.passed_by_mover);
        row.stuck += u32::from(outcome.stuck);
        row.max_depth_m = row.max_depth_m.max(outcome.max_depth);
    }
    log::set_max_level(level);
    TunnelReport {
        rows,
        seconds: start.elapsed().as_secs_f64(),
    }
}

pub(super) fn print_tunnel(report: &TunnelReport) {
    println!(
        "\nTunnelling: each trial runs the whole controller (broad phase, push-out, step-up, \
         ground snap) through Game::frame at 30 or 64 Hz: 0.75 s at the obstacle, then walking \
         away ({:.1} s in all)",
        report.seconds
    );
    println!(
        "  reached: trials that came within 2 skins of the obstacle; the other columns count \
         every trial, reached or not; penetration: inside a \
         static solid by more than the {SKIN} m skin after a step, or through one in a single \
         step; passed by mover: a moving solid went through the player instead of pushing it \
         through a static one; stuck: ended inside a solid, or could not walk 0.5 m in any of \
         4 directions ({RETREAT_STEPS} steps each)"
    );
    println!(
        "{:<12} {:>7} {:>8} {:>13} {:>15} {:>6} {:>8} {:>12}",
        "kind",
        "trials",
        "reached",
        "penetrations",
        "passed by mover",
        "stuck",
        "max m/s",
        "max depth m"
    );
    for r in &report.rows {
        println!(
            "{:<12} {:>7} {:>8} {:>13} {:>15} {:>6} {:>8.0} {:>12.1e}",
            r.kind,
            r.trials,
            r.reached,
            r.penetrations,
            r.passed_by_mover,
            r.stuck,
            r.max_speed,
            r.max_depth_m
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossed_sees_a_step_through_but_not_one_around_or_short() {
        let wall = Aabb::new(Vec3::new(1.0, 0.0, -5.0), Vec3::new(1.05, 3.0, 5.0));
        let at = |x: f32, z: f32| Aabb::new(Vec3::new(x, 0.0, z), Vec3::new(x + 0.6, 1.8, z + 0.6));
        assert!(
            crossed(&at(0.0, 0.0), &at(1.2, 0.0), &wall, &wall),
            "through"
        );
        assert!(
            crossed(&at(1.2, 0.0), &at(0.0, 0.0), &wall, &wall),
            "back through"
        );
        assert!(
            !crossed(&at(0.0, 0.0), &at(0.39, 0.0), &wall, &wall),
            "stopped at the face"
        );
        assert!(
            !crossed(&at(0.0, 6.0), &at(1.2, 6.0), &wall, &wall),
            "beside the wall"
        );
        assert!(
            !crossed(&at(0.0, 0.0), &at(1.2, 6.0), &wall, &wall),
            "ended beside it"
        );
        // A wall that moved past a standing player went through it too.
        let moved = wall.translated(Vec3::X * -1.5);
        assert!(crossed(&at(0.0, 0.0), &at(0.0, 0.0), &wall, &moved));
    }

    #[test]
    fn trials_reach_their_obstacles_and_nothing_goes_through_a_static_solid() {
        let report = tunnel_trials(120);
        assert_eq!(report.rows.len(), TRIAL_KINDS.len());
        for r in &report.rows {
            assert_eq!(r.trials, 20, "{r:?}");
            assert!(r.reached >= 15, "most trials reach the obstacle: {r:?}");
            assert_eq!(r.penetrations, 0, "{r:?}");
            assert_eq!(r.stuck, 0, "{r:?}");
            assert!(r.max_depth_m <= f64::from(SKIN), "{r:?}");
        }
    }
}
