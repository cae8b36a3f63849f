//! The RON scene file: named materials, entities referring to them by name, the player
//! spawn and the sun. Angles are in degrees; see `docs/scene-format.md`.

mod errors;

use std::collections::HashMap;
use std::path::Path;

use glam::{EulerRot, Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::{EntityDesc, SceneDesc};
use crate::game::{
    Attenuation, Hitbox, Light, LightColors, LightKind, MaterialDesc, Shape, Transform,
};
use errors::describe;

/// Where the player starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpawnFile {
    /// Feet position, metres.
    pub position: Vec3,
    /// Heading, degrees (0 looks down −Z, positive turns left).
    #[serde(default)]
    pub yaw: f32,
    /// Pitch, degrees (positive looks up).
    #[serde(default)]
    pub pitch: f32,
}

/// The sun: a directional light.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SunFile {
    /// Direction the sunlight travels (need not be normalized).
    pub direction: Vec3,
    /// Its colours.
    pub colors: LightColors,
    /// Whether it casts shadows (default true).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub shadows: bool,
}

/// A light in the file; cone angles in degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum LightFile {
    /// Radiates in all directions from the entity.
    Point {
        /// Distance fall-off.
        attenuation: Attenuation,
        /// Where the light is windowed to zero, metres; left out, it is derived.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        range: Option<f32>,
        /// Colours.
        colors: LightColors,
        /// Whether it casts shadows (default true).
        #[serde(default = "yes", skip_serializing_if = "is_true")]
        shadows: bool,
    },
    /// A cone from the entity.
    Spot {
        /// Where the cone points.
        direction: Vec3,
        /// Distance fall-off.
        attenuation: Attenuation,
        /// Half-angle of the fully lit core, degrees.
        inner: f32,
        /// Half-angle where the light reaches zero, degrees.
        outer: f32,
        /// Where the light is windowed to zero, metres; left out, it is derived.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        range: Option<f32>,
        /// Colours.
        colors: LightColors,
        /// Whether it casts shadows (default true).
        #[serde(default = "yes", skip_serializing_if = "is_true")]
        shadows: bool,
    },
    /// Infinitely far away (more suns).
    Directional {
        /// Direction the light travels.
        direction: Vec3,
        /// Colours.
        colors: LightColors,
        /// Whether it casts shadows (default true).
        #[serde(default = "yes", skip_serializing_if = "is_true")]
        shadows: bool,
    },
}

fn yes() -> bool {
    true
}

fn is_true(v: &bool) -> bool {
    *v
}

fn one() -> Vec3 {
    Vec3::ONE
}

fn zero() -> Vec3 {
    Vec3::ZERO
}

fn is_zero(v: &Vec3) -> bool {
    *v == Vec3::ZERO
}

fn is_one(v: &Vec3) -> bool {
    *v == Vec3::ONE
}

/// One entity of the file: everything optional but its position.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntityFile {
    /// Named for error messages.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Mesh kind and parameters.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<Shape>,
    /// Material name (required with a mesh).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// Centre, metres.
    pub position: Vec3,
    /// Euler angles in degrees, applied as yaw (Y), then pitch (X), then roll (Z).
    #[serde(default = "zero", skip_serializing_if = "is_zero")]
    pub rotation: Vec3,
    /// Size, metres (meshes are unit-sized); every axis > 0.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub scale: Vec3,
    /// Collision box relative to the object.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hitbox: Option<Hitbox>,
    /// Light it emits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light: Option<LightFile>,
    /// Whether its mesh casts a shadow (default true).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub casts_shadow: bool,
}

/// A whole scene file. Every struct in it rejects fields it does not know, so a typo
/// (`colour:`, `sacle:`) is an error rather than a silently ignored line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Materials, referred to by `name`.
    pub materials: Vec<MaterialDesc>,
    /// Where the player starts.
    pub spawn: SpawnFile,
    /// The sun, if the scene has one.
    #[serde(default)]
    pub sun: Option<SunFile>,
    /// Everything else.
    pub entities: Vec<EntityFile>,
}

impl SceneFile {
    /// Parses RON text (a leading BOM allowed); `origin` names the file in errors ("file:line:column: problem").
    /// An unknown field or variant is an error that suggests the closest valid name.
    pub fn parse(text: &str, origin: &str) -> Result<Self, String> {
        // Some editors start UTF-8 files with a byte-order mark; RON has no use for it.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        ron::from_str(text).map_err(|e| {
            format!(
                "{origin}:{}:{}: {}",
                e.span.start.line,
                e.span.start.col,
                describe(&e.code)
            )
        })
    }

    /// Writes RON text that [`SceneFile::parse`] reads back to an equal value.
    pub fn to_ron(&self) -> Result<String, String> {
        let config = ron::ser::PrettyConfig::new().struct_names(false);
        ron::ser::to_string_pretty(self, config).map_err(|e| format!("cannot write scene: {e}"))
    }

    /// Resolves names and degrees into a validated [`SceneDesc`]; `assets` is where
    /// texture paths are checked to exist. Errors name the entity or material.
    pub fn to_desc(&self, assets: &Path) -> Result<SceneDesc, String> {
        let desc = self.resolve()?;
        for m in &self.materials {
            check_textures_exist(m, assets)?;
        }
        Ok(desc)
    }

    /// Like [`SceneFile::to_desc`] without checking that texture files exist. Texture
    /// paths must still be relative and stay inside the assets folder.
    pub fn resolve(&self) -> Result<SceneDesc, String> {
        let mut index = HashMap::new();
        for (i, m) in self.materials.iter().enumerate() {
            if index.insert(m.name.as_str(), i as u32).is_some() {
                return Err(format!("material '{}' is defined twice", m.name));
            }
            check_texture_paths(m)?;
        }
        let mut entities = Vec::with_capacity(self.entities.len() + 1);
        if let Some(sun) = &self.sun {
            let sun = light_entity(
                Vec3::ZERO,
                LightKind::Directional {
                    direction: sun.direction,
                },
                sun.colors,
                sun.shadows,
            );
            // Checked here so the error names the sun, not entity 0 of the description.
            super::validate_entity(&sun, self.materials.len())
                .map_err(|msg| format!("sun: {msg}"))?;
            entities.push(sun);
        }
        for (i, e) in self.entities.iter().enumerate() {
            let who = match &e.name {
                Some(name) => format!("entity {i} ('{name}')"),
                None => format!("entity {i}"),
            };
            // Checked here, not only by `desc.validate()` below, so the error names the
            // file's entity: the sun shifts every index in the description by one.
            let desc = entity_desc(e, &index)
                .and_then(|d| super::validate_entity(&d, self.materials.len()).map(|()| d))
                .map_err(|msg| format!("{who}: {msg}"))?;
            entities.push(desc);
        }
        let desc = SceneDesc {
            materials: self.materials.clone(),
            entities,
            spawn: self.spawn.position,
            spawn_yaw: self.spawn.yaw.to_radians(),
            spawn_pitch: self.spawn.pitch.to_radians(),
        };
        desc.validate()?;
        Ok(desc)
    }
}

/// The texture paths a material names.
fn texture_paths(m: &MaterialDesc) -> impl Iterator<Item = &String> {
    m.maps.slots().filter_map(|(_, path)| path)
}

/// Rejects texture paths that are absolute or climb out of the assets folder: a scene
/// someone else wrote must not read arbitrary files. (Materials built in code may name
/// any file; this rule is the file format's.)
fn check_texture_paths(m: &MaterialDesc) -> Result<(), String> {
    for path in texture_paths(m) {
        if let Some(problem) = texture_path_problem(path) {
            return Err(format!(
                "material '{}': texture '{path}' {problem}; texture paths are relative \
                 to the assets folder and stay inside it",
                m.name
            ));
        }
    }
    Ok(())
}

/// What is wrong with `path` as a scene file's texture path, if anything. Both `/` and
/// `\` count as separators and drive or scheme prefixes (`C:`, `file:`) as absolute on
/// every platform, so a scene is judged the same wherever it is opened.
fn texture_path_problem(path: &str) -> Option<&'static str> {
    let mut parts = path.split(['/', '\\']);
    let first = parts.clone().next().unwrap_or_default();
    if path.is_empty() {
        Some("is empty")
    } else if first.is_empty() || first.contains(':') || Path::new(path).is_absolute() {
        Some("is an absolute path")
    } else if parts.any(|part| part == "..") {
        Some("climbs out of the assets folder")
    } else {
        None
    }
}

fn check_textures_exist(m: &MaterialDesc, assets: &Path) -> Result<(), String> {
    for path in texture_paths(m) {
        if !assets.join(path).is_file() {
            return Err(format!(
                "material '{}': unknown texture '{path}' (no such file under {})",
                m.name,
                assets.display()
            ));
        }
    }
    Ok(())
}

fn light_entity(at: Vec3, kind: LightKind, colors: LightColors, shadows: bool) -> EntityDesc {
    EntityDesc {
        casts_shadow: true,
        light_shadows: shadows,
        transform: Transform::from_translation(at),
        shape: None,
        material: None,
        hitbox: None,
        light: Some(Light { kind, colors }),
    }
}

fn entity_desc(e: &EntityFile, materials: &HashMap<&str, u32>) -> Result<EntityDesc, String> {
    let r = e.rotation;
    let rotation = Quat::from_euler(
        EulerRot::YXZ,
        r.y.to_radians(),
        r.x.to_radians(),
        r.z.to_radians(),
    );
    let material = match (&e.mesh, &e.material) {
        (_, Some(name)) => Some(
            *materials
                .get(name.as_str())
                .ok_or_else(|| format!("unknown material '{name}'"))?,
        ),
        (Some(_), None) => return Err("a mesh needs a material".into()),
        (None, None) => None,
    };
    let light = e.light.as_ref().map(|l| match *l {
        LightFile::Point {
            attenuation,
            range,
            colors,
            ..
        } => Light {
            kind: LightKind::Point { attenuation, range },
            colors,
        },
        LightFile::Directional {
            direction, colors, ..
        } => Light {
            kind: LightKind::Directional { direction },
            colors,
        },
        LightFile::Spot {
            direction,
            attenuation,
            inner,
            outer,
            range,
            colors,
            ..
        } => Light {
            kind: LightKind::Spot {
                direction,
                attenuation,
                inner_angle: inner.to_radians(),
                outer_angle: outer.to_radians(),
                range,
            },
            colors,
        },
    });
    let light_shadows = match e.light {
        Some(
            LightFile::Point { shadows, .. }
            | LightFile::Spot { shadows, .. }
            | LightFile::Directional { shadows, .. },
        ) => shadows,
        None => true,
    };
    Ok(EntityDesc {
        casts_shadow: e.casts_shadow,
        light_shadows,
        transform: Transform {
            translation: e.position,
            rotation,
            scale: e.scale,
        },
        shape: e.mesh,
        material,
        hitbox: e.hitbox,
        light,
    })
}

/// Loads and validates a scene file; nothing is returned half-loaded.
pub fn load_scene(path: &Path, assets: &Path) -> Result<SceneDesc, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read scene {}: {e}", path.display()))?;
    SceneFile::parse(&text, &path.display().to_string())?
        .to_desc(assets)
        .map_err(|e| format!("{}: {e}", path.display()))
}

impl SceneFile {
    /// The file form of a scene (for saving): the first directional light without a
    /// mesh becomes the sun; rotations become degrees; materials are named by index
    /// when two share a name.
    pub fn from_desc(desc: &SceneDesc) -> Self {
        let mut sun = None;
        let mut entities = Vec::new();
        for e in &desc.entities {
            if let (
                None,
                None,
                Some(Light {
                    kind: LightKind::Directional { direction },
                    colors,
                }),
            ) = (&e.shape, &sun, &e.light)
            {
                sun = Some(SunFile {
                    direction: *direction,
                    colors: *colors,
                    shadows: e.light_shadows,
                });
                continue;
            }
            entities.push(entity_file(e, &desc.materials));
        }
        Self {
            materials: desc.materials.clone(),
            spawn: SpawnFile {
                position: desc.spawn,
                yaw: desc.spawn_yaw.to_degrees(),
                pitch: desc.spawn_pitch.to_degrees(),
            },
            sun,
            entities,
        }
    }
}

/// One entity of a description in the file's form (named nothing).
pub(crate) fn entity_file(e: &EntityDesc, materials: &[MaterialDesc]) -> EntityFile {
    let (y, x, z) = e.transform.rotation.to_euler(EulerRot::YXZ);
    let light = e.light.map(|l| match l.kind {
        LightKind::Point { attenuation, range } => LightFile::Point {
            attenuation,
            range,
            colors: l.colors,
            shadows: e.light_shadows,
        },
        LightKind::Directional { direction } => LightFile::Directional {
            direction,
            colors: l.colors,
            shadows: e.light_shadows,
        },
        LightKind::Spot {
            direction,
            attenuation,
            inner_angle,
            outer_angle,
            range,
        } => LightFile::Spot {
            direction,
            attenuation,
            inner: inner_angle.to_degrees(),
            outer: outer_angle.to_degrees(),
            range,
            colors: l.colors,
            shadows: e.light_shadows,
        },
    });
    EntityFile {
        name: None,
        mesh: e.shape,
        material: e
            .material
            .and_then(|i| materials.get(i as usize))
            .map(|m| m.name.clone()),
        position: e.transform.translation,
        // Rounded to 1e-4° so a saved file reads 20.0, not 19.999998.
        rotation: (Vec3::new(x, y, z) * (180.0 / std::f32::consts::PI) * 1e4).round() / 1e4,
        scale: e.transform.scale,
        hitbox: e.hitbox,
        light,
        casts_shadow: e.casts_shadow,
    }
}

#[cfg(test)]
mod tests;
