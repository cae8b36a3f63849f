//! The `vidda` command line: play (default), render headless, or benchmark.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use vidda::config;
use vidda::game::input::InputScript;
use vidda::game::{FixedTime, Settings};
use vidda::headless::{self, RenderOptions, RunError};
use vidda::scene::file::SceneFile;
use vidda::scene::{SceneDesc, assets_dir, builtin_scene};

#[derive(Parser)]
#[command(
    name = "vidda",
    version,
    about = "A first-person 3D scene on bevy_ecs + wgpu"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// The window's flags, also taken without `play`.
    #[command(flatten)]
    play: PlayArgs,
    /// Scene to play: default, stress, stress:N, lights, lights:N or a .ron file.
    #[arg(long, default_value = "default", global = true)]
    scene: String,
    /// Override a runtime setting, e.g. --set exposure=1.5 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", global = true)]
    sets: Vec<String>,
}

#[derive(Subcommand)]
enum Command {
    /// Open a window and play (the default).
    Play(PlayArgs),
    /// Render offscreen and write the last frame as PNG.
    Render(RenderArgs),
    /// Run a benchmark suite.
    Bench {
        #[command(subcommand)]
        suite: BenchSuite,
    },
    /// List every setting: its name, group, default, values and what it does.
    Settings {
        /// As the Markdown table docs/settings.md holds.
        #[arg(long)]
        markdown: bool,
    },
}

#[derive(clap::Args, Clone)]
struct PlayArgs {
    /// The window's inner size in logical pixels, WIDTHxHEIGHT [default: 1280x720].
    #[arg(long, value_parser = parse_size)]
    size: Option<(u32, u32)>,
    /// Write the game's state (player, view, settings, window) as JSON here while
    /// playing, for scripts and tests.
    #[arg(long, value_name = "PATH")]
    state_file: Option<PathBuf>,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Output size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    size: (u32, u32),
    /// Frames to simulate and draw (at least 1; default 1, or all of a recording's
    /// frames when the input script has their times).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    frames: Option<u32>,
    /// Where to write the PNG.
    #[arg(long, default_value = "shot.png")]
    out: PathBuf,
    /// RON script of timed input to replay.
    #[arg(long)]
    input: Option<PathBuf>,
    /// Fixed frame time in seconds.
    #[arg(long, default_value_t = 1.0 / 60.0, value_parser = parse_dt)]
    dt: f64,
    /// Where to write the JSON report.
    #[arg(long)]
    report: Option<PathBuf>,
}

#[derive(Subcommand)]
enum BenchSuite {
    /// Sphere generation: triangles, radial and area error, time per level.
    Sphere {
        /// Also write the rows as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Frame cost of the default scene and a stress grid of cubes.
    Scene(vidda::bench::scene::SceneBenchArgs),
    /// Integrators, step cost against world size, tunnelling trials, a random soak.
    Physics(vidda::bench::physics::PhysicsBenchArgs),
    /// Parallax-occlusion mapping: cost per pixel and error against 256 steps.
    Parallax(vidda::bench::parallax::ParallaxBenchArgs),
    /// Bloom: the mip chain against two Gaussians of its radius: time, PSF error, energy.
    Bloom(vidda::bench::bloom::BloomBenchArgs),
    /// Clouds: pass time against error per step count and resolution, noise times.
    Clouds(vidda::bench::clouds::CloudBenchArgs),
    /// Lights: frame time against point-light count, clustered against brute force.
    Lights(vidda::bench::lights::LightBenchArgs),
    /// Frame cost against object count (10 to 100,000 cubes), static and moving, per
    /// CPU phase and GPU pass.
    Frame(vidda::bench::frame::FrameBenchArgs),
    /// Every suite in one run, into `docs/benchmarks.md` with plots.
    All(vidda::bench::report::AllArgs),
    /// Many headless frames of random play: no NaN, memory flat after the warm-up.
    Soak(vidda::bench::soak::SoakArgs),
    /// Shadow maps: cost per frame and wrong pixels against a CPU ray test, per map
    /// size and filter taps.
    Shadows(vidda::bench::shadows::ShadowBenchArgs),
    /// Edited shaders against the shipped ones, frame by frame in one process (the
    /// default scene; takes `--set`).
    Shaders(vidda::bench::shaders::ShaderBenchArgs),
}

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size '{text}' must look like 320x180"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<u32>()
            .map_err(|_| format!("size '{text}': '{s}' is not a whole number"))
    };
    let (w, h) = (parse(w)?, parse(h)?);
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        return Err(format!("size '{text}' must be between 1x1 and 8192x8192"));
    }
    Ok((w, h))
}

/// A frame time in `0..=`[`FixedTime::MAX_BACKLOG`]: the game never simulates more
/// than that in one frame, so a longer one would be cut short without a word.
fn parse_dt(text: &str) -> Result<f64, String> {
    let max = FixedTime::MAX_BACKLOG;
    match text.parse::<f64>() {
        Ok(dt) if dt.is_finite() && (0.0..=max).contains(&dt) => Ok(dt),
        _ => Err(format!(
            "dt '{text}' must be a number of seconds in 0..={max} (the most game time \
             one frame simulates)"
        )),
    }
}

/// Refuses `path` for `flag` before any work when its folder does not exist, naming both.
fn check_folder(flag: &str, path: &Path) -> Result<(), RunError> {
    match path.parent().filter(|p| !p.as_os_str().is_empty()) {
        Some(folder) if !folder.is_dir() => Err(RunError::Usage(format!(
            "{flag} {}: the folder {} does not exist",
            path.display(),
            folder.display()
        ))),
        _ => Ok(()),
    }
}

fn settings_from(sets: &[String]) -> Result<Settings, RunError> {
    with_overrides(Settings::default(), sets)
}

fn with_overrides(mut settings: Settings, sets: &[String]) -> Result<Settings, RunError> {
    for assignment in sets {
        settings
            .apply_assignment(assignment)
            .map_err(|e| RunError::Usage(format!("--set {assignment}: {e}")))?;
    }
    if let Err(e) = settings.check_cloud_layer() {
        return Err(RunError::Usage(format!("--set: {e}")));
    }
    Ok(settings)
}

/// The scene and settings a run plays: a recording's own where it holds them (its
/// settings first, then `--set`), else `--scene` and the defaults with `--set`.
fn played(
    input: Option<&InputScript>,
    scene: &str,
    sets: &[String],
) -> Result<(SceneDesc, Settings), RunError> {
    let mut settings = Settings::default();
    let mut recorded = None;
    if let Some(script) = input {
        for (key, value) in &script.settings {
            settings.set(key, value).map_err(|e| {
                RunError::Usage(format!("--input: the recording's {key} = {value}: {e}"))
            })?;
        }
        if let Some(text) = &script.scene {
            let desc = SceneFile::parse(text, "the recording's scene")
                .and_then(|file| file.to_desc(&assets_dir()))
                .map_err(|e| RunError::Usage(format!("--input: {e}")))?;
            recorded = Some(desc);
        }
    }
    let desc = match recorded {
        Some(desc) => desc,
        None => scene_from(scene)?,
    };
    Ok((desc, with_overrides(settings, sets)?))
}

fn scene_from(name: &str) -> Result<SceneDesc, RunError> {
    builtin_scene(name).map_err(|e| RunError::Usage(format!("--scene: {e}")))
}

fn render(args: RenderArgs, scene: &str, sets: &[String]) -> Result<(), RunError> {
    check_folder("--out", &args.out)?;
    // A pipe or a device (`/dev/stdout`) takes the PNG whatever its name.
    let special = std::fs::metadata(&args.out).is_ok_and(|m| !m.is_file());
    let named_other = (args.out.extension()).is_some_and(|e| !e.eq_ignore_ascii_case("png"));
    if named_other && !special {
        return Err(RunError::Usage(format!(
            "--out {}: the image is written as PNG; give the file a .png name",
            args.out.display()
        )));
    }
    if let Some(report) = &args.report {
        check_folder("--report", report)?;
    }
    let input = match &args.input {
        Some(path) => Some(InputScript::load(path).map_err(RunError::Usage)?),
        None => None,
    };
    // A recording plays to its end unless --frames says otherwise.
    let recorded = input
        .as_ref()
        .map_or(0, |s: &InputScript| s.dts.len() as u32);
    let (scene, settings) = played(input.as_ref(), scene, sets)?;
    let opts = RenderOptions {
        width: args.size.0,
        height: args.size.1,
        frames: args.frames.unwrap_or(recorded.max(1)),
        dt: args.dt,
        scene,
        input,
        settings,
    };
    let (report, image) = headless::run(&opts)?;
    headless::save_png(&image, &args.out).map_err(RunError::Io)?;
    if let Some(path) = &args.report {
        let json = serde_json::to_vec_pretty(&report)
            .map_err(|e| RunError::Io(format!("cannot encode report: {e}")))?;
        vidda::fs::write_atomically(path, &json).map_err(RunError::Io)?;
    }
    println!(
        "wrote {} ({}x{}, {} frames, {} on {}): {:.2} ms/frame median",
        args.out.display(),
        opts.width,
        opts.height,
        report.frames,
        report.adapter,
        report.backend,
        report.cpu_ms.frame_total.median
    );
    Ok(())
}

fn run(cli: Cli) -> Result<(), RunError> {
    match cli.command {
        None => play(cli.play, &cli.scene, &cli.sets),
        Some(Command::Play(args)) => {
            let merged = PlayArgs {
                size: args.size.or(cli.play.size),
                state_file: args.state_file.or(cli.play.state_file),
            };
            play(merged, &cli.scene, &cli.sets)
        }
        Some(_) if cli.play.size.is_some() || cli.play.state_file.is_some() => {
            // Before a subcommand they would be silently ignored.
            Err(RunError::Usage(
                "--size and --state-file before a subcommand are the window's; give \
                 `render` its own --size after it"
                    .into(),
            ))
        }
        Some(Command::Render(args)) => render(args, &cli.scene, &cli.sets),
        Some(Command::Bench { suite }) => bench(suite, &cli.scene, &cli.sets),
        Some(Command::Settings { markdown }) => {
            list_settings(markdown);
            Ok(())
        }
    }
}

/// Prints every setting, as a Markdown table or as aligned text.
fn list_settings(markdown: bool) {
    if markdown {
        print!("{}", vidda::game::settings::markdown_table());
        return;
    }
    let defaults = Settings::default().to_map();
    for info in vidda::game::settings::SETTINGS {
        let default = defaults.get(info.name).map(ToString::to_string);
        println!(
            "{:<18} {:<9} {:<12} {:<28} {}",
            info.name,
            info.group,
            default.unwrap_or_default(),
            info.range_text(),
            info.doc
        );
    }
}

/// Opens the window: the saved settings, then `--set` for this run only.
fn play(args: PlayArgs, scene: &str, sets: &[String]) -> Result<(), RunError> {
    let path = config::default_settings_path();
    let recordings = vidda::app::recordings_folder(path.as_deref());
    let loaded = path.as_deref().map(config::load);
    let (file, warnings, keep_out) = loaded.map_or_else(
        || (Settings::default(), Vec::new(), None),
        |l| (l.settings, l.warnings, l.keep_out),
    );
    for warning in &warnings {
        log::warn!("{warning}");
    }
    let settings = with_overrides(file.clone(), sets)?;
    let desc = scene_from(scene)?;
    // The window keeps the cloud noise on disk so a second start loads it.
    vidda::clouds::use_cache_dir(vidda::clouds::cache::cache_dir(|k| std::env::var(k).ok()));
    // A file the game may not edit is never saved over; the panel says why.
    let notes = match (&path, keep_out) {
        (Some(path), Some(_)) => warnings.into_iter().map(|w| (path.clone(), w)).collect(),
        _ => Vec::new(),
    };
    let persisted = path
        .filter(|_| notes.is_empty())
        .map(|p| config::Persisted::new(p, file, settings.clone(), sets));
    vidda::app::play(vidda::app::PlayOptions {
        scene: desc,
        scene_file: vidda::scene::scene_file(scene),
        settings,
        persisted,
        notes,
        size: args.size.unwrap_or((1280, 720)),
        state_file: args.state_file,
        recordings,
    })
}

/// Runs one suite. Only the clouds suite takes `--set` (as its base settings); the
/// others build their own scenes and settings, so the global flags are refused there
/// rather than silently ignored.
fn bench(suite: BenchSuite, scene: &str, sets: &[String]) -> Result<(), RunError> {
    if scene != "default" {
        return Err(RunError::Usage(
            "--scene: the benchmarks build their own scenes; it has no effect here".into(),
        ));
    }
    if !sets.is_empty()
        && !matches!(
            suite,
            BenchSuite::Clouds(_) | BenchSuite::Soak(_) | BenchSuite::Shaders(_)
        )
    {
        return Err(RunError::Usage(
            "--set: only `vidda bench clouds`, `soak` and `shaders` take settings; this \
             suite sets its own"
                .into(),
        ));
    }
    match suite {
        BenchSuite::Sphere { json } => {
            vidda::bench::sphere::run(json.as_deref()).map_err(RunError::Io)
        }
        BenchSuite::Scene(args) => vidda::bench::scene::run(&args),
        BenchSuite::Physics(args) => vidda::bench::physics::run(&args).map_err(RunError::Io),
        BenchSuite::Parallax(args) => vidda::bench::parallax::run(&args),
        BenchSuite::Bloom(args) => vidda::bench::bloom::run(&args),
        BenchSuite::Clouds(args) => vidda::bench::clouds::run(&args, settings_from(sets)?),
        BenchSuite::Lights(args) => vidda::bench::lights::run(&args),
        BenchSuite::Shadows(args) => vidda::bench::shadows::run(&args),
        BenchSuite::Frame(args) => vidda::bench::frame::run(&args),
        BenchSuite::All(args) => vidda::bench::report::run(&args),
        BenchSuite::Soak(args) => vidda::bench::soak::run(&args, settings_from(sets)?),
        BenchSuite::Shaders(args) => vidda::bench::shaders::run(&args, settings_from(sets)?),
    }
}

fn main() -> ExitCode {
    // The first thing the process does, on its only thread (see the function's docs).
    vidda::render::gpu::quiet_vulkan_loader();
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn,vidda=info"))
        .init();
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vidda: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
