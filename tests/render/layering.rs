//! The layers the architecture promises, checked in the source: the simulation knows
//! no window library, and the renderer sees lights only as extract.rs makes them.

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

/// The files under `src/<dir>` whose code (not comments) names `needle`.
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
fn the_light_store_takes_render_data_only() {
    // Lights reach the renderer as `RenderLight`s made in extract.rs; no other file
    // under render/ may name the game's light types.
    let extract = Path::new("render").join("extract.rs");
    for needle in ["game::Light", "LightKind", "LightSwitch", "Attenuation"] {
        let offenders: Vec<String> = mentioning("render", needle)
            .into_iter()
            .filter(|f| Path::new(f) != extract)
            .collect();
        assert!(
            offenders.is_empty(),
            "only render/extract.rs knows the game's {needle}: {offenders:?}"
        );
    }
    assert!(
        mentioning("render", "crate::game").contains(&extract.display().to_string()),
        "the check looks at the right files"
    );
}
