//! The level editor in the window: F2, a press on a box, a drag and Ctrl+S change the
//! scene file in that box's position line alone, and the live reload leaves the
//! game's own save alone.

use std::path::Path;

use glam::{Vec2, Vec3};
use vidda::render::extract::{CameraView, view_projection};

use super::SECONDS;
use super::x11::{Game, Xvfb, wait_until};

/// The first crate's front face in the default scene (entry 6, at (-3, 0.5, -2)).
const CRATE_FACE: Vec3 = Vec3::new(-3.0, 0.5, -1.5);

/// Where `point` is in the window, pixels, seen by the camera of the state file.
fn pixel(camera: &CameraView, window: [u32; 2], point: Vec3) -> Vec2 {
    let size = Vec2::new(window[0] as f32, window[1] as f32);
    let ndc = view_projection(camera, size.x / size.y).project_point3(point);
    Vec2::new((ndc.x + 1.0) / 2.0 * size.x, (1.0 - ndc.y) / 2.0 * size.y)
}

/// From the spawn, before anything moved the player: the crate is in view.
pub fn select_drag_and_save(x: &Xvfb, game: &mut Game, scene: &Path) {
    let before = std::fs::read_to_string(scene).expect("the scene file");
    x.xdotool(&["windowfocus", "--sync", &game.window]);
    x.xdotool(&["key", "F2"]);
    let editing = game.wait("F2 turns edit mode on", SECONDS(20), |s| {
        s.editing && !s.grabbed
    });
    let (position, forward, fov_y, near) = editing.camera.expect("the camera");
    let camera = CameraView {
        position: Vec3::from_array(position),
        forward: Vec3::from_array(forward),
        fov_y,
        near,
    };
    let at = |p: Vec3| {
        let px = pixel(&camera, editing.window, p);
        [format!("{:.0}", px.x), format!("{:.0}", px.y)]
    };
    let [ax, ay] = at(CRATE_FACE);
    x.xdotool(&["mousemove", "--window", &game.window, &ax, &ay]);
    x.xdotool(&["mousedown", "1"]);
    game.wait("a press selects the crate", SECONDS(20), |s| {
        s.selected == Some(6)
    });
    // A metre to the right on its level, in steps as a hand moves.
    for step in 1..=4 {
        let [bx, by] = at(CRATE_FACE + Vec3::X * step as f32 / 4.0);
        x.xdotool(&["mousemove", "--window", &game.window, &bx, &by]);
    }
    x.xdotool(&["mouseup", "1"]);
    let dragged = game.settle();
    game.shot("0-edit-dragged");
    x.xdotool(&["key", "ctrl+s"]);
    let saved = wait_until(SECONDS(20), || {
        let now = std::fs::read_to_string(scene).ok()?;
        (now != before).then_some(now)
    })
    .unwrap_or_else(|| game.fail("Ctrl+S did not change the scene file"));
    let changed: Vec<(&str, &str)> = before
        .lines()
        .zip(saved.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(before.lines().count(), saved.lines().count(), "{saved}");
    assert_eq!(changed.len(), 1, "one line: {changed:?}");
    let (was, now) = changed[0];
    assert_eq!(was.trim(), "position: (-3.0, 0.5, -2.0),");
    let numbers: Vec<f32> = now
        .trim()
        .strip_prefix("position: (")
        .and_then(|rest| rest.strip_suffix("),"))
        .map(|list| list.split(", ").filter_map(|n| n.parse().ok()).collect())
        .unwrap_or_default();
    // The point grabbed follows the cursor's pixels on the crate's level: a metre to
    // the right, give or take a pixel, and not up or down at all.
    assert_eq!(numbers.len(), 3, "{now}");
    let moved = Vec3::from_slice(&numbers);
    assert_eq!(moved.y, 0.5, "not up or down: {now}");
    assert!(
        (moved - Vec3::new(-2.0, 0.5, -2.0)).length() < 0.05,
        "a metre right: {now}"
    );
    // The game's own save is not reloaded (the selection stays).
    std::thread::sleep(SECONDS(1));
    let after = game.settle();
    assert_eq!(after.reloads, dragged.reloads, "no reload of its own save");
    assert_eq!(after.selected, Some(6));
    x.xdotool(&["key", "F2"]);
    game.wait("F2 leaves edit mode", SECONDS(20), |s| {
        !s.editing && s.selected.is_none()
    });
    // The save's line at the bottom fades after a few seconds: gone before the next
    // steps compare still frames.
    let toast = std::time::Duration::from_secs_f32(vidda::ui::scene::TOAST_SECONDS);
    std::thread::sleep(toast.saturating_sub(SECONDS(1)) + std::time::Duration::from_millis(500));
    game.settle();
}
