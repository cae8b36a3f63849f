//! F5 in the window: what the player does, recorded into an input script that
//! `vidda render --input` replays headless to the same end (see [`crate::game::record`]).
//!
//! A recording begins and ends between two frames, so it holds whole frames: every
//! frame that steps the game gives the recorder the same events the game got, in the
//! same order, and the time it stepped. Frames not stepped (a hidden window) are not in
//! it, as they are not in the game.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

use bevy_ecs::prelude::World;
use serde::{Deserialize, Serialize};

use super::keys::Buffered;
use crate::game::input::InputScript;
use crate::game::record::{PlayStart, Recorder};
use crate::game::{FixedTime, Input, Settings};
use crate::scene::capture_scene;
use crate::scene::file::SceneFile;
use crate::ui::hud::RecordLine;

/// How long the corner says where the last recording went.
const NOTICE: Duration = Duration::from_secs(5);

/// The folder recordings go in: `recordings/` beside the settings file, or in the
/// current folder where there is no settings file (no config folder could be found).
pub fn recordings_folder(settings_file: Option<&Path>) -> PathBuf {
    settings_file
        .and_then(Path::parent)
        .unwrap_or(Path::new(""))
        .join("recordings")
}

/// A recording the window wrote, and where the player stood when it ended: what a
/// replay of it must end at.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Recorded {
    /// The file.
    pub path: PathBuf,
    /// Frames recorded.
    pub frames: u32,
    /// Simulated seconds recorded.
    pub seconds: f64,
    /// The player and the clock after the last recorded frame (`None`: no player).
    pub end: Option<PlayStart>,
}

/// The frame time a recording keeps for a frame the game stepped by `dt`: the same
/// simulation, in the range a script may hold. `Game::frame` counts at most
/// [`FixedTime::MAX_BACKLOG`] of one frame, in its fixed steps and in `Update` alike
/// (the rest only adds to `FixedTime::dropped`, which nothing reads back), so a stall
/// recorded as the cap replays as it played.
fn recorded_dt(dt: f64) -> f64 {
    dt.clamp(0.0, FixedTime::MAX_BACKLOG)
}

/// One recording under way.
struct Recording {
    recorder: Recorder,
    start: Option<PlayStart>,
    settings: BTreeMap<String, String>,
    scene: Option<String>,
    seconds: f64,
}

impl Recording {
    /// Begins between two frames, with `world` as the next frame will step it.
    fn begin(world: &mut World) -> Self {
        let held: Vec<_> = world.resource::<Input>().held_keys().collect();
        let settings = world.resource::<Settings>().to_map();
        // The world as it is now, not the file it came from: a scene reloaded or
        // edited since the start replays as it was played.
        let scene = SceneFile::from_desc(&capture_scene(world)).to_ron();
        if let Err(e) = &scene {
            log::warn!("{e}; the recording replays with the scene `--scene` names");
        }
        Self {
            recorder: Recorder::new(held),
            start: PlayStart::capture(world),
            settings: settings
                .into_iter()
                .map(|(name, value)| (name.to_string(), value.to_string()))
                .collect(),
            scene: scene.ok(),
            seconds: 0.0,
        }
    }

    /// One event the game got this frame. Mouse motion counts only while the cursor
    /// is `grabbed`, as it does in the game (a replay looks with every motion).
    fn feed(&mut self, event: Buffered, grabbed: bool) {
        match event {
            Buffered::Press(key) => self.recorder.press(key),
            Buffered::Release(key) => self.recorder.release(key),
            Buffered::Mouse(delta) if grabbed => self.recorder.mouse(delta),
            Buffered::Mouse(_) => {}
            Buffered::FocusLost => self.recorder.release_all(),
        }
    }

    /// The frame ends: the game was stepped by `dt`.
    fn end_frame(&mut self, dt: f64) {
        let dt = recorded_dt(dt);
        self.recorder.end_frame(dt);
        self.seconds += dt;
    }

    /// The script.
    fn finish(self) -> InputScript {
        InputScript {
            start: self.start,
            settings: self.settings,
            scene: self.scene,
            ..self.recorder.finish()
        }
    }
}

/// The script as RON text that [`InputScript::parse`] reads back to an equal value:
/// one event per line, the scene as a block of its own lines.
fn script_text(script: &InputScript) -> Result<String, String> {
    let config = ron::ser::PrettyConfig::new()
        .struct_names(false)
        .compact_structs(true)
        .escape_strings(false);
    ron::ser::to_string_pretty(script, config).map_err(|e| format!("cannot write recording: {e}"))
}

/// `2026-12-23T18-40-05Z`: `now` in UTC, to the second, with `-` for `:` (which some
/// file systems refuse in names).
fn utc_stamp(now: SystemTime) -> String {
    let secs = now
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let rest = secs % 86_400;
    let (year, month, day) = crate::utc::civil_date(secs);
    let (h, m, s) = (rest / 3600, rest / 60 % 60, rest % 60);
    format!("{year:04}-{month:02}-{day:02}T{h:02}-{m:02}-{s:02}Z")
}

/// A new, empty file `<stamp>.ron` in `folder` (made if missing), or `<stamp>-2.ron`,
/// `-3`, … where that exists: a second recording in the same second never replaces
/// the first, even one another vidda is writing.
fn reserve(folder: &Path, stamp: &str) -> Result<PathBuf, String> {
    std::fs::create_dir_all(folder)
        .map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
    for n in 1..=1000 {
        let name = match n {
            1 => format!("{stamp}.ron"),
            n => format!("{stamp}-{n}.ron"),
        };
        let path = folder.join(name);
        if crate::fs::reserve_new(&path)? {
            return Ok(path);
        }
    }
    Err(format!(
        "{}: a thousand recordings named {stamp} already",
        folder.display()
    ))
}

/// Writes `script` to a new file in `folder` named for `now`; its path.
fn write_new(folder: &Path, now: SystemTime, script: &InputScript) -> Result<PathBuf, String> {
    let text = script_text(script)?;
    let path = reserve(folder, &utc_stamp(now))?;
    crate::fs::write_atomically(&path, text.as_bytes()).inspect_err(|_| {
        // The empty file reserved for it is ours, and worth nothing.
        let _ = std::fs::remove_file(&path);
    })?;
    Ok(path)
}

/// F5's state in the window: the recording under way, and what became of the last.
pub(super) struct Recordings {
    folder: PathBuf,
    active: Option<Recording>,
    /// F5 went down since the last frame stepped.
    toggle: bool,
    /// What the corner says about the last recording, until when.
    notice: Option<(RecordLine, Instant)>,
    last: Option<Recorded>,
}

impl Recordings {
    /// Nothing recorded yet; recordings go in `folder`.
    pub(super) fn new(folder: PathBuf) -> Self {
        Self {
            folder,
            active: None,
            toggle: false,
            notice: None,
            last: None,
        }
    }

    /// F5 went down: the next frame that steps the game starts or stops recording
    /// (pressed twice before it, nothing changes).
    pub(super) fn toggle(&mut self) {
        self.toggle = !self.toggle;
    }

    /// Called before a frame's events reach the game: starts or stops a recording F5
    /// asked for. A recording that could not be written gives its file (or folder)
    /// and why, for the problem list.
    pub(super) fn start_frame(&mut self, world: &mut World) -> Option<(PathBuf, String)> {
        if !std::mem::take(&mut self.toggle) {
            return None;
        }
        if self.active.is_some() {
            return self.stop(world);
        }
        log::info!("recording; F5 stops and saves it");
        self.active = Some(Recording::begin(world));
        None
    }

    /// One event the game gets this frame (see [`Recording::feed`]).
    pub(super) fn feed(&mut self, event: Buffered, grabbed: bool) {
        if let Some(recording) = self.active.as_mut() {
            recording.feed(event, grabbed);
        }
    }

    /// The frame stepped the game by `dt` seconds.
    pub(super) fn end_frame(&mut self, dt: f64) {
        if let Some(recording) = self.active.as_mut() {
            recording.end_frame(dt);
        }
    }

    /// Ends and writes the recording under way, if any (F5, or the window closing);
    /// `world` is where the last recorded frame left it.
    pub(super) fn stop(&mut self, world: &mut World) -> Option<(PathBuf, String)> {
        let recording = self.active.take()?;
        let (frames, seconds) = (recording.recorder.frames(), recording.seconds);
        let script = recording.finish();
        match write_new(&self.folder, SystemTime::now(), &script) {
            Ok(path) => {
                log::info!(
                    "saved {} ({frames} frames, {seconds:.1} s); replay it with \
                     `vidda render --input {0}`",
                    path.display()
                );
                let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
                let shown = format!("recordings/{}", name.unwrap_or_default());
                self.notice = Some((RecordLine::Saved(shown), Instant::now() + NOTICE));
                self.last = Some(Recorded {
                    path,
                    frames,
                    seconds,
                    end: PlayStart::capture(world),
                });
                None
            }
            Err(e) => {
                let problem = format!("recording not saved: {e}");
                log::warn!("{problem}");
                self.notice = Some((RecordLine::Failed(e), Instant::now() + NOTICE));
                Some((self.folder.clone(), problem))
            }
        }
    }

    /// Whether a recording is under way.
    pub(super) fn recording(&self) -> bool {
        self.active.is_some()
    }

    /// The last recording written this run.
    pub(super) fn last(&self) -> Option<&Recorded> {
        self.last.as_ref()
    }

    /// What the corner shows at `now`: the recording's length, or for a few seconds
    /// after one ended where it went.
    pub(super) fn line(&self, now: Instant) -> Option<RecordLine> {
        if let Some(recording) = &self.active {
            return Some(RecordLine::Recording(recording.seconds));
        }
        let (line, until) = self.notice.as_ref()?;
        (now < *until).then(|| line.clone())
    }
}

impl super::Running {
    /// Ends a recording still under way as the window closes (a failure is logged).
    pub(super) fn stop_recording(&mut self) {
        let _ = self.recordings.stop(&mut self.driver.game.world);
    }
}

#[cfg(test)]
mod tests;
