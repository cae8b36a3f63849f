//! Scripted gameplay replayed headlessly: the input script in tests/scripts/ walks the
//! player into the garden wall, jumps onto it and drops off its far edge.

use std::process::Command;

use vidda::game::Settings;
use vidda::game::input::InputScript;
use vidda::headless::{RenderOptions, run};
use vidda::scene::default_scene;

const SCRIPT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/scripts/wall_jump_fall.ron"
);

/// The player after `frames` frames of the script: (position, grounded).
fn after(frames: u32) -> ([f64; 3], bool) {
    let opts = RenderOptions {
        width: 8,
        height: 8,
        frames,
        dt: 1.0 / 60.0,
        scene: default_scene(),
        input: Some(InputScript::load(std::path::Path::new(SCRIPT)).expect("script loads")),
        settings: Settings::default(),
    };
    let (report, _) = run(&opts).unwrap_or_else(|e| panic!("headless run: {e}"));
    (report.player.position, report.player.grounded)
}

/// `vidda render --size 8x8` with `args`, its image and report named `name` in `dir`;
/// the report.
fn cli_report(dir: &std::path::Path, args: &[&str], name: &str) -> serde_json::Value {
    let report = dir.join(format!("{name}.json"));
    let out = Command::new(env!("CARGO_BIN_EXE_vidda"))
        .args(["render", "--size", "8x8"])
        .args(args)
        .arg("--out")
        .arg(dir.join(format!("{name}.png")))
        .arg("--report")
        .arg(&report)
        .output()
        .expect("run vidda");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&std::fs::read(&report).expect("report")).expect("JSON")
}

#[test]
fn walks_into_the_wall_jumps_on_and_falls_off() {
    // The wall spans x −4.2..−3.8 (1 m tall); the player is 0.6 m wide, skin 1 cm.
    let ([x, y, _], grounded) = after(55);
    assert!(
        (x - -3.49).abs() < 1e-3 && y.abs() < 0.011 && grounded,
        "pressed against it: {x} {y}"
    );
    let ([x, y, _], grounded) = after(140);
    assert!(
        (-4.5..=-3.5).contains(&x) && (y - 1.01).abs() < 1e-3 && grounded,
        "on top: {x} {y}"
    );
    let ([x, y, z], grounded) = after(260);
    assert!(
        x < -4.5 && y < 0.02 && grounded,
        "dropped off the far side: {x} {y}"
    );
    assert!((z - 6.0).abs() < 1e-6, "never moved along the wall: {z}");
}

#[test]
fn the_cli_replays_the_same_script() {
    let scratch = tempfile::tempdir().expect("temporary folder");
    let json = cli_report(
        scratch.path(),
        &["--frames", "260", "--input", SCRIPT],
        "gameplay",
    );
    let x = json["player"]["position"][0].as_f64().expect("x");
    assert_eq!(json["player"]["grounded"], true);
    assert_eq!(
        (x * 1e6).round(),
        (after(260).0[0] * 1e6).round(),
        "CLI and library agree"
    );
}

/// A recorded play: W held throughout, a jump, a turn, frame times that change.
fn recorded_play() -> (vidda::game::record::Recorder, Vec<(bool, bool, f32, f64)>) {
    use vidda::game::Key;
    let mut recorder = vidda::game::record::Recorder::new([]);
    let mut play = Vec::new();
    for frame in 0..90u32 {
        let (press_w, jump) = (frame == 0, frame == 30);
        let turn = if (40..50).contains(&frame) { 12.0 } else { 0.0 };
        let dt = [1.0 / 30.0, 1.0 / 144.0, 1.0 / 60.0][frame as usize % 3];
        if press_w {
            recorder.press(Key::W);
        }
        if jump {
            recorder.press(Key::Space);
            recorder.release(Key::Space);
        }
        recorder.mouse(glam::Vec2::new(turn, 0.0));
        recorder.end_frame(dt);
        play.push((press_w, jump, turn, dt));
    }
    (recorder, play)
}

#[test]
fn a_recording_plays_to_its_end_with_its_own_frame_times() {
    use vidda::game::{Body, Game, Key};
    let (recorder, play) = recorded_play();
    let scratch = tempfile::tempdir().expect("temporary folder");
    let file = scratch.path().join("rec.ron");
    let text = ron::to_string(&recorder.finish()).expect("written");
    std::fs::write(&file, text).expect("the recording");
    // The same play lived through the game itself, no renderer.
    let mut game = Game::new(Settings::default());
    vidda::scene::spawn_scene(&mut game.world, &default_scene()).expect("scene");
    for &(press_w, jump, turn, dt) in &play {
        {
            let mut input = game.input_mut();
            input.cursor_grabbed = true;
            if press_w {
                input.press(Key::W);
            }
            if jump {
                input.press(Key::Space);
                input.release(Key::Space);
            }
            input.add_mouse_delta(glam::Vec2::new(turn, 0.0));
        }
        game.frame(dt);
    }
    let lived = *game
        .world
        .query::<&Body>()
        .single(&game.world)
        .expect("a player");
    let replay = |n: u32| {
        let input = ["--input", file.to_str().expect("a UTF-8 path")];
        let json = cli_report(scratch.path(), &input, &format!("replay{n}"));
        assert_eq!(json["frames"], 90, "no --frames: the whole recording");
        json["player"].clone()
    };
    let (first, second) = (replay(1), replay(2));
    assert_eq!(
        first.to_string(),
        second.to_string(),
        "the same bytes twice"
    );
    for axis in 0..3 {
        let replayed = first["position"][axis].as_f64().expect("a coordinate");
        assert!(
            (replayed - lived.position[axis]).abs() < 1e-9,
            "axis {axis}: replayed {replayed}, lived {}",
            lived.position[axis]
        );
    }
    let spawn = default_scene().spawn.as_dvec3();
    let walked = (lived.position - spawn).length();
    assert!(walked > 1.0, "the play walked {walked} m");
}

#[test]
fn a_recording_begun_mid_play_replays_with_its_own_scene_and_settings() {
    use vidda::game::record::{PlayStart, Recorder};
    use vidda::game::{Body, Game, Key};
    let settings = Settings {
        walk_speed: 6.5,
        gravity: 7.0,
        ..Settings::default()
    };
    let mut game = Game::new(settings.clone());
    vidda::scene::spawn_scene(&mut game.world, &default_scene()).expect("scene");
    let mut recorder = None;
    let mut start = None;
    for frame in 0..120u32 {
        if frame == 50 {
            // W is held from frame 10: the recording begins with it down.
            start = PlayStart::capture(&mut game.world);
            recorder = Some(Recorder::new([Key::W]));
        }
        let dt = [1.0 / 60.0, 1.0 / 90.0][frame as usize % 2];
        {
            let mut input = game.input_mut();
            input.cursor_grabbed = true;
            if frame == 10 {
                input.press(Key::W);
            }
            if frame == 70 {
                input.press(Key::Space);
                input.release(Key::Space);
            }
        }
        if let Some(r) = recorder.as_mut() {
            if frame == 70 {
                r.press(Key::Space);
                r.release(Key::Space);
            }
            r.end_frame(dt);
        }
        game.frame(dt);
    }
    let lived = *game
        .world
        .query::<&Body>()
        .single(&game.world)
        .expect("a player");
    let mut script = recorder.expect("recording").finish();
    script.start = start;
    script.settings = settings
        .to_map()
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let captured = vidda::scene::capture_scene(&mut game.world);
    let file = vidda::scene::file::SceneFile::from_desc(&captured);
    script.scene = Some(file.to_ron().expect("the scene as text"));
    let scratch = tempfile::tempdir().expect("temporary folder");
    let path = scratch.path().join("mid.ron");
    std::fs::write(&path, ron::to_string(&script).expect("written")).expect("the recording");
    // --scene names another scene: the recording's own wins.
    let args = [
        "--input",
        path.to_str().expect("UTF-8"),
        "--scene",
        "stress:10",
    ];
    let json = cli_report(scratch.path(), &args, "mid");
    assert_eq!(json["frames"], 70);
    assert_eq!(json["settings"]["walk_speed"], 6.5);
    for axis in 0..3 {
        let replayed = json["player"]["position"][axis]
            .as_f64()
            .expect("a coordinate");
        assert!(
            (replayed - lived.position[axis]).abs() < 1e-9,
            "axis {axis}: replayed {replayed}, lived {}",
            lived.position[axis]
        );
    }
}
