//! Live reload while playing: a changed scene file is respawned (the player keeps
//! its place and view), a changed shader file rebuilds the pipelines of every shader
//! composed from it (a part like `mesh/lighting.wgsl` rebuilds `mesh.wgsl`). A scene
//! or shader with an error leaves the last good version running and is listed in
//! [`Problems`] (the panel shows it) and the log until a later save fixes it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::watch::FileWatcher;
use crate::game::Game;
use crate::render::Renderer;
use crate::render::shaders::{Folder, wgsl_names};
use crate::scene::save::SceneOnDisk;
use crate::scene::{assets_dir, file::load_scene, respawn_scene};
use crate::ui::Problems;

/// How often the files are looked at: a change shows within this plus one frame.
const POLL: Duration = Duration::from_millis(250);

/// How many folders below `shaders/` parts are looked for (`shaders/mesh/…` is one).
const PART_DEPTH: usize = 3;

/// The watched files and what is wrong with them.
pub struct LiveReload {
    watcher: FileWatcher,
    scene_file: Option<PathBuf>,
    shaders: PathBuf,
    /// Errors by scene file or top-level shader, until it loads again.
    problems: BTreeMap<PathBuf, String>,
    /// Reloads applied successfully so far, a scene or a shader's pipelines (for the
    /// state file and tests).
    pub applied: u32,
}

/// The `.wgsl` files in `dir` and its folders, sorted.
fn shader_files(dir: &Path) -> Vec<PathBuf> {
    wgsl_names(dir, PART_DEPTH)
        .iter()
        .map(|name| name.split('/').fold(dir.to_path_buf(), |p, s| p.join(s)))
        .collect()
}

/// The name in `shaders/` (`mesh/lighting.wgsl`) of the file at `path` in `dir`.
fn shader_name(dir: &Path, path: &Path) -> Option<String> {
    let parts: Option<Vec<&str>> = path
        .strip_prefix(dir)
        .ok()?
        .components()
        .map(|c| c.as_os_str().to_str())
        .collect();
    Some(parts?.join("/"))
}

impl LiveReload {
    /// Watches `scene_file` (if the scene came from one) and the shaders in
    /// `shaders` (`render::shaders::shaders_dir()`), parts in its folders included.
    pub fn new(scene_file: Option<PathBuf>, shaders: PathBuf) -> Self {
        let watched_scene = scene_file.clone();
        let dir = shaders.clone();
        let watcher = FileWatcher::spawn(POLL, move || {
            let mut files = shader_files(&dir);
            files.extend(watched_scene.clone());
            files
        });
        Self {
            watcher,
            scene_file,
            shaders,
            problems: BTreeMap::new(),
            applied: 0,
        }
    }

    /// The problems listed now, as [`Problems`] shows them.
    pub fn problems(&self) -> Vec<String> {
        self.problems.values().cloned().collect()
    }

    /// Lists `problem` with the file at `path` in [`Problems`] until it is replaced (a
    /// file that is not watched, like the settings file, keeps it for the run).
    pub fn note(&mut self, path: PathBuf, problem: String, game: &mut Game) {
        self.problems.insert(path, problem);
        self.publish(game);
    }

    fn publish(&self, game: &mut Game) {
        game.world.insert_resource(Problems(self.problems()));
    }

    /// Applies every file changed since the last frame and refreshes [`Problems`].
    pub fn apply(&mut self, game: &mut Game, renderer: &mut Renderer) {
        let changed = self.watcher.changed();
        if changed.is_empty() {
            return;
        }
        for path in changed {
            if Some(&path) == self.scene_file.as_ref() {
                self.apply_scene(game, path);
            } else {
                for (shader, result) in reload_shaders(renderer, &self.shaders, &path) {
                    self.record(shader, result);
                }
            }
        }
        self.publish(game);
    }

    /// Reloads the scene file at `path`, unless it holds the game's own save.
    pub(super) fn apply_scene(&mut self, game: &mut Game, path: PathBuf) {
        if own_save(game, &path) {
            // The game's own Ctrl+S: the world already is what the file says.
            log::debug!("{} is the game's own save", path.display());
            return;
        }
        let result = reload_scene(game, &path);
        self.record(path, result);
    }

    /// Notes how reloading the scene file or shader at `path` went.
    fn record(&mut self, path: PathBuf, result: Result<(), String>) {
        match result {
            Ok(()) => {
                self.applied += 1;
                if self.problems.remove(&path).is_some() {
                    log::info!("{} is fixed", path.display());
                }
            }
            Err(e) => {
                log::error!("{e}; the last good version stays in use");
                self.problems.insert(path, e);
            }
        }
    }
}

/// Whether the scene file at `path` holds the bytes the game last read or wrote.
fn own_save(game: &Game, path: &Path) -> bool {
    let Some(disk) = game.world.get_resource::<SceneOnDisk>() else {
        return false;
    };
    disk.path == path && std::fs::read(path).is_ok_and(|bytes| bytes == disk.bytes)
}

/// Loads the scene file at `path` and respawns it around the player; a later save
/// edits the file as it is now.
pub fn reload_scene(game: &mut Game, path: &Path) -> Result<(), String> {
    let desc = load_scene(path, &assets_dir())?;
    respawn_scene(&mut game.world, &desc).map_err(|e| format!("{}: {e}", path.display()))?;
    // The edits recorded were of the scene before: undoing them now would write old
    // parts over the file's new entities. The selection's entity is gone too.
    game.world
        .insert_resource(crate::editor::History::default());
    crate::editor::edit::select(&mut game.world, None);
    match SceneOnDisk::read(path, &desc) {
        Ok(disk) => game.world.insert_resource(disk),
        Err(e) => {
            // Changed again already: that change is reloaded next, and saves wait.
            log::debug!("{e}");
            game.world.remove_resource::<SceneOnDisk>();
        }
    }
    log::info!("reloaded the scene from {}", path.display());
    Ok(())
}

/// Rebuilds the pipelines of every shader composed from the file at `path` in `dir`,
/// each composed anew from `dir`: each such shader's path and how it went.
fn reload_shaders(
    renderer: &mut Renderer,
    dir: &Path,
    path: &Path,
) -> Vec<(PathBuf, Result<(), String>)> {
    let users = shader_name(dir, path).map_or_else(Vec::new, |n| renderer.shaders_using(&n));
    if users.is_empty() {
        log::info!("{} changed; the frame does not use it", path.display());
    }
    let files = Folder::new(dir);
    users
        .into_iter()
        .map(|shader| {
            let result = match renderer.reload_shader(&files, shader) {
                Ok(_) => {
                    log::info!("reloaded {shader} after {} changed", path.display());
                    Ok(())
                }
                Err(e) => Err(e.to_string()),
            };
            (dir.join(shader), result)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::Settings;

    #[test]
    fn a_noted_file_is_listed_in_the_panels_problems_until_the_run_ends() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let mut reload = LiveReload::new(None, dir.path().join("shaders"));
        let mut game = Game::new(Settings::default());
        let path = dir.path().join("settings.conf");
        let line = format!("{} is not a settings file: not text", path.display());
        reload.note(path.clone(), line.clone(), &mut game);
        assert_eq!(
            game.world.resource::<Problems>().0,
            std::slice::from_ref(&line)
        );
        // A shader fixed later does not take the settings file's line with it.
        reload.record(dir.path().join("shaders/sky.wgsl"), Ok(()));
        reload.publish(&mut game);
        assert_eq!(game.world.resource::<Problems>().0, [line]);
    }
}
