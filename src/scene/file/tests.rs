use super::*;
use crate::scene::{assets_dir, default_scene};

/// The example in docs/scene-format.md, extracted from the Markdown.
fn documented_example() -> String {
    let doc = include_str!("../../../docs/scene-format.md");
    let start = doc.find("```ron\n").expect("an example") + 7;
    let end = start + doc[start..].find("```").expect("closed");
    doc[start..end].to_string()
}

fn load(text: &str) -> Result<SceneDesc, String> {
    SceneFile::parse(text, "test.ron")?.to_desc(&assets_dir())
}

/// The documented example with `from` replaced by `to` (which must occur).
fn variant(from: &str, to: &str) -> String {
    let text = documented_example();
    assert!(text.contains(from), "the example has '{from}'");
    text.replacen(from, to, 1)
}

#[test]
fn documented_example_loads() {
    let scene = load(&documented_example()).expect("the documented example is valid");
    assert_eq!(scene.materials.len(), 2);
    assert_eq!(scene.entities.len(), 6, "the sun and five entities");
    let spot = scene.entities.iter().find_map(|e| match e.light?.kind {
        LightKind::Spot { inner_angle, .. } => Some(inner_angle),
        _ => None,
    });
    assert!(
        (spot.unwrap() - 14f32.to_radians()).abs() < 1e-6,
        "degrees in the file"
    );
    assert!((scene.spawn_pitch - (-5f32).to_radians()).abs() < 1e-6);
}

#[test]
fn shadow_switches_load_and_save() {
    let scene = load(&documented_example()).expect("valid");
    let floor = scene.entities.iter().find(|e| e.shape == Some(Shape::Cube));
    assert!(
        floor.is_some_and(|f| !f.casts_shadow),
        "the floor casts none"
    );
    let lamp = scene
        .entities
        .iter()
        .find(|e| matches!(e.light.map(|l| l.kind), Some(LightKind::Point { .. })));
    assert!(
        lamp.is_some_and(|l| !l.light_shadows),
        "the lamp casts none"
    );
    let others = scene
        .entities
        .iter()
        .filter(|e| e.casts_shadow && e.light_shadows);
    assert_eq!(others.count(), 4, "the rest keep the default");
    // Saved and read again, the switches survive; defaults are not written.
    let text = SceneFile::from_desc(&scene).to_ron().expect("serializes");
    assert_eq!(text.matches("casts_shadow: false").count(), 1, "{text}");
    assert_eq!(text.matches("shadows: false").count(), 1, "{text}");
    let again = SceneFile::parse(&text, "saved.ron")
        .and_then(|f| f.resolve())
        .expect("reads");
    let flags = |d: &SceneDesc| -> Vec<(bool, bool)> {
        d.entities
            .iter()
            .map(|e| (e.casts_shadow, e.light_shadows))
            .collect()
    };
    assert_eq!(flags(&again), flags(&scene));
    let typo = load(&variant("casts_shadow: false", "cast_shadow: false")).unwrap_err();
    assert!(
        typo.contains("casts_shadow"),
        "the closest name is offered: {typo}"
    );
}

#[test]
fn syntax_errors_name_file_line_and_column() {
    let broken = variant("shininess: 96.0,", "shininess: 96.0,,");
    let err = load(&broken).unwrap_err();
    let line = broken.lines().position(|l| l.contains(",,")).unwrap() + 1;
    assert!(err.starts_with(&format!("test.ron:{line}:")), "{err}");
    let err = load(&variant("scale: (2.0, 2.0, 2.0)", "scale: (2.0, 2.0)")).unwrap_err();
    assert!(err.contains("test.ron:"), "{err}");
}

#[test]
fn a_spot_without_shadows_may_be_wider_than_one_with() {
    let wide = variant("outer: 20.0", "outer: 85.0");
    let unshadowed = wide.replacen(
        "range: Some(12.0),",
        "range: Some(12.0),\n                shadows: false,",
        1,
    );
    assert!(load(&unshadowed).is_ok(), "{:?}", load(&unshadowed).err());
    assert!(
        load(&variant("outer: 20.0", "outer: 80.0")).is_ok(),
        "80° casts shadows"
    );
}

#[test]
fn every_semantic_error_is_rejected_by_name() {
    let cases = [
        (
            variant("scale: (2.0, 2.0, 2.0)", "scale: (2.0, NaN, 2.0)"),
            "scale",
        ),
        (
            variant("scale: (2.0, 2.0, 2.0)", "scale: (2.0, 0.0, 2.0)"),
            "scale",
        ),
        (
            variant("scale: (2.0, 2.0, 2.0)", "scale: (2.0, -1.0, 2.0)"),
            "scale",
        ),
        (
            variant(r#"material: Some("red")"#, r#"material: Some("blue")"#),
            "unknown material 'blue'",
        ),
        (
            variant("textures/tiles/ao.png", "textures/tiles/nope.png"),
            "unknown texture 'textures/tiles/nope.png'",
        ),
        (variant("outer: 20.0", "outer: 10.0"), "outer angle"),
        (variant("linear: 0.09", "linear: -0.09"), "attenuation"),
        (
            variant("range: Some(12.0)", "range: Some(NaN)"),
            "light range NaN",
        ),
        (
            variant("range: Some(12.0)", "range: Some(-3.0)"),
            "light range -3",
        ),
        (
            variant(
                "hitbox: Some((scale: (1.5, 1.0, 1.5)",
                "hitbox: Some((scale: (0.0, 1.0, 1.5)",
            ),
            "hitbox",
        ),
        (
            variant(r#"name: "red","#, r#"name: "tiles","#),
            "defined twice",
        ),
        (
            variant(
                "spawn: (position: (0.0, 0.0, 5.0), yaw: 0.0, pitch: -5.0),",
                "",
            ),
            "spawn",
        ),
        (
            variant("direction: (0.8, -0.9, -0.5)", "direction: (0.0, 0.0, 0.0)"),
            "sun: light direction",
        ),
        (
            variant("tile_size: Some(2.0)", "tile_size: Some(0.0)"),
            "material 0 ('tiles'): tile_size 0",
        ),
        (
            variant("tile_size: Some(2.0)", "tile_size: Some(NaN)"),
            "tile_size NaN",
        ),
        (
            variant("parallax_depth: 0.03", "parallax_depth: -5.0"),
            "parallax_depth -5",
        ),
        (
            variant("parallax_depth: 0.03", "parallax_depth: 1e30"),
            "parallax_depth 1",
        ),
        (
            variant(
                "base_color: (0.8, 0.1, 0.1, 1.0)",
                "base_color: (-1.0, 0.1, 0.1, 1.0)",
            ),
            "material 1 ('red'): base_color",
        ),
        (
            variant(
                "base_color: (0.8, 0.1, 0.1, 1.0)",
                "base_color: (0.8, 0.1, 0.1, 2.0)",
            ),
            "base_color alpha 2",
        ),
        (
            variant("diffuse: (1.0, 0.7, 0.4)", "diffuse: (-3.0, 0.7, 0.4)"),
            "light diffuse",
        ),
        (
            variant("position: (0.0, -0.1, 0.0)", "position: (1e30, -0.1, 0.0)"),
            "entity 0 ('floor'): position",
        ),
        (
            variant(
                "hitbox: Some((scale: (1.5, 1.0, 1.5)",
                "hitbox: Some((scale: (1e6, 1.0, 1.5)",
            ),
            "hitbox size",
        ),
        (
            variant(
                "spawn: (position: (0.0, 0.0, 5.0)",
                "spawn: (position: (2e5, 0.0, 5.0)",
            ),
            "player spawn",
        ),
        (
            variant("outer: 20.0", "outer: 81.0"),
            "wider than the 80° a spot light that casts shadows may have",
        ),
    ];
    for (text, needle) in cases {
        let err = load(&text).expect_err(needle);
        assert!(err.contains(needle), "'{err}' should mention '{needle}'");
    }
    let err = load(&variant(
        r#"material: Some("red")"#,
        r#"material: Some("blue")"#,
    ))
    .unwrap_err();
    assert!(err.contains("'ball'"), "names the entity: {err}");
}

/// Line and column (1-based) of the first occurrence of `needle` in `text`.
fn position_of(text: &str, needle: &str) -> (usize, usize) {
    let at = text.find(needle).expect("present");
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    (text[..at].matches('\n').count() + 1, at - line_start + 1)
}

#[test]
fn unknown_fields_name_line_column_and_the_closest_field() {
    let cases = [
        // (text replaced, typo, what it is, suggestion)
        (
            "base_color: (0.8, 0.1, 0.1, 1.0)",
            "colour: (0.8, 0.1, 0.1, 1.0)",
            "unknown field 'colour' in a material",
            "base_color",
        ),
        (
            "scale: (2.0, 2.0, 2.0)",
            "sacle: (2.0, 2.0, 2.0)",
            "unknown field 'sacle' in an entity",
            "scale",
        ),
        ("ao: Some(", "a0: Some(", "unknown field 'a0' in maps", "ao"),
        (
            "solid: false",
            "soild: false",
            "unknown field 'soild' in a hitbox",
            "solid",
        ),
        (
            "yaw: 0.0, pitch",
            "yaww: 0.0, pitch",
            "unknown field 'yaww' in spawn",
            "yaw",
        ),
        (
            "quadratic: 0.032",
            "quadratric: 0.032",
            "unknown field 'quadratric' in attenuation",
            "quadratic",
        ),
        (
            "Sphere(subdivisions: 4)",
            "Sphere(subdivision: 4)",
            "unknown field 'subdivision'",
            "subdivisions",
        ),
        (
            "Sphere(subdivisions: 4)",
            "Spehre(subdivisions: 4)",
            "unknown variant 'Spehre'",
            "Sphere",
        ),
        ("inner: 14.0", "iner: 14.0", "unknown field 'iner'", "inner"),
    ];
    for (from, to, what, near) in cases {
        let text = variant(from, to);
        let err = load(&text).expect_err(to);
        let typo = what.split('\'').nth(1).expect("the typo is quoted");
        let (line, col) = position_of(&text, typo);
        let at = format!("test.ron:{line}:");
        assert!(err.starts_with(&at), "'{err}' should start with '{at}'");
        let reported: usize = err[at.len()..]
            .split(':')
            .next()
            .and_then(|c| c.parse().ok())
            .expect("a column");
        assert!(
            (col..=col + typo.len()).contains(&reported),
            "'{err}': column {reported}, the typo spans {col}..{}",
            col + typo.len()
        );
        assert!(err.contains(what), "'{err}' should say '{what}'");
        assert!(
            err.contains(&format!("did you mean '{near}'?")),
            "'{err}' should suggest '{near}'"
        );
    }
}

#[test]
fn far_off_names_get_the_list_but_no_guess() {
    let err = load(&variant(
        "scale: (2.0, 2.0, 2.0)",
        "wobble: (2.0, 2.0, 2.0)",
    ))
    .unwrap_err();
    assert!(!err.contains("did you mean"), "{err}");
    assert!(
        err.contains("'position'") && err.contains("'scale'"),
        "{err}"
    );
}

#[test]
fn a_ten_megabyte_unknown_field_is_rejected_at_once() {
    // Once 41 s and 1.4 GB in the closest-name search; now the name is past the
    // suggestion cap and skipped (this test's run time is the evidence).
    let huge = "q".repeat(10_000_000);
    let text = variant(
        "scale: (2.0, 2.0, 2.0)",
        &format!("{huge}: (2.0, 2.0, 2.0)"),
    );
    let started = std::time::Instant::now();
    let err = load(&text).unwrap_err();
    // A bound fifty times the usual cost, far below the 41 s the search once took.
    let took = started.elapsed().as_secs_f64();
    assert!(took < 5.0, "rejected in {took:.2} s");
    assert!(err.len() < 1000, "a short message: {} bytes", err.len());
    assert!(
        err.contains("unknown field 'qqqq") && err.contains("(10000000 characters)"),
        "{err}"
    );
    assert!(!err.contains("did you mean"), "{err}");
    assert!(err.contains("'scale'"), "the valid names are listed: {err}");
}

#[test]
fn sphere_subdivisions_above_the_maximum_are_rejected_by_name() {
    let max = crate::mesh::MAX_SPHERE_SUBDIVISIONS;
    let ok = variant(
        "Sphere(subdivisions: 4)",
        &format!("Sphere(subdivisions: {max})"),
    );
    load(&ok).expect("the maximum itself is fine");
    for n in [max + 1, 200, u32::MAX] {
        let text = variant(
            "Sphere(subdivisions: 4)",
            &format!("Sphere(subdivisions: {n})"),
        );
        let err = load(&text).expect_err("too fine");
        assert!(
            err.contains(&format!("sphere subdivisions {n}")) && err.contains(&max.to_string()),
            "{err}"
        );
        assert!(
            err.contains("entity 1 ('ball')"),
            "names the file's entity: {err}"
        );
    }
}

#[test]
fn texture_paths_must_stay_inside_the_assets_folder() {
    let cases = [
        ("../../etc/passwd", "climbs out of the assets folder"),
        (
            "textures/../../secret.png",
            "climbs out of the assets folder",
        ),
        ("..\\..\\secret.png", "climbs out of the assets folder"),
        ("/etc/passwd", "is an absolute path"),
        ("\\\\server\\share\\x.png", "is an absolute path"),
        ("C:\\Windows\\x.png", "is an absolute path"),
        ("C:x.png", "is an absolute path"),
        ("file:///etc/passwd", "is an absolute path"),
        ("", "is empty"),
    ];
    for (path, problem) in cases {
        let text = variant("textures/tiles/ao.png", &path.replace('\\', "\\\\"));
        let file = SceneFile::parse(&text, "test.ron").expect("parses");
        for err in [
            file.resolve().expect_err(path),
            file.to_desc(&assets_dir()).expect_err(path),
        ] {
            assert!(
                err.contains(&format!("material 'tiles': texture '{path}' {problem}")),
                "'{err}' should name the material, '{path}' and '{problem}'"
            );
        }
    }
    // Paths inside the folder, in any spelling, are fine.
    for path in ["textures/tiles/ao.png", "./textures/tiles/ao.png"] {
        load(&variant("textures/tiles/ao.png", path)).expect(path);
    }
}

#[test]
fn materials_built_in_code_may_name_any_file() {
    // The path rule is the file format's: code (tests, tools) may point anywhere.
    let mut scene = default_scene();
    scene.materials[0].maps.diffuse = Some("/tmp/elsewhere/diffuse.png".into());
    scene.validate().expect("not a scene file");
}

#[test]
fn default_scene_round_trips() {
    let text = include_str!("../../../assets/scenes/default.ron");
    let file = SceneFile::parse(text, "default.ron").expect("parses");
    let saved = file.to_ron().expect("saves");
    assert_eq!(
        SceneFile::parse(&saved, "saved.ron").expect("re-parses"),
        file,
        "file round trip"
    );
    // Through the world description: load, save (from the description), load.
    let world = file.to_desc(&assets_dir()).expect("valid");
    let again = SceneFile::parse(&SceneFile::from_desc(&world).to_ron().unwrap(), "again.ron")
        .and_then(|f| f.to_desc(&assets_dir()))
        .expect("saved world loads");
    assert_eq!(again.materials, world.materials);
    assert_eq!(again.entities.len(), world.entities.len());
    for (a, b) in again.entities.iter().zip(&world.entities) {
        assert_eq!(
            (a.shape, a.material, a.hitbox, a.light),
            (b.shape, b.material, b.hitbox, b.light)
        );
        let (ta, tb) = (a.transform, b.transform);
        assert!(ta.translation == tb.translation && ta.scale == tb.scale);
        assert!(
            ta.rotation.dot(tb.rotation).abs() > 1.0 - 1e-6,
            "{ta:?} vs {tb:?}"
        );
    }
    assert_eq!(
        default_scene().entities.len(),
        world.entities.len(),
        "compiled-in copy"
    );
}
