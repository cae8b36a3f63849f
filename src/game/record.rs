//! Recording what the player does into an [`InputScript`] that replays it: each key's
//! holds and taps, the mouse motion and the time of every frame, so `vidda render
//! --input` walks the same path again.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;
use glam::{DVec3, Vec2};
use serde::{Deserialize, Serialize};

use super::input::{Input, InputScript, Key, ScriptEvent};
use super::time::{FixedTime, Time};
use super::{Body, Grounded, Look, Player, Transform, Velocity};

/// The player and the clock when a recording began, so one started mid-play replays
/// from there: everything the next fixed steps read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlayStart {
    /// The feet, after the last fixed step, metres.
    pub position: DVec3,
    /// The feet before it (drawing interpolates between them).
    pub previous: DVec3,
    /// Metres per second.
    pub velocity: DVec3,
    /// Seconds since the player last stood on the ground (coyote time).
    pub since_grounded: f32,
    /// Seconds a buffered jump may still wait for the ground.
    pub jump_pending: Option<f32>,
    /// Whether the player stood on the ground.
    pub grounded: bool,
    /// View angles, radians.
    pub yaw: f32,
    /// See `yaw`.
    pub pitch: f32,
    /// Fixed-step time accumulated and not yet stepped, seconds.
    pub accumulator: f64,
    /// Simulated seconds since the game began.
    pub elapsed: f64,
    /// Keys down: restored as held, so the script's holds from frame 0 press none of
    /// them again (a held Space would jump, a held E raise the exposure).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub held: Vec<Key>,
    /// Keys pressed since the last fixed step, which the next one still sees (a jump
    /// tapped in a frame that stepped nothing).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pending: Vec<Key>,
}

impl PlayStart {
    /// The state of `world`'s player and clock now (`None` without a player).
    pub fn capture(world: &mut World) -> Option<Self> {
        let mut players =
            world.query_filtered::<(&Body, &Velocity, &Grounded, &Look), With<Player>>();
        let (body, velocity, grounded, look) = players.iter(world).next()?;
        let (accumulator, elapsed) = (
            world.resource::<FixedTime>().accumulator,
            world.resource::<Time>().elapsed,
        );
        let (held, pending) = world
            .get_resource::<Input>()
            .map_or_else(Default::default, |i| {
                (i.held_keys().collect(), i.pending_fixed_presses().collect())
            });
        Some(Self {
            position: body.position,
            previous: body.previous,
            velocity: velocity.0,
            since_grounded: body.since_grounded,
            jump_pending: body.jump_pending,
            grounded: grounded.0,
            yaw: look.yaw,
            pitch: look.pitch,
            accumulator,
            elapsed,
            held,
            pending,
        })
    }

    /// Puts `game`'s player and clock in this state, after its `Startup` (which would
    /// place the player at its spawn); `false` without a player.
    pub fn restore(&self, game: &mut super::Game) -> bool {
        game.start();
        let world = &mut game.world;
        let mut players = world.query_filtered::<(
            &mut Body,
            &mut Velocity,
            &mut Grounded,
            &mut Look,
            &mut Transform,
        ), With<Player>>();
        let Some((mut body, mut velocity, mut grounded, mut look, mut transform)) =
            players.iter_mut(world).next()
        else {
            return false;
        };
        (body.position, body.previous) = (self.position, self.previous);
        (body.since_grounded, body.jump_pending) = (self.since_grounded, self.jump_pending);
        velocity.0 = self.velocity;
        grounded.0 = self.grounded;
        (look.yaw, look.pitch) = (self.yaw, self.pitch);
        transform.translation = self.position.as_vec3();
        world.resource_mut::<FixedTime>().accumulator = self.accumulator;
        world.resource_mut::<Time>().elapsed = self.elapsed;
        let (held, pending) = (self.held.iter().copied(), self.pending.iter().copied());
        world.resource_mut::<Input>().restore_keys(held, pending);
        true
    }
}

/// Builds an input script frame by frame from the key and mouse events a game gets.
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    /// Frames recorded so far; the next events belong to this one.
    frame: u32,
    /// Keys down, with the frame their hold began.
    holds: BTreeMap<Key, u32>,
    /// Motion this frame so far.
    mouse: Vec2,
    events: Vec<ScriptEvent>,
    dts: Vec<f64>,
}

impl Recorder {
    /// Starts recording with `held` already down (their holds begin at frame 0).
    pub fn new(held: impl IntoIterator<Item = Key>) -> Self {
        Self {
            holds: held.into_iter().map(|k| (k, 0)).collect(),
            ..Self::default()
        }
    }

    /// A key went down (a repeat while it is held changes nothing, as in the game).
    pub fn press(&mut self, key: Key) {
        self.holds.entry(key).or_insert(self.frame);
    }

    /// A key went up: a hold since an earlier frame ends here, and one begun this
    /// frame was a tap.
    pub fn release(&mut self, key: Key) {
        let Some(from) = self.holds.remove(&key) else {
            return;
        };
        self.events.push(if from == self.frame {
            ScriptEvent::Press {
                key,
                at: self.frame,
            }
        } else {
            ScriptEvent::Hold {
                key,
                from,
                to: self.frame,
            }
        });
    }

    /// Every key went up (the window lost focus: the game let them all go).
    pub fn release_all(&mut self) {
        let held: Vec<Key> = self.holds.keys().copied().collect();
        for key in held {
            self.release(key);
        }
    }

    /// The mouse moved (summed over the frame, as the game sums it).
    pub fn mouse(&mut self, delta: Vec2) {
        let sum = self.mouse + delta;
        if sum.is_finite() {
            self.mouse = sum;
        }
    }

    /// Ends the frame, which simulated `dt` seconds.
    pub fn end_frame(&mut self, dt: f64) {
        if self.mouse != Vec2::ZERO {
            self.events.push(ScriptEvent::Mouse {
                at: self.frame,
                delta: (self.mouse.x, self.mouse.y),
            });
        }
        self.mouse = Vec2::ZERO;
        self.dts.push(dt);
        self.frame += 1;
    }

    /// Frames recorded.
    pub fn frames(&self) -> u32 {
        self.frame
    }

    /// The script: keys still down are held to the end.
    pub fn finish(mut self) -> InputScript {
        let end = self.frame;
        for (key, from) in std::mem::take(&mut self.holds) {
            if from < end {
                self.events.push(ScriptEvent::Hold { key, from, to: end });
            }
        }
        InputScript {
            events: self.events,
            dts: self.dts,
            ..InputScript::default()
        }
    }
}

#[cfg(test)]
mod tests;
