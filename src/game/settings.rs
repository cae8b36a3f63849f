//! Runtime settings: one resource, every field settable by name (`--set key=value`).

use std::collections::BTreeMap;
use std::fmt;

use bevy_ecs::prelude::*;

/// Everything a user may tweak while the game runs. See [`SETTINGS`] for ranges.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct Settings {
    /// Tone-mapping exposure in `1 − exp(−hdr · exposure)`; default 1.0, range 0..=100.
    pub exposure: f32,
    /// Factor per Q/E press; default 1.1, range 1..=4.
    pub exposure_step: f32,
    /// Walking speed, m/s; default 4.0, range 0..=50.
    pub walk_speed: f32,
    /// Mouse look, radians per device unit; default 0.0025, range 0..=0.1.
    pub mouse_sensitivity: f32,
    /// Vertical field of view, degrees; default 70, range 20..=120.
    pub fov_degrees: f32,
    /// Fixed simulation rate, Hz; default 64, range 1..=1000.
    pub fixed_hz: f32,
    /// Downward acceleration, m/s²; default 9.81, range 0..=100.
    pub gravity: f32,
    /// Upward speed a jump starts with, m/s; default 5.0 (apex ≈ 1.27 m), range 0..=50.
    pub jump_speed: f32,
    /// Seconds after walking off a ledge that a jump still works; default 0.1, range 0..=1.
    pub coyote_time: f32,
    /// Seconds a jump press waits for the ground; default 0.1, range 0..=1.
    pub jump_buffer: f32,
    /// Falling below this height respawns the player, m; default −50, range −1e6..=0.
    pub kill_height: f32,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            exposure: 1.0,
            exposure_step: 1.1,
            walk_speed: 4.0,
            mouse_sensitivity: 0.0025,
            fov_degrees: 70.0,
            fixed_hz: 64.0,
            gravity: 9.81,
            jump_speed: 5.0,
            coyote_time: 0.1,
            jump_buffer: 0.1,
            kill_height: -50.0,
        }
    }
}

/// One named setting: its valid range and how to reach its field.
pub struct SettingInfo {
    /// The name used by `--set`.
    pub name: &'static str,
    /// Smallest valid value.
    pub min: f32,
    /// Largest valid value.
    pub max: f32,
    /// What it does, for error messages and `--help`.
    pub doc: &'static str,
    field: fn(&mut Settings) -> &mut f32,
}

/// Every runtime setting, in the order they are listed to users.
pub const SETTINGS: &[SettingInfo] = &[
    SettingInfo {
        name: "exposure",
        min: 0.0,
        max: 100.0,
        doc: "tone-mapping exposure",
        field: |s| &mut s.exposure,
    },
    SettingInfo {
        name: "exposure_step",
        min: 1.0,
        max: 4.0,
        doc: "exposure factor per Q/E press",
        field: |s| &mut s.exposure_step,
    },
    SettingInfo {
        name: "walk_speed",
        min: 0.0,
        max: 50.0,
        doc: "walking speed, m/s",
        field: |s| &mut s.walk_speed,
    },
    SettingInfo {
        name: "mouse_sensitivity",
        min: 0.0,
        max: 0.1,
        doc: "mouse look, radians per device unit",
        field: |s| &mut s.mouse_sensitivity,
    },
    SettingInfo {
        name: "fov",
        min: 20.0,
        max: 120.0,
        doc: "vertical field of view, degrees",
        field: |s| &mut s.fov_degrees,
    },
    SettingInfo {
        name: "fixed_hz",
        min: 1.0,
        max: 1000.0,
        doc: "fixed simulation rate, Hz",
        field: |s| &mut s.fixed_hz,
    },
    SettingInfo {
        name: "gravity",
        min: 0.0,
        max: 100.0,
        doc: "downward acceleration, m/s²",
        field: |s| &mut s.gravity,
    },
    SettingInfo {
        name: "jump_speed",
        min: 0.0,
        max: 50.0,
        doc: "upward speed a jump starts with, m/s",
        field: |s| &mut s.jump_speed,
    },
    SettingInfo {
        name: "coyote_time",
        min: 0.0,
        max: 1.0,
        doc: "seconds after leaving the ground a jump still works",
        field: |s| &mut s.coyote_time,
    },
    SettingInfo {
        name: "jump_buffer",
        min: 0.0,
        max: 1.0,
        doc: "seconds a jump press waits for the ground",
        field: |s| &mut s.jump_buffer,
    },
    SettingInfo {
        name: "kill_height",
        min: -1.0e6,
        max: 0.0,
        doc: "falling below this height respawns, m",
        field: |s| &mut s.kill_height,
    },
];

/// Why a `key=value` could not be applied.
#[derive(Debug, Clone, PartialEq)]
pub enum SettingError {
    /// The text had no `=`.
    Malformed(String),
    /// No setting has that name.
    UnknownKey(String),
    /// The value did not parse or is out of range.
    BadValue {
        /// The setting.
        key: String,
        /// The offending text.
        value: String,
        /// Why it was rejected.
        reason: String,
    },
}

impl fmt::Display for SettingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Malformed(s) => write!(f, "expected key=value, got '{s}'"),
            Self::UnknownKey(k) => write!(f, "unknown setting '{k}'"),
            Self::BadValue { key, value, reason } => {
                write!(f, "bad value '{value}' for setting '{key}': {reason}")
            }
        }?;
        write!(f, "\nvalid settings:")?;
        for info in SETTINGS {
            write!(
                f,
                "\n  {:<18} {} ({}..={})",
                info.name, info.doc, info.min, info.max
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for SettingError {}

impl Settings {
    /// Sets `key` from text; rejects unknown keys, non-numbers, NaN and out-of-range values.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), SettingError> {
        let info = SETTINGS
            .iter()
            .find(|i| i.name == key)
            .ok_or_else(|| SettingError::UnknownKey(key.to_string()))?;
        let bad = |reason: String| SettingError::BadValue {
            key: key.to_string(),
            value: value.to_string(),
            reason,
        };
        let parsed: f32 = value
            .trim()
            .parse()
            .map_err(|_| bad("not a number".to_string()))?;
        if !(info.min..=info.max).contains(&parsed) {
            return Err(bad(format!("must be in {}..={}", info.min, info.max)));
        }
        *(info.field)(self) = parsed;
        Ok(())
    }

    /// Applies `key=value`.
    pub fn apply_assignment(&mut self, assignment: &str) -> Result<(), SettingError> {
        let (key, value) = assignment
            .split_once('=')
            .ok_or_else(|| SettingError::Malformed(assignment.to_string()))?;
        self.set(key.trim(), value)
    }

    /// Every setting by name with its effective value (for reports).
    pub fn to_map(&self) -> BTreeMap<&'static str, f32> {
        let mut copy = self.clone();
        SETTINGS
            .iter()
            .map(|info| (info.name, *(info.field)(&mut copy)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_by_name() {
        let mut s = Settings::default();
        s.apply_assignment("exposure=2.5").expect("valid");
        assert_eq!(s.exposure, 2.5);
        s.apply_assignment(" fov = 90 ").expect("spaces are fine");
        assert_eq!(s.fov_degrees, 90.0);
    }

    #[test]
    fn bad_input_is_named_and_lists_keys() {
        let mut s = Settings::default();
        let err = s.apply_assignment("exposur=2").unwrap_err();
        assert_eq!(err, SettingError::UnknownKey("exposur".into()));
        let text = err.to_string();
        assert!(
            text.contains("exposur") && text.contains("walk_speed"),
            "{text}"
        );
        for bad in [
            "exposure=NaN",
            "exposure=-1",
            "exposure=abc",
            "exposure=inf",
        ] {
            let err = s.apply_assignment(bad).unwrap_err();
            assert!(matches!(err, SettingError::BadValue { .. }), "{bad}: {err}");
        }
        assert!(matches!(
            s.apply_assignment("exposure"),
            Err(SettingError::Malformed(_))
        ));
        assert_eq!(s, Settings::default(), "rejected values change nothing");
    }

    #[test]
    fn map_lists_every_setting() {
        let map = Settings::default().to_map();
        assert_eq!(map.len(), SETTINGS.len());
        assert_eq!(map["exposure"], 1.0);
    }
}
