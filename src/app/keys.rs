//! The keyboard as the game sees it: winit's physical keys mapped to game keys, and
//! which physical keys hold each game key down.

use std::collections::BTreeMap;

use glam::Vec2;
use winit::event::ElementState;
use winit::keyboard::KeyCode;

use crate::game::{Input, Key};

/// A window event reduced to what the game needs, applied at the next frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Buffered {
    Press(Key),
    Release(Key),
    Mouse(Vec2),
    FocusLost,
}

impl Buffered {
    /// Gives the event to the game's input.
    pub(super) fn apply(self, input: &mut Input) {
        match self {
            Self::Press(key) => input.press(key),
            Self::Release(key) => input.release(key),
            Self::Mouse(delta) => input.add_mouse_delta(delta),
            Self::FocusLost => input.release_all(),
        }
    }
}

/// Maps a physical key to a game key; `None` for keys the game ignores. Arrows and
/// the numeric keypad double for WASD and the digits.
pub fn key_from_winit(code: KeyCode) -> Option<Key> {
    Some(match code {
        KeyCode::KeyW | KeyCode::ArrowUp => Key::W,
        KeyCode::KeyA | KeyCode::ArrowLeft => Key::A,
        KeyCode::KeyS | KeyCode::ArrowDown => Key::S,
        KeyCode::KeyD | KeyCode::ArrowRight => Key::D,
        KeyCode::Space => Key::Space,
        KeyCode::KeyQ => Key::Q,
        KeyCode::KeyE => Key::E,
        KeyCode::Digit1 | KeyCode::Numpad1 => Key::Digit1,
        KeyCode::Digit2 | KeyCode::Numpad2 => Key::Digit2,
        KeyCode::Escape => Key::Escape,
        _ => return None,
    })
}

/// The physical keys held down per game key: a game key bound to two (W and
/// ArrowUp) goes up only when the last of them does.
#[derive(Clone, Debug, Default)]
pub(super) struct HeldKeys(BTreeMap<Key, Vec<KeyCode>>);

impl HeldKeys {
    /// What a physical key going down or up means for the game, if anything.
    ///
    /// `to_egui`: egui consumed the event (a text field has the keyboard). A press then
    /// belongs to egui alone, but a release always reaches the game: a key held before
    /// egui took the keyboard must still go up, or the player walks on for good.
    pub(super) fn event(
        &mut self,
        code: KeyCode,
        state: ElementState,
        to_egui: bool,
    ) -> Option<Buffered> {
        let key = key_from_winit(code)?;
        let codes = self.0.entry(key).or_default();
        match state {
            ElementState::Pressed if to_egui => None,
            ElementState::Pressed => {
                let first = codes.is_empty();
                if !codes.contains(&code) {
                    codes.push(code);
                }
                // Key repeat, or a second key for the same action: already down.
                first.then_some(Buffered::Press(key))
            }
            ElementState::Released => {
                codes.retain(|c| *c != code);
                codes.is_empty().then_some(Buffered::Release(key))
            }
        }
    }

    /// Forgets every key (focus lost: their key-up events will never arrive).
    pub(super) fn clear(&mut self) {
        self.0.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn winit_keys_map() {
        assert_eq!(key_from_winit(KeyCode::KeyW), Some(Key::W));
        assert_eq!(key_from_winit(KeyCode::ArrowUp), Some(Key::W));
        assert_eq!(key_from_winit(KeyCode::Numpad2), Some(Key::Digit2));
        assert_eq!(key_from_winit(KeyCode::KeyZ), None);
    }

    #[test]
    fn a_key_bound_twice_goes_up_with_the_last_physical_key() {
        use ElementState::{Pressed, Released};
        let mut keys = HeldKeys::default();
        assert_eq!(
            keys.event(KeyCode::KeyW, Pressed, false),
            Some(Buffered::Press(Key::W))
        );
        assert_eq!(
            keys.event(KeyCode::ArrowUp, Pressed, false),
            None,
            "already walking"
        );
        assert_eq!(
            keys.event(KeyCode::KeyW, Pressed, false),
            None,
            "key repeat"
        );
        assert_eq!(
            keys.event(KeyCode::KeyW, Released, false),
            None,
            "ArrowUp still holds W: keep walking"
        );
        assert_eq!(
            keys.event(KeyCode::ArrowUp, Released, false),
            Some(Buffered::Release(Key::W))
        );
        assert_eq!(
            keys.event(KeyCode::KeyZ, Pressed, false),
            None,
            "not a game key"
        );
        keys.event(KeyCode::KeyA, Pressed, false);
        keys.clear();
        assert_eq!(
            keys.event(KeyCode::KeyA, Pressed, false),
            Some(Buffered::Press(Key::A)),
            "after focus loss nothing is held"
        );
    }

    #[test]
    fn a_release_egui_consumed_still_lets_the_key_go() {
        use ElementState::{Pressed, Released};
        let mut keys = HeldKeys::default();
        assert_eq!(
            keys.event(KeyCode::KeyW, Pressed, false),
            Some(Buffered::Press(Key::W)),
            "walking"
        );
        // A value box now has the keyboard: key repeat and the release go to egui.
        assert_eq!(keys.event(KeyCode::KeyW, Pressed, true), None, "repeat");
        assert_eq!(
            keys.event(KeyCode::KeyW, Released, true),
            Some(Buffered::Release(Key::W)),
            "the player stops"
        );
        assert_eq!(
            keys.event(KeyCode::KeyE, Pressed, true),
            None,
            "typing 'e' into a box does not raise the exposure"
        );
        assert_eq!(
            keys.event(KeyCode::KeyE, Released, true),
            Some(Buffered::Release(Key::E)),
            "a release of a key the game never saw go down is harmless"
        );
        assert_eq!(
            keys.event(KeyCode::KeyE, Pressed, false),
            Some(Buffered::Press(Key::E)),
            "and nothing is stuck afterwards"
        );
    }
}
