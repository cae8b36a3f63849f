//! Every top-level WGSL file in shaders/, composed from its parts as the renderer
//! composes it, parses and validates with naga; every part is used by one of them.

use std::collections::BTreeSet;

use vidda::render::shaders::{Composed, Folder, compose, wgsl_names};

/// Where naga's error is, in the part a person edits: `file:line: ` or nothing.
fn place(composed: &Composed, location: Option<naga::SourceLocation>) -> String {
    location
        .and_then(|l| composed.locate(l.line_number))
        .map_or_else(String::new, |(file, line)| format!("{file}:{line}: "))
}

/// Parses and validates `composed` as naga would for wgpu, or says where it fails.
fn validate(composed: &Composed) -> Result<(), String> {
    let source = &composed.text;
    let module = naga::front::wgsl::parse_str(source).map_err(|e| {
        let at = place(composed, e.location(source));
        format!("{at}does not parse:\n{}", e.emit_to_string(source))
    })?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .map_err(|e| {
        let at = place(composed, e.location(source));
        format!("{at}does not validate:\n{}", e.emit_to_string(source))
    })?;
    Ok(())
}

#[test]
fn every_composed_shader_validates() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let files = Folder::new(&dir);
    let names = wgsl_names(&dir, 4);
    let (tops, parts): (Vec<&String>, Vec<&String>) = names.iter().partition(|n| !n.contains('/'));
    let mut included = BTreeSet::new();
    for name in &tops {
        let composed = compose(&files, name)
            .result
            .unwrap_or_else(|e| panic!("{name} does not compose: {e}"));
        validate(&composed).unwrap_or_else(|e| panic!("{name}: {e}"));
        included.extend(composed.files().map(str::to_string));
    }
    assert!(
        tops.len() >= 9,
        "expected every pass's shader, found {tops:?}"
    );
    for part in parts {
        assert!(
            included.contains(part),
            "shaders/{part} is included by no shader"
        );
    }
}

#[test]
fn an_error_in_a_part_is_told_by_the_part_and_its_line() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let lighting = std::fs::read_to_string(dir.join("mesh/lighting.wgsl")).expect("the part");
    let line = 1 + lighting
        .lines()
        .position(|l| l.contains("let x2 = x * x;"))
        .expect("range_window's first line") as u32;
    let broken = lighting.replace("let x2 = x * x;", "let x2 = x * undeclared;");
    let base = Folder::new(&dir);
    let files = vidda::render::shaders::Edited {
        base: &base,
        name: "mesh/lighting.wgsl",
        text: &broken,
    };
    let composed = compose(&files, "mesh.wgsl").result.expect("composes");
    let e = validate(&composed).expect_err("an unknown name");
    let shown = dir.join("mesh").join("lighting.wgsl");
    assert!(
        e.starts_with(&format!("{}:{line}: ", shown.display())),
        "{e}"
    );
}
