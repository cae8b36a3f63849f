//! Runtime settings: one resource, every field settable by name (`--set key=value`),
//! all written once in [`list`]'s list.

use std::collections::BTreeMap;

use bevy_ecs::prelude::*;

mod list;
mod registry;
mod table;
pub use list::*;
pub use registry::*;
pub use table::*;

/// Least thickness [`Settings::keep_cloud_layer`] leaves the cloud layer, m.
pub const MIN_CLOUD_THICKNESS: f32 = 1.0;

/// How many pixels share one cloud ray (the rest is upsampled with depth awareness).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CloudResolution {
    /// One ray per pixel.
    Full,
    /// One ray per 2×2 pixels.
    Half,
    /// One ray per 4×4 pixels.
    Quarter,
    /// One ray per 4×4 pixels each frame, a different pixel of the block every frame,
    /// the others reprojected from the last frames: full resolution when still.
    #[default]
    Temporal,
}

impl CloudResolution {
    /// Every choice, in menu order.
    pub const ALL: [CloudResolution; 4] = [Self::Full, Self::Half, Self::Quarter, Self::Temporal];

    /// Their names, as `--set cloud_resolution=` takes them.
    pub const NAMES: &[&str] = &["full", "half", "quarter", "temporal"];

    /// Pixels per ray along each axis.
    pub fn divisor(self) -> u32 {
        match self {
            Self::Full => 1,
            Self::Half => 2,
            Self::Quarter | Self::Temporal => 4,
        }
    }
}

/// Which lights a pixel loops over.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LightCulling {
    /// The lights listed for its cluster of the view (tiles × depth slices).
    #[default]
    Clustered,
    /// Every light (brute force; the reference the clusters are tested against).
    Off,
}

impl LightCulling {
    /// Every choice, in menu order.
    pub const ALL: [LightCulling; 2] = [Self::Clustered, Self::Off];

    /// Their names, as `--set light_culling=` takes them.
    pub const NAMES: &[&str] = &["clustered", "off"];
}

/// The tone curve that maps HDR light to the display's 0..1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Tonemapper {
    /// `1 − exp(−x)`, the seed's operator.
    #[default]
    Exponential,
    /// Narkowicz's fit of the ACES filmic curve.
    Aces,
    /// AgX (Sobotka), with Wrensch's polynomial fit; desaturates bright colours.
    Agx,
}

impl Tonemapper {
    /// Every curve, in the order menus list them.
    pub const ALL: [Tonemapper; 3] = [Self::Exponential, Self::Aces, Self::Agx];

    /// Their names, as `--set tonemapper=` takes them.
    pub const NAMES: &[&str] = &["exponential", "aces", "agx"];

    /// The name `--set tonemapper=` takes.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }
}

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
        match info.kind {
            SettingKind::Number {
                min,
                max,
                field,
                powers_of_two,
            } => {
                let parsed: f32 = value
                    .trim()
                    .parse()
                    .map_err(|_| bad("not a number".to_string()))?;
                if !(min..=max).contains(&parsed) {
                    return Err(bad(format!("must be in {min}..={max}")));
                }
                *field(self) = if powers_of_two {
                    nearest_power_of_two(parsed)
                } else {
                    parsed
                };
            }
            SettingKind::Toggle { field } => {
                *field(self) = match value.trim() {
                    "true" | "on" | "1" => true,
                    "false" | "off" | "0" => false,
                    _ => return Err(bad("must be true or false".to_string())),
                };
            }
            SettingKind::Choice { names, set, .. } => {
                let index = names
                    .iter()
                    .position(|n| *n == value.trim())
                    .ok_or_else(|| bad(format!("must be one of {}", names.join(", "))))?;
                set(self, index);
            }
        }
        Ok(())
    }

    /// Whether the cloud layer has a thickness: `cloud_bottom` below `cloud_top` (an
    /// empty layer draws no clouds at all, with no other sign of why); the error
    /// names both.
    pub fn check_cloud_layer(&self) -> Result<(), String> {
        if self.cloud_bottom < self.cloud_top {
            Ok(())
        } else {
            Err(format!(
                "cloud_bottom {} must be below cloud_top {}: the layer would be empty",
                self.cloud_bottom, self.cloud_top
            ))
        }
    }

    /// After `moved` (`cloud_bottom` or `cloud_top`) was dragged past the other end of
    /// the cloud layer, moves that end along, [`MIN_CLOUD_THICKNESS`] away, so the
    /// panel's sliders never leave the layer empty; any other name changes nothing.
    pub fn keep_cloud_layer(&mut self, moved: &str) {
        if self.check_cloud_layer().is_ok() {
            return;
        }
        match moved {
            "cloud_bottom" => self.cloud_top = self.cloud_bottom + MIN_CLOUD_THICKNESS,
            "cloud_top" => {
                self.cloud_bottom = (self.cloud_top - MIN_CLOUD_THICKNESS).max(0.0);
            }
            _ => {}
        }
    }

    /// Applies `key=value`.
    pub fn apply_assignment(&mut self, assignment: &str) -> Result<(), SettingError> {
        let (key, value) = assignment
            .split_once('=')
            .ok_or_else(|| SettingError::Malformed(assignment.to_string()))?;
        self.set(key.trim(), value)
    }

    /// Every setting by name with its effective value (for reports).
    pub fn to_map(&self) -> BTreeMap<&'static str, SettingValue> {
        let mut copy = self.clone();
        SETTINGS
            .iter()
            .map(|info| {
                let value = match info.kind {
                    SettingKind::Number { field, .. } => SettingValue::Number(*field(&mut copy)),
                    SettingKind::Toggle { field } => SettingValue::Toggle(*field(&mut copy)),
                    SettingKind::Choice { names, get, .. } => {
                        SettingValue::Choice(names[get(&copy).min(names.len() - 1)])
                    }
                };
                (info.name, value)
            })
            .collect()
    }

    /// The range of the number setting `name` (`None` for unknown or toggle settings).
    pub fn range_of(name: &str) -> Option<(f32, f32)> {
        SETTINGS
            .iter()
            .find(|i| i.name == name)
            .and_then(|i| match i.kind {
                SettingKind::Number { min, max, .. } => Some((min, max)),
                SettingKind::Toggle { .. } | SettingKind::Choice { .. } => None,
            })
    }
}

/// The power of two nearest `v` on a log scale (1400 → 1024, 1500 → 2048); at least 1.
pub fn nearest_power_of_two(v: f32) -> f32 {
    // NaN fails the comparison too.
    if v.is_nan() || v < 1.0 {
        return 1.0;
    }
    v.log2().round().exp2()
}

#[cfg(test)]
mod tests;
