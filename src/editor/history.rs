//! Edits of a spawned scene as undoable steps: each step records every changed
//! entity's parts before and after, by its [`SceneOrder`] (entity ids do not survive a
//! delete and its undo), so undo and redo put the world back exactly. A drag is many
//! changes merged into one step.

use bevy_ecs::prelude::*;

use crate::game::{
    Hitbox, Light, Material, MaterialDesc, MaterialId, Materials, Mesh, NotShadowCaster,
    ShadowlessLight, Transform,
};
use crate::scene::{SceneEntity, SceneOrder};

/// The parts of one scene entity an edit can change.
#[derive(Clone, Debug, PartialEq)]
pub struct EntityParts {
    /// Where it is and how big.
    pub transform: Transform,
    /// Its mesh and material, if drawn.
    pub drawn: Option<(Mesh, Material)>,
    /// Its collision box.
    pub hitbox: Option<Hitbox>,
    /// The light it emits.
    pub light: Option<Light>,
    /// Whether its mesh casts shadows.
    pub casts_shadow: bool,
    /// Whether its light casts shadows.
    pub light_shadows: bool,
}

impl EntityParts {
    /// The parts of the scene entity at `order` in `world`, if there is one.
    pub fn read(world: &mut World, order: SceneOrder) -> Option<Self> {
        let entity = find(world, order)?;
        let e = world.entity(entity);
        Some(Self {
            transform: *e.get::<Transform>()?,
            drawn: e.get::<Mesh>().copied().zip(e.get::<Material>().copied()),
            hitbox: e.get::<Hitbox>().copied(),
            light: e.get::<Light>().copied(),
            casts_shadow: !e.contains::<NotShadowCaster>(),
            light_shadows: !e.contains::<ShadowlessLight>(),
        })
    }

    /// Makes the entity at `order` hold exactly these parts (spawned if missing).
    pub fn write(&self, world: &mut World, order: SceneOrder) {
        let entity = find(world, order).unwrap_or_else(|| world.spawn((SceneEntity, order)).id());
        let mut e = world.entity_mut(entity);
        e.insert(self.transform);
        match self.drawn {
            Some(drawn) => e.insert(drawn),
            None => e.remove::<(Mesh, Material)>(),
        };
        match self.hitbox {
            Some(hitbox) => e.insert(hitbox),
            None => e.remove::<Hitbox>(),
        };
        match self.light {
            Some(light) => e.insert(light),
            None => e.remove::<Light>(),
        };
        if self.casts_shadow {
            e.remove::<NotShadowCaster>();
        } else {
            e.insert(NotShadowCaster);
        }
        if self.light_shadows {
            e.remove::<ShadowlessLight>();
        } else {
            e.insert(ShadowlessLight);
        }
    }
}

/// The scene entity with `order`, if any.
pub(super) fn find(world: &mut World, order: SceneOrder) -> Option<Entity> {
    world
        .query_filtered::<(Entity, &SceneOrder), With<SceneEntity>>()
        .iter(world)
        .find(|(_, o)| **o == order)
        .map(|(e, _)| e)
}

/// One entity's parts before and after (`None`: it did not exist, or no longer does).
#[derive(Clone, Debug, PartialEq)]
struct Change {
    order: SceneOrder,
    before: Option<EntityParts>,
    after: Option<EntityParts>,
}

/// Puts `parts` at `order`, or despawns the entity there for `None`.
fn set(world: &mut World, order: SceneOrder, parts: Option<&EntityParts>) {
    match parts {
        Some(parts) => parts.write(world, order),
        None => {
            if let Some(entity) = find(world, order) {
                world.despawn(entity);
            }
        }
    }
}

/// One material's description before and after.
#[derive(Clone, Debug, PartialEq)]
struct MaterialChange {
    id: MaterialId,
    before: MaterialDesc,
    after: MaterialDesc,
}

/// Puts `desc` as material `id`, if it exists.
fn set_material(world: &mut World, id: MaterialId, desc: &MaterialDesc) {
    if let Some(mut materials) = world.get_resource_mut::<Materials>()
        && let Some(m) = materials.get_mut(id)
    {
        *m = desc.clone();
    }
}

/// One undoable step: the changes of one or more entities and materials.
#[derive(Clone, Debug, Default, PartialEq)]
struct Step {
    changes: Vec<Change>,
    materials: Vec<MaterialChange>,
    /// Edits with the same key in a row join this step (one drag, one slider).
    merge: Option<u64>,
}

/// The undo and redo stacks of a scene's edits.
#[derive(Resource, Debug, Default)]
pub struct History {
    done: Vec<Step>,
    undone: Vec<Step>,
}

impl History {
    /// Records that the entity at `order` went from `before` to `after` (either `None`
    /// for a spawn or a delete), already applied to the world. An edit with the
    /// `merge` key of the last step joins it, keeping that step's first `before`; any
    /// other edit starts a step. Redo is cleared: a new edit forks the history.
    pub fn record(
        &mut self,
        order: SceneOrder,
        (before, after): (Option<EntityParts>, Option<EntityParts>),
        merge: Option<u64>,
    ) {
        self.undone.clear();
        if let Some(last) = self.done.last_mut()
            && merge.is_some()
            && last.merge == merge
        {
            match last.changes.iter_mut().find(|c| c.order == order) {
                Some(change) => change.after = after,
                None => last.changes.push(Change {
                    order,
                    before,
                    after,
                }),
            }
            return;
        }
        self.done.push(Step {
            changes: vec![Change {
                order,
                before,
                after,
            }],
            materials: Vec::new(),
            merge,
        });
    }

    /// Records that material `id` went from `before` to `after`, already applied; merged
    /// and forking as [`History::record`].
    pub fn record_material(
        &mut self,
        id: MaterialId,
        (before, after): (MaterialDesc, MaterialDesc),
        merge: Option<u64>,
    ) {
        self.undone.clear();
        if let Some(last) = self.done.last_mut()
            && merge.is_some()
            && last.merge == merge
        {
            match last.materials.iter_mut().find(|c| c.id == id) {
                Some(change) => change.after = after,
                None => last.materials.push(MaterialChange { id, before, after }),
            }
            return;
        }
        self.done.push(Step {
            changes: Vec::new(),
            materials: vec![MaterialChange { id, before, after }],
            merge,
        });
    }

    /// Ends merging: the next edit starts a step even with the same key (a second
    /// drag of the same entity is its own step).
    pub fn seal(&mut self) {
        if let Some(last) = self.done.last_mut() {
            last.merge = None;
        }
    }

    /// Undoes the last step; `false` when there is none.
    pub fn undo(&mut self, world: &mut World) -> bool {
        let Some(step) = self.done.pop() else {
            return false;
        };
        for change in step.changes.iter().rev() {
            set(world, change.order, change.before.as_ref());
        }
        for change in step.materials.iter().rev() {
            set_material(world, change.id, &change.before);
        }
        self.undone.push(Step {
            merge: None,
            ..step
        });
        true
    }

    /// Redoes the last undone step; `false` when there is none.
    pub fn redo(&mut self, world: &mut World) -> bool {
        let Some(step) = self.undone.pop() else {
            return false;
        };
        for change in &step.changes {
            set(world, change.order, change.after.as_ref());
        }
        for change in &step.materials {
            set_material(world, change.id, &change.after);
        }
        self.done.push(step);
        true
    }

    /// Steps that can be undone and redone.
    pub fn depth(&self) -> (usize, usize) {
        (self.done.len(), self.undone.len())
    }
}

#[cfg(test)]
mod tests;
