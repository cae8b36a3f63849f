use glam::Vec3;

use super::*;
use crate::game::{Game, Settings};
use crate::scene::{SceneDesc, capture_scene, default_scene, next_scene_order, spawn_scene};

fn spawned() -> (Game, SceneDesc) {
    let scene = default_scene();
    let mut game = Game::new(Settings::default());
    spawn_scene(&mut game.world, &scene).expect("the default scene");
    (game, scene)
}

/// Changes the entity at `order` with `edit`, applies and records it.
fn edit(
    world: &mut World,
    history: &mut History,
    order: u32,
    merge: Option<u64>,
    edit: impl FnOnce(&mut EntityParts),
) {
    let order = SceneOrder(order);
    let before = EntityParts::read(world, order).expect("an entity there");
    let mut after = before.clone();
    edit(&mut after);
    set(world, order, Some(&after));
    history.record(order, (Some(before), Some(after)), merge);
}

fn moved(by: Vec3) -> impl FnOnce(&mut EntityParts) {
    move |p: &mut EntityParts| p.transform.translation += by
}

#[test]
fn undo_puts_the_world_back_exactly_and_redo_repeats_it() {
    let (mut game, scene) = spawned();
    let mut history = History::default();
    let world = &mut game.world;
    edit(world, &mut history, 2, None, moved(Vec3::X));
    edit(world, &mut history, 5, None, |p| {
        p.casts_shadow = false;
        p.hitbox = None;
    });
    let edited = capture_scene(world);
    assert_ne!(edited, scene);
    assert!(history.undo(world) && history.undo(world));
    assert!(!history.undo(world), "nothing left to undo");
    assert_eq!(capture_scene(world), scene, "every component as spawned");
    assert!(history.redo(world) && history.redo(world));
    assert!(!history.redo(world));
    assert_eq!(capture_scene(world), edited);
}

#[test]
fn a_drag_is_one_step_and_a_new_edit_forks_the_history() {
    let (mut game, scene) = spawned();
    let mut history = History::default();
    let world = &mut game.world;
    for _ in 0..30 {
        edit(
            world,
            &mut history,
            3,
            Some(7),
            moved(Vec3::new(0.0, 0.0, 0.1)),
        );
    }
    history.seal();
    assert_eq!(history.depth(), (1, 0), "thirty drag steps, one undo step");
    edit(world, &mut history, 3, Some(7), moved(Vec3::Y));
    assert_eq!(history.depth(), (2, 0), "a sealed drag is not joined");
    history.undo(world);
    history.undo(world);
    assert_eq!(capture_scene(world), scene);
    history.redo(world);
    edit(world, &mut history, 4, None, moved(Vec3::X));
    assert_eq!(history.depth(), (2, 0), "the undone step is gone");
}

#[test]
fn a_delete_and_an_add_undo_with_their_place_in_the_file() {
    let (mut game, scene) = spawned();
    let mut history = History::default();
    let world = &mut game.world;
    let gone = SceneOrder(4);
    let parts = EntityParts::read(world, gone);
    set(world, gone, None);
    history.record(gone, (parts, None), None);
    let added = next_scene_order(world);
    let lamp = EntityParts::read(world, SceneOrder(1)).expect("an entity");
    set(world, added, Some(&lamp));
    history.record(added, (None, Some(lamp)), None);
    let edited = capture_scene(world);
    assert_eq!(edited.entities.len(), scene.entities.len());
    history.undo(world);
    history.undo(world);
    assert_eq!(
        capture_scene(world),
        scene,
        "the deleted entity back in its place"
    );
    history.redo(world);
    history.redo(world);
    assert_eq!(capture_scene(world), edited);
}
