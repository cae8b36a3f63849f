//! What one editor edit costs in a big level: a drag step of one cube of
//! `stress:10000` (the edit, recorded for undo, then the frame whose fixed steps see it
//! through the broad phase's incremental update), against the same step when the
//! colliders are rebuilt from every hitbox, as an editor without incremental updates
//! would; and a click's pick over the whole level.

use std::time::Instant;

use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::Serialize;

use crate::bench::harness::{Harness, Spread};
use crate::editor::{Picker, Ray, edit};
use crate::game::physics::colliders::{Collider, Colliders, hitbox_aabb};
use crate::game::{Game, Hitbox, Mesh, Settings, Transform};
use crate::scene::{SceneOrder, spawn_scene, stress_scene};

/// Per-edit costs, microseconds, over blocks.
#[derive(Clone, Debug, Serialize)]
pub struct EditReport {
    /// Cubes in the level.
    pub cubes: usize,
    /// Colliders in the broad phase.
    pub colliders: usize,
    /// A drag step with the incremental update (what ships), µs.
    pub incremental_us: Spread,
    /// The same step with every collider rebuilt, µs.
    pub rebuild_us: Spread,
    /// Incremental over rebuild, per block.
    pub ratio: Spread,
    /// A click's pick over the level, µs.
    pub pick_us: Spread,
}

/// Measures a drag across `cubes` cubes: `blocks` blocks of 20 steps each way.
pub fn measure_edits(cubes: usize, blocks: usize) -> EditReport {
    let mut game = Game::new(Settings::default());
    if spawn_scene(&mut game.world, &stress_scene(cubes)).is_err() {
        return EditReport::empty(cubes);
    }
    game.start();
    game.frame(1.0 / 60.0);
    let order = SceneOrder(stress_scene(cubes).entities.len() as u32 / 2);
    let colliders = game.world.resource::<Colliders>().len();
    let harness = Harness { warmup: 1, blocks };
    let mut step = 0u64;
    let times = harness.run_plain(2, |k| {
        let t = Instant::now();
        for _ in 0..20 {
            step += 1;
            let dx = if step % 40 < 20 { 0.05 } else { -0.05 };
            edit::change(&mut game.world, order, Some(1), |p| {
                p.transform.translation.x += dx
            });
            if k == 1 {
                rebuild(&mut game.world);
            }
            game.frame(1.0 / 60.0);
        }
        t.elapsed().as_secs_f64() * 1e6 / 20.0
    });
    let mut picker = Picker::default();
    let ray = Ray {
        origin: Vec3::new(0.0, 1.7, 6.0),
        direction: Vec3::new(0.0, -0.2, -1.0).normalize(),
    };
    let picks = harness.run_plain(1, |_| {
        let t = Instant::now();
        std::hint::black_box(picker.pick(&mut game.world, ray));
        t.elapsed().as_secs_f64() * 1e6
    });
    EditReport {
        cubes,
        colliders,
        incremental_us: times.spread(0),
        rebuild_us: times.spread(1),
        ratio: times.ratio(0, 1),
        pick_us: picks.spread(0),
    }
}

/// Every collider anew from the hitboxes.
fn rebuild(world: &mut World) {
    let mut all = world.query::<(Entity, &Transform, &Hitbox, Option<&Mesh>)>();
    let boxes: Vec<(Entity, Collider)> = all
        .iter(world)
        .map(|(e, t, h, m)| {
            let aabb = hitbox_aabb(t, h, m);
            (
                e,
                Collider {
                    aabb,
                    solid: h.solid,
                },
            )
        })
        .collect();
    let mut colliders = Colliders::default();
    colliders.extend(boxes);
    world.insert_resource(colliders);
}

impl EditReport {
    fn empty(cubes: usize) -> Self {
        let none = Spread::of(&[]);
        Self {
            cubes,
            colliders: 0,
            incremental_us: none,
            rebuild_us: none,
            ratio: none,
            pick_us: none,
        }
    }
}

/// The edits' lines under the physics tables.
pub fn print_edits(r: &EditReport) {
    println!(
        "Editing stress:{} ({} colliders): a drag step {} µs with the incremental broad \
         phase, {} µs rebuilding it ({} per block); a click's pick {} µs",
        r.cubes,
        r.colliders,
        r.incremental_us.text(0),
        r.rebuild_us.text(0),
        r.ratio.times(3),
        r.pick_us.text(0),
    );
    println!(
        "  (one thread of this machine's CPU, wall time per step: the edit with its undo \
         record, then one 1/60 s frame of the game; median and range over blocks taken \
         in turns)"
    );
}
