//! The window under Xvfb, played with real X input events (xdotool: keys, clicks,
//! relative mouse motion under the grab) the way a person plays it: look, walk, jump,
//! exposure and cloud-range keys, the level editor's select, drag and save, the panel
//! and its exposure slider, a scene edited while playing, an F5 recording replayed headless to the same end, resize, minimise
//! and restore, and the close button's WM_DELETE_WINDOW. After each step a screenshot
//! of the window, read back from the X server, shows what a player would see; the
//! game's `--state-file` gives the exact numbers. A second test destroys the window
//! from outside.
//!
//! Skipped, with a message, where Xvfb, xdotool, xprop or python3-xlib is missing.
//! Screenshots are kept in the test's folder and copied to
//! `target/tmp/failures/window/` when a test fails.

mod edit;
mod record;
mod x11;

use std::path::Path;
use std::time::{Duration, Instant};

use x11::{Game, KeepOnFailure, Xvfb, brightness, cores_busy, crop, difference};

/// A small window keeps frames fast on one rasterizer thread.
const SIZE: &str = "480x300";
const SECONDS: fn(u64) -> Duration = Duration::from_secs;

fn horizontal(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// A click grabs the cursor; then relative motion turns the view.
fn look_around(x: &Xvfb, game: &mut Game) {
    x.xdotool(&["windowfocus", "--sync", &game.window]);
    x.xdotool(&[
        "mousemove",
        "--window",
        &game.window,
        "240",
        "150",
        "click",
        "1",
    ]);
    let before = game.wait("the click grabs the cursor", SECONDS(20), |s| s.grabbed);
    let still = game.shot("0-start");
    game.settle();
    let noise = difference(&still, &game.shot("0-start-again"));
    x.xdotool(&["mousemove_relative", "--", "120", "0"]);
    let turned = game.wait("the mouse turns the view", SECONDS(20), |s| {
        (s.yaw - before.yaw).abs() > 0.2
    });
    assert!(
        turned.yaw < before.yaw,
        "moving right turns right (yaw falls)"
    );
    game.settle();
    let change = difference(&still, &game.shot("1-turned"));
    eprintln!("turn: image changed {change:.4} (still: {noise:.4})");
    assert!(
        change > 0.04 && change > 4.0 * noise,
        "the view turned: mean change {change:.4}, between still frames {noise:.4}"
    );
}

/// Holding W walks; Space jumps and the player lands again.
fn walk_and_jump(x: &Xvfb, game: &mut Game) {
    let start = game.settle();
    let before = game.shot("1-turned-again");
    x.xdotool(&["keydown", "w"]);
    game.wait("holding W walks 1.5 m", SECONDS(30), |s| {
        horizontal(s.position, start.position) > 1.5
    });
    x.xdotool(&["keyup", "w"]);
    let stopped = game.settle();
    let walked = game.shot("2-walked");
    let change = difference(&before, &walked);
    eprintln!("walk: image changed {change:.4}");
    assert!(change > 0.02, "the view moved with the player: {change:.4}");
    assert!(stopped.grounded, "walking on the floor");

    let ground = stopped.position[1];
    x.xdotool(&["key", "space"]);
    let up = game.wait("Space jumps", SECONDS(20), |s| s.position[1] > ground + 0.3);
    assert!(!up.grounded, "in the air");
    game.shot("3-jumping");
    let landed = game.wait("and lands", SECONDS(20), |s| {
        s.grounded && s.frame > up.frame && (s.position[1] - ground).abs() < 0.05
    });
    eprintln!(
        "jump: {:.2} m up, landed at {:.3}",
        up.position[1] - ground,
        landed.position[1]
    );
    game.settle();
    let back = difference(&walked, &game.shot("3-landed"));
    eprintln!("landed: the view differs {back:.4} from before the jump");
    assert!(
        back < 0.03,
        "back on the ground, the view is as before the jump: {back:.4}"
    );
}

/// Q darkens, E brightens; 1 and 2 shorten and lengthen the cloud range.
fn exposure_and_clouds(x: &Xvfb, game: &mut Game) {
    let start = game.settle();
    let normal = brightness(&game.shot("4-exposure"), u32::MAX);
    x.xdotool(&["key", "q", "q", "q"]);
    let darker = start.exposure / 1.1f32.powi(3);
    game.wait("Q lowers exposure", SECONDS(20), |s| {
        (s.exposure - darker).abs() < 1e-3
    });
    game.settle();
    let dark = brightness(&game.shot("4-darker"), u32::MAX);
    x.xdotool(&["key", "e", "e", "e", "e", "e", "e"]);
    let brighter = start.exposure * 1.1f32.powi(3);
    game.wait("E raises exposure", SECONDS(20), |s| {
        (s.exposure - brighter).abs() < 1e-3
    });
    game.settle();
    let bright = brightness(&game.shot("4-brighter"), u32::MAX);
    eprintln!("exposure: brightness {normal:.3} → Q {dark:.3} → E {bright:.3}");
    assert!(dark < normal - 0.02, "Q darkens: {normal:.3} → {dark:.3}");
    assert!(
        bright > normal + 0.02,
        "E brightens: {normal:.3} → {bright:.3}"
    );

    let range = start.cloud_range;
    x.xdotool(&["key", "1"]);
    game.wait("1 shortens the cloud range", SECONDS(20), |s| {
        (s.cloud_range - range / 1.25).abs() < 0.5
    });
    x.xdotool(&["key", "2", "2"]);
    game.wait("2 lengthens it", SECONDS(20), |s| {
        (s.cloud_range - range * 1.25).abs() < 0.5
    });
}

/// F1 opens the panel; dragging the exposure slider changes exposure and its number.
fn panel_and_slider(x: &Xvfb, game: &mut Game) {
    let before = game.shot("5-before-panel");
    x.xdotool(&["key", "F1"]);
    let open = game.wait("F1 opens the panel", SECONDS(20), |s| {
        s.panel && !s.grabbed && s.exposure_slider.is_some()
    });
    game.settle();
    let panel = game.shot("5-panel");
    let [x0, y0, x1, y1] = open.exposure_slider.unwrap_or_default().map(|v| v as u32);
    // The panel sits at the right edge; the slider is inside it.
    let right = [x0.saturating_sub(20), 0, 480, 300];
    let change = difference(&crop(&before, right), &crop(&panel, right));
    eprintln!("panel: its area changed {change:.4}; exposure rail at {x0},{y0}..{x1},{y1}");
    assert!(change > 0.1, "the panel appeared: {change:.4}");
    // Its number box and label follow the rail on the same row.
    let number = [x1, y0, x1 + 60, y1];
    let y = ((y0 + y1) / 2).to_string();
    let at = |f: f32| ((x0 as f32 + f * (x1 - x0) as f32) as u32).to_string();
    x.xdotool(&[
        "mousemove",
        "--window",
        &game.window,
        &at(0.3),
        &y,
        "mousedown",
        "1",
    ]);
    game.settle();
    x.xdotool(&["mousemove", "--window", &game.window, &at(0.6), &y]);
    game.settle();
    x.xdotool(&["mousemove", "--window", &game.window, &at(0.9), &y]);
    game.settle();
    x.xdotool(&["mouseup", "1"]);
    let dragged = game.wait("the drag raises exposure", SECONDS(20), |s| {
        s.exposure > open.exposure * 1.5
    });
    game.settle();
    let after = game.shot("5-dragged");
    let shown = difference(&crop(&panel, number), &crop(&after, number));
    eprintln!(
        "slider: exposure {:.2} → {:.2}; its number changed {shown:.4}",
        open.exposure, dragged.exposure
    );
    assert!(
        shown > 0.02,
        "the number beside the slider changed: {shown:.4}"
    );
    assert!(
        brightness(&after, x0) > brightness(&panel, x0) + 0.02,
        "the scene left of the panel got brighter"
    );
    x.xdotool(&["key", "F1"]);
    game.wait("F1 closes the panel", SECONDS(20), |s| !s.panel);
}

/// A key let go while egui has the keyboard is still let go: hold W, click into the
/// exposure's number box (egui now takes key events), release W, and the player stops.
fn release_while_typing(x: &Xvfb, game: &mut Game) {
    x.xdotool(&["key", "F1"]);
    let open = game.wait("F1 opens the panel", SECONDS(20), |s| {
        s.panel && s.exposure_slider.is_some()
    });
    let start = game.settle();
    x.xdotool(&["keydown", "w"]);
    game.wait("holding W walks", SECONDS(30), |s| {
        horizontal(s.position, start.position) > 0.5
    });
    let [_, y0, x1, y1] = open.exposure_slider.unwrap_or_default().map(|v| v as u32);
    let (bx, by) = ((x1 + 25).to_string(), ((y0 + y1) / 2).to_string());
    x.xdotool(&[
        "mousemove",
        "--window",
        &game.window,
        &bx,
        &by,
        "click",
        "1",
    ]);
    game.wait("the value box has the keyboard", SECONDS(20), |s| s.typing);
    x.xdotool(&["keyup", "w"]);
    game.settle();
    let released = game.settle();
    std::thread::sleep(Duration::from_secs(1));
    let later = game.settle();
    let drift = horizontal(later.position, released.position);
    eprintln!("released while typing: {drift:.3} m walked in the second after");
    assert!(
        drift < 0.05,
        "W was let go: the player walked on {drift:.2} m"
    );
    // Leave the number box, then close the panel.
    x.xdotool(&["key", "Escape"]);
    game.settle();
    x.xdotool(&["key", "F1"]);
    game.wait("F1 closes the panel", SECONDS(20), |s| !s.panel);
}

/// Editing the scene file while playing respawns it; the player stays put. A broken
/// file is reported with its line and column and the old scene plays on.
fn edit_scene(game: &mut Game, scene: &Path, text: &str) {
    let start = game.settle();
    let at = text.find("entities: [").expect("the scene lists entities");
    let line = text[..at].matches('\n').count() + 1;
    let column = at - text[..at].rfind('\n').map_or(0, |n| n + 1) + "entities: [ ".len() + 1;
    std::fs::write(scene, text.replacen("entities: [", "entities: [ oops", 1))
        .expect("break the scene");
    let broken = game.wait("a broken scene is reported", SECONDS(10), |s| {
        !s.problems.is_empty()
    });
    let problem = &broken.problems[0];
    let place = format!("scene.ron:{line}:{column}: ");
    assert!(problem.contains(&place), "{place}: {problem}");
    assert_eq!(broken.meshes, start.meshes, "the old scene plays on");
    // The fix also takes the triangle's mesh away, so the change is countable.
    let fewer = text.replacen("mesh: Some(Triangle),", "", 1);
    assert_ne!(fewer, text, "the default scene has a triangle");
    std::fs::write(scene, fewer).expect("fix the scene");
    let saved = Instant::now();
    let fixed = game.wait("the fixed scene is respawned", SECONDS(10), |s| {
        s.problems.is_empty() && s.reloads > start.reloads
    });
    eprintln!("scene reload: seen {:?} after the save", saved.elapsed());
    assert_eq!(fixed.meshes + 1, start.meshes, "one mesh fewer");
    assert!(
        horizontal(fixed.position, start.position) < 0.01 && fixed.yaw == start.yaw,
        "the player keeps place and view: {:?} → {:?}",
        start.position,
        fixed.position
    );
}

/// Mean red and blue of `image`, 0..255.
fn red_blue(image: &image::RgbImage) -> (f64, f64) {
    let n = f64::from(image.width() * image.height()).max(1.0);
    let mean = |c: usize| image.pixels().map(|p| f64::from(p[c])).sum::<f64>() / n;
    (mean(0), mean(2))
}

/// Saving a broken shader shows its error (file:line:column) over the game, which
/// draws on; the fix shows at once (here: red and blue swapped), the original again.
fn edit_shader(game: &mut Game, shaders: &Path) {
    let file = shaders.join("tonemap.wgsl");
    let original = std::fs::read_to_string(&file).expect("the tonemap shader");
    let start = game.settle();
    let before = game.shot("6-before-shader");
    let broken = format!("{original}\nfn broken() {{ let x = ; }}\n");
    let place = format!(
        "tonemap.wgsl:{}:{}: ",
        broken.lines().count(),
        "fn broken() { let x = ".len() + 1
    );
    std::fs::write(&file, &broken).expect("break the shader");
    let reported = game.wait("a broken shader is reported", SECONDS(10), |s| {
        !s.problems.is_empty()
    });
    assert!(
        reported.problems[0].contains(&place),
        "{place}: {:?}",
        reported.problems
    );
    game.settle();
    let shown = game.shot("6-shader-error");
    let (w, h) = shown.dimensions();
    let corner = [0, h - 40, w / 2, h];
    let change = difference(&crop(&before, corner), &crop(&shown, corner));
    eprintln!("shader error: the lower left corner changed {change:.4}");
    assert!(change > 0.01, "the error shows over the game: {change:.4}");

    let swapped = original.replace(
        "var encoded = linear_to_srgb(mapped);",
        "var encoded = linear_to_srgb(mapped).bgr;",
    );
    std::fs::write(&file, swapped).expect("fix the shader");
    let saved = Instant::now();
    game.wait("the fixed shader is used", SECONDS(10), |s| {
        s.problems.is_empty() && s.reloads > start.reloads
    });
    eprintln!("shader reload: seen {:?} after the save", saved.elapsed());
    game.settle();
    let (red, blue) = red_blue(&before);
    let (new_red, new_blue) = red_blue(&game.shot("6-shader-fixed"));
    eprintln!("shader fix: red, blue ({red:.0}, {blue:.0}) → ({new_red:.0}, {new_blue:.0})");
    assert!(
        blue > red && new_red > new_blue,
        "the fixed shader's swap shows: ({red:.0}, {blue:.0}) → ({new_red:.0}, {new_blue:.0})"
    );
    std::fs::write(&file, original).expect("restore the shader");
    game.wait("the original shader is back", SECONDS(10), |s| {
        s.reloads > start.reloads + 1
    });
}

/// A resize reaches the game and the screenshot has the new size; minimised, the
/// game neither draws nor simulates, and restored it goes on; the same unmapped alone.
fn resize_minimise_restore(x: &Xvfb, game: &mut Game) {
    x.xdotool(&["windowsize", &game.window, "400", "260"]);
    game.wait("the resize reaches the game", SECONDS(20), |s| {
        s.window == [400, 260]
    });
    game.settle();
    assert_eq!(game.shot("7-resized").dimensions(), (400, 260));

    // What a window manager does to minimise: the EWMH hidden state, then unmap.
    let w = game.window.clone();
    x.run(
        "xprop",
        &[
            "-id",
            &w,
            "-f",
            "_NET_WM_STATE",
            "32a",
            "-set",
            "_NET_WM_STATE",
            "_NET_WM_STATE_HIDDEN",
        ],
    );
    x.xdotool(&["windowunmap", &w]);
    std::thread::sleep(Duration::from_secs(1));
    let frozen = game.state().map(|s| s.frame);
    let hidden = cores_busy(game.pid(), SECONDS(2));
    eprintln!("minimised: {hidden:.3} cores busy");
    assert!(
        hidden < 0.1,
        "minimised, the game waits: {hidden:.2} cores busy"
    );
    assert_eq!(
        game.state().map(|s| s.frame),
        frozen,
        "no frames while minimised"
    );

    x.run("xprop", &["-id", &w, "-remove", "_NET_WM_STATE"]);
    x.xdotool(&["windowmap", &w]);
    let frame = frozen.unwrap_or(0);
    game.wait("frames resume when restored", SECONDS(20), |s| {
        s.frame > frame + 2
    });

    // Unmapped with no hidden state, as some tiling window managers leave a window on
    // another workspace: nothing can be seen, so nothing is drawn either.
    x.xdotool(&["windowunmap", &w]);
    std::thread::sleep(Duration::from_secs(1));
    let frozen = game.state().map(|s| s.frame);
    let unmapped = cores_busy(game.pid(), SECONDS(2));
    eprintln!("unmapped: {unmapped:.3} cores busy");
    assert!(
        unmapped < 0.1,
        "unmapped, the game waits: {unmapped:.2} cores busy"
    );
    assert_eq!(
        game.state().map(|s| s.frame),
        frozen,
        "no frames while unmapped"
    );
    x.xdotool(&["windowmap", &w]);
    let frame = frozen.unwrap_or(0);
    game.wait("frames resume when mapped", SECONDS(20), |s| {
        s.frame > frame + 2
    });
    let shown = cores_busy(game.pid(), SECONDS(2));
    eprintln!("restored: {shown:.3} cores busy");
    assert!(
        shown > 0.15,
        "restored, frames go on: {shown:.2} cores busy"
    );
    game.shot("8-restored");
}

#[test]
fn a_player_looks_walks_jumps_tunes_and_closes_the_window() {
    let Some(python) = x11::tools() else { return };
    let x = Xvfb::start(python);
    let scratch = tempfile::tempdir().expect("temporary folder");
    let scene = scratch.path().join("scene.ron");
    let default = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/default.ron");
    let text = std::fs::read_to_string(default).expect("the default scene");
    std::fs::write(&scene, &text).expect("a scene to edit");
    let scene_arg = scene.to_string_lossy().into_owned();
    // A copy of shaders/ (parts in its folders) to edit, read by the game instead of
    // the source tree's.
    let shaders = scratch.path().join("shaders");
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    for name in vidda::render::shaders::wgsl_names(&source, 4) {
        let to = shaders.join(&name);
        std::fs::create_dir_all(to.parent().expect("in the folder")).expect("a shader folder");
        std::fs::copy(source.join(&name), to).expect("copy a shader");
    }
    let mut game = Game::launch(
        &x,
        scratch.path(),
        &["--size", SIZE, "--scene", &scene_arg],
        &[("VIDDA_SHADERS", &shaders)],
    );
    let _keep = KeepOnFailure(game.shots().to_path_buf());

    // First, from the spawn: the editor's click needs a known view.
    edit::select_drag_and_save(&x, &mut game, &scene);
    look_around(&x, &mut game);
    walk_and_jump(&x, &mut game);
    exposure_and_clouds(&x, &mut game);
    edit_scene(&mut game, &scene, &text);
    edit_shader(&mut game, &shaders);
    // After the scene edit: the recording holds the scene as it is now.
    record::record_and_replay(&x, &mut game, scratch.path());
    // Last before the window steps: the drag leaves a bright exposure.
    panel_and_slider(&x, &mut game);
    release_while_typing(&x, &mut game);
    resize_minimise_restore(&x, &mut game);

    record::start_another(&x, &mut game);

    // The close button: WM_DELETE_WINDOW, as a window manager sends it.
    x.helper(&["delete", &game.window]);
    let status = game.wait_exit(SECONDS(20));
    let log = game.stderr();
    assert!(status.success(), "exit {status}; stderr:\n{log}");
    assert!(!log.contains("panicked"), "{log}");
    record::both_saved(scratch.path());
    if log.contains("did not release the window") {
        // The driver's swapchain hang, ended by the watchdog: a pass, said out loud.
        eprintln!("close: the release watchdog ended the process");
    }
}

#[test]
fn a_window_destroyed_from_outside_ends_the_game_cleanly() {
    let Some(python) = x11::tools() else { return };
    let x = Xvfb::start(python);
    let scratch = tempfile::tempdir().expect("temporary folder");
    let mut game = Game::launch(&x, scratch.path(), &["--size", "160x100"], &[]);
    // XDestroyWindow from outside: a clean exit, not a panic in Surface::configure.
    x.xdotool(&["windowclose", &game.window]);
    let status = game.wait_exit(SECONDS(20));
    let log = game.stderr();
    assert!(status.success(), "exit {status}; stderr:\n{log}");
    assert!(!log.contains("panicked"), "{log}");
    assert!(
        !log.contains("XDG_RUNTIME_DIR"),
        "probed Wayland on X11:\n{log}"
    );
}
