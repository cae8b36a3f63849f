//! Shaders composed of parts, on the GPU: an edit to a part shows in the shader that
//! includes it and an error there names the part; live reload of a folder rebuilds
//! every shader a saved part is in, and lists a cycle or a missing part until fixed.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use vidda::app::LiveReload;
use vidda::frame::FrameDriver;
use vidda::render::Gpu;
use vidda::render::offscreen::OFFSCREEN_FORMAT;
use vidda::render::shaders::{Builtin, Edited, wgsl_names};

const LIGHTING: &str = include_str!("../../shaders/mesh/lighting.wgsl");
const DENSITY: &str = include_str!("../../shaders/common/cloud_density.wgsl");

#[test]
fn a_part_edit_shows_in_its_shader_and_its_error_names_the_part() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let (w, h) = (64, 36);
    let mut views = crate::reload::default_scene_views::<2>(&gpu, (w, h));
    let users = |part| views[0].driver.renderer.shaders_using(part);
    assert_eq!(users("mesh/lighting.wgsl"), ["mesh.wgsl"]);
    assert_eq!(
        users("common/cloud_density.wgsl"),
        ["cloud_shadow.wgsl", "clouds.wgsl"]
    );
    assert_eq!(
        users("common/fullscreen.wgsl"),
        [
            "bloom.wgsl",
            "cloud_shadow.wgsl",
            "clouds.wgsl",
            "selection.wgsl",
            "tonemap.wgsl"
        ]
    );
    assert_eq!(
        users("seed_bloom.wgsl"),
        Vec::<&str>::new(),
        "a bench's, not the frame's"
    );

    // Every light at a quarter: the scene darkens, through mesh.wgsl's part.
    let lit = "return (ambient + (diffuse + specular) * facing * shadow) * scale;";
    let dim = LIGHTING.replace(
        lit,
        "return (ambient + (diffuse + specular) * facing * shadow) * scale * 0.25;",
    );
    assert_ne!(dim, LIGHTING, "shade_light ends with that line");
    let edit = |text| Edited {
        base: &Builtin,
        name: "mesh/lighting.wgsl",
        text,
    };
    assert_eq!(
        views[1]
            .driver
            .renderer
            .reload_shader(&edit(&dim), "mesh.wgsl"),
        Ok(true)
    );
    let frames = crate::reload::default_scene_frames(&gpu, &mut views, 2);
    let d = crate::compare::diff(&frames[0], &frames[1]);
    assert!(
        d.mean > 0.01,
        "the dimmer lights show: mean difference {}",
        d.mean
    );

    // A syntax error in the part: its file and line, and the shader it is part of.
    let line = 1 + LIGHTING
        .lines()
        .position(|l| l.contains(lit))
        .expect("the line") as u32;
    let broken = LIGHTING.replace(lit, "return (ambient + ) * scale;");
    let err = views[1]
        .driver
        .renderer
        .reload_shader(&edit(&broken), "mesh.wgsl")
        .expect_err("a syntax error");
    assert_eq!(err.file, "shaders/mesh/lighting.wgsl", "{err}");
    assert_eq!(err.location.map(|(l, _)| l), Some(line), "{err}");
    assert_eq!(err.part_of.as_deref(), Some("mesh.wgsl"), "{err}");

    // The shipped part again: the same frame as the renderer that never changed.
    assert_eq!(
        views[1]
            .driver
            .renderer
            .reload_shader(&edit(LIGHTING), "mesh.wgsl"),
        Ok(true)
    );
    let frames = crate::reload::default_scene_frames(&gpu, &mut views, 2);
    let d = crate::compare::diff(&frames[0], &frames[1]);
    assert!(
        d.mean < 1e-4 && d.outliers == 0.0,
        "the shipped part draws the shipped frame: mean difference {}",
        d.mean
    );
    assert_eq!(gpu.errors.count(), 0);
}

/// A copy of shaders/ in `dir`, parts in their folders.
fn copy_shaders(dir: &Path) -> PathBuf {
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let shaders = dir.join("shaders");
    for name in wgsl_names(&source, 4) {
        let to = shaders.join(&name);
        std::fs::create_dir_all(to.parent().expect("in the folder")).expect("a folder");
        std::fs::copy(source.join(&name), to).expect("copy a shader");
    }
    shaders
}

/// What a live-reload test drives: the watcher and a frame driver.
struct Live {
    reload: LiveReload,
    driver: FrameDriver,
}

impl Live {
    /// Applies changes until `done` holds of the listed problems (5 s at most).
    fn until(&mut self, what: &str, done: impl Fn(&[String]) -> bool) -> Vec<String> {
        let start = Instant::now();
        loop {
            self.reload
                .apply(&mut self.driver.game, &mut self.driver.renderer);
            let problems = self.reload.problems();
            if done(&problems) {
                return problems;
            }
            assert!(
                start.elapsed() < Duration::from_secs(5),
                "{what}: {problems:?}"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

#[test]
fn saving_a_part_reloads_every_shader_that_includes_it() {
    let gpu = Gpu::headless().expect("a GPU adapter (install mesa-vulkan-drivers)");
    let scratch = tempfile::tempdir().expect("a temporary folder");
    let shaders = copy_shaders(scratch.path());
    let mut live = Live {
        reload: LiveReload::new(None, shaders.clone()),
        driver: FrameDriver::new(
            &gpu,
            vidda::game::Game::new(vidda::game::Settings::default()),
            OFFSCREEN_FORMAT,
            (16, 16),
        )
        .expect("the passes build"),
    };
    // The watcher's first look, which later ones are compared with.
    std::thread::sleep(Duration::from_millis(400));
    let density = shaders.join("common").join("cloud_density.wgsl");
    // Saved whole (temporary file and rename), so no poll reads a half-written part.
    let save = |path: &Path, text: &str| {
        vidda::fs::write_atomically(path, text.as_bytes()).expect("save a part");
    };
    let write = |text: &str| save(&density, text);

    // A syntax error: both cloud shaders are listed, each at the part's line.
    let line = 1 + DENSITY
        .lines()
        .position(|l| l.contains("let worley"))
        .expect("line");
    write(&DENSITY.replace("let worley = ", "let worley = ;"));
    let problems = live.until("the error is listed", |p| p.len() == 2);
    let place = format!("{}:{line}:", density.display());
    for (problem, shader) in problems.iter().zip(["cloud_shadow.wgsl", "clouds.wgsl"]) {
        assert!(problem.starts_with(&place), "{place} in {problem}");
        assert!(
            problem.ends_with(&format!("(part of {shader})")),
            "{problem}"
        );
    }
    let listed = live.driver.game.world.resource::<vidda::ui::Problems>();
    assert_eq!(listed.0, problems, "the panel shows them");

    // The fix rebuilds both shaders.
    let applied = live.reload.applied;
    write(DENSITY);
    live.until("the fix is applied", <[String]>::is_empty);
    assert_eq!(
        live.reload.applied,
        applied + 2,
        "clouds and cloud shadows rebuilt"
    );

    // A cycle through a new part, then a part that is not there: errors, not panics.
    let looped = shaders.join("common").join("loop.wgsl");
    save(&looped, "#include \"common/cloud_density.wgsl\"\n");
    write(&format!("#include \"common/loop.wgsl\"\n{DENSITY}"));
    let problems = live.until("the cycle is listed", |p| p.len() == 2);
    assert!(
        problems[0].contains(
            "include cycle: cloud_shadow.wgsl → common/cloud_density.wgsl → \
             common/loop.wgsl → common/cloud_density.wgsl"
        ),
        "{problems:?}"
    );
    write(&format!("#include \"common/gone.wgsl\"\n{DENSITY}"));
    let problems = live.until("the missing part is listed", |p| {
        p.len() == 2 && p.iter().all(|e| e.contains("no such file"))
    });
    assert!(
        problems[0].starts_with(&format!("{}:1:1: ", density.display())),
        "{problems:?}"
    );
    // Creating the missing part is enough: the shaders were waiting for it.
    let gone = shaders.join("common").join("gone.wgsl");
    save(&gone, "// Nothing yet.\n");
    live.until("the new part is used", <[String]>::is_empty);
    assert_eq!(gpu.errors.count(), 0);
}
