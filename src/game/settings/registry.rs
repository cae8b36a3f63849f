//! The settings registry: every setting's name, kind, range and doc, how its field is
//! reached, and the errors setting one by name can give.

use std::fmt;

use super::{SETTINGS, Settings};

/// What kind of value a setting holds, and how to reach its field.
#[derive(Clone, Copy)]
pub enum SettingKind {
    /// A number in `min..=max`.
    Number {
        /// Smallest valid value.
        min: f32,
        /// Largest valid value.
        max: f32,
        /// The field.
        field: fn(&mut Settings) -> &mut f32,
        /// Only powers of two are valid (a texture size): the panel's slider steps
        /// through them and a value between two is rounded to the nearer.
        powers_of_two: bool,
    },
    /// On or off (`true`/`false`, `on`/`off`, `1`/`0`).
    Toggle {
        /// The field.
        field: fn(&mut Settings) -> &mut bool,
    },
    /// One of a list of names.
    Choice {
        /// The valid names, in menu order.
        names: &'static [&'static str],
        /// The index of the current one.
        get: fn(&Settings) -> usize,
        /// Selects by index (always < `names.len()`).
        set: fn(&mut Settings, usize),
    },
}

/// One named setting: what it does and its valid values.
pub struct SettingInfo {
    /// The name used by `--set`.
    pub name: &'static str,
    /// What it does, for error messages and `--help`.
    pub doc: &'static str,
    /// The panel section it is listed in ("Image", "Clouds", …).
    pub group: &'static str,
    /// Its kind and range.
    pub kind: SettingKind,
}

/// A setting's effective value, as reports show it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum SettingValue {
    /// A number.
    Number(f32),
    /// A toggle.
    Toggle(bool),
    /// A choice, by name.
    Choice(&'static str),
}

impl fmt::Display for SettingValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Number(v) => write!(f, "{v}"),
            Self::Toggle(v) => write!(f, "{v}"),
            Self::Choice(v) => f.write_str(v),
        }
    }
}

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
            Self::UnknownKey(k) => {
                write!(f, "unknown setting '{}'", crate::suggest::shown_name(k))?;
                let names = super::SETTINGS.iter().map(|i| i.name);
                match crate::suggest::closest_name(k, names) {
                    Some(near) => write!(f, "; did you mean '{near}'?"),
                    None => Ok(()),
                }
            }
            Self::BadValue { key, value, reason } => {
                write!(f, "bad value '{value}' for setting '{key}': {reason}")
            }
        }?;
        write!(f, "\nvalid settings:")?;
        for info in SETTINGS {
            let range = info.range_text();
            write!(f, "\n  {:<18} {} ({range})", info.name, info.doc)?;
        }
        Ok(())
    }
}

impl std::error::Error for SettingError {}
