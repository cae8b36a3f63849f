//! Ctrl+S in the window: the level saved into its file, and the outcome shown.

use std::path::Path;

use bevy_ecs::prelude::*;

use crate::scene::SceneDesc;
use crate::scene::save::{SceneOnDisk, save_scene};
use crate::ui::SceneStatus;

/// Notes where the scene in `world` came from (`desc`, spawned from the file at
/// `path`; `None`: built in code), so that a save edits that file and a live reload
/// can tell the game's own save.
pub(super) fn track_scene_file(world: &mut World, path: Option<&Path>, desc: &SceneDesc) {
    if let Some(path) = path {
        match SceneOnDisk::read(path, desc) {
            Ok(disk) => {
                world.insert_resource(disk);
            }
            Err(e) => log::warn!("{e}; saving the scene is off until it reloads"),
        }
    }
    world.insert_resource(SceneStatus {
        file: path.map(|p| p.display().to_string()),
        ..SceneStatus::default()
    });
}

/// Saves the scene into its file and says how it went in [`SceneStatus`] and the log.
pub(super) fn save_level(world: &mut World) {
    let line = match save_scene(world) {
        Ok(saved) if saved.written => {
            log::info!("saved the scene to {}", saved.path.display());
            format!("saved {}", file_name(&saved.path))
        }
        Ok(saved) => format!(
            "{}: nothing changed, nothing written",
            file_name(&saved.path)
        ),
        Err(e) => {
            log::error!("the scene was not saved: {e}");
            format!("not saved: {e}")
        }
    };
    let mut status = world.get_resource_or_insert_with(SceneStatus::default);
    status.last = Some(line);
    status.saves += 1;
}

fn file_name(path: &Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::app::reload::LiveReload;
    use crate::game::{Game, Settings, Transform};
    use crate::scene::file::load_scene;
    use crate::scene::{SceneEntity, SceneOrder, assets_dir, spawn_scene};

    /// A game playing a copy of the default scene file in a temporary folder.
    fn playing(dir: &Path) -> (Game, std::path::PathBuf) {
        let path = dir.join("level.ron");
        std::fs::copy(assets_dir().join("scenes/default.ron"), &path).expect("copied");
        let desc = load_scene(&path, &assets_dir()).expect("loads");
        let mut game = Game::new(Settings::default());
        spawn_scene(&mut game.world, &desc).expect("spawned");
        track_scene_file(&mut game.world, Some(&path), &desc);
        (game, path)
    }

    fn crate_box(game: &mut Game) -> Entity {
        let mut q = game
            .world
            .query_filtered::<(Entity, &SceneOrder), With<SceneEntity>>();
        let found = q.iter(&game.world).find(|(_, o)| o.0 == 6).map(|(e, _)| e);
        found.expect("the first crate")
    }

    fn status(game: &Game) -> SceneStatus {
        game.world.resource::<SceneStatus>().clone()
    }

    #[test]
    fn a_save_writes_the_file_and_says_so() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let (mut game, path) = playing(dir.path());
        assert_eq!(status(&game).file, Some(path.display().to_string()));
        save_level(&mut game.world);
        let s = status(&game);
        assert_eq!(
            (s.saves, s.last.as_deref()),
            (1, Some("level.ron: nothing changed, nothing written"))
        );
        let e = crate_box(&mut game);
        game.world
            .get_mut::<Transform>(e)
            .expect("placed")
            .translation
            .x = 1.5;
        save_level(&mut game.world);
        assert_eq!(status(&game).last.as_deref(), Some("saved level.ron"));
        let desc = load_scene(&path, &assets_dir()).expect("loads");
        assert_eq!(desc.entities[6].transform.translation.x, 1.5);
        std::fs::remove_file(&path).expect("removed");
        save_level(&mut game.world);
        let last = status(&game).last.unwrap_or_default();
        assert!(last.starts_with("not saved: cannot read"), "{last}");
    }

    #[test]
    fn the_live_reload_leaves_the_games_own_save_alone_and_reloads_anothers() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let (mut game, path) = playing(dir.path());
        let mut reload = LiveReload::new(Some(path.clone()), dir.path().join("shaders"));
        let e = crate_box(&mut game);
        let moved = crate::editor::edit::change(&mut game.world, SceneOrder(6), None, |p| {
            p.transform.translation = Vec3::new(1.0, 0.5, 1.0);
        });
        assert!(moved, "an editor's edit, recorded for undo");
        save_level(&mut game.world);
        reload.apply_scene(&mut game, path.clone());
        assert_eq!(reload.applied, 0, "no reload of the game's own save");
        let history = game.world.resource::<crate::editor::History>().depth();
        assert_eq!(history, (1, 0), "and the edit can still be undone");
        assert_eq!(
            crate_box(&mut game),
            e,
            "the entities stay (an editor's selection with them)"
        );
        // Someone else edits the file: that is reloaded, and the next save edits
        // their version.
        let text = std::fs::read_to_string(&path).expect("read");
        let theirs = text.replace("position: (1.0, 0.5, 1.0)", "position: (2.0, 0.5, 1.0)");
        std::fs::write(&path, theirs).expect("written");
        reload.apply_scene(&mut game, path.clone());
        assert_eq!(reload.applied, 1, "their edit is reloaded");
        let history = game.world.resource::<crate::editor::History>().depth();
        assert_eq!(
            history,
            (0, 0),
            "edits of the scene before cannot be undone into it"
        );
        let e = crate_box(&mut game);
        assert_eq!(
            game.world.get::<Transform>(e).map(|t| t.translation.x),
            Some(2.0)
        );
        game.world
            .get_mut::<Transform>(e)
            .expect("placed")
            .translation
            .z = 3.0;
        save_level(&mut game.world);
        let desc = load_scene(&path, &assets_dir()).expect("loads");
        assert_eq!(
            desc.entities[6].transform.translation,
            Vec3::new(2.0, 0.5, 3.0)
        );
    }
}
