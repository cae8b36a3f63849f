//! The layers the architecture promises, checked in the source: the simulation knows
//! no window library, the renderer sees the game only through render/extract/, and
//! helpers written once stay written once.

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("readable folder") {
        let path = entry.expect("readable entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Whether `code` has `word` as a whole identifier (`LightKind`, not `RenderLightKind`).
fn has_word(code: &str, word: &str) -> bool {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    code.match_indices(word).any(|(at, _)| {
        let before = code[..at].chars().next_back();
        let after = code[at + word.len()..].chars().next();
        !before.is_some_and(ident) && !after.is_some_and(ident)
    })
}

/// The files under `src/<dir>` (a folder, or `name.rs` for a file) whose code (not
/// comments) names `needle`.
fn mentioning(dir: &str, needle: &str) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    let at = root.join(dir);
    if at.is_file() {
        files.push(at);
    } else {
        rust_files(&at, &mut files);
    }
    files
        .into_iter()
        .filter(|path| {
            let text = std::fs::read_to_string(path).expect("readable source");
            text.lines()
                .map(|line| line.split("//").next().unwrap_or(""))
                .any(|code| has_word(code, needle))
        })
        .map(|path| {
            path.strip_prefix(&root)
                .unwrap_or(&path)
                .display()
                .to_string()
        })
        .collect()
}

#[test]
fn the_game_knows_no_window_library() {
    assert_eq!(
        mentioning("game", "winit"),
        Vec::<String>::new(),
        "the key mapping lives with the window code (src/app.rs)"
    );
}

#[test]
fn the_game_imports_no_renderer_window_or_overlay() {
    for needle in [
        "crate::render",
        "crate::app",
        "crate::ui",
        "crate::headless",
        "crate::editor",
    ] {
        let offenders = mentioning("game", needle);
        assert!(
            offenders.is_empty(),
            "game/ imports {needle}: {offenders:?}"
        );
    }
}

#[test]
fn nothing_below_the_offscreen_session_imports_it() {
    // `headless` runs `vidda render` on top of the game, the renderer and the files;
    // a module under it that reached back up made the 21-file import cycle that
    // `write_atomically` living in headless.rs once caused.
    let below = [
        "clouds",
        "config",
        "editor",
        "fs.rs",
        "game",
        "material.rs",
        "mesh",
        "render",
        "scene",
        "ui",
    ];
    for dir in below {
        for needle in ["crate::headless", "headless::"] {
            let offenders = mentioning(dir, needle);
            assert!(
                offenders.is_empty(),
                "{dir} imports headless: {offenders:?}"
            );
        }
    }
    assert!(
        !mentioning("app.rs", "crate::headless").is_empty(),
        "the check sees imports: the window does use it"
    );
}

#[test]
fn the_renderer_reads_the_game_only_in_extract() {
    // The renderer gets plain render data from the extract step: no file under render/
    // but those in render/extract/ may import the game or name its light, material
    // or setting types (before 2026-12-17 shadows.rs, materials.rs and the tone pass did).
    let seam = Path::new("render").join("extract");
    let outside = |files: Vec<String>| -> Vec<String> {
        files
            .into_iter()
            .filter(|f| !Path::new(f).starts_with(&seam))
            .collect()
    };
    for needle in [
        "crate::game",
        "game::Light",
        "LightKind",
        "LightSwitch",
        "Attenuation",
        "Tonemapper",
        "Settings",
    ] {
        let offenders = outside(mentioning("render", needle));
        assert!(
            offenders.is_empty(),
            "only render/extract/ knows the game's {needle}: {offenders:?}"
        );
    }
    assert!(
        mentioning("render", "crate::game")
            .iter()
            .any(|f| Path::new(f).starts_with(&seam)),
        "the check looks at the right files"
    );
}

#[test]
fn one_median_for_every_report_and_benchmark() {
    // Three copies of "sort, take the middle" (headless, bench/broad.rs,
    // bench/sphere.rs) differed when empty (NaN or 0); `headless::median` is the one.
    // A method of that name (the harness's `Blocks::median`) may call it.
    let helpers: Vec<String> = code_lines("src")
        .into_iter()
        .filter(|(_, line)| line.contains("fn median(") && !line.contains("&self"))
        .map(|(file, _)| file)
        .collect();
    assert_eq!(
        helpers,
        vec!["src/headless.rs".to_string()],
        "one median helper"
    );
    // A median written out by hand sorts floats and takes the middle one; the one
    // helper now takes any rank (`headless::percentile`, which `median` calls).
    let mut middle = mentioning("", "len() / 2");
    middle.extend(mentioning("", "percent / 100"));
    let by_hand: Vec<String> = mentioning("", "total_cmp")
        .into_iter()
        .filter(|f| middle.contains(f))
        .collect();
    assert_eq!(
        by_hand,
        vec!["headless.rs".to_string()],
        "no median written out by hand"
    );
}

#[test]
fn the_map_slots_are_listed_once() {
    // The five maps were written out as `[&m.maps.diffuse, …, &m.maps.ao]` in four
    // places; `MapSlot::ALL` is the one list now.
    assert_eq!(
        mentioning("", "&m.maps."),
        Vec::<String>::new(),
        "iterate `MaterialMaps::slots()` instead"
    );
}

#[test]
fn the_window_never_waits_for_assets() {
    // Only offscreen renders block on loads; the window shows stand-ins instead.
    let waiting = mentioning("", "wait_for_assets()");
    assert!(
        !waiting.iter().any(|f| f.starts_with("app")) && waiting.iter().any(|f| f == "frame.rs"),
        "{waiting:?}"
    );
    // The frame driver waits only when asked; the window never asks.
    let app = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/app.rs"))
        .expect("src/app.rs");
    let prepares: Vec<&str> = app.lines().filter(|l| l.contains(".prepare(")).collect();
    assert!(
        !prepares.is_empty() && prepares.iter().all(|l| l.contains(", false)")),
        "{prepares:?}"
    );
}

#[test]
fn only_the_frame_driver_builds_a_renderer() {
    // One frame loop: the window, `vidda render`, the benches and the GPU tests all run
    // their frames through `FrameDriver`, so none builds a `Renderer` of its own (a
    // test of one pass builds that pass alone).
    let builders: Vec<String> = code_lines("src")
        .into_iter()
        .chain(code_lines("tests"))
        .filter(|(file, _)| !file.ends_with("layering.rs"))
        .filter(|(_, code)| has_word(code, "Renderer::new") && !code.contains("egui_wgpu::"))
        .map(|(file, code)| format!("{file}: {}", code.trim()))
        .collect();
    assert_eq!(
        builders,
        ["src/frame.rs: Renderer::new(gpu, format, width, height)"],
        "drive frames with vidda::frame::FrameDriver or Offscreen"
    );
}

/// Code lines (comments cut off) of every Rust file under `dir` (relative to the
/// crate), with the file's path relative to the crate.
fn code_lines(dir: &str) -> Vec<(String, String)> {
    let crate_root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&crate_root.join(dir), &mut files);
    let mut lines = Vec::new();
    for path in files {
        let text = std::fs::read_to_string(&path).expect("readable source");
        let name = path
            .strip_prefix(crate_root)
            .expect("under the crate")
            .to_string_lossy()
            .into_owned();
        for line in text.lines() {
            let code = line.split("//").next().unwrap_or("").to_string();
            lines.push((name.clone(), code));
        }
    }
    lines
}

#[test]
fn box_translation_is_written_once() {
    // Moving a box by an offset was written out six times (`min: b.min + p, max:
    // b.max + p`); `Aabb::translated` is the one.
    let lines = code_lines("src");
    let written_out: Vec<String> = lines
        .windows(2)
        .filter(|pair| pair[0].0 == pair[1].0 && !pair[0].0.ends_with("physics/aabb.rs"))
        .map(|pair| {
            (
                &pair[0].0,
                format!("{} {}", pair[0].1.trim(), pair[1].1.trim()),
            )
        })
        .filter(|(_, code)| code.contains(".min + ") && code.contains(".max + "))
        .map(|(file, code)| format!("{file}: {code}"))
        .collect();
    assert_eq!(written_out, Vec::<String>::new(), "use Aabb::translated");
}

#[test]
fn no_test_names_a_path_outside_its_temporary_folder() {
    // A test's `--out` to the null device once replaced the device node with a PNG
    // (CI runs as root): tests write inside their own temporary folder only. The one
    // literal path allowed is the scene test's texture that must be *rejected* for
    // lying outside the assets folder.
    let allowed = |file: &str, code: &str| {
        file.ends_with("scene/file/tests.rs") && code.contains("elsewhere/diffuse.png")
    };
    let mut outside: Vec<String> = code_lines("tests")
        .into_iter()
        .chain(code_lines("src"))
        .filter(|(file, code)| {
            // The needles are put together here, so that this line does not match.
            let named = ["dev/", "tmp"]
                .iter()
                .any(|d| code.contains(&format!("\"/{d}")));
            named && !allowed(file, code)
        })
        .map(|(file, code)| format!("{file}: {}", code.trim()))
        .collect();
    outside.sort();
    assert_eq!(
        outside,
        Vec::<String>::new(),
        "write into a tempfile::tempdir()"
    );
}

#[test]
fn only_the_file_writer_writes_files() {
    // Every file the game writes goes through fs::write_atomically, so none can be left
    // torn or empty. Test code (after `#[cfg(test)]`, or in a tests file) may write its
    // own temporary files.
    let crate_root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&crate_root.join("src"), &mut files);
    let mut direct = Vec::new();
    for path in files {
        let name = path
            .strip_prefix(crate_root)
            .expect("in the crate")
            .display()
            .to_string();
        if name == "src/fs.rs" || name.ends_with("tests.rs") || name.contains("/tests/") {
            continue;
        }
        let text = std::fs::read_to_string(&path).expect("readable source");
        let shipped = text.split("#[cfg(test)]").next().unwrap_or_default();
        for (i, line) in shipped.lines().enumerate() {
            let code = line.split("//").next().unwrap_or_default();
            if ["fs::write(", "File::create", "OpenOptions"]
                .iter()
                .any(|w| code.contains(w))
            {
                direct.push(format!("{name}:{}: {}", i + 1, code.trim()));
            }
        }
    }
    assert_eq!(
        direct,
        Vec::<String>::new(),
        "write through crate::fs::write_atomically"
    );
}
