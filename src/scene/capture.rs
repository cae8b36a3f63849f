//! The world as a scene description again — what saving a level writes: every entity
//! the scene spawned (and any added since) with its components as they are now, in
//! the order the scene listed them, and the scene's materials as they are now.

use std::ops::Range;

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::{EntityDesc, SceneDesc, SceneEntity};
use crate::game::{
    Hitbox, Light, Material, MaterialId, Materials, Mesh, NotShadowCaster, Player, ShadowlessLight,
    Transform,
};

/// What a spawned scene was made from that its entities do not hold: where the player
/// starts and which of [`Materials`] are the scene's own.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct SceneOrigin {
    /// The player's feet at start.
    pub spawn: Vec3,
    /// The player's initial yaw, radians.
    pub spawn_yaw: f32,
    /// The player's initial pitch, radians.
    pub spawn_pitch: f32,
    /// The scene's materials' ids, in the scene's order.
    pub materials: Range<u32>,
}

/// An entity's place in its scene's list, so a save keeps the file's order (entity
/// ids do not: a reload reuses freed ones in any order).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SceneOrder(pub u32);

/// The components of one scene entity, as the capture reads them.
type Parts<'a> = (
    &'a SceneOrder,
    &'a Transform,
    Option<&'a Mesh>,
    Option<&'a Material>,
    Option<&'a Hitbox>,
    Option<&'a Light>,
    Has<NotShadowCaster>,
    Has<ShadowlessLight>,
);

/// The scene in `world` as a description that spawns the same world: the scene's
/// entities (not the player) in [`SceneOrder`], the materials they use — the scene's
/// own first, in its order, then any other in the order first used — and the spawn
/// from [`SceneOrigin`] (the player's current spawn point without one).
pub fn capture_scene(world: &mut World) -> SceneDesc {
    capture_scene_in_order(world).0
}

/// [`capture_scene`] and the [`SceneOrder`] of each of its entities.
pub fn capture_scene_in_order(world: &mut World) -> (SceneDesc, Vec<SceneOrder>) {
    let origin = world.get_resource::<SceneOrigin>().cloned();
    let mut parts: Vec<_> = world
        .query_filtered::<Parts<'_>, (With<SceneEntity>, Without<Player>)>()
        .iter(world)
        .map(
            |(order, t, mesh, material, hitbox, light, no_cast, no_light_shadow)| {
                let drawn = mesh.zip(material).map(|(m, mat)| (m.0, mat.0));
                (
                    *order,
                    *t,
                    drawn,
                    hitbox.copied(),
                    light.copied(),
                    no_cast,
                    no_light_shadow,
                )
            },
        )
        .collect();
    parts.sort_by_key(|p| p.0);
    let materials = world.resource::<Materials>();
    let own = origin.as_ref().map_or(0..0, |o| o.materials.clone());
    let mut ids: Vec<MaterialId> = own.map(MaterialId).collect();
    for (_, _, drawn, ..) in &parts {
        if let Some((_, id)) = drawn
            && !ids.contains(id)
        {
            ids.push(*id);
        }
    }
    // An id with no material behind it cannot be written; its entity saves undrawn.
    ids.retain(|&id| materials.get(id).is_some());
    let index_of = |id: MaterialId| ids.iter().position(|&i| i == id).map(|i| i as u32);
    let entities = parts
        .iter()
        .map(
            |&(_, transform, drawn, hitbox, light, no_cast, no_light_shadow)| EntityDesc {
                transform,
                shape: drawn.filter(|d| index_of(d.1).is_some()).map(|d| d.0),
                material: drawn.and_then(|d| index_of(d.1)),
                hitbox,
                light,
                casts_shadow: !no_cast,
                light_shadows: !no_light_shadow,
            },
        )
        .collect();
    let orders = parts.iter().map(|p| p.0).collect();
    let materials = ids
        .iter()
        .filter_map(|&id| materials.get(id).cloned())
        .collect();
    let (spawn, spawn_yaw, spawn_pitch) = match origin {
        Some(o) => (o.spawn, o.spawn_yaw, o.spawn_pitch),
        None => {
            let mut players = world.query::<&Player>();
            let spawn = players.iter(world).next().map_or(Vec3::ZERO, |p| p.spawn);
            (spawn, 0.0, 0.0)
        }
    };
    let desc = SceneDesc {
        materials,
        entities,
        spawn,
        spawn_yaw,
        spawn_pitch,
    };
    (desc, orders)
}

/// The next free [`SceneOrder`]: where an entity added to the scene goes in its list.
pub fn next_scene_order(world: &mut World) -> SceneOrder {
    let last = world.query::<&SceneOrder>().iter(world).map(|o| o.0).max();
    SceneOrder(last.map_or(0, |l| l + 1))
}

#[cfg(test)]
mod tests;
