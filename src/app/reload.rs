//! Live reload while playing: a changed scene file is respawned (the player keeps
//! its place and view), a changed shader rebuilds its pipelines. A file with an
//! error leaves the last good version running and is listed in [`Problems`] (the
//! panel shows it) and the log until a later save fixes it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::watch::FileWatcher;
use crate::game::Game;
use crate::render::Renderer;
use crate::render::shaders::shaders_dir;
use crate::scene::{assets_dir, file::load_scene, respawn_scene};
use crate::ui::Problems;

/// How often the files are looked at: a change shows within this plus one frame.
const POLL: Duration = Duration::from_millis(250);

/// The watched files and what is wrong with them.
pub struct LiveReload {
    watcher: FileWatcher,
    scene_file: Option<PathBuf>,
    /// Errors by file, until the file is fixed.
    problems: BTreeMap<PathBuf, String>,
    /// Files applied successfully so far (for the state file and tests).
    pub applied: u32,
}

/// The `.wgsl` files in `dir`, sorted.
fn shader_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

impl LiveReload {
    /// Watches `scene_file` (if the scene came from one) and `shaders/`.
    pub fn new(scene_file: Option<PathBuf>) -> Self {
        let shaders = shaders_dir();
        let watched_scene = scene_file.clone();
        let watcher = FileWatcher::spawn(POLL, move || {
            let mut files = shader_files(&shaders);
            files.extend(watched_scene.clone());
            files
        });
        Self {
            watcher,
            scene_file,
            problems: BTreeMap::new(),
            applied: 0,
        }
    }

    /// Lists `problem` with the file at `path` in [`Problems`] until it is replaced (a
    /// file that is not watched, like the settings file, keeps it for the run).
    pub fn note(&mut self, path: PathBuf, problem: String, game: &mut Game) {
        self.problems.insert(path, problem);
        self.publish(game);
    }

    fn publish(&self, game: &mut Game) {
        let problems = Problems(self.problems.values().cloned().collect());
        game.world.insert_resource(problems);
    }

    /// Applies every file changed since the last frame and refreshes [`Problems`].
    pub fn apply(&mut self, game: &mut Game, renderer: &mut Renderer) {
        let changed = self.watcher.changed();
        if changed.is_empty() {
            return;
        }
        for path in changed {
            let result = if Some(&path) == self.scene_file.as_ref() {
                reload_scene(game, &path)
            } else {
                reload_shader(renderer, &path)
            };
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
        self.publish(game);
    }
}

/// Loads the scene file at `path` and respawns it around the player.
pub fn reload_scene(game: &mut Game, path: &Path) -> Result<(), String> {
    let desc = load_scene(path, &assets_dir())?;
    respawn_scene(&mut game.world, &desc).map_err(|e| format!("{}: {e}", path.display()))?;
    log::info!("reloaded the scene from {}", path.display());
    Ok(())
}

/// Rebuilds the pipelines made from the shader file at `path`.
fn reload_shader(renderer: &mut Renderer, path: &Path) -> Result<(), String> {
    let shown = path.display().to_string();
    let source = std::fs::read_to_string(path).map_err(|e| format!("cannot read {shown}: {e}"))?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    match renderer.reload_shader(name, &shown, &source) {
        Ok(true) => log::info!("reloaded {shown}"),
        Ok(false) => log::info!("{shown} changed; the frame does not use it"),
        Err(e) => return Err(e.to_string()),
    }
    Ok(())
}
