//! The `vidda` binary as a user runs it: outputs, reports and exit codes.

use std::process::Command;

fn vidda(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_vidda"))
        .args(args)
        .output()
        .expect("run vidda")
}

/// This test's own folder, removed when it is dropped: tests write nowhere else.
fn scratch() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary folder")
}

#[test]
fn render_writes_png_and_report() {
    let dir = scratch();
    let (png, json) = (dir.path().join("cli.png"), dir.path().join("cli.json"));
    let out = vidda(&[
        "render",
        "--size",
        "48x27",
        "--frames",
        "3",
        "--out",
        png.to_str().unwrap(),
        "--report",
        json.to_str().unwrap(),
        "--set",
        "exposure=1.5",
    ]);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let image = image::open(&png).expect("a PNG was written").to_rgba8();
    assert_eq!(image.dimensions(), (48, 27));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).expect("report written")).expect("JSON");
    assert_eq!(report["frames"], 3);
    assert_eq!(report["settings"]["exposure"], 1.5);
    for key in ["adapter", "backend", "draw_calls", "triangles", "player"] {
        assert!(!report[key].is_null(), "report has {key}");
    }
    for phase in ["simulation", "extract_upload", "encode_submit"] {
        assert!(
            report["cpu_ms"][phase]["median"].is_number(),
            "report times {phase}"
        );
    }
}

#[test]
#[cfg(unix)]
fn output_to_a_pipe_is_written_in_place() {
    use std::os::unix::fs::FileTypeExt;
    // Like writing to the null device as root: a rename would replace the node with a file.
    let dir = scratch();
    let fifo = dir.path().join("out.pipe");
    let made = Command::new("mkfifo").arg(&fifo).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo");
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).expect("read the pipe"))
    };
    let out = vidda(&["render", "--size", "8x8", "--out", fifo.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let png = image::load_from_memory(&reader.join().unwrap()).expect("a PNG came through");
    assert_eq!((png.width(), png.height()), (8, 8));
    let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(kind.is_fifo(), "the pipe is still a pipe");
}

#[test]
fn bad_settings_exit_2_and_list_valid_keys() {
    let dir = scratch();
    let png = dir.path().join("never.png");
    for (arg, needle) in [
        ("exposur=1", "exposur"),
        ("exposure=nan", "exposure"),
        ("fov=1000", "fov"),
    ] {
        let out = vidda(&[
            "render",
            "--size",
            "8x8",
            "--out",
            png.to_str().unwrap(),
            "--set",
            arg,
        ]);
        assert_eq!(out.status.code(), Some(2), "--set {arg}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains(needle) && stderr.contains("walk_speed"),
            "{stderr}"
        );
        assert!(!png.exists(), "a rejected run writes nothing");
    }
}

#[test]
fn bad_flags_exit_2_with_a_message() {
    for args in [
        &["render", "--size", "0x10"][..],
        &["render", "--size", "big"][..],
        &["render", "--dt", "-1"][..],
        // More than one frame's cap of game time would be cut short without a word.
        &["render", "--dt", "1"][..],
        // A folder that is not there is refused before the render, not after it.
        &["render", "--out", "/nonexistent/shot.png"][..],
        &["render", "--report", "/nonexistent/report.json"][..],
        &["render", "--frames", "0"][..],
        // PNG data under another name would mislead whatever opens it.
        &["render", "--out", "shot.jpg"][..],
        // An empty cloud layer would draw no clouds with no sign of why.
        &["render", "--set", "cloud_bottom=2000"][..],
        &["render", "--scene", "nowhere"][..],
        &["render", "--input", "/nonexistent/script.ron"][..],
        // Flags a suite cannot use are refused, not silently ignored.
        &["bench", "sphere", "--set", "exposure=2"][..],
        &["bench", "physics", "--scene", "stress"][..],
        &["bench", "clouds", "--set", "cloud_stepz=3"][..],
        // The window's flags before a subcommand would be ignored there.
        &["--size", "8x8", "render"][..],
        &["--state-file", "s.json", "bench", "sphere"][..],
        &["play", "--size", "0x3"][..],
    ] {
        let out = vidda(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(!out.stderr.is_empty(), "{args:?} explains itself");
    }
}

#[test]
fn play_without_a_display_points_to_render() {
    let out = Command::new(env!("CARGO_BIN_EXE_vidda"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run vidda");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("vidda render"), "{stderr}");
}

#[test]
#[cfg(target_os = "linux")]
fn no_adapter_fails_with_a_way_to_get_one() {
    // No Metal on Linux: the instance finds no adapter at all.
    let dir = scratch();
    let png = dir.path().join("never.png");
    let out = Command::new(env!("CARGO_BIN_EXE_vidda"))
        .args(["render", "--size", "8x8", "--out", png.to_str().unwrap()])
        .env("WGPU_BACKEND", "metal")
        .output()
        .expect("run vidda");
    assert_eq!(out.status.code(), Some(3));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("mesa-vulkan-drivers"), "{stderr}");
}

#[test]
fn scene_files_load_and_bad_ones_exit_2_with_the_place() {
    let dir = scratch();
    let good = dir.path().join("scene_ok.ron");
    let png = dir.path().join("scene.png");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenes/default.ron"),
        &good,
    )
    .expect("copy the default scene");
    let render = |scene: &std::path::Path| {
        vidda(&[
            "render",
            "--size",
            "8x8",
            "--out",
            png.to_str().unwrap(),
            "--scene",
            scene.to_str().unwrap(),
        ])
    };
    let out = render(&good);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bad = dir.path().join("scene_bad.ron");
    std::fs::write(
        &bad,
        "(\n  materials: [\n    (name: \"x\", base_color: (1, 1, 1, 1),,\n",
    )
    .unwrap();
    let out = render(&bad);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("scene_bad.ron:3:"),
        "file and line: {stderr}"
    );
}

#[test]
fn a_clean_render_prints_nothing_on_stderr() {
    // No Wayland session and no XDG_RUNTIME_DIR, as on a server or in CI: nothing may
    // probe a display (libwayland then printed "error: XDG_RUNTIME_DIR is invalid…").
    let dir = scratch();
    let png = dir.path().join("quiet.png");
    let out = Command::new(env!("CARGO_BIN_EXE_vidda"))
        .args(["render", "--size", "16x9", "--out", png.to_str().unwrap()])
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("RUST_LOG")
        .env_remove("NODEVICE_SELECT")
        .output()
        .expect("run vidda");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "",
        "a successful render is silent on stderr"
    );
    assert!(png.is_file());
}

/// A GPU test run in-process by `in_process_gpu_tests_print_nothing_from_the_loader`.
#[test]
fn a_device_for_the_quiet_harness_test() {
    let gpu = vidda::render::Gpu::headless().expect("a GPU adapter");
    assert!(!gpu.adapter_summary().0.is_empty());
    // What the parent test expects NODEVICE_SELECT to be once a device exists.
    if let Ok(want) = std::env::var("VIDDA_EXPECT_NODEVICE_SELECT") {
        assert_eq!(std::env::var("NODEVICE_SELECT").ok(), Some(want));
    }
}

#[test]
fn in_process_gpu_tests_print_nothing_from_the_loader() {
    // This test binary runs one of its own GPU tests, in a process where nothing set
    // NODEVICE_SELECT (as under `cargo test` on a server): the harness never runs
    // vidda's `main`, so before, the Vulkan loader's device-select layer made
    // libwayland print "error: XDG_RUNTIME_DIR is invalid…" into the test output.
    let out = Command::new(std::env::current_exe().expect("the test binary"))
        .args([
            "cli::a_device_for_the_quiet_harness_test",
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("NODEVICE_SELECT")
        .env_remove("RUST_LOG")
        .env("VIDDA_EXPECT_NODEVICE_SELECT", "1")
        .output()
        .expect("run the test binary");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(
        out.status.success() && stdout.contains("1 passed"),
        "{stdout}{stderr}"
    );
    assert!(
        !stderr.contains("XDG_RUNTIME_DIR") && !stdout.contains("XDG_RUNTIME_DIR"),
        "the loader stays quiet in-process: {stderr}"
    );
}

#[test]
fn quieting_the_loader_keeps_what_the_user_set() {
    // The user's own NODEVICE_SELECT (here 0: keep the layer) is left as it is.
    let out = Command::new(std::env::current_exe().expect("the test binary"))
        .args([
            "cli::a_device_for_the_quiet_harness_test",
            "--exact",
            "--test-threads=1",
        ])
        .env("NODEVICE_SELECT", "0")
        .env("VIDDA_EXPECT_NODEVICE_SELECT", "0")
        .output()
        .expect("run the test binary");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
