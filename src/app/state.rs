//! `--state-file`: the game's state as JSON, rewritten while playing (atomically, at
//! most 20 times a second), so scripts and tests that drive the window from outside
//! can check exactly what happened.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

/// Shortest time between two writes.
const EVERY: Duration = Duration::from_millis(50);

/// What the state file holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlayState {
    /// Frames drawn so far.
    pub frame: u64,
    /// The player's feet, metres.
    pub position: [f64; 3],
    /// View yaw and pitch, radians.
    pub yaw: f32,
    /// See `yaw`.
    pub pitch: f32,
    /// Standing on something.
    pub grounded: bool,
    /// The `exposure` setting.
    pub exposure: f32,
    /// The `cloud_range` setting, metres.
    pub cloud_range: f32,
    /// The settings panel is open.
    pub panel: bool,
    /// Mouse look is on (the cursor is grabbed).
    pub grabbed: bool,
    /// The window's inner size, pixels.
    pub window: [u32; 2],
    /// The exposure slider's rail in window pixels (min x, min y, max x, max y),
    /// while the panel is open.
    pub exposure_slider: Option<[f32; 4]>,
    /// Entities drawn with a mesh.
    pub meshes: usize,
    /// Files live reload applied so far.
    pub reloads: u32,
    /// Files that could not be used (see `ui::Problems`).
    pub problems: Vec<String>,
    /// F5 is recording.
    #[serde(default)]
    pub recording: bool,
    /// The last recording F5 saved this run, and where it ended.
    #[serde(default)]
    pub recorded: Option<super::Recorded>,
    /// A text field of the overlay has the keyboard (keys go to it, releases also
    /// to the game).
    #[serde(default)]
    pub typing: bool,
    /// Edit mode (F2) is on.
    #[serde(default)]
    pub editing: bool,
    /// The scene place ([`crate::scene::SceneOrder`]) of the entity selected.
    #[serde(default)]
    pub selected: Option<u32>,
    /// The camera the last frame was drawn with: eye, unit forward, vertical field of
    /// view (radians) and near plane (a click is picked with it).
    #[serde(default)]
    pub camera: Option<([f32; 3], [f32; 3], f32, f32)>,
}

/// Where the state goes, and when it was last written.
pub struct StateFile {
    path: PathBuf,
    next: Instant,
}

impl StateFile {
    /// Writes to `path` (its folder must exist).
    pub fn new(path: PathBuf) -> Self {
        Self {
            path,
            next: Instant::now(),
        }
    }

    /// Writes the state `collect` gives, unless the last write was under 50 ms ago.
    /// `false` once a write failed (the caller stops writing; it was logged).
    pub fn write(&mut self, collect: impl FnOnce() -> PlayState) -> bool {
        let now = Instant::now();
        if now < self.next {
            return true;
        }
        self.next = now + EVERY;
        let written = serde_json::to_vec_pretty(&collect())
            .map_err(|e| e.to_string())
            .and_then(|json| crate::fs::write_atomically(&self.path, &json));
        match written {
            Ok(()) => true,
            Err(e) => {
                log::warn!("--state-file: {e}; no longer written");
                false
            }
        }
    }
}

impl super::Running {
    /// Writes the state file, if there is one (see [`StateFile::write`]).
    pub(super) fn write_state(&mut self) {
        let Some(mut file) = self.state_file.take() else {
            return;
        };
        if file.write(|| self.play_state()) {
            self.state_file = Some(file);
        }
    }

    /// The state as it is now.
    fn play_state(&mut self) -> PlayState {
        use crate::game::{Mesh, Settings};
        let player = self.driver.game.player_state();
        let meshes = self
            .driver
            .game
            .world
            .query::<&Mesh>()
            .iter(&self.driver.game.world)
            .count();
        let settings = self.driver.game.world.resource::<Settings>();
        let panel = settings.ui;
        // The surface's size, not the window's: asking X for the latter panics in
        // winit once the window was destroyed from outside.
        let (width, height) = self.surface.size();
        PlayState {
            frame: self.frames,
            position: player.map_or([0.0; 3], |(body, ..)| body.position.to_array()),
            yaw: player.map_or(0.0, |(.., look)| look.yaw),
            pitch: player.map_or(0.0, |(.., look)| look.pitch),
            grounded: player.is_some_and(|(_, _, grounded, _)| grounded.0),
            exposure: settings.exposure,
            cloud_range: settings.cloud_range,
            panel,
            grabbed: self.grabbed,
            window: [width, height],
            exposure_slider: panel
                .then(|| self.overlay.control_rect("exposure"))
                .flatten(),
            meshes,
            reloads: self.reload.applied,
            problems: self
                .driver
                .game
                .world
                .get_resource::<crate::ui::Problems>()
                .map(|p| p.0.clone())
                .unwrap_or_default(),
            recording: self.recordings.recording(),
            recorded: self.recordings.last().cloned(),
            typing: self.overlay.context().egui_wants_keyboard_input(),
            editing: self.editing.on,
            selected: crate::editor::edit::selected(&self.driver.game.world).map(|o| o.0),
            camera: {
                let c = self.driver.scene().camera;
                Some((c.position.to_array(), c.forward.to_array(), c.fov_y, c.near))
            },
        }
    }
}
