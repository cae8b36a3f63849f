use glam::Vec3;

use super::*;
use crate::editor::history::find;
use crate::game::{Game, Settings};
use crate::scene::{SceneEntity, capture_scene, default_scene, spawn_scene};

fn playing() -> Game {
    let mut game = Game::new(Settings::default());
    spawn_scene(&mut game.world, &default_scene()).expect("spawned");
    game
}

fn marked(world: &mut World) -> Vec<SceneOrder> {
    world
        .query_filtered::<&SceneOrder, With<Selected>>()
        .iter(world)
        .copied()
        .collect()
}

#[test]
fn the_marker_follows_the_selection_and_nothing_else_has_it() {
    let mut game = playing();
    let world = &mut game.world;
    select(world, Some(SceneOrder(3)));
    assert_eq!(
        (selected(world), marked(world)),
        (Some(SceneOrder(3)), vec![SceneOrder(3)])
    );
    select(world, Some(SceneOrder(5)));
    assert_eq!(marked(world), [SceneOrder(5)]);
    select(world, Some(SceneOrder(9999)));
    assert_eq!(
        (selected(world), marked(world)),
        (None, vec![]),
        "no such entity: nothing"
    );
}

#[test]
fn delete_duplicate_and_add_undo_to_the_scene_as_it_was() {
    let mut game = playing();
    let world = &mut game.world;
    let original = capture_scene(world);
    select(world, Some(SceneOrder(2)));
    let copy = duplicate_selected(world).expect("a copy");
    assert_eq!(selected(world), Some(copy), "the copy is selected");
    assert!(delete_selected(world));
    assert_eq!(selected(world), None);
    let lamp = add(world, NewEntity::PointLight, Vec3::new(0.0, 2.0, 0.0));
    add(world, NewEntity::Cube, Vec3::new(1.0, 0.5, 0.0));
    assert_eq!(
        capture_scene(world).entities.len(),
        original.entities.len() + 2
    );
    select(world, Some(lamp));
    for _ in 0..4 {
        assert!(undo(world));
    }
    assert!(!undo(world), "four steps, no more");
    assert_eq!(capture_scene(world), original);
    assert_eq!(
        selected(world),
        None,
        "the selected lamp is gone with its step"
    );
    for _ in 0..4 {
        assert!(redo(world));
    }
    assert_eq!(
        capture_scene(world).entities.len(),
        original.entities.len() + 2
    );
    assert!(find(world, lamp).is_some(), "the lamp is back");
    assert_eq!(marked(world), [], "a selection undone away stays cleared");
}

#[test]
fn a_drag_is_one_step_and_changes_that_make_nothing_new_are_none() {
    let mut game = playing();
    let world = &mut game.world;
    let original = capture_scene(world);
    let order = SceneOrder(6);
    for i in 1..=10 {
        let moved = change(world, order, Some(7), |p| {
            p.transform.translation.x += 0.1 * i as f32
        });
        assert!(moved);
    }
    seal(world);
    assert!(!change(world, order, None, |_| {}), "no change, no step");
    assert!(change(world, order, None, |p| p.hitbox = None));
    assert_eq!(
        world.resource::<History>().depth(),
        (2, 0),
        "the drag, then the hitbox"
    );
    undo(world);
    undo(world);
    assert_eq!(capture_scene(world), original);
    let placed = world
        .query_filtered::<&SceneOrder, With<SceneEntity>>()
        .iter(world)
        .count();
    assert_eq!(placed, original.entities.len(), "no entity left over");
}
