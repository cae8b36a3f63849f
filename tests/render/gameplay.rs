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
    let dir = scratch.path();
    let report = dir.join("gameplay.json");
    let out = Command::new(env!("CARGO_BIN_EXE_vidda"))
        .args([
            "render", "--size", "8x8", "--frames", "260", "--input", SCRIPT,
        ])
        .args(["--out", dir.join("gameplay.png").to_str().unwrap()])
        .args(["--report", report.to_str().unwrap()])
        .output()
        .expect("run vidda");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&report).expect("report")).expect("JSON");
    let x = json["player"]["position"][0].as_f64().expect("x");
    assert_eq!(json["player"]["grounded"], true);
    assert_eq!(
        (x * 1e6).round(),
        (after(260).0[0] * 1e6).round(),
        "CLI and library agree"
    );
}
