//! Player physics systems: jump control, the fixed-step move, triggers, interpolation.

use bevy_ecs::message::MessageRegistry;
use bevy_ecs::prelude::*;
use glam::{DVec3, Vec3};

use crate::game::components::{Body, Grounded, Look, Player, Transform, Velocity};
use crate::game::input::{Input, Key};
use crate::game::physics::aabb::Aabb;
use crate::game::physics::colliders::{Colliders, to_world};
use crate::game::physics::controller::{Obstacles, gather_and_push_out, ground_snap, step_move};
use crate::game::physics::narrow::overlaps_on_the_way;
use crate::game::settings::Settings;
use crate::game::systems::player::walk_direction;
use crate::game::time::FixedTime;

/// A body (the player) entered a trigger (a non-solid hitbox). Sent by a fixed step;
/// every `FixedUpdate` and `Update` reader sees it once (see `build_schedules`).
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub struct TriggerEntered {
    /// The trigger's entity.
    pub trigger: Entity,
    /// The entity that entered it.
    pub body: Entity,
}

/// A body left a trigger: moved out, or it or the trigger went. Read like
/// [`TriggerEntered`].
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub struct TriggerExited {
    /// The trigger's entity (despawned already, if its despawn is the exit).
    pub trigger: Entity,
    /// The entity that left it (despawned already, if its despawn is the exit).
    pub body: Entity,
}

/// Triggers a body overlapped after the last step, sorted.
#[derive(Component, Clone, Debug, Default, PartialEq)]
pub struct TriggerContacts(pub Vec<Entity>);

/// Turns WASD into horizontal velocity and Space into a jump, with coyote time and a
/// jump buffer (a press shortly before landing still jumps).
pub fn control_player(
    fixed: Res<FixedTime>,
    input: Res<Input>,
    settings: Res<Settings>,
    mut players: Query<(&Look, &mut Velocity, &mut Body, &Grounded), With<Player>>,
) {
    let dt = fixed.step as f32;
    for (look, mut velocity, mut body, grounded) in &mut players {
        let walk = walk_direction(&input, look) * settings.walk_speed;
        velocity.0.x = walk.x as f64;
        velocity.0.z = walk.z as f64;
        if input.fixed_just_pressed(Key::Space) {
            body.jump_pending = Some(settings.jump_buffer);
        }
        let Some(wait) = body.jump_pending else {
            continue;
        };
        if grounded.0 || body.since_grounded <= settings.coyote_time {
            velocity.0.y = settings.jump_speed as f64;
            body.jump_pending = None;
            // No second jump from the same coyote window.
            body.since_grounded = f32::INFINITY;
        } else {
            body.jump_pending = (wait - dt > 0.0).then_some(wait - dt);
        }
    }
}

/// Advances the player one fixed step: exact constant-acceleration motion
/// (`x += v·dt + ½·a·dt²`, `v += a·dt`), swept and slid through the solids, a snap
/// down onto ground up to `step_height` below (only when it stood on the ground and did
/// not start the step rising), then the ground probe, and a respawn below the kill
/// height.
///
/// The sweep between two steps follows the straight chord from one end to the other,
/// not the parabola: at 1 Hz a jump's chord passes up to about 1.2 m under its arc, so
/// a thin bar there is not hit (docs/physics.md says so too).
pub fn step_player(
    fixed: Res<FixedTime>,
    settings: Res<Settings>,
    mut colliders: ResMut<Colliders>,
    mut players: Query<(&Player, &mut Body, &mut Velocity, &mut Grounded)>,
) {
    let dt = fixed.step;
    let g = -settings.gravity as f64;
    for (player, mut body, mut velocity, mut grounded) in &mut players {
        if !velocity.0.is_finite() {
            log::warn!("player velocity {} is not finite; stopping it", velocity.0);
            velocity.0 = DVec3::ZERO;
        }
        body.previous = body.position;
        let v = velocity.0;
        let motion = DVec3::new(v.x * dt, v.y * dt + 0.5 * g * dt * dt, v.z * dt).as_vec3();
        velocity.0.y += g * dt;
        // Ledges are climbed (and ground snapped to) only from the ground, and not by a
        // step that starts rising: the velocity *before* gravity says so. After it, a
        // long step (1 Hz) of a jump already reads as falling and would snap it back.
        let step_height = if grounded.0 && v.y <= 0.0 {
            settings.step_height
        } else {
            0.0
        };
        let me = body.local_box();
        let (obstacles, push) =
            gather_and_push_out(&mut colliders, body.position, &me, motion, step_height);
        let push = push.unwrap_or(Vec3::ZERO);
        let mut offset = move_body(
            &obstacles,
            &mut body,
            &mut velocity,
            push,
            motion,
            step_height,
        );
        let mut here = me.translated(offset);
        let mut on_ground = velocity.0.y <= 0.0 && obstacles.ground_below(&here);
        // `step_height` is non-zero only for a grounded, non-rising player: walking
        // down a stair keeps it on the ground, a jump or a ledge higher than that does not.
        if !on_ground && let Some(drop) = ground_snap(&obstacles, &here, step_height) {
            offset.y -= drop;
            here = me.translated(offset);
            velocity.0.y = 0.0;
            on_ground = obstacles.ground_below(&here);
        }
        body.position += offset.as_dvec3();
        grounded.0 = on_ground;
        if grounded.0 {
            body.since_grounded = 0.0;
        } else {
            body.since_grounded += dt as f32;
        }
        if body.position.y < kill_plane(settings.kill_height, player.spawn.y) {
            respawn(player, &mut body, &mut velocity);
        }
    }
}

/// Applies `push`, the way out of a solid the body started in (warning once), then
/// moves it by `motion`; returns the offset and leaves the velocity clipped by what it hit.
fn move_body(
    obstacles: &Obstacles,
    body: &mut Body,
    velocity: &mut Velocity,
    push: Vec3,
    motion: Vec3,
    step_height: f32,
) -> Vec3 {
    let me = body.local_box();
    if push != Vec3::ZERO && !body.warned_inside {
        log::warn!(
            "player started a step inside a solid at {}; pushed out by {push}",
            body.position
        );
        body.warned_inside = true;
    }
    let start = me.translated(push);
    let mut clipped = velocity.0.as_vec3();
    let moved = step_move(obstacles, &start, motion, &mut clipped, step_height);
    if moved.hits > 0 {
        // Only a contact changes the velocity's direction; without one the f64 value
        // is kept as is.
        velocity.0 = clipped.as_dvec3();
    }
    push + moved.offset
}

/// Height below which the player respawns: `kill_height`, or, where the spawn is not
/// above it (a scene's spawn, or the setting raised in the panel), [`KILL_BELOW_SPAWN`]
/// below the spawn, so the player falls a while and respawns rather than respawning on
/// every step, frozen.
fn kill_plane(kill_height: f32, spawn_y: f32) -> f64 {
    let (kill, spawn) = (f64::from(kill_height), f64::from(spawn_y));
    if spawn > kill {
        kill
    } else {
        spawn - KILL_BELOW_SPAWN
    }
}

/// How far a player whose spawn is under the kill height falls before it respawns, m.
const KILL_BELOW_SPAWN: f64 = 10.0;

fn respawn(player: &Player, body: &mut Body, velocity: &mut Velocity) {
    let spawn = player.spawn.as_dvec3();
    log::info!("fell below the kill height; respawning at {spawn}");
    *body = Body::new(spawn);
    velocity.0 = DVec3::ZERO;
}

/// Emits [`TriggerEntered`] / [`TriggerExited`] when a body's box starts or stops
/// overlapping a non-solid hitbox. A trigger the box passed through during the step,
/// though it overlaps it at neither end, gets both: a thin one crossed at speed is not
/// missed. The motion is relative: the body's less the trigger's (a trigger that moved
/// across a standing player is entered and left too).
pub fn detect_triggers(
    mut colliders: ResMut<Colliders>,
    mut bodies: Query<(Entity, &Body, &mut TriggerContacts)>,
    mut entered: MessageWriter<TriggerEntered>,
    mut exited: MessageWriter<TriggerExited>,
) {
    for (body, state, mut contacts) in &mut bodies {
        let motion = (state.position - state.previous).as_vec3();
        let (now, crossed) = touched_triggers(&mut colliders, state, motion);
        let new = |e: &&Entity| contacts.0.binary_search(e).is_err();
        for &trigger in now.iter().filter(new) {
            entered.write(TriggerEntered { trigger, body });
        }
        // Crossed from outside to outside: in and out within the step.
        for &trigger in crossed.iter().filter(new) {
            entered.write(TriggerEntered { trigger, body });
            exited.write(TriggerExited { trigger, body });
        }
        for &trigger in contacts.0.iter().filter(|e| now.binary_search(e).is_err()) {
            exited.write(TriggerExited { trigger, body });
        }
        if contacts.0 != now {
            contacts.0 = now;
        }
    }
}

/// The triggers `body`'s box overlaps now, and those it passed through this step
/// without overlapping them at its end, each sorted. `motion` is the body's this step;
/// against a trigger that moved too, the sweep is the relative motion, in the trigger's
/// frame.
fn touched_triggers(
    colliders: &mut Colliders,
    body: &Body,
    motion: Vec3,
) -> (Vec<Entity>, Vec<Entity>) {
    let me = body.local_box();
    let (mut now, mut crossed) = (Vec::new(), Vec::new());
    let mut sort = |e: Entity, trigger: &Aabb, relative: Vec3| {
        if trigger.overlaps(&me) {
            now.push(e);
        } else if overlaps_on_the_way(&me.translated(-relative), relative, trigger) {
            crossed.push(e);
        }
    };
    // Moved triggers may have crossed the body from anywhere: each is tested by itself,
    // not found near the body's own path.
    let mut moved = colliders.moved_triggers(body.position);
    moved.sort_by_key(|m| m.0);
    for &(e, trigger, trigger_motion) in &moved {
        sort(e, &trigger, motion - trigger_motion);
    }
    let path = me.union(&me.translated(-motion));
    let region = to_world(&path, body.position).expanded(Vec3::splat(0.01));
    colliders.for_each_near(body.position, &region, |e, c| {
        if !c.solid && moved.binary_search_by_key(&e, |m| m.0).is_err() {
            sort(e, &c.aabb, motion);
        }
    });
    now.sort();
    crossed.sort();
    (now, crossed)
}

/// Observer: a body whose [`TriggerContacts`] go (it is despawned, or they are
/// removed) leaves every trigger it was inside: one [`TriggerExited`] each.
///
/// [`detect_triggers`] never sees such a body again, so without this its triggers
/// would stay entered for good.
pub fn exit_triggers_of_removed_body(
    removed: On<Remove<TriggerContacts>>,
    bodies: Query<&TriggerContacts>,
    mut exited: MessageWriter<TriggerExited>,
) {
    let Ok(contacts) = bodies.get(removed.entity) else {
        return;
    };
    for &trigger in &contacts.0 {
        exited.write(TriggerExited {
            trigger,
            body: removed.entity,
        });
    }
}

/// Adds the trigger messages and the observer that ends a removed body's contacts to
/// `world`.
pub fn init_triggers(world: &mut World) {
    // Registered, so `message_update_system` swaps them (see `build_schedules`).
    MessageRegistry::register_message::<TriggerEntered>(world);
    MessageRegistry::register_message::<TriggerExited>(world);
    world.add_observer(exit_triggers_of_removed_body);
}

/// Places the drawable transform between the last two fixed states, so motion is
/// smooth at any frame rate.
pub fn interpolate_player(fixed: Res<FixedTime>, mut players: Query<(&Body, &mut Transform)>) {
    let alpha = fixed.overstep_fraction() as f64;
    for (body, mut transform) in &mut players {
        let p: DVec3 = body.previous.lerp(body.position, alpha);
        transform.translation = p.as_vec3();
    }
}

#[cfg(test)]
mod tests;
