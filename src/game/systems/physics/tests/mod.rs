//! The player physics systems, tested through `Game::frame`: a shared `Sim` and
//! `TriggerLog`, the tests by topic in the files beside this one.

//! System tests of the player physics on a full `Game` (World + schedules).

use super::*;
use crate::game::physics::aabb::Aabb;
use crate::game::physics::controller::SKIN;
use crate::game::player_bundle;
use crate::game::{FixedTime, Game, Hitbox};

mod changes;
mod collision;
mod motion;
mod random_worlds;
mod triggers;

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

/// A display frame at 144 Hz: shorter than a fixed step, so most frames run none.
const DISPLAY_DT: f64 = 1.0 / 144.0;

/// Fixed rates with the run of step-free 144 Hz frames each can have: two at the default
/// 64 Hz (enough to outlive removal messages), four at 30 Hz.
const QUIET_RUNS: [(f32, u32); 2] = [(64.0, 2), (30.0, 4)];
