//! Scene descriptions: what to spawn, validated before anything is spawned.
//!
//! The built-in scenes are made in code here; a RON scene file format follows.

mod builtin;
mod capture;
pub mod file;
mod respawn;
pub mod save;

use bevy_ecs::prelude::*;
use glam::{Vec3, Vec4};
use serde::{Deserialize, Serialize};

pub use capture::{
    SceneOrder, SceneOrigin, capture_scene, capture_scene_in_order, next_scene_order,
};
pub use respawn::respawn_scene;

pub use builtin::{
    FLOOR_MATERIAL, LIGHTS_DEFAULT, LIGHTS_MAX, STRESS_DEFAULT_CUBES, default_scene, lights_scene,
    stress_scene,
};

use crate::game::{
    Hitbox, Light, LightKind, MaterialDesc, MaterialId, Materials, Mesh, Shape, Transform,
};

/// One entity to spawn: every part optional except its transform.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EntityDesc {
    /// Where it is and how big.
    pub transform: Transform,
    /// Drawn with this mesh and material, if both are set.
    pub shape: Option<Shape>,
    /// Index into [`SceneDesc::materials`].
    pub material: Option<u32>,
    /// Collision box.
    pub hitbox: Option<Hitbox>,
    /// Light it emits.
    pub light: Option<Light>,
    /// Its mesh blocks light (off: [`crate::game::NotShadowCaster`]).
    pub casts_shadow: bool,
    /// Its light casts shadows (off: [`crate::game::ShadowlessLight`]).
    pub light_shadows: bool,
}

impl EntityDesc {
    /// A mesh of `material` at `at`, `size` big, casting shadows, without a hitbox.
    pub fn mesh(shape: Shape, material: u32, at: Vec3, size: Vec3) -> Self {
        Self {
            transform: Transform::from_translation(at).with_scale(size),
            shape: Some(shape),
            material: Some(material),
            hitbox: None,
            light: None,
            casts_shadow: true,
            light_shadows: true,
        }
    }

    /// A light at `at` with its shadows on, and nothing else.
    pub fn lamp(light: Light, at: Vec3) -> Self {
        Self {
            transform: Transform::from_translation(at),
            shape: None,
            material: None,
            hitbox: None,
            light: Some(light),
            casts_shadow: true,
            light_shadows: true,
        }
    }
}

/// A whole scene: materials, entities and where the player starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneDesc {
    /// Materials entities refer to by index.
    pub materials: Vec<MaterialDesc>,
    /// Everything in the world.
    pub entities: Vec<EntityDesc>,
    /// The player's feet at start.
    pub spawn: Vec3,
    /// The player's initial yaw, radians (0 looks down −Z).
    pub spawn_yaw: f32,
    /// The player's initial pitch, radians (positive looks up; clamped short of ±90°).
    pub spawn_pitch: f32,
}

impl SceneDesc {
    /// Checks every value a scene can get wrong; the error names the entity and field.
    pub fn validate(&self) -> Result<(), String> {
        if !self.spawn.is_finite() || !self.spawn_yaw.is_finite() || !self.spawn_pitch.is_finite() {
            return Err("player spawn is not finite".into());
        }
        check_reach("player spawn", self.spawn)?;
        for (i, m) in self.materials.iter().enumerate() {
            if !(m.shininess > 0.0 && m.shininess.is_finite()) {
                return Err(format!(
                    "material {i} ('{}'): shininess must be > 0",
                    m.name
                ));
            }
            validate_material(m).map_err(|msg| format!("material {i} ('{}'): {msg}", m.name))?;
        }
        for (i, e) in self.entities.iter().enumerate() {
            validate_entity(e, self.materials.len()).map_err(|msg| format!("entity {i}: {msg}"))?;
        }
        Ok(())
    }
}

/// How far from the origin a scene may place or size anything, m (100 km): f32
/// positions are 7.8 mm apart there, and the physics is tested out to it.
pub const MAX_REACH: f32 = 1.0e5;

/// Rejects a position or size beyond [`MAX_REACH`] on any axis; `what` names it.
fn check_reach(what: &str, v: Vec3) -> Result<(), String> {
    if v.abs().max_element() > MAX_REACH {
        Err(format!(
            "{what} {v} is beyond the {} km a scene may reach (f32 precision)",
            MAX_REACH / 1000.0
        ))
    } else {
        Ok(())
    }
}

/// The most parallax depth a material may ask for, in texture repeats (0.02–0.08 looks
/// right; a whole repeat is already far past what a height map can show).
pub const MAX_PARALLAX_DEPTH: f32 = 1.0;

/// Checks a material's colours, tile size and parallax depth; the error names the field.
fn validate_material(m: &MaterialDesc) -> Result<(), String> {
    for (field, colour) in [
        ("base_color", m.base_color),
        ("specular", m.specular.extend(0.0)),
        ("emissive", m.emissive.extend(0.0)),
    ] {
        check_colour(field, colour)?;
    }
    if m.base_color.w > 1.0 {
        return Err(format!(
            "base_color alpha {} must be in 0..=1",
            m.base_color.w
        ));
    }
    if let Some(t) = m.tile_size
        && !(t.is_finite() && t > 0.0)
    {
        return Err(format!("tile_size {t} must be finite and > 0 (or None)"));
    }
    if !(0.0..=MAX_PARALLAX_DEPTH).contains(&m.parallax_depth) {
        return Err(format!(
            "parallax_depth {} must be in 0..={MAX_PARALLAX_DEPTH}",
            m.parallax_depth
        ));
    }
    Ok(())
}

/// Rejects a colour with a NaN, infinite or negative component (HDR values above 1
/// are fine); `field` names it.
fn check_colour(field: &str, colour: Vec4) -> Result<(), String> {
    if !colour.is_finite() {
        Err(format!("{field} {colour} is not finite"))
    } else if colour.min_element() < 0.0 {
        Err(format!("{field} {colour} has a negative component"))
    } else {
        Ok(())
    }
}

/// Checks one entity of a scene with `materials` materials; the error names the field.
fn validate_entity(e: &EntityDesc, materials: usize) -> Result<(), String> {
    let t = &e.transform;
    if !t.translation.is_finite() || !t.rotation.is_finite() {
        return Err("transform is not finite".into());
    }
    if !(t.scale.is_finite() && t.scale.min_element() > 0.0) {
        return Err(format!("scale {} must be finite and > 0", t.scale));
    }
    check_reach("position", t.translation)?;
    check_reach("scale", t.scale)?;
    if let Some(Shape::Sphere { subdivisions }) = e.shape
        && subdivisions > crate::mesh::MAX_SPHERE_SUBDIVISIONS
    {
        // Rejected, not clamped: the file would not show what it asks for.
        return Err(format!(
            "sphere subdivisions {subdivisions} is more than the maximum of {}",
            crate::mesh::MAX_SPHERE_SUBDIVISIONS
        ));
    }
    if let Some(m) = e.material
        && m as usize >= materials
    {
        return Err(format!("material {m} does not exist ({materials} defined)"));
    }
    if let Some(h) = &e.hitbox {
        if !(h.scale.is_finite() && h.scale.min_element() > 0.0) {
            return Err(format!("hitbox scale {} must be finite and > 0", h.scale));
        }
        check_reach("hitbox size (scale × hitbox scale)", t.scale * h.scale)?;
    }
    if let Some(light) = &e.light {
        validate_light(light)?;
        if let LightKind::Spot { outer_angle, .. } = light.kind
            && e.light_shadows
            && outer_angle > crate::game::MAX_SHADOWED_SPOT_ANGLE
        {
            return Err(format!(
                "spot outer angle {:.1}° is wider than the {:.0}° a spot light that casts \
                 shadows may have (its shadow map would not hold the cone): narrow it or \
                 set its shadows to false",
                outer_angle.to_degrees(),
                crate::game::MAX_SHADOWED_SPOT_ANGLE.to_degrees()
            ));
        }
    }
    Ok(())
}

fn validate_light(light: &Light) -> Result<(), String> {
    let c = &light.colors;
    for (field, colour) in [
        ("ambient", c.ambient),
        ("diffuse", c.diffuse),
        ("specular", c.specular),
    ] {
        check_colour(&format!("light {field}"), colour.extend(0.0))?;
    }
    let check_att = |a: &crate::game::Attenuation| {
        let terms = [a.constant, a.linear, a.quadratic];
        if terms.iter().any(|x| !x.is_finite() || *x < 0.0) {
            Err("attenuation terms must be finite and ≥ 0".to_string())
        } else if terms.iter().all(|x| *x == 0.0) {
            Err("attenuation terms are all zero".to_string())
        } else {
            Ok(())
        }
    };
    match &light.kind {
        LightKind::Directional { direction } => check_direction(*direction),
        LightKind::Point { attenuation, range } => {
            check_att(attenuation)?;
            check_range(*range)
        }
        LightKind::Spot {
            direction,
            attenuation,
            inner_angle,
            outer_angle,
            range,
        } => {
            check_direction(*direction)?;
            check_att(attenuation)?;
            check_range(*range)?;
            let half_pi = std::f32::consts::FRAC_PI_2;
            if !(0.0..half_pi).contains(inner_angle) || !(0.0..half_pi).contains(outer_angle) {
                return Err("spot angles must be in [0, 90°)".into());
            }
            if outer_angle < inner_angle {
                return Err(format!(
                    "spot outer angle {outer_angle} is smaller than inner angle {inner_angle}"
                ));
            }
            Ok(())
        }
    }
}

/// A given range must be a finite distance > 0 (leave it out to have it derived).
fn check_range(range: Option<f32>) -> Result<(), String> {
    match range {
        Some(r) if !(r.is_finite() && r > 0.0) => Err(format!(
            "light range {r} must be a finite number of metres > 0 (leave `range` out to \
             derive it from the attenuation and colours)"
        )),
        _ => Ok(()),
    }
}

fn check_direction(d: Vec3) -> Result<(), String> {
    if d.is_finite() && d.length_squared() > 1e-12 {
        Ok(())
    } else {
        Err(format!("light direction {d} must be finite and non-zero"))
    }
}

/// The folder textures and scenes are read from: `$VIDDA_ASSETS`, else `./assets` if it
/// exists, else the `assets` folder of the source tree this binary was built from.
pub fn assets_dir() -> std::path::PathBuf {
    if let Some(dir) = std::env::var_os("VIDDA_ASSETS") {
        return dir.into();
    }
    let local = std::path::PathBuf::from("assets");
    if local.is_dir() {
        return local;
    }
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// Picks a built-in scene by name: `default`, `stress` or `stress:N` (N cubes),
/// `lights` or `lights:N` (N point lights over a floor).
pub fn builtin_scene(name: &str) -> Result<SceneDesc, String> {
    match name.split_once(':') {
        None if name == "default" => {
            // The file on disk, so edits to it show; the compiled-in copy without one.
            let path = assets_dir().join("scenes/default.ron");
            if path.is_file() {
                file::load_scene(&path, &assets_dir())
            } else {
                Ok(default_scene())
            }
        }
        None if name == "stress" => Ok(stress_scene(STRESS_DEFAULT_CUBES)),
        Some(("stress", n)) => {
            let n: usize = n
                .parse()
                .map_err(|_| format!("scene 'stress:{n}': '{n}' is not a cube count"))?;
            if n > 1_000_000 {
                return Err(format!("scene 'stress:{n}': at most 1000000 cubes"));
            }
            Ok(stress_scene(n))
        }
        None if name == "lights" => Ok(lights_scene(LIGHTS_DEFAULT)),
        Some(("lights", n)) => {
            let n: usize = n
                .parse()
                .map_err(|_| format!("scene 'lights:{n}': '{n}' is not a light count"))?;
            if n > LIGHTS_MAX {
                return Err(format!("scene 'lights:{n}': at most {LIGHTS_MAX} lights"));
            }
            Ok(lights_scene(n))
        }
        _ if name.ends_with(".ron") || std::path::Path::new(name).is_file() => {
            file::load_scene(std::path::Path::new(name), &assets_dir())
        }
        _ => Err(format!(
            "unknown scene '{name}': not a .ron file, nor a built-in scene (default, \
             stress, stress:N, lights, lights:N)"
        )),
    }
}

/// The file [`builtin_scene`] reads for `name`, if it reads one (live reload
/// watches it): the default scene's file, or a `.ron` file.
pub fn scene_file(name: &str) -> Option<std::path::PathBuf> {
    let path = match name {
        "default" => assets_dir().join("scenes/default.ron"),
        _ if name.ends_with(".ron") => std::path::PathBuf::from(name),
        _ => return None,
    };
    path.is_file().then_some(path)
}

/// Marks an entity [`spawn_scene`] spawned: a reload ([`respawn_scene`]) replaces
/// these and leaves entities other code spawned alone.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneEntity;

/// Validates `desc` and spawns it into `world`, every entity (the player too) marked
/// [`SceneEntity`]; nothing is spawned if it is invalid.
pub fn spawn_scene(world: &mut World, desc: &SceneDesc) -> Result<(), String> {
    desc.validate()?;
    spawn_entities(world, desc);
    world.spawn((
        crate::game::player_bundle(desc.spawn, desc.spawn_yaw, desc.spawn_pitch),
        SceneEntity,
    ));
    Ok(())
}

/// Spawns `desc`'s materials and entities (not the player) into `world`, each marked
/// [`SceneEntity`] with its [`SceneOrder`], and records the [`SceneOrigin`].
fn spawn_entities(world: &mut World, desc: &SceneDesc) {
    let first = {
        let mut materials = world.resource_mut::<Materials>();
        let first = materials.len() as u32;
        for m in &desc.materials {
            materials.add(m.clone());
        }
        first
    };
    world.insert_resource(SceneOrigin {
        spawn: desc.spawn,
        spawn_yaw: desc.spawn_yaw,
        spawn_pitch: desc.spawn_pitch,
        materials: first..first + desc.materials.len() as u32,
    });
    for (i, e) in desc.entities.iter().enumerate() {
        let mut entity = world.spawn((e.transform, SceneEntity, SceneOrder(i as u32)));
        if let (Some(shape), Some(material)) = (e.shape, e.material) {
            entity.insert((
                Mesh(shape),
                crate::game::Material(MaterialId(first + material)),
            ));
        }
        if let Some(hitbox) = e.hitbox {
            entity.insert(hitbox);
        }
        if let Some(light) = e.light {
            entity.insert(light);
            if !e.light_shadows {
                entity.insert(crate::game::ShadowlessLight);
            }
        }
        if !e.casts_shadow {
            entity.insert(crate::game::NotShadowCaster);
        }
    }
}

#[cfg(test)]
mod tests;
