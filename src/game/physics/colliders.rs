//! The static collision world: every entity with a [`Hitbox`], kept in a broad phase.

use std::collections::HashMap;

use bevy_ecs::prelude::*;
use glam::{DVec3, Vec3};

use super::aabb::Aabb;
use super::broad::BroadPhase;
use crate::game::components::{Hitbox, Mesh, Transform};

/// Cell size of the broad phase, metres: a few player widths, near the size of a box.
pub const CELL_SIZE: f32 = 4.0;

/// A collider as the narrow phase sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collider {
    /// World box.
    pub aabb: Aabb,
    /// Blocks movement (true) or is a trigger (false).
    pub solid: bool,
}

/// All hitboxes, indexed for "what is near this region" queries.
#[derive(Resource)]
pub struct Colliders {
    broad: BroadPhase<Entity>,
    solid: HashMap<Entity, bool>,
    /// How far each trigger that moved at the last [`sync_colliders`] moved, m.
    moved: HashMap<Entity, Vec3>,
    scratch: Vec<Entity>,
}

impl Default for Colliders {
    fn default() -> Self {
        Self {
            broad: BroadPhase::new(CELL_SIZE),
            solid: HashMap::new(),
            moved: HashMap::new(),
            scratch: Vec::new(),
        }
    }
}

/// The world box of `hitbox` on an entity with `transform` and optional `mesh`: the
/// mesh's bounds, transformed (rotation gives the enclosing box), scaled about their
/// centre by the hitbox scale.
pub fn hitbox_aabb(transform: &Transform, hitbox: &Hitbox, mesh: Option<&Mesh>) -> Aabb {
    let (lo, hi) = mesh.map_or((Vec3::splat(-0.5), Vec3::splat(0.5)), |m| {
        m.0.local_bounds()
    });
    Aabb::from_local_bounds(
        lo,
        hi,
        transform.translation,
        transform.rotation,
        transform.scale,
    )
    .scaled_about_center(hitbox.scale)
}

impl Colliders {
    /// Adds or moves a collider.
    pub fn insert(&mut self, entity: Entity, collider: Collider) {
        self.broad.insert(entity, collider.aabb);
        self.solid.insert(entity, collider.solid);
    }

    /// Adds or moves each collider in order, as [`Colliders::insert`] would; into an
    /// empty set (a scene loading) in bulk, see [`BroadPhase::extend`].
    pub fn extend(&mut self, colliders: impl IntoIterator<Item = (Entity, Collider)>) {
        let solid = &mut self.solid;
        self.broad
            .extend(colliders.into_iter().map(|(entity, collider)| {
                solid.insert(entity, collider.solid);
                (entity, collider.aabb)
            }));
    }

    /// Removes a collider (no-op if absent).
    pub fn remove(&mut self, entity: Entity) {
        self.broad.remove(entity);
        self.solid.remove(&entity);
        self.moved.remove(&entity);
    }

    /// Every trigger that moved at the last [`sync_colliders`] (since the step before),
    /// as `(entity, collider, how far it moved)`, its box relative to `origin` as in
    /// [`Colliders::for_each_near`]; in no particular order.
    pub fn moved_triggers(&self, origin: DVec3) -> Vec<(Entity, Aabb, Vec3)> {
        let placed = |(&entity, &motion): (&Entity, &Vec3)| {
            let aabb = self.broad.get(entity)?;
            Some((entity, to_local(&aabb, origin), motion))
        };
        self.moved.iter().filter_map(placed).collect()
    }

    /// Number of colliders.
    pub fn len(&self) -> usize {
        self.solid.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.solid.is_empty()
    }

    /// Calls `f` with every collider touching `region` (world space, f64), its box
    /// translated so `origin` is at zero: sweeps then run in small, precise numbers
    /// even 100 km from the world origin.
    pub fn for_each_near(
        &mut self,
        origin: DVec3,
        region: &Aabb,
        mut f: impl FnMut(Entity, Collider),
    ) {
        let mut found = std::mem::take(&mut self.scratch);
        found.clear();
        self.broad.query(region, &mut found);
        for &entity in &found {
            let (Some(aabb), Some(&solid)) = (self.broad.get(entity), self.solid.get(&entity))
            else {
                continue;
            };
            f(
                entity,
                Collider {
                    aabb: to_local(&aabb, origin),
                    solid,
                },
            );
        }
        self.scratch = found;
    }
}

/// `aabb` relative to `origin`; the subtraction is done in f64 so nothing is lost.
pub fn to_local(aabb: &Aabb, origin: DVec3) -> Aabb {
    Aabb {
        min: (aabb.min.as_dvec3() - origin).as_vec3(),
        max: (aabb.max.as_dvec3() - origin).as_vec3(),
    }
}

/// The world box of `local`, a box relative to `origin` (the inverse of [`to_local`]);
/// the addition is done in f64 and rounded once.
pub fn to_world(local: &Aabb, origin: DVec3) -> Aabb {
    Aabb {
        min: (local.min.as_dvec3() + origin).as_vec3(),
        max: (local.max.as_dvec3() + origin).as_vec3(),
    }
}

/// Hitboxes whose box may have changed since the system last ran.
type ChangedHitboxes<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static Transform,
        &'static Hitbox,
        Option<&'static Mesh>,
    ),
    Or<(Changed<Transform>, Changed<Hitbox>, Changed<Mesh>)>,
>;

/// Keeps [`Colliders`] in step with hitboxes that were added, moved or resized; removed
/// ones are taken out at once by [`remove_collider`].
///
/// Change detection compares each component's change tick with this system's last run,
/// so a move made on a frame that runs no fixed step is still seen by the next step.
/// How far each trigger moved is kept for [`Colliders::moved_triggers`].
pub fn sync_colliders(mut colliders: ResMut<Colliders>, changed: ChangedHitboxes) {
    let colliders = &mut *colliders;
    colliders.moved.clear();
    for (entity, transform, hitbox, mesh) in &changed {
        let Some(old) = colliders.broad.get(entity).filter(|_| !hitbox.solid) else {
            continue;
        };
        // Centre to centre in f64: f32 positions far out would round the motion away.
        let centre = |b: &Aabb| (b.min.as_dvec3() + b.max.as_dvec3()) * 0.5;
        let motion = centre(&hitbox_aabb(transform, hitbox, mesh)) - centre(&old);
        if motion != DVec3::ZERO {
            colliders.moved.insert(entity, motion.as_vec3());
        }
    }
    colliders.extend(changed.iter().map(|(entity, transform, hitbox, mesh)| {
        let aabb = hitbox_aabb(transform, hitbox, mesh);
        let solid = hitbox.solid;
        (entity, Collider { aabb, solid })
    }));
}

/// Observer: takes a hitbox out of the broad phase the moment it is removed or its
/// entity despawned.
///
/// Not a `RemovedComponents` reader in [`sync_colliders`]: removal messages live only
/// two `World::clear_trackers` calls (one per frame), and at 144 fps with 64 Hz physics
/// two frames often pass without a fixed step, so such a reader would miss the removal
/// and leave a ghost collider that blocks and triggers for good.
pub fn remove_collider(removed: On<Remove<Hitbox>>, mut colliders: ResMut<Colliders>) {
    colliders.remove(removed.entity);
}

/// Observer: takes a hitbox out of the broad phase the moment its entity loses the
/// [`Transform`] that places it; inserting one again puts it back (at the next step).
///
/// An observer, as [`remove_collider`] is, and for the same reason.
pub fn remove_unplaced_collider(removed: On<Remove<Transform>>, mut colliders: ResMut<Colliders>) {
    colliders.remove(removed.entity);
}

/// Observer: a hitbox whose [`Mesh`] is removed is re-placed at the next step with the
/// box it would have had without one (the unit cube, as [`hitbox_aabb`] gives), not
/// left with the old mesh's bounds.
///
/// It marks the [`Hitbox`] changed rather than moving the collider now: while an entity
/// is despawned its removal observers run in no set order, and placing a collider here
/// could put back one that [`remove_collider`] had just taken out.
pub fn replace_meshless_collider(removed: On<Remove<Mesh>>, mut hitboxes: Query<&mut Hitbox>) {
    if let Ok(mut hitbox) = hitboxes.get_mut(removed.entity) {
        hitbox.set_changed();
    }
}

/// Adds [`Colliders`] and the observers that keep removals out of it to `world`.
pub fn init_colliders(world: &mut World) {
    world.init_resource::<Colliders>();
    world.add_observer(remove_collider);
    world.add_observer(remove_unplaced_collider);
    world.add_observer(replace_meshless_collider);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::Shape;

    #[test]
    fn hitbox_scale_is_about_the_centre_and_rotation_encloses() {
        let t = Transform::from_translation(Vec3::new(10.0, 1.0, 0.0))
            .with_scale(Vec3::new(2.0, 2.0, 2.0));
        let zone = Hitbox {
            scale: Vec3::splat(1.5),
            solid: false,
        };
        let aabb = hitbox_aabb(&t, &zone, Some(&Mesh(Shape::Cube)));
        assert!(
            (aabb.min - Vec3::new(8.5, -0.5, -1.5)).length() < 1e-5,
            "{aabb:?}"
        );
        assert!(
            (aabb.max - Vec3::new(11.5, 2.5, 1.5)).length() < 1e-5,
            "{aabb:?}"
        );
        let turned = t.with_rotation(glam::Quat::from_rotation_y(std::f32::consts::FRAC_PI_4));
        let solid = Hitbox {
            scale: Vec3::ONE,
            solid: true,
        };
        let aabb = hitbox_aabb(&turned, &solid, Some(&Mesh(Shape::Cube)));
        assert!(
            (aabb.size().x - 2.0 * std::f32::consts::SQRT_2).abs() < 1e-4,
            "{aabb:?}"
        );
    }

    #[test]
    fn to_world_undoes_to_local_far_from_the_origin() {
        let origin = DVec3::new(1e5, 2.0, -1e5);
        let local = Aabb::new(Vec3::new(-0.3, 0.0, -0.3), Vec3::new(0.3, 1.8, 0.3));
        let world = to_world(&local, origin);
        assert!((world.center().as_dvec3() - (origin + DVec3::Y * 0.9)).length() < 0.01);
        let back = to_local(&world, origin);
        assert!(
            (back.min - local.min).abs().max_element() < 0.01
                && (back.max - local.max).abs().max_element() < 0.01,
            "{back:?}"
        );
        assert_eq!(to_world(&local, DVec3::ZERO), local);
    }

    #[test]
    fn sync_follows_adds_moves_and_removals() {
        let mut world = World::default();
        init_colliders(&mut world);
        let mut schedule = Schedule::default();
        schedule.add_systems(sync_colliders);
        let solid = Hitbox {
            scale: Vec3::ONE,
            solid: true,
        };
        let e = world.spawn((Transform::default(), solid)).id();
        schedule.run(&mut world);
        assert_eq!(world.resource::<Colliders>().len(), 1);
        world.get_mut::<Transform>(e).unwrap().translation.x = 50.0;
        schedule.run(&mut world);
        let mut near = Vec::new();
        let region = Aabb::new(Vec3::new(49.0, -1.0, -1.0), Vec3::new(51.0, 1.0, 1.0));
        world
            .resource_mut::<Colliders>()
            .for_each_near(DVec3::ZERO, &region, |id, _| near.push(id));
        assert_eq!(near, vec![e], "found where it moved to");
        world.entity_mut(e).remove::<Hitbox>();
        schedule.run(&mut world);
        assert!(
            world.resource::<Colliders>().is_empty(),
            "removed hitboxes leave"
        );
    }

    #[test]
    fn a_hitbox_without_transform_leaves_and_one_without_mesh_loses_its_bounds() {
        let mut world = World::default();
        init_colliders(&mut world);
        let mut schedule = Schedule::default();
        schedule.add_systems(sync_colliders);
        let zone = Hitbox {
            scale: Vec3::ONE,
            solid: false,
        };
        let placed = world.spawn((Transform::default(), zone)).id();
        // A rectangle is flat: its hitbox is 0 deep in z.
        let flat = Transform::from_translation(Vec3::X * 10.0);
        let drawn = world.spawn((flat, zone, Mesh(Shape::Rectangle))).id();
        schedule.run(&mut world);
        assert_eq!(world.resource::<Colliders>().len(), 2);
        let depth = |world: &mut World| {
            let mut depth = None;
            let region = Aabb::new(Vec3::new(9.0, -1.0, -1.0), Vec3::new(11.0, 1.0, 1.0));
            let mut colliders = world.resource_mut::<Colliders>();
            colliders.for_each_near(DVec3::ZERO, &region, |_, c| depth = Some(c.aabb.size().z));
            depth
        };
        assert_eq!(depth(&mut world), Some(0.0), "the rectangle's bounds");

        world.entity_mut(placed).remove::<Transform>();
        world.entity_mut(drawn).remove::<Mesh>();
        schedule.run(&mut world);
        assert_eq!(
            world.resource::<Colliders>().len(),
            1,
            "a hitbox with nothing placing it is out of the broad phase"
        );
        assert_eq!(
            depth(&mut world),
            Some(1.0),
            "without its mesh the hitbox is the unit box, as if spawned without one"
        );
        world.entity_mut(placed).insert(Transform::default());
        world.entity_mut(drawn).insert(Mesh(Shape::Rectangle));
        schedule.run(&mut world);
        assert_eq!(
            world.resource::<Colliders>().len(),
            2,
            "placed again, back in"
        );
        assert_eq!(depth(&mut world), Some(0.0), "with the mesh's bounds again");
        world.despawn(drawn);
        assert_eq!(
            world.resource::<Colliders>().len(),
            1,
            "despawning a drawn hitbox (its mesh removed with it) leaves no ghost"
        );
        schedule.run(&mut world);
        assert_eq!(world.resource::<Colliders>().len(), 1);
    }
}
