//! Recording what the player does into an [`InputScript`] that replays it: each key's
//! holds and taps, the mouse motion and the time of every frame, so `vidda render
//! --input` walks the same path again.

use std::collections::BTreeMap;

use glam::Vec2;

use super::input::{InputScript, Key, ScriptEvent};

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
        }
    }
}

#[cfg(test)]
mod tests;
