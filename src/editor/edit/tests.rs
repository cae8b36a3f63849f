use glam::Vec3;

use super::*;
use crate::editor::history::find;
use crate::game::{Game, Hitbox, Settings, Shape};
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

/// A floor and three boxes away from the player standing at the origin: a wall, a
/// step and a trigger zone.
fn arena() -> Game {
    use crate::scene::{EntityDesc, SceneDesc};
    let grey = crate::game::MaterialDesc::flat("grey", Vec3::splat(0.5));
    let solid = |at: Vec3, size: Vec3| {
        let mut e = EntityDesc::mesh(Shape::Cube, 0, at, size);
        e.hitbox = Some(Hitbox {
            scale: Vec3::ONE,
            solid: true,
        });
        e
    };
    let mut zone = solid(Vec3::new(10.0, 1.0, 0.0), Vec3::splat(2.0));
    zone.hitbox = zone.hitbox.map(|h| Hitbox { solid: false, ..h });
    let desc = SceneDesc {
        materials: vec![grey],
        entities: vec![
            solid(Vec3::new(0.0, -0.5, 0.0), Vec3::new(100.0, 1.0, 100.0)),
            solid(Vec3::new(5.0, 1.0, 0.0), Vec3::new(0.5, 2.0, 4.0)),
            solid(Vec3::new(-5.0, 0.25, 0.0), Vec3::new(2.0, 0.5, 2.0)),
            zone,
        ],
        spawn: Vec3::ZERO,
        spawn_yaw: 0.0,
        spawn_pitch: 0.0,
    };
    let mut game = Game::new(Settings::default());
    spawn_scene(&mut game.world, &desc).expect("spawned");
    game.start();
    for _ in 0..30 {
        game.frame(1.0 / 60.0);
    }
    game
}

fn feet(game: &mut Game) -> glam::DVec3 {
    game.player_state().expect("a player").0.position
}

fn move_to(game: &mut Game, order: u32, to: Vec3) {
    assert!(change(&mut game.world, SceneOrder(order), None, |p| p
        .transform
        .translation =
        to));
}

#[test]
fn a_wall_moved_into_the_player_pushes_them_out_at_the_next_step() {
    let mut game = arena();
    let start = feet(&mut game);
    // The 0.5 m wall dropped onto the player's spot, off centre: they end up beside it.
    move_to(&mut game, 1, Vec3::new(0.2, 1.0, 0.0));
    game.frame(1.0 / 60.0);
    let now = feet(&mut game);
    let (body_half, wall_half) = (0.3, 0.25);
    assert!(
        now.x <= 0.2 - wall_half - body_half + 1e-4,
        "pushed out of the wall to its near side: {now} (from {start})"
    );
}

#[test]
fn a_box_raised_under_the_player_lifts_them() {
    let mut game = arena();
    // The step slid under the player, then raised in small edits, as a drag does.
    move_to(&mut game, 2, Vec3::new(0.0, -0.26, 0.0));
    for i in 1..=20 {
        move_to(&mut game, 2, Vec3::new(0.0, -0.26 + 0.02 * i as f32, 0.0));
        game.frame(1.0 / 60.0);
    }
    for _ in 0..10 {
        game.frame(1.0 / 60.0);
    }
    let (body, _, grounded, _) = game.player_state().expect("a player");
    // Top of the 0.5 m step at y = 0.14 + 0.25.
    assert!(
        (body.position.y - 0.39).abs() < 0.02 && grounded.0,
        "on top: {}",
        body.position
    );
}

#[test]
fn a_trigger_moved_onto_the_player_is_entered_and_off_again_left() {
    use crate::game::systems::physics::{TriggerEntered, TriggerExited};
    use bevy_ecs::message::Messages;
    let mut game = arena();
    let mut cursors = (
        game.world
            .resource::<Messages<TriggerEntered>>()
            .get_cursor(),
        game.world
            .resource::<Messages<TriggerExited>>()
            .get_cursor(),
    );
    let mut count = |game: &Game| {
        let w = &game.world;
        let entered = cursors
            .0
            .read(w.resource::<Messages<TriggerEntered>>())
            .count();
        let exited = cursors
            .1
            .read(w.resource::<Messages<TriggerExited>>())
            .count();
        (entered, exited)
    };
    move_to(&mut game, 3, Vec3::new(0.0, 1.0, 0.0));
    game.frame(1.0 / 60.0);
    assert_eq!(count(&game), (1, 0), "entered");
    move_to(&mut game, 3, Vec3::new(10.0, 1.0, 0.0));
    game.frame(1.0 / 60.0);
    assert_eq!(count(&game), (0, 1), "left");
}
