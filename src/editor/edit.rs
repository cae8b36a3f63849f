//! The level editor's commands on a spawned scene: select, add, duplicate, delete and
//! change an entity, each recorded in the [`History`] so that undo and redo put the
//! world back; the selection follows undo and redo.

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::history::find;
use super::{EntityParts, History};
use crate::game::{
    Attenuation, Hitbox, Light, LightColors, LightKind, Look, Material, MaterialDesc, MaterialId,
    Materials, Mesh, Player, Selected, Shape, Transform,
};
use crate::scene::{SceneOrder, SceneOrigin, next_scene_order};

/// The entity the editor has selected, by its place in the scene.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Selection(pub Option<SceneOrder>);

/// What "add" puts in front of the player.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NewEntity {
    /// A solid 1 m cube.
    Cube,
    /// A solid 1 m sphere.
    Sphere,
    /// A point light.
    PointLight,
    /// A spot light pointing down.
    SpotLight,
}

/// Selects the scene entity at `order` (`None`: nothing), moving the [`Selected`]
/// marker to it.
pub fn select(world: &mut World, order: Option<SceneOrder>) {
    let marked: Vec<Entity> = world
        .query_filtered::<Entity, With<Selected>>()
        .iter(world)
        .collect();
    for entity in marked {
        world.entity_mut(entity).remove::<Selected>();
    }
    let entity = order.and_then(|o| find(world, o));
    if let Some(entity) = entity {
        world.entity_mut(entity).insert(Selected);
    }
    world.insert_resource(Selection(entity.and(order)));
}

/// The selected entity's place in the scene, if any.
pub fn selected(world: &World) -> Option<SceneOrder> {
    world.get_resource::<Selection>().and_then(|s| s.0)
}

/// Changes the parts of the entity at `order` with `change`, recorded as one step (or
/// joined to the last one with the same `merge` key: one drag, one slider); `false`
/// when there is no such entity or nothing changed.
pub fn change(
    world: &mut World,
    order: SceneOrder,
    merge: Option<u64>,
    change: impl FnOnce(&mut EntityParts),
) -> bool {
    let Some(before) = EntityParts::read(world, order) else {
        return false;
    };
    let mut after = before.clone();
    change(&mut after);
    if after == before {
        return false;
    }
    after.write(world, order);
    record(world, order, (Some(before), Some(after)), merge);
    true
}

/// Changes material `id` with `change`, recorded as [`change`] records entities;
/// `false` when there is no such material or nothing changed.
pub fn change_material(
    world: &mut World,
    id: MaterialId,
    merge: Option<u64>,
    change: impl FnOnce(&mut MaterialDesc),
) -> bool {
    let Some(before) = world
        .get_resource::<Materials>()
        .and_then(|m| m.get(id).cloned())
    else {
        return false;
    };
    let mut after = before.clone();
    change(&mut after);
    if after == before {
        return false;
    }
    if let Some(m) = world.resource_mut::<Materials>().get_mut(id) {
        *m = after.clone();
    }
    world
        .get_resource_or_init::<History>()
        .record_material(id, (before, after), merge);
    true
}

/// Deletes the selected entity; `false` when nothing is selected.
pub fn delete_selected(world: &mut World) -> bool {
    let Some(order) = selected(world) else {
        return false;
    };
    let Some(before) = EntityParts::read(world, order) else {
        return false;
    };
    if let Some(entity) = find(world, order) {
        world.despawn(entity);
    }
    record(world, order, (Some(before), None), None);
    select(world, None);
    true
}

/// Duplicates the selected entity in place and selects the copy.
pub fn duplicate_selected(world: &mut World) -> Option<SceneOrder> {
    let parts = EntityParts::read(world, selected(world)?)?;
    Some(spawn(world, parts))
}

/// Adds `what` at `at` and selects it.
pub fn add(world: &mut World, what: NewEntity, at: Vec3) -> SceneOrder {
    // The scene's first material: a new shape looks like the level it joins.
    let material = world
        .get_resource::<SceneOrigin>()
        .map_or(MaterialId(0), |o| MaterialId(o.materials.start));
    let solid = |shape: Shape| EntityParts {
        transform: Transform::from_translation(at),
        drawn: Some((Mesh(shape), Material(material))),
        hitbox: Some(Hitbox {
            scale: Vec3::ONE,
            solid: true,
        }),
        light: None,
        casts_shadow: true,
        light_shadows: true,
    };
    let lamp = |kind: LightKind| EntityParts {
        transform: Transform::from_translation(at),
        drawn: None,
        hitbox: None,
        light: Some(Light {
            kind,
            colors: LightColors {
                ambient: Vec3::ZERO,
                diffuse: Vec3::new(1.0, 0.9, 0.75),
                specular: Vec3::new(1.0, 0.9, 0.75),
            },
        }),
        casts_shadow: true,
        light_shadows: true,
    };
    let attenuation = Attenuation {
        constant: 1.0,
        linear: 0.09,
        quadratic: 0.032,
    };
    let parts = match what {
        NewEntity::Cube => solid(Shape::Cube),
        NewEntity::Sphere => solid(Shape::Sphere { subdivisions: 4 }),
        NewEntity::PointLight => lamp(LightKind::Point {
            attenuation,
            range: Some(8.0),
        }),
        NewEntity::SpotLight => lamp(spot_down(attenuation, Some(10.0))),
    };
    spawn(world, parts)
}

/// Where "add" puts `what`: 3 m ahead of the player on the ground (a shape) or 2 m
/// above it (a light); the origin without a player.
pub fn in_front_of_player(world: &mut World, what: NewEntity) -> Vec3 {
    let mut players = world.query_filtered::<(&Transform, &Look), With<Player>>();
    let Some((feet, look)) = players.iter(world).next() else {
        return Vec3::ZERO;
    };
    let lift = match what {
        NewEntity::Cube | NewEntity::Sphere => 0.5,
        NewEntity::PointLight | NewEntity::SpotLight => 2.5,
    };
    feet.translation + look.walk_axes().0 * 3.0 + Vec3::Y * lift
}

/// A new spot light's kind: a 20° core in a 30° cone pointing straight down.
pub fn spot_down(attenuation: Attenuation, range: Option<f32>) -> LightKind {
    LightKind::Spot {
        direction: Vec3::NEG_Y,
        attenuation,
        inner_angle: 20f32.to_radians(),
        outer_angle: 30f32.to_radians(),
        range,
    }
}

/// What a run of changes merged into one undo step is: one kind of change to one
/// entity or material.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Merge {
    /// Values dragged or typed in the inspector, for an entity.
    Inspector(SceneOrder),
    /// The entity dragged in the view.
    Drag(SceneOrder),
    /// A material's values in the inspector.
    Material(MaterialId),
}

impl Merge {
    /// The history's merge key.
    pub fn key(self) -> Option<u64> {
        let (kind, id) = match self {
            Merge::Inspector(o) => (1, o.0),
            Merge::Drag(o) => (2, o.0),
            Merge::Material(m) => (3, m.0),
        };
        Some(u64::from(id) | kind << 40)
    }
}

/// Undoes the last edit; `false` when there is none.
pub fn undo(world: &mut World) -> bool {
    world.init_resource::<History>();
    let done = world.resource_scope(|world, mut history: Mut<History>| history.undo(world));
    reselect(world);
    done
}

/// Redoes the last undone edit; `false` when there is none.
pub fn redo(world: &mut World) -> bool {
    world.init_resource::<History>();
    let done = world.resource_scope(|world, mut history: Mut<History>| history.redo(world));
    reselect(world);
    done
}

/// Ends the step edits with one merge key join (a drag let go).
pub fn seal(world: &mut World) {
    world.get_resource_or_init::<History>().seal();
}

/// Spawns `parts` as a new scene entity, recorded and selected.
fn spawn(world: &mut World, parts: EntityParts) -> SceneOrder {
    let order = next_scene_order(world);
    parts.write(world, order);
    record(world, order, (None, Some(parts)), None);
    select(world, Some(order));
    order
}

fn record(
    world: &mut World,
    order: SceneOrder,
    change: (Option<EntityParts>, Option<EntityParts>),
    merge: Option<u64>,
) {
    world
        .get_resource_or_init::<History>()
        .record(order, change, merge);
}

/// Marks the selection again after undo or redo respawned or removed it.
fn reselect(world: &mut World) {
    let order = selected(world);
    select(world, order);
}

#[cfg(test)]
mod tests;
