use std::time::UNIX_EPOCH;

use glam::Vec2;

use super::*;
use crate::game::{Game, Key};
use crate::scene::{assets_dir, builtin_scene, spawn_scene};

/// The default scene, as the window plays it.
fn default_game() -> Game {
    let mut game = Game::new(Settings::default());
    let scene = builtin_scene("default").expect("the default scene");
    spawn_scene(&mut game.world, &scene).expect("spawned");
    game
}

/// What the window buffers on frame `frame` of the play below, and whether the
/// cursor is grabbed then.
fn window_frame(frame: u32) -> (Vec<Buffered>, bool) {
    use Buffered::{FocusLost, Mouse, Press, Release};
    let events = match frame {
        // Held when F5 goes down at frame 20: walking, and E (whose presses count).
        5 => vec![Press(Key::W)],
        17 => vec![Press(Key::E)],
        // A jump tapped in a frame that steps nothing: the step after F5 sees it.
        19 => vec![Press(Key::Space), Release(Key::Space)],
        30 => vec![Release(Key::E)],
        40 => vec![Press(Key::D), Mouse(Vec2::new(30.0, -4.0))],
        70 => vec![Release(Key::D)],
        // A jump tapped within one frame, and two taps of E in another.
        80 => vec![Press(Key::Space), Release(Key::Space)],
        120 => vec![
            Press(Key::E),
            Release(Key::E),
            Press(Key::E),
            Release(Key::E),
        ],
        // Focus lost with W held: the game lets every key go.
        150 => vec![FocusLost],
        160 => vec![Press(Key::A)],
        200 => vec![Press(Key::Space)],
        210 => vec![Release(Key::Space)],
        230 => vec![Release(Key::A), Press(Key::W)],
        f if f % 3 == 0 => vec![Mouse(Vec2::new(f as f32 % 7.0 - 3.0, 1.5))],
        _ => Vec::new(),
    };
    // Motion while the cursor is free turns nothing, in the game or the replay.
    (events, !(100..110).contains(&frame))
}

/// Frame `frame`'s time: uneven, with one stall longer than a frame may count.
fn window_dt(frame: u32) -> f64 {
    match frame {
        19 => 0.0,
        180 => 0.4,
        f => [1.0 / 60.0, 1.0 / 144.0, 0.021_337, 1.0 / 30.0][f as usize % 4],
    }
}

/// Plays frames `0..frames` the way `Running::frame` does, F5 going down before
/// each frame in `f5`; the game and its recordings.
fn play(folder: &Path, frames: u32, f5: &[u32]) -> (Game, Recordings) {
    let mut game = default_game();
    let mut recordings = Recordings::new(folder.to_path_buf());
    for frame in 0..frames {
        if f5.contains(&frame) {
            recordings.toggle();
        }
        let problem = recordings.start_frame(&mut game.world);
        assert_eq!(problem, None, "frame {frame}");
        let (events, grabbed) = window_frame(frame);
        let mut input = game.input_mut();
        input.cursor_grabbed = grabbed;
        for event in events {
            recordings.feed(event, grabbed);
            event.apply(&mut input);
        }
        game.frame(window_dt(frame));
        recordings.end_frame(window_dt(frame));
    }
    (game, recordings)
}

/// Replays the file at `path` as `vidda render --input` does (its settings, its
/// scene, its start, its frame times); the game at its end.
fn replay(path: &Path) -> Game {
    let text = std::fs::read_to_string(path).expect("the recording");
    let script = InputScript::parse(&text).expect("the recording parses");
    let mut settings = Settings::default();
    for (name, value) in &script.settings {
        settings.set(name, value).expect("a valid setting");
    }
    let scene = script.scene.as_deref().expect("the scene");
    let desc = SceneFile::parse(scene, "the recording's scene")
        .and_then(|file| file.to_desc(&assets_dir()))
        .expect("the recording's scene loads");
    let mut game = Game::new(settings);
    spawn_scene(&mut game.world, &desc).expect("spawned");
    let start = script.start.as_ref().expect("a start");
    assert!(start.restore(&mut game), "a player to restore");
    game.input_mut().cursor_grabbed = true;
    for frame in 0..script.dts.len() as u32 {
        script.apply(frame, &mut game.input_mut());
        game.frame(script.dt_of(frame, 1.0 / 60.0));
    }
    game
}

#[test]
fn a_recording_of_window_events_replays_to_the_same_end() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let folder = dir.path().join("recordings");
    let (mut live, recordings) = play(&folder, 260, &[20, 250]);
    assert!(!recordings.recording(), "the second F5 stopped it");
    let recorded = recordings.last().expect("a recording written").clone();
    assert_eq!(recorded.frames, 230, "frames 20..250");
    assert!(recorded.path.starts_with(&folder), "{:?}", recorded.path);
    let end = recorded.end.clone().expect("a player");
    assert_ne!(
        PlayStart::capture(&mut live.world),
        Some(end.clone()),
        "the game went on after the recording"
    );
    let mut replayed = replay(&recorded.path);
    let walked = end.position - recorded_start(&recorded.path).position;
    assert!(
        walked.length() > 1.0 && end.yaw != 0.0,
        "the recording walked and looked: {walked}, yaw {}",
        end.yaw
    );
    assert_eq!(
        PlayStart::capture(&mut replayed.world),
        Some(end),
        "the replay ends where the recording did, bit for bit"
    );
    let exposure = |game: &Game| game.world.resource::<Settings>().exposure;
    assert_eq!(
        exposure(&replayed),
        exposure(&live),
        "the taps of E replayed"
    );
}

/// The start a recording file holds.
fn recorded_start(path: &Path) -> PlayStart {
    let text = std::fs::read_to_string(path).expect("the recording");
    let script = InputScript::parse(&text).expect("parses");
    script.start.expect("a start")
}

#[test]
fn a_stall_is_recorded_as_the_most_a_frame_counts_and_replays_alike() {
    assert_eq!(recorded_dt(0.4), FixedTime::MAX_BACKLOG);
    assert_eq!(recorded_dt(1.0 / 60.0), 1.0 / 60.0);
    let run = |dt: f64| {
        let mut game = default_game();
        game.input_mut().press(Key::W);
        for _ in 0..3 {
            game.frame(dt);
        }
        PlayStart::capture(&mut game.world)
    };
    assert_eq!(run(0.4), run(recorded_dt(0.4)), "the same simulation");
}

#[test]
fn keys_egui_or_the_frame_dropped_are_not_in_the_recording() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let mut game = default_game();
    let mut recordings = Recordings::new(dir.path().to_path_buf());
    recordings.toggle();
    recordings.toggle();
    assert_eq!(recordings.start_frame(&mut game.world), None);
    assert!(
        !recordings.recording(),
        "F5 twice before a frame: no change"
    );
    recordings.feed(Buffered::Press(Key::W), true);
    recordings.end_frame(1.0 / 60.0);
    assert_eq!(recordings.line(Instant::now()), None, "nothing recorded");

    recordings.toggle();
    recordings.start_frame(&mut game.world);
    recordings.feed(Buffered::Mouse(Vec2::new(5.0, 0.0)), false);
    recordings.end_frame(0.5);
    assert_eq!(
        recordings.line(Instant::now()),
        Some(RecordLine::Recording(FixedTime::MAX_BACKLOG))
    );
    recordings.toggle();
    assert_eq!(recordings.start_frame(&mut game.world), None);
    let recorded = recordings.last().expect("written");
    let text = std::fs::read_to_string(&recorded.path).expect("the file");
    let script = InputScript::parse(&text).expect("parses");
    assert_eq!(script.dts, [FixedTime::MAX_BACKLOG]);
    assert!(
        script.events.is_empty(),
        "motion with the cursor free turned nothing in the game: {:?}",
        script.events
    );
    let name = recorded.path.file_name().map(|n| n.to_string_lossy());
    let shown = format!("recordings/{}", name.unwrap_or_default());
    assert_eq!(
        recordings.line(Instant::now()),
        Some(RecordLine::Saved(shown))
    );
    assert_eq!(
        recordings.line(Instant::now() + NOTICE),
        None,
        "for a while"
    );
}

#[test]
fn file_names_are_the_utc_second() {
    let at = |secs: u64| utc_stamp(UNIX_EPOCH + Duration::from_secs(secs));
    assert_eq!(at(0), "1970-01-01T00-00-00Z");
    assert_eq!(at(1_798_051_205), "2026-12-23T18-40-05Z");
    assert_eq!(at(1_709_251_199), "2024-02-29T23-59-59Z", "a leap day");
    assert_eq!(
        at(951_868_800),
        "2000-03-01T00-00-00Z",
        "after 2000's leap day"
    );
    let before = UNIX_EPOCH - Duration::from_secs(5);
    assert_eq!(
        utc_stamp(before),
        "1970-01-01T00-00-00Z",
        "a clock before 1970"
    );
}

#[test]
fn recordings_in_the_same_second_never_overwrite_each_other() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let folder = dir.path().join("made/recordings");
    let now = UNIX_EPOCH + Duration::from_secs(1_798_051_205);
    let scripts: Vec<InputScript> = (1..=3)
        .map(|n| InputScript {
            dts: vec![0.01; n],
            ..InputScript::default()
        })
        .collect();
    let paths: Vec<PathBuf> = scripts
        .iter()
        .map(|s| write_new(&folder, now, s).expect("written"))
        .collect();
    let names: Vec<_> = paths
        .iter()
        .map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    assert_eq!(
        names,
        [
            "2026-12-23T18-40-05Z.ron",
            "2026-12-23T18-40-05Z-2.ron",
            "2026-12-23T18-40-05Z-3.ron"
        ]
        .map(|n| Some(n.to_string()))
    );
    for (path, script) in paths.iter().zip(&scripts) {
        let text = std::fs::read_to_string(path).expect("the file");
        assert_eq!(&InputScript::parse(&text).expect("parses"), script);
    }
}

#[test]
fn a_recording_that_cannot_be_written_is_a_problem_not_a_panic() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let file = dir.path().join("a file");
    std::fs::write(&file, "not a folder").expect("a file");
    let mut game = default_game();
    let mut recordings = Recordings::new(file.join("recordings"));
    recordings.toggle();
    recordings.start_frame(&mut game.world);
    recordings.end_frame(0.01);
    let (path, problem) = recordings.stop(&mut game.world).expect("a problem");
    assert_eq!(path, file.join("recordings"));
    assert!(
        problem.starts_with("recording not saved: cannot create"),
        "{problem}"
    );
    assert!(matches!(
        recordings.line(Instant::now()),
        Some(RecordLine::Failed(_))
    ));
    assert_eq!(recordings.last(), None);
    assert_eq!(
        std::fs::read_to_string(&file).ok().as_deref(),
        Some("not a folder")
    );
}

#[test]
fn recordings_go_beside_the_settings_file() {
    let settings = Path::new("/home/me/.config/vidda/settings.conf");
    assert_eq!(
        recordings_folder(Some(settings)),
        Path::new("/home/me/.config/vidda/recordings")
    );
    assert_eq!(
        recordings_folder(Some(Path::new("settings.conf"))),
        Path::new("recordings")
    );
    assert_eq!(recordings_folder(None), Path::new("recordings"));
}
