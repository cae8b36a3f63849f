//! Input state the systems read, and scripted input. The game knows only [`Key`]s;
//! which physical keys produce them is the window's business (`crate::app`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use bevy_ecs::prelude::*;
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// The keys the game reacts to, independent of the windowing library.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Key {
    /// Walk forward.
    W,
    /// Strafe left.
    A,
    /// Walk backward.
    S,
    /// Strafe right.
    D,
    /// Jump.
    Space,
    /// Lower exposure.
    Q,
    /// Raise exposure.
    E,
    /// Lower cloud range (the seed's key 1).
    Digit1,
    /// Raise cloud range (the seed's key 2).
    Digit2,
    /// Release the cursor.
    Escape,
}

/// Keyboard and mouse state for the current frame.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct Input {
    held: BTreeSet<Key>,
    /// Presses this frame, counted: at a low frame rate two quick taps land in one frame.
    just_pressed: BTreeMap<Key, u32>,
    /// Presses not yet seen by a fixed step: a tap between two steps is never lost.
    fixed_pressed: BTreeSet<Key>,
    /// Mouse movement this frame, in device units (right and down are positive).
    pub mouse_delta: Vec2,
    /// Whether the cursor is grabbed; mouse look only applies while it is.
    pub cursor_grabbed: bool,
}

impl Input {
    /// Ends a frame: clears its presses and mouse motion, keeping held keys.
    pub fn clear_frame_events(&mut self) {
        self.just_pressed.clear();
        self.mouse_delta = Vec2::ZERO;
    }

    /// Records a key going down (repeats while held are ignored).
    pub fn press(&mut self, key: Key) {
        if self.held.insert(key) {
            *self.just_pressed.entry(key).or_default() += 1;
            self.fixed_pressed.insert(key);
        }
    }

    /// Records a key going up.
    pub fn release(&mut self, key: Key) {
        self.held.remove(&key);
    }

    /// Releases every key (focus lost: the key-up events will never arrive).
    pub fn release_all(&mut self) {
        self.held.clear();
    }

    /// Adds mouse motion; non-finite deltas (broken drivers) are ignored, and so is one
    /// that would make the frame's sum overflow (which would turn the view NaN for good).
    pub fn add_mouse_delta(&mut self, delta: Vec2) {
        let sum = self.mouse_delta + delta;
        if sum.is_finite() {
            self.mouse_delta = sum;
        }
    }

    /// The keys down, in [`Key`] order.
    pub fn held_keys(&self) -> impl Iterator<Item = Key> + '_ {
        self.held.iter().copied()
    }

    /// Presses no fixed step has seen yet, in [`Key`] order.
    pub fn pending_fixed_presses(&self) -> impl Iterator<Item = Key> + '_ {
        self.fixed_pressed.iter().copied()
    }

    /// Puts exactly `held` down and `pending` as presses the next fixed step sees,
    /// without counting any as pressed this frame: the keys as they were where a
    /// recording began (a replay's first frame then presses none of `held` again).
    pub fn restore_keys(
        &mut self,
        held: impl IntoIterator<Item = Key>,
        pending: impl IntoIterator<Item = Key>,
    ) {
        self.held = held.into_iter().collect();
        self.fixed_pressed = pending.into_iter().collect();
    }

    /// Whether `key` is down.
    pub fn held(&self, key: Key) -> bool {
        self.held.contains(&key)
    }

    /// Whether `key` went down this frame.
    pub fn just_pressed(&self, key: Key) -> bool {
        self.just_pressed.contains_key(&key)
    }

    /// How many times `key` went down this frame.
    pub fn presses(&self, key: Key) -> u32 {
        self.just_pressed.get(&key).copied().unwrap_or(0)
    }

    /// Whether `key` went down since the last fixed step consumed presses.
    pub fn fixed_just_pressed(&self, key: Key) -> bool {
        self.fixed_pressed.contains(&key)
    }

    /// Called after a fixed step ran: its presses have been seen.
    pub fn consume_fixed_presses(&mut self) {
        self.fixed_pressed.clear();
    }
}

/// One timed input event of a script; frames count from 0. An unknown field is an
/// error naming the closest valid one, not a silently ignored value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ScriptEvent {
    /// `key` is held down for frames `from..to`. Holds of one key may overlap or touch:
    /// the key is held on every frame any of them covers.
    Hold {
        /// Which key.
        key: Key,
        /// First frame held.
        from: u32,
        /// First frame released again.
        to: u32,
    },
    /// `key` is tapped (pressed and released) at frame `at`; during a Hold of it the
    /// key is already down and stays down.
    Press {
        /// Which key.
        key: Key,
        /// Frame of the tap.
        at: u32,
    },
    /// The mouse moves by `delta` at frame `at`.
    Mouse {
        /// Frame of the motion.
        at: u32,
        /// Motion in device units (right/down positive).
        delta: (f32, f32),
    },
}

/// Timed input that replays gameplay headlessly (`vidda render --input FILE`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputScript {
    /// The events, in any order.
    pub events: Vec<ScriptEvent>,
    /// Each frame's simulated seconds, as recorded (empty: every frame takes `--dt`).
    /// A script with them plays to their end unless `--frames` says otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dts: Vec<f64>,
    /// Where the player and the clock stood when the recording began (none: the
    /// scene's spawn, as a fresh game).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<super::record::PlayStart>,
    /// The settings it was made with, by name (none: the defaults and `--set`); `--set`
    /// still applies on top.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub settings: BTreeMap<String, String>,
    /// The scene it was made with, as the text of a scene file (none: `--scene`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<String>,
}

impl InputScript {
    /// Parses RON text; the error names the line, column and problem, and an unknown
    /// field or variant the closest valid name.
    pub fn parse(text: &str) -> Result<Self, String> {
        let script: Self = ron::from_str(text).map_err(|e| {
            let problem = crate::suggest::describe_ron_error(&e.code, script_term);
            format!("{}:{}: {problem}", e.span.start.line, e.span.start.col)
        })?;
        for (i, event) in script.events.iter().enumerate() {
            match event {
                ScriptEvent::Hold { from, to, key } if from >= to => {
                    return Err(format!(
                        "event {i}: Hold of {key:?} has from ({from}) ≥ to ({to})"
                    ));
                }
                ScriptEvent::Mouse { delta, .. }
                    if !(delta.0.is_finite() && delta.1.is_finite()) =>
                {
                    return Err(format!("event {i}: mouse delta is not finite"));
                }
                _ => {}
            }
        }
        if let Some(i) = script.dts.iter().position(|dt| {
            !(dt.is_finite() && *dt >= 0.0 && *dt <= crate::game::time::FixedTime::MAX_BACKLOG)
        }) {
            return Err(format!(
                "dts: frame {i} takes {} s (each must be 0..={} s)",
                script.dts[i],
                crate::game::time::FixedTime::MAX_BACKLOG
            ));
        }
        Ok(script)
    }

    /// The seconds frame `frame` simulates: the recorded time, or `default` beyond
    /// the recording or without one.
    pub fn dt_of(&self, frame: u32, default: f64) -> f64 {
        self.dts.get(frame as usize).copied().unwrap_or(default)
    }

    /// Reads and parses a script file; errors name the file.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read input script {}: {e}", path.display()))?;
        Self::parse(&text).map_err(|e| format!("input script {}: {e}", path.display()))
    }

    /// Feeds frame `frame`'s events into `input` (before the frame runs); call it for
    /// frames 0, 1, 2, … in order.
    ///
    /// A key is pressed on the first frame a Hold of it covers and released on the
    /// first frame none does, so overlapping or touching holds are one hold.
    pub fn apply(&self, frame: u32, input: &mut Input) {
        let held_at = |key: Key, at: u32| {
            self.events.iter().any(|e| {
                matches!(*e, ScriptEvent::Hold { key: k, from, to }
                    if k == key && (from..to).contains(&at))
            })
        };
        // Holds first, so a tap on the frame a hold ends comes after its release.
        for event in &self.events {
            if let ScriptEvent::Hold { key, from, to } = *event {
                // Each change is made by the hold that starts or ends it, and only if no
                // other hold covers the frame before (a start) or this frame (an end).
                let held_before = || frame.checked_sub(1).is_some_and(|f| held_at(key, f));
                if frame == from && !held_before() {
                    input.press(key);
                } else if frame == to && !held_at(key, frame) {
                    input.release(key);
                }
            }
        }
        for event in &self.events {
            match *event {
                ScriptEvent::Press { key, at } if at == frame && !held_at(key, frame) => {
                    input.press(key);
                    input.release(key);
                }
                ScriptEvent::Mouse { at, delta } if at == frame => {
                    input.add_mouse_delta(Vec2::new(delta.0, delta.1));
                }
                _ => {}
            }
        }
    }
}

/// How an input script names the type `outer` in error messages.
fn script_term(outer: &str) -> &str {
    match outer {
        "InputScript" => "the script",
        "ScriptEvent" => "an event",
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mouse_motion_that_would_overflow_the_frame_s_sum_is_dropped() {
        // 2^127 twice is 2^128, past f32::MAX.
        let (huge, half) = (2f32.powi(127), 2f32.powi(126));
        let mut input = Input::default();
        input.add_mouse_delta(Vec2::new(huge, 1.0));
        input.add_mouse_delta(Vec2::new(huge, 1.0));
        input.add_mouse_delta(Vec2::new(f32::NAN, 0.0));
        assert_eq!(input.mouse_delta, Vec2::new(huge, 1.0));
        input.add_mouse_delta(Vec2::new(-half, 2.0));
        assert_eq!(input.mouse_delta, Vec2::new(half, 3.0));
    }

    #[test]
    fn press_is_seen_once_and_fixed_press_survives_a_frame_without_steps() {
        let mut input = Input::default();
        input.press(Key::Space);
        input.press(Key::Space); // key repeat
        assert!(input.just_pressed(Key::Space));
        input.release(Key::Space);
        input.clear_frame_events();
        assert!(!input.just_pressed(Key::Space), "a press lasts one frame");
        for _ in 0..3 {
            input.press(Key::Q);
            input.release(Key::Q);
        }
        assert_eq!(
            input.presses(Key::Q),
            3,
            "quick taps within one frame all count"
        );
        assert!(
            input.fixed_just_pressed(Key::Space),
            "a fixed step that runs later still sees the tap"
        );
        input.consume_fixed_presses();
        assert!(!input.fixed_just_pressed(Key::Space));
    }

    #[test]
    fn script_replays_holds_taps_and_mouse() {
        let script = InputScript::parse(
            "(events: [Hold(key: W, from: 1, to: 3), Press(key: Q, at: 2), \
             Mouse(at: 2, delta: (4.0, -1.0))])",
        )
        .expect("valid script");
        let mut input = Input::default();
        let mut seen = Vec::new();
        for frame in 0..4 {
            input.clear_frame_events();
            script.apply(frame, &mut input);
            seen.push((
                input.held(Key::W),
                input.just_pressed(Key::Q),
                input.mouse_delta,
            ));
        }
        assert_eq!(
            seen,
            vec![
                (false, false, Vec2::ZERO),
                (true, false, Vec2::ZERO),
                (true, true, Vec2::new(4.0, -1.0)),
                (false, false, Vec2::ZERO),
            ]
        );
    }

    #[test]
    fn script_errors_name_the_problem() {
        let err = InputScript::parse("(events: [Hold(key: X, from: 0, to: 2)])").unwrap_err();
        assert!(err.contains("1:"), "error has a position: {err}");
        let err = InputScript::parse("(events: [Hold(key: W, from: 5, to: 2)])").unwrap_err();
        assert!(err.contains("from (5)"), "{err}");
    }

    /// Which frames of `0..frames` `script` holds W on, and on which it presses W.
    fn w_frames(script: &str, frames: u32) -> (Vec<u32>, Vec<u32>) {
        let script = InputScript::parse(script).expect("valid script");
        let mut input = Input::default();
        let (mut held, mut pressed) = (Vec::new(), Vec::new());
        for frame in 0..frames {
            input.clear_frame_events();
            script.apply(frame, &mut input);
            if input.held(Key::W) {
                held.push(frame);
            }
            if input.just_pressed(Key::W) {
                pressed.push(frame);
            }
        }
        (held, pressed)
    }

    #[test]
    fn overlapping_or_touching_holds_of_a_key_are_one_hold() {
        let overlapping =
            "(events: [Hold(key: W, from: 0, to: 10), Hold(key: W, from: 5, to: 20)])";
        let (held, pressed) = w_frames(overlapping, 25);
        assert_eq!(
            held,
            (0..20).collect::<Vec<_>>(),
            "held while any hold covers"
        );
        assert_eq!(pressed, vec![0], "pressed once");
        let inner = "(events: [Hold(key: W, from: 5, to: 8), Hold(key: W, from: 0, to: 10)])";
        assert_eq!(
            w_frames(inner, 12).0,
            (0..10).collect::<Vec<_>>(),
            "in any order"
        );
        let touching = "(events: [Hold(key: W, from: 5, to: 10), Hold(key: W, from: 0, to: 5)])";
        let (held, pressed) = w_frames(touching, 12);
        assert_eq!(held, (0..10).collect::<Vec<_>>(), "one continuous hold");
        assert_eq!(pressed, vec![0], "not released and pressed again at 5");
        let tapped = "(events: [Press(key: W, at: 3), Hold(key: W, from: 0, to: 6), \
                      Press(key: W, at: 6)])";
        let (held, pressed) = w_frames(tapped, 8);
        assert_eq!(
            held,
            (0..6).collect::<Vec<_>>(),
            "a tap in a hold keeps it held"
        );
        assert_eq!(pressed, vec![0, 6], "a tap as the hold ends is a press");
    }

    #[test]
    fn unknown_fields_are_errors_naming_the_closest_field() {
        let err = InputScript::parse("(events: [Hold(key: W, from: 0, to: 10, strength: 3)])")
            .unwrap_err();
        assert!(err.contains("unknown field 'strength'"), "{err}");
        assert!(
            err.contains("'from'") && err.contains("'to'"),
            "lists the valid: {err}"
        );
        let err = InputScript::parse("(events: [Press(key: W, att: 3)])").unwrap_err();
        assert!(err.contains("did you mean 'at'?"), "{err}");
        let err = InputScript::parse("(events: [], evnts: [])").unwrap_err();
        assert!(
            err.contains("'evnts'") && err.contains("did you mean 'events'?"),
            "{err}"
        );
        let err = InputScript::parse("(events: [Hould(key: W, from: 0, to: 1)])").unwrap_err();
        assert!(err.contains("did you mean 'Hold'?"), "{err}");
    }

    #[test]
    fn non_finite_mouse_is_ignored() {
        let mut input = Input::default();
        input.add_mouse_delta(Vec2::new(f32::NAN, 1.0));
        input.add_mouse_delta(Vec2::new(2.0, 1.0));
        assert_eq!(input.mouse_delta, Vec2::new(2.0, 1.0));
    }

    #[test]
    fn losing_focus_lets_every_held_key_go() {
        let mut input = Input::default();
        input.press(Key::W);
        input.press(Key::A);
        input.clear_frame_events();
        input.release_all();
        assert!(
            !input.held(Key::W) && !input.held(Key::A),
            "nothing walks on"
        );
        input.press(Key::W);
        assert!(input.just_pressed(Key::W), "the next press is a new press");
    }
}
