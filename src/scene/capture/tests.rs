use super::*;
use crate::game::{Game, MaterialDesc, Settings, Shape};
use crate::scene::file::SceneFile;
use crate::scene::{assets_dir, default_scene, respawn_scene, spawn_scene};

fn spawned(desc: &SceneDesc) -> Game {
    let mut game = Game::new(Settings::default());
    spawn_scene(&mut game.world, desc).expect("a valid scene");
    game
}

/// The scene file's text as a description (textures checked to exist).
fn resolved(text: &str) -> SceneDesc {
    SceneFile::parse(text, "test.ron")
        .and_then(|f| f.to_desc(&assets_dir()))
        .expect("a valid file")
}

/// Load, spawn, capture, save to RON, load again: both loads give the same scene.
fn saved_and_loaded(text: &str) -> (SceneDesc, SceneDesc) {
    let first = resolved(text);
    let mut game = spawned(&first);
    let captured = capture_scene(&mut game.world);
    assert_eq!(captured, first, "the world captured is the scene spawned");
    let ron = SceneFile::from_desc(&captured).to_ron().expect("written");
    (first, resolved(&ron))
}

#[test]
fn the_default_scene_file_saves_as_the_same_world() {
    let path = assets_dir().join("scenes/default.ron");
    let text = std::fs::read_to_string(path).expect("assets/scenes/default.ron");
    let (first, again) = saved_and_loaded(&text);
    assert_eq!(again, first);
}

#[test]
fn the_documented_example_saves_as_the_same_world() {
    let doc = include_str!("../../../docs/scene-format.md");
    let start = doc.find("```ron\n").expect("an example") + 7;
    let end = start + doc[start..].find("```").expect("closed");
    let (first, again) = saved_and_loaded(&doc[start..end]);
    assert_eq!(again, first);
}

#[test]
fn a_reload_keeps_the_file_order_though_entity_ids_are_reused() {
    let scene = default_scene();
    let mut game = spawned(&scene);
    // Reversed, then back: freed ids come back in another order than the list's.
    let mut reversed = scene.clone();
    reversed.entities.reverse();
    respawn_scene(&mut game.world, &reversed).expect("reversed");
    respawn_scene(&mut game.world, &scene).expect("back");
    assert_eq!(capture_scene(&mut game.world), scene);
}

#[test]
fn an_edit_shows_in_that_entity_alone() {
    let scene = default_scene();
    let mut game = spawned(&scene);
    let moved = Vec3::new(1.5, 0.5, -2.25);
    {
        let world = &mut game.world;
        let mut q = world.query::<(&SceneOrder, &mut Transform)>();
        for (order, mut t) in q.iter_mut(world) {
            if order.0 == 3 {
                t.translation = moved;
            }
        }
    }
    let captured = capture_scene(&mut game.world);
    for (i, (now, was)) in captured.entities.iter().zip(&scene.entities).enumerate() {
        if i == 3 {
            assert_eq!(now.transform.translation, moved);
            assert_eq!(now.transform.rotation, was.transform.rotation);
        } else {
            assert_eq!(now, was, "entity {i} untouched");
        }
    }
    assert_eq!(captured.materials, scene.materials);
}

#[test]
fn an_added_entity_and_material_are_saved_after_the_scene_s() {
    let scene = default_scene();
    let mut game = spawned(&scene);
    let glass = MaterialDesc {
        name: "glass".into(),
        ..scene.materials[0].clone()
    };
    let id = game.world.resource_mut::<Materials>().add(glass.clone());
    let order = next_scene_order(&mut game.world);
    assert_eq!(order.0 as usize, scene.entities.len());
    let at = Transform::from_translation(Vec3::new(0.0, 2.0, 0.0));
    game.world.spawn((
        at,
        Mesh(Shape::Cube),
        Material(id),
        SceneEntity,
        order,
        NotShadowCaster,
    ));
    let captured = capture_scene(&mut game.world);
    assert_eq!(captured.materials.len(), scene.materials.len() + 1);
    assert_eq!(captured.materials.last(), Some(&glass));
    let added = captured.entities.last().expect("an entity");
    assert_eq!(added.transform, at);
    assert_eq!(added.material, Some(scene.materials.len() as u32));
    assert!(!added.casts_shadow);
    assert_eq!(
        &captured.entities[..scene.entities.len()],
        &scene.entities[..]
    );
    captured.validate().expect("the capture is a valid scene");
}
