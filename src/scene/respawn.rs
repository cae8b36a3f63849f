//! Replacing the scene while playing (live reload): the new scene's materials and
//! entities take the old ones' place, and the player stays where it stood, looking
//! where it looked.

use bevy_ecs::prelude::*;

use super::{SceneDesc, SceneEntity, spawn_entities};
use crate::game::player_bundle;
use crate::game::{Materials, Player};

/// Validates `desc`, then despawns the entities the last scene spawned (those marked
/// [`SceneEntity`], but the player) and spawns `desc`'s in their place; entities other
/// code spawned stay. The player keeps its body, velocity and look; only its respawn
/// point follows the new scene. An invalid `desc` changes nothing.
pub fn respawn_scene(world: &mut World, desc: &SceneDesc) -> Result<(), String> {
    desc.validate()?;
    let old: Vec<Entity> = world
        .query_filtered::<Entity, (With<SceneEntity>, Without<Player>)>()
        .iter(world)
        .collect();
    for entity in old {
        world.despawn(entity);
    }
    // Material ids are indices: the new scene's start again at 0.
    *world.resource_mut::<Materials>() = Materials::default();
    spawn_entities(world, desc);
    let mut players = world.query::<&mut Player>();
    let kept = match players.iter_mut(world).next() {
        Some(mut player) => {
            player.spawn = desc.spawn;
            true
        }
        None => false,
    };
    if !kept {
        world.spawn((
            player_bundle(desc.spawn, desc.spawn_yaw, desc.spawn_pitch),
            SceneEntity,
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::{Body, Game, Key, Look, Mesh, Settings, Shape, Transform};
    use crate::scene::{default_scene, spawn_scene};

    fn meshes(game: &mut Game) -> usize {
        game.world.query::<&Mesh>().iter(&game.world).count()
    }

    #[test]
    fn a_reloaded_scene_replaces_the_entities_and_keeps_the_player() {
        let mut game = Game::new(Settings::default());
        let scene = default_scene();
        spawn_scene(&mut game.world, &scene).unwrap();
        game.input_mut().press(Key::W);
        for _ in 0..30 {
            game.frame(1.0 / 30.0);
        }
        game.input_mut().release(Key::W);
        game.frame(1.0 / 30.0);
        game.world
            .query::<&mut Look>()
            .single_mut(&mut game.world)
            .unwrap()
            .yaw = 0.7;
        let (body, _, _, look) = game.player_state().unwrap();
        let before = meshes(&mut game);

        let mut changed = scene.clone();
        let removed = changed.entities.iter().position(|e| e.shape.is_some());
        changed
            .entities
            .remove(removed.expect("the default scene draws something"));
        changed.spawn.x += 3.0;
        respawn_scene(&mut game.world, &changed).unwrap();
        game.frame(1.0 / 30.0);

        assert_eq!(meshes(&mut game), before - 1, "one drawn entity fewer");
        let players = game.world.query::<&Player>().iter(&game.world).count();
        assert_eq!(players, 1, "the player is kept, not doubled");
        let (after, _, _, look_after) = game.player_state().unwrap();
        assert!(
            (after.position - body.position).length() < 0.05,
            "the player stays where it stood: {} → {}",
            body.position,
            after.position
        );
        assert_eq!(look_after, look, "and looks where it looked");
        let player = game.world.query::<&Player>().single(&game.world).unwrap();
        assert_eq!(player.spawn, changed.spawn, "respawns go to the new spawn");
        assert_eq!(
            game.world.resource::<Materials>().len(),
            changed.materials.len(),
            "materials are replaced, not appended"
        );
    }

    #[test]
    fn a_reload_leaves_entities_other_code_spawned() {
        let mut game = Game::new(Settings::default());
        spawn_scene(&mut game.world, &default_scene()).unwrap();
        let mine = game
            .world
            .spawn((
                Transform::from_translation(glam::Vec3::X),
                Mesh(Shape::Cube),
            ))
            .id();
        game.frame(1.0 / 30.0);
        let before = meshes(&mut game);
        respawn_scene(&mut game.world, &default_scene()).unwrap();
        game.frame(1.0 / 30.0);
        assert!(
            game.world.get_entity(mine).is_ok(),
            "an entity the scene did not spawn survives its reload"
        );
        assert_eq!(
            game.world.get::<Transform>(mine).map(|t| t.translation),
            Some(glam::Vec3::X)
        );
        assert_eq!(
            meshes(&mut game),
            before,
            "the scene's are replaced, not doubled"
        );
    }

    #[test]
    fn an_invalid_scene_changes_nothing() {
        let mut game = Game::new(Settings::default());
        spawn_scene(&mut game.world, &default_scene()).unwrap();
        game.frame(1.0 / 30.0);
        let before = meshes(&mut game);
        let mut broken = default_scene();
        broken.entities[0].transform.scale.x = 0.0;
        let err = respawn_scene(&mut game.world, &broken).unwrap_err();
        assert!(err.contains("entity 0"), "{err}");
        assert_eq!(meshes(&mut game), before);
        let body: Option<&Body> = game
            .world
            .query_filtered::<&Body, With<Player>>()
            .iter(&game.world)
            .next();
        assert!(body.is_some());
    }
}
