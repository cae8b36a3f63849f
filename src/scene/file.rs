//! The RON scene file: named materials, entities referring to them by name, the player
//! spawn and the sun. Angles are in degrees; see `docs/scene-format.md`.

use std::collections::HashMap;
use std::path::Path;

use glam::{EulerRot, Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::{EntityDesc, SceneDesc};
use crate::game::{
    Attenuation, Hitbox, Light, LightColors, LightKind, MaterialDesc, Shape, Transform,
};

/// Where the player starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
pub struct SunFile {
    /// Direction the sunlight travels (need not be normalized).
    pub direction: Vec3,
    /// Its colours.
    pub colors: LightColors,
}

/// A light in the file; cone angles in degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LightFile {
    /// Radiates in all directions from the entity.
    Point {
        /// Distance fall-off.
        attenuation: Attenuation,
        /// Colours.
        colors: LightColors,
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
        /// Colours.
        colors: LightColors,
    },
    /// Infinitely far away (more suns).
    Directional {
        /// Direction the light travels.
        direction: Vec3,
        /// Colours.
        colors: LightColors,
    },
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
}

/// A whole scene file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    /// Parses RON text; `origin` names the file in errors ("file:line:column: problem").
    pub fn parse(text: &str, origin: &str) -> Result<Self, String> {
        ron::from_str(text).map_err(|e| {
            format!(
                "{origin}:{}:{}: {}",
                e.span.start.line, e.span.start.col, e.code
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
        for m in &self.materials {
            check_textures(m, assets)?;
        }
        self.resolve()
    }

    /// Like [`SceneFile::to_desc`] without checking that texture files exist (a missing
    /// one then shows as the checker).
    pub fn resolve(&self) -> Result<SceneDesc, String> {
        let mut index = HashMap::new();
        for (i, m) in self.materials.iter().enumerate() {
            if index.insert(m.name.as_str(), i as u32).is_some() {
                return Err(format!("material '{}' is defined twice", m.name));
            }
        }
        let mut entities = Vec::with_capacity(self.entities.len() + 1);
        if let Some(sun) = &self.sun {
            entities.push(light_entity(
                Vec3::ZERO,
                LightKind::Directional {
                    direction: sun.direction,
                },
                sun.colors,
            ));
        }
        for (i, e) in self.entities.iter().enumerate() {
            let who = match &e.name {
                Some(name) => format!("entity {i} ('{name}')"),
                None => format!("entity {i}"),
            };
            entities.push(entity_desc(e, &index).map_err(|msg| format!("{who}: {msg}"))?);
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

fn check_textures(m: &MaterialDesc, assets: &Path) -> Result<(), String> {
    let maps = [
        &m.maps.diffuse,
        &m.maps.specular,
        &m.maps.normal,
        &m.maps.height,
        &m.maps.ao,
    ];
    for path in maps.into_iter().flatten() {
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

fn light_entity(at: Vec3, kind: LightKind, colors: LightColors) -> EntityDesc {
    EntityDesc {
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
            colors,
        } => Light {
            kind: LightKind::Point { attenuation },
            colors,
        },
        LightFile::Directional { direction, colors } => Light {
            kind: LightKind::Directional { direction },
            colors,
        },
        LightFile::Spot {
            direction,
            attenuation,
            inner,
            outer,
            colors,
        } => Light {
            kind: LightKind::Spot {
                direction,
                attenuation,
                inner_angle: inner.to_radians(),
                outer_angle: outer.to_radians(),
            },
            colors,
        },
    });
    Ok(EntityDesc {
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

fn entity_file(e: &EntityDesc, materials: &[MaterialDesc]) -> EntityFile {
    let (y, x, z) = e.transform.rotation.to_euler(EulerRot::YXZ);
    let light = e.light.map(|l| match l.kind {
        LightKind::Point { attenuation } => LightFile::Point {
            attenuation,
            colors: l.colors,
        },
        LightKind::Directional { direction } => LightFile::Directional {
            direction,
            colors: l.colors,
        },
        LightKind::Spot {
            direction,
            attenuation,
            inner_angle,
            outer_angle,
        } => LightFile::Spot {
            direction,
            attenuation,
            inner: inner_angle.to_degrees(),
            outer: outer_angle.to_degrees(),
            colors: l.colors,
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{assets_dir, default_scene};

    /// The example in docs/scene-format.md, extracted from the Markdown.
    fn documented_example() -> String {
        let doc = include_str!("../../docs/scene-format.md");
        let start = doc.find("```ron\n").expect("an example") + 7;
        let end = start + doc[start..].find("```").expect("closed");
        doc[start..end].to_string()
    }

    fn load(text: &str) -> Result<SceneDesc, String> {
        SceneFile::parse(text, "test.ron")?.to_desc(&assets_dir())
    }

    /// The documented example with `from` replaced by `to` (which must occur).
    fn variant(from: &str, to: &str) -> String {
        let text = documented_example();
        assert!(text.contains(from), "the example has '{from}'");
        text.replacen(from, to, 1)
    }

    #[test]
    fn documented_example_loads() {
        let scene = load(&documented_example()).expect("the documented example is valid");
        assert_eq!(scene.materials.len(), 2);
        assert_eq!(scene.entities.len(), 6, "the sun and five entities");
        let spot = scene.entities.iter().find_map(|e| match e.light?.kind {
            LightKind::Spot { inner_angle, .. } => Some(inner_angle),
            _ => None,
        });
        assert!(
            (spot.unwrap() - 14f32.to_radians()).abs() < 1e-6,
            "degrees in the file"
        );
        assert!((scene.spawn_pitch - (-5f32).to_radians()).abs() < 1e-6);
    }

    #[test]
    fn syntax_errors_name_file_line_and_column() {
        let broken = variant("shininess: 96.0,", "shininess: 96.0,,");
        let err = load(&broken).unwrap_err();
        let line = broken.lines().position(|l| l.contains(",,")).unwrap() + 1;
        assert!(err.starts_with(&format!("test.ron:{line}:")), "{err}");
        let err = load(&variant("scale: (2.0, 2.0, 2.0)", "scale: (2.0, 2.0)")).unwrap_err();
        assert!(err.contains("test.ron:"), "{err}");
    }

    #[test]
    fn every_semantic_error_is_rejected_by_name() {
        let cases = [
            (
                variant("scale: (2.0, 2.0, 2.0)", "scale: (2.0, NaN, 2.0)"),
                "scale",
            ),
            (
                variant("scale: (2.0, 2.0, 2.0)", "scale: (2.0, 0.0, 2.0)"),
                "scale",
            ),
            (
                variant("scale: (2.0, 2.0, 2.0)", "scale: (2.0, -1.0, 2.0)"),
                "scale",
            ),
            (
                variant(r#"material: Some("red")"#, r#"material: Some("blue")"#),
                "unknown material 'blue'",
            ),
            (
                variant("textures/tiles/ao.png", "textures/tiles/nope.png"),
                "unknown texture 'textures/tiles/nope.png'",
            ),
            (variant("outer: 20.0", "outer: 10.0"), "outer angle"),
            (variant("linear: 0.09", "linear: -0.09"), "attenuation"),
            (
                variant(
                    "hitbox: Some((scale: (1.5, 1.0, 1.5)",
                    "hitbox: Some((scale: (0.0, 1.0, 1.5)",
                ),
                "hitbox",
            ),
            (
                variant(r#"name: "red","#, r#"name: "tiles","#),
                "defined twice",
            ),
            (
                variant(
                    "spawn: (position: (0.0, 0.0, 5.0), yaw: 0.0, pitch: -5.0),",
                    "",
                ),
                "spawn",
            ),
        ];
        for (text, needle) in cases {
            let err = load(&text).expect_err(needle);
            assert!(err.contains(needle), "'{err}' should mention '{needle}'");
        }
        let err = load(&variant(
            r#"material: Some("red")"#,
            r#"material: Some("blue")"#,
        ))
        .unwrap_err();
        assert!(err.contains("'ball'"), "names the entity: {err}");
    }

    #[test]
    fn default_scene_round_trips() {
        let text = include_str!("../../assets/scenes/default.ron");
        let file = SceneFile::parse(text, "default.ron").expect("parses");
        let saved = file.to_ron().expect("saves");
        assert_eq!(
            SceneFile::parse(&saved, "saved.ron").expect("re-parses"),
            file,
            "file round trip"
        );
        // Through the world description: load, save (from the description), load.
        let world = file.to_desc(&assets_dir()).expect("valid");
        let again = SceneFile::parse(&SceneFile::from_desc(&world).to_ron().unwrap(), "again.ron")
            .and_then(|f| f.to_desc(&assets_dir()))
            .expect("saved world loads");
        assert_eq!(again.materials, world.materials);
        assert_eq!(again.entities.len(), world.entities.len());
        for (a, b) in again.entities.iter().zip(&world.entities) {
            assert_eq!(
                (a.shape, a.material, a.hitbox, a.light),
                (b.shape, b.material, b.hitbox, b.light)
            );
            let (ta, tb) = (a.transform, b.transform);
            assert!(ta.translation == tb.translation && ta.scale == tb.scale);
            assert!(
                ta.rotation.dot(tb.rotation).abs() > 1.0 - 1e-6,
                "{ta:?} vs {tb:?}"
            );
        }
        assert_eq!(
            default_scene().entities.len(),
            world.entities.len(),
            "compiled-in copy"
        );
    }
}
