//! The layers the architecture promises, checked in the source: the simulation knows
//! no window library, the light store reads only what the extract step packed, and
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

/// The files under `src/<dir>` whose code (not comments) mentions `needle`.
fn mentioning(dir: &str, needle: &str) -> Vec<String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&root.join(dir), &mut files);
    files
        .into_iter()
        .filter(|path| {
            let text = std::fs::read_to_string(path).expect("readable source");
            text.lines()
                .map(|line| line.split("//").next().unwrap_or(""))
                .any(|code| code.contains(needle))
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
fn the_light_store_takes_render_data_only() {
    let lights = Path::new("render").join("lights.rs");
    let offenders: Vec<String> = mentioning("render", "crate::game")
        .into_iter()
        .filter(|f| Path::new(f) == lights)
        .collect();
    assert!(
        offenders.is_empty(),
        "render/lights.rs packs nothing from the game: {offenders:?}"
    );
}

#[test]
fn one_median_for_every_report_and_benchmark() {
    // Three copies of "sort, take the middle" (headless, bench/broad.rs,
    // bench/sphere.rs) differed when empty (NaN or 0); `headless::median` is the one.
    assert_eq!(
        mentioning("", "fn median"),
        vec!["headless.rs".to_string()],
        "one median helper"
    );
    // A median written out by hand sorts floats and takes the middle one.
    let middle = mentioning("", "len() / 2");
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
        !waiting.iter().any(|f| f == "app.rs") && waiting.iter().any(|f| f == "headless.rs"),
        "{waiting:?}"
    );
}
