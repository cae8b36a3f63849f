use bevy_ecs::prelude::*;
use glam::{Quat, Vec3};

use super::*;
use crate::game::{
    Game, Hitbox, Light, LightKind, Material, MaterialId, Materials, Mesh, NotShadowCaster,
    Settings, Shape, Transform,
};
use crate::scene::{SceneEntity, assets_dir, spawn_scene};

fn default_text() -> String {
    std::fs::read_to_string(assets_dir().join("scenes/default.ron")).expect("default.ron")
}

fn docs_example() -> String {
    let doc = include_str!("../../../docs/scene-format.md");
    let start = doc.find("```ron\n").expect("an example") + 7;
    let end = start + doc[start..].find("```").expect("closed");
    doc[start..end].to_string()
}

fn resolved(text: &str) -> SceneDesc {
    let body = text.strip_prefix(BOM).unwrap_or(text);
    SceneFile::parse(body, "test.ron")
        .and_then(|f| f.to_desc(&assets_dir()))
        .expect("a valid file")
}

/// The scene in `text`, spawned, and its file's entries' orders.
fn loaded(text: &str) -> (Game, Vec<SceneOrder>) {
    let desc = resolved(text);
    let mut game = Game::new(Settings::default());
    spawn_scene(&mut game.world, &desc).expect("spawned");
    let entries = (0..desc.entities.len() as u32).map(SceneOrder).collect();
    (game, entries)
}

/// `text` saved from `world`, and the new entries' orders.
fn saved(text: &str, world: &mut World, entries: &[SceneOrder]) -> (String, Vec<SceneOrder>) {
    let (desc, orders) = capture_scene_in_order(world);
    write_into(text, &desc, &orders, entries, "test.ron").expect("saved")
}

/// The entity with `order`.
fn entity(world: &mut World, order: u32) -> Entity {
    let mut q = world.query_filtered::<(Entity, &SceneOrder), With<SceneEntity>>();
    let found = q.iter(world).find(|(_, o)| o.0 == order).map(|(e, _)| e);
    found.expect("an entity with that order")
}

/// Lines of `a` and `b` that differ, as (line number, a's, b's); same line counts.
fn changed_lines(a: &str, b: &str) -> Vec<(usize, String, String)> {
    assert_eq!(a.lines().count(), b.lines().count(), "{b}");
    a.lines()
        .zip(b.lines())
        .enumerate()
        .filter(|(_, (x, y))| x != y)
        .map(|(i, (x, y))| (i + 1, x.to_string(), y.to_string()))
        .collect()
}

/// `a` and `b` describe the same world; angles written anew may round by 1e-4°.
fn assert_same_world(a: &SceneDesc, b: &SceneDesc, what: &str) {
    assert_eq!(a.materials, b.materials, "{what}: materials");
    assert_eq!(a.entities.len(), b.entities.len(), "{what}: entity count");
    for (i, (x, y)) in a.entities.iter().zip(&b.entities).enumerate() {
        let (mut x, mut y) = (x.clone(), y.clone());
        // A chord, not acos (which reads 7e-4 rad for equal f32 quaternions).
        let (p, q) = (x.transform.rotation, y.transform.rotation);
        let chord = (p - q).length().min((p + q).length());
        assert!(
            chord < 1e-5,
            "{what}: entity {i} turned by a chord of {chord}"
        );
        x.transform.rotation = Quat::IDENTITY;
        y.transform.rotation = Quat::IDENTITY;
        for light in [&mut x.light, &mut y.light].into_iter().flatten() {
            if let LightKind::Spot {
                inner_angle,
                outer_angle,
                ..
            } = &mut light.kind
            {
                // Degrees in the file, radians in the world: one rounding apart.
                *inner_angle = (*inner_angle * 1e5).round();
                *outer_angle = (*outer_angle * 1e5).round();
            }
        }
        assert_eq!(x, y, "{what}: entity {i}");
    }
}

#[test]
fn an_untouched_scene_saves_byte_for_byte() {
    for text in [default_text(), docs_example()] {
        let (mut game, entries) = loaded(&text);
        let (out, orders) = saved(&text, &mut game.world, &entries);
        assert_eq!(out, text);
        assert_eq!(orders, entries);
    }
}

#[test]
fn a_moved_box_changes_its_position_line_alone() {
    let text = default_text();
    let (mut game, entries) = loaded(&text);
    // Entry 6: the first crate (after the sun, the floor and four walls).
    let crate_box = entity(&mut game.world, 6);
    game.world
        .get_mut::<Transform>(crate_box)
        .expect("placed")
        .translation = Vec3::new(-2.5, 0.5, -1.25);
    let (out, _) = saved(&text, &mut game.world, &entries);
    let lines = changed_lines(&text, &out);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert_eq!(lines[0].1.trim(), "position: (-3.0, 0.5, -2.0),");
    assert_eq!(lines[0].2.trim(), "position: (-2.5, 0.5, -1.25),");
}

/// One edit of each kind a person can make, by entry order.
/// An edit of a spawned scene.
type Edit = Box<dyn Fn(&mut World)>;

fn edits() -> Vec<(&'static str, Edit)> {
    fn with<T: Component<Mutability = bevy_ecs::component::Mutable>>(
        order: u32,
        edit: impl Fn(&mut T) + 'static,
    ) -> Edit {
        Box::new(move |world: &mut World| {
            let e = entity(world, order);
            edit(&mut world.get_mut::<T>(e).expect("the component"));
        })
    }
    vec![
        (
            "position",
            with(7, |t: &mut Transform| t.translation.y = 2.0),
        ),
        (
            "rotation",
            with(7, |t: &mut Transform| {
                t.rotation = Quat::from_rotation_y(0.7)
            }),
        ),
        (
            "scale",
            with(8, |t: &mut Transform| t.scale = Vec3::new(1.0, 2.0, 0.5)),
        ),
        (
            "shape",
            with(6, |m: &mut Mesh| m.0 = Shape::Sphere { subdivisions: 2 }),
        ),
        ("material", with(6, |m: &mut Material| m.0 = MaterialId(2))),
        (
            "hitbox",
            with(6, |h: &mut Hitbox| {
                *h = Hitbox {
                    scale: Vec3::splat(0.8),
                    solid: false,
                }
            }),
        ),
        (
            "sun",
            with(0, |l: &mut Light| {
                l.colors.diffuse = Vec3::new(1.0, 0.5, 0.25)
            }),
        ),
        (
            "material factors",
            Box::new(|world: &mut World| {
                let mut materials = world.resource_mut::<Materials>();
                let id = materials
                    .iter()
                    .find(|(_, m)| m.name == "crate")
                    .map(|(i, _)| i);
                let crate_id = id.expect("the crate material");
                let m = materials.get_mut(crate_id).expect("it");
                m.shininess = 12.5;
            }),
        ),
        (
            "light",
            Box::new(|world: &mut World| {
                let mut q = world.query::<(&SceneOrder, &mut Light)>();
                for (_, mut light) in q.iter_mut(world).filter(|(o, _)| o.0 > 0) {
                    light.colors.specular = Vec3::new(0.5, 0.5, 0.5);
                    if let LightKind::Spot { outer_angle, .. } = &mut light.kind {
                        *outer_angle = 0.5;
                    }
                }
            }),
        ),
        (
            "no shadow",
            Box::new(|world: &mut World| {
                let e = entity(world, 9);
                world.entity_mut(e).insert(NotShadowCaster);
                let floor = entity(world, 1);
                world.entity_mut(floor).remove::<NotShadowCaster>();
            }),
        ),
        (
            "no hitbox",
            Box::new(|world: &mut World| {
                let e = entity(world, 10);
                world.entity_mut(e).remove::<Hitbox>();
            }),
        ),
        (
            "added and deleted",
            Box::new(|world: &mut World| {
                let gone = entity(world, 8);
                world.despawn(gone);
                let order = crate::scene::next_scene_order(world);
                let at = Transform::from_translation(Vec3::new(0.0, 0.5, 3.0));
                world.spawn((
                    at,
                    Mesh(Shape::Cube),
                    Material(MaterialId(1)),
                    SceneEntity,
                    order,
                ));
            }),
        ),
    ]
}

#[test]
fn every_kind_of_edit_saves_and_loads_as_the_world_with_every_comment() {
    let text = default_text();
    let comments: Vec<&str> = text
        .lines()
        .filter(|l| l.trim_start().starts_with("//"))
        .collect();
    for (what, edit) in edits() {
        let (mut game, entries) = loaded(&text);
        edit(&mut game.world);
        let (out, orders) = saved(&text, &mut game.world, &entries);
        assert_ne!(out, text, "{what}: something was written");
        let (desc, _) = capture_scene_in_order(&mut game.world);
        assert_same_world(&resolved(&out), &desc, what);
        for comment in &comments {
            assert!(
                out.contains(comment),
                "{what}: the comment {comment:?} is kept"
            );
        }
        // Saved again with nothing changed since: nothing more is written.
        let (again, _) = saved(&out, &mut game.world, &orders);
        assert_eq!(again, out, "{what}: a second save changes nothing");
    }
}

#[test]
fn an_entity_added_then_moved_is_found_again_by_the_next_save() {
    let text = docs_example();
    let (mut game, entries) = loaded(&text);
    let order = crate::scene::next_scene_order(&mut game.world);
    let lamp = game
        .world
        .spawn((Transform::from_translation(Vec3::ONE), SceneEntity, order))
        .id();
    let (first, orders) = saved(&text, &mut game.world, &entries);
    assert_eq!(orders.last(), Some(&order), "appended last");
    game.world
        .get_mut::<Transform>(lamp)
        .expect("placed")
        .translation = Vec3::new(2.0, 1.0, 1.0);
    let (second, _) = saved(&first, &mut game.world, &orders);
    assert_eq!(
        resolved(&second).entities.len(),
        resolved(&text).entities.len() + 1
    );
    assert_eq!(
        changed_lines(&first, &second).len(),
        1,
        "moved, not added twice"
    );
}

#[test]
fn a_file_with_a_bom_and_crlf_keeps_both() {
    let text = format!("{BOM}{}", default_text().replace('\n', "\r\n"));
    let (mut game, entries) = loaded(&text);
    let order = crate::scene::next_scene_order(&mut game.world);
    game.world.spawn((Transform::IDENTITY, SceneEntity, order));
    let crate_box = entity(&mut game.world, 6);
    game.world
        .get_mut::<Transform>(crate_box)
        .expect("placed")
        .scale = Vec3::splat(2.0);
    let (out, _) = saved(&text, &mut game.world, &entries);
    assert!(out.starts_with(BOM), "the BOM is kept");
    assert_eq!(
        out.matches('\n').count(),
        out.matches("\r\n").count(),
        "every line ends in CRLF"
    );
    assert_eq!(
        resolved(&out).entities.len(),
        resolved(&text).entities.len() + 1
    );
}

#[test]
fn save_scene_writes_the_file_and_refuses_one_changed_on_disk() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join("level.ron");
    let text = docs_example();
    std::fs::write(&path, &text).expect("written");
    let (mut game, entries) = loaded(&text);
    let err = save_scene(&mut game.world).expect_err("no file known");
    assert!(err.contains("not loaded from a file"), "{err}");
    game.world.insert_resource(SceneOnDisk::loaded(
        &path,
        text.clone().into_bytes(),
        entries.len(),
    ));
    let saved = save_scene(&mut game.world).expect("saved");
    assert!(!saved.written, "nothing changed: nothing written");
    let order = crate::scene::next_scene_order(&mut game.world);
    game.world.spawn((Transform::IDENTITY, SceneEntity, order));
    assert!(save_scene(&mut game.world).expect("saved").written);
    let on_disk = std::fs::read_to_string(&path).expect("read");
    assert_eq!(
        resolved(&on_disk).entities.len(),
        resolved(&text).entities.len() + 1
    );
    assert_eq!(
        game.world.resource::<SceneOnDisk>().bytes,
        on_disk.as_bytes(),
        "what was written is what the next save compares against"
    );
    // Someone edits the file; the game has not reloaded it yet.
    let theirs = on_disk.replace("entities: [", "entities: [ // mine");
    std::fs::write(&path, &theirs).expect("written");
    let err = save_scene(&mut game.world).expect_err("changed on disk");
    assert!(err.contains("changed on disk"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&path).expect("read"),
        theirs,
        "their edit is kept"
    );
}
