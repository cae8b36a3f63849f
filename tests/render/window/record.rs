//! The window's F5 recording, played for real and replayed headless.

use std::path::Path;
use std::time::Instant;

use vidda::game::FixedTime;
use vidda::game::input::InputScript;

use super::x11::{Game, Xvfb};
use super::{SECONDS, horizontal};

const MAX_BACKLOG: f64 = FixedTime::MAX_BACKLOG;

/// F5 records a walk, a jump and a look; F5 again saves the recording beside the
/// settings file, and `vidda render --input` replays it headless to where the window's
/// player stood when the recording stopped (the state file's `recorded.end`).
pub fn record_and_replay(x: &Xvfb, game: &mut Game, scratch: &Path) {
    let start = game.settle();
    assert!(start.grabbed, "mouse look is on");
    x.xdotool(&["key", "F5"]);
    game.wait("F5 starts recording", SECONDS(20), |s| s.recording);
    x.xdotool(&["keydown", "w"]);
    game.wait("holding W walks 1 m", SECONDS(30), |s| {
        horizontal(s.position, start.position) > 1.0
    });
    x.xdotool(&["keyup", "w"]);
    let walked = game.settle();
    x.xdotool(&["key", "space"]);
    let up = game.wait("Space jumps", SECONDS(20), |s| !s.grounded);
    game.shot("9-recording");
    game.wait("and lands", SECONDS(20), |s| {
        s.grounded && s.frame > up.frame
    });
    x.xdotool(&["mousemove_relative", "--", "-80", "30"]);
    game.wait("the mouse turns the view", SECONDS(20), |s| {
        (s.yaw - walked.yaw).abs() > 0.1
    });
    x.xdotool(&["key", "F5"]);
    let saved = game.wait("F5 saves the recording", SECONDS(20), |s| {
        !s.recording && s.recorded.is_some()
    });
    game.settle();
    game.shot("9-saved");
    let recorded = saved.recorded.expect("waited for it");
    let end = recorded.end.expect("the player when it stopped");
    assert!(
        recorded.path.starts_with(scratch.join("recordings")),
        "beside the settings file: {}",
        recorded.path.display()
    );
    let t = Instant::now();
    let report = scratch.join("replay.json");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_vidda"))
        .args(["render", "--size", "16x9", "--input"])
        .arg(&recorded.path)
        .arg("--out")
        .arg(scratch.join("replay.png"))
        .arg("--report")
        .arg(&report)
        .output()
        .expect("run vidda render");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&report).expect("the report")).expect("JSON");
    assert_eq!(json["frames"], recorded.frames, "every recorded frame");
    let at = |i: usize| json["player"]["position"][i].as_f64().unwrap_or(f64::NAN);
    let replayed = [at(0), at(1), at(2)];
    let off = (0..3)
        .map(|i| (replayed[i] - end.position[i]).abs())
        .fold(0.0, f64::max);
    let script = InputScript::load(&recorded.path).expect("the recording");
    let capped = script.dts.iter().filter(|&&dt| dt >= MAX_BACKLOG).count();
    eprintln!(
        "recording: {} frames ({capped} at the {MAX_BACKLOG} s cap), {:.2} s, replayed in \
         {:?}; {:?} in the window, {replayed:?} replayed ({off:e} m apart)",
        recorded.frames,
        recorded.seconds,
        t.elapsed(),
        end.position
    );
    assert!(
        off <= 1e-9,
        "the replay ends where the window's player did: {replayed:?} against {:?}",
        end.position
    );
    assert!(
        horizontal(end.position.to_array(), start.position) > 1.0 && end.yaw != start.yaw,
        "it walked and looked"
    );
}

/// F5 once more, left running for the close to save.
pub fn start_another(x: &Xvfb, game: &mut Game) {
    x.xdotool(&["windowfocus", "--sync", &game.window]);
    x.xdotool(&["key", "F5"]);
    game.wait("F5 starts another recording", SECONDS(20), |s| s.recording);
    game.settle();
}

/// After the close: the recording F5 left running was saved too, beside the first,
/// and both are scripts `vidda render --input` reads.
pub fn both_saved(scratch: &Path) {
    let folder = scratch.join("recordings");
    let mut files: Vec<_> = std::fs::read_dir(&folder)
        .expect("the recordings folder")
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    assert_eq!(files.len(), 2, "{files:?}");
    for file in &files {
        let script = InputScript::load(file).expect("a script vidda render reads");
        assert!(
            !script.dts.is_empty(),
            "{}: frames recorded",
            file.display()
        );
    }
}
