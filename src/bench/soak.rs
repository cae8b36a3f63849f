//! `vidda bench soak`: many headless frames of the default scene under random scripted
//! play — walking, jumping, looking, exposure and cloud keys, settings changed as the
//! panel would, scene reloads, frame-time spikes — checking that nothing turns NaN and
//! that resident and GPU memory stay flat after the warm-up.

use super::headline::{Headline, write_json};
use std::path::PathBuf;
use std::time::Instant;

use glam::Vec2;
use serde::Serialize;

use crate::frame::Offscreen;
use crate::game::{Game, Key, Player, Settings, Transform, Velocity};
use crate::headless::{RunError, Stat};
use crate::render::{Gpu, RenderScene};
use crate::scene::{default_scene, respawn_scene, spawn_scene};

/// Options of `vidda bench soak`.
#[derive(clap::Args, Clone, Debug)]
pub struct SoakArgs {
    /// Frames to run.
    #[arg(long, default_value_t = 100_000)]
    pub frames: u32,
    /// Output width, pixels.
    #[arg(long, default_value_t = 64)]
    pub width: u32,
    /// Output height, pixels.
    #[arg(long, default_value_t = 36)]
    pub height: u32,
    /// Seed of the scripted input.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Frames before memory is taken as the baseline (pipelines, caches, noise).
    #[arg(long, default_value_t = 2_000)]
    pub warmup: u32,
    /// Frames between scene reloads (0: never).
    #[arg(long, default_value_t = 4_999)]
    pub reload_every: u32,
    /// Frames between settings changes (0: never).
    #[arg(long, default_value_t = 97)]
    pub change_every: u32,
    /// Also write the report as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Frames between progress lines on stderr, each also rewriting `--json` with the
    /// report so far, so a long run can be read (or stopped) half-way (0: never).
    #[arg(long, default_value_t = 5_000)]
    pub progress_every: u32,
}

/// Memory at one point of the run.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct MemorySample {
    /// Frame the sample was taken after.
    pub frame: u32,
    /// Resident set size of the process, MiB.
    pub rss_mib: f64,
    /// Bytes the GPU allocator has handed out, MiB (`None`: the backend cannot say).
    pub gpu_mib: Option<f64>,
    /// Live GPU allocations.
    pub gpu_allocations: Option<usize>,
}

/// What the soak saw.
#[derive(Clone, Debug, Serialize)]
pub struct SoakReport {
    /// Adapter and backend.
    pub adapter: String,
    /// Frames run.
    pub frames: u32,
    /// Wall time, seconds.
    pub seconds: f64,
    /// Frame wall time, ms.
    pub frame_ms: Stat,
    /// Frames whose player, camera or lights held a NaN or infinity.
    pub non_finite_frames: u32,
    /// The first of them.
    pub first_non_finite: Option<u32>,
    /// Settings changed as the panel would.
    pub settings_changed: u32,
    /// Scene reloads.
    pub reloads: u32,
    /// Frame-time spikes (0.5 s frames) and zero-length frames.
    pub spikes: u32,
    /// Memory after the warm-up.
    pub baseline: MemorySample,
    /// Memory at the end.
    pub end: MemorySample,
    /// Every sample (one per 100 frames).
    pub samples: Vec<MemorySample>,
}

impl SoakReport {
    /// Resident memory growth from the baseline to the end, MiB.
    pub fn rss_growth_mib(&self) -> f64 {
        self.end.rss_mib - self.baseline.rss_mib
    }

    /// GPU memory growth from the baseline to the end, MiB.
    pub fn gpu_growth_mib(&self) -> Option<f64> {
        Some(self.end.gpu_mib? - self.baseline.gpu_mib?)
    }
}

/// The play's random choices: a seed replays the same play.
struct Rng(super::broad::SplitMix);

impl Rng {
    fn unit(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n.max(1) as u64) as usize
    }
}

/// Settings the soak changes, with the values it picks from: every kind the panel
/// offers, in ranges that keep a frame of a few milliseconds.
const CHANGES: &[(&str, &[&str])] = &[
    ("exposure", &["0.2", "1.0", "3.5"]),
    ("fov", &["40", "70", "110"]),
    ("walk_speed", &["0", "4", "30"]),
    ("jump_speed", &["2", "5", "20"]),
    ("gravity", &["0", "9.81", "60"]),
    ("bloom", &["true", "false"]),
    ("bloom_threshold", &["0", "1.5", "20"]),
    ("tonemapper", &["exponential", "aces", "agx"]),
    ("clouds", &["true", "false"]),
    ("cloud_coverage", &["0", "0.45", "1"]),
    ("cloud_steps", &["1", "32", "64"]),
    ("cloud_resolution", &["full", "half", "quarter", "temporal"]),
    ("cloud_range", &["0", "4000", "50000"]),
    ("shadows", &["true", "false"]),
    ("shadow_resolution", &["256", "512", "1024"]),
    ("shadow_cascades", &["1", "2", "4"]),
    ("shadow_pcf", &["1", "4", "16"]),
    ("shadow_debug", &["false", "true"]),
    ("light_culling", &["clustered", "off"]),
    ("light_debug", &["false", "true"]),
    ("parallax", &["true", "false"]),
    ("skybox", &["true", "false"]),
];

/// The keys a player uses, held or tapped at random.
const KEYS: [Key; 9] = [
    Key::W,
    Key::A,
    Key::S,
    Key::D,
    Key::Space,
    Key::Q,
    Key::E,
    Key::Digit1,
    Key::Digit2,
];

/// Resident set size of this process, MiB (0 where /proc is missing).
fn rss_mib() -> f64 {
    let pages = std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<f64>().ok())
        .unwrap_or(0.0);
    pages * 4096.0 / (1024.0 * 1024.0)
}

fn memory(gpu: &Gpu, frame: u32) -> MemorySample {
    let report = gpu.device.generate_allocator_report();
    MemorySample {
        frame,
        rss_mib: rss_mib(),
        gpu_mib: report
            .as_ref()
            .map(|r| r.total_allocated_bytes as f64 / (1024.0 * 1024.0)),
        gpu_allocations: report.map(|r| r.allocations.len()),
    }
}

/// Whether everything the frame shows is a finite number.
fn finite(scene: &RenderScene) -> bool {
    let c = &scene.camera;
    c.position.is_finite()
        && c.forward.is_finite()
        && scene.exposure.is_finite()
        && scene
            .lights
            .iter()
            .all(|l| l.position.is_finite() && l.diffuse.is_finite())
}

fn player_finite(game: &mut Game) -> bool {
    let mut q = game.world.query::<(&Transform, &Velocity, &Player)>();
    q.iter(&game.world)
        .all(|(t, v, _)| t.translation.is_finite() && v.0.is_finite())
}

/// This frame's scripted input: keys pressed and released, the mouse moved, and the
/// frame's length (mostly 4–50 ms, now and then a 0.5 s spike or a zero-length frame).
fn play(rng: &mut Rng, game: &mut Game, counts: &mut [u32; 3]) -> f64 {
    let mut input = game.input_mut();
    input.cursor_grabbed = true;
    for key in KEYS {
        let tap = matches!(
            key,
            Key::Space | Key::Q | Key::E | Key::Digit1 | Key::Digit2
        );
        if tap && input.held(key) {
            input.release(key);
        } else if rng.chance(if tap { 0.01 } else { 0.03 }) {
            if input.held(key) {
                input.release(key);
            } else {
                input.press(key);
            }
        }
    }
    let mouse = Vec2::new(rng.unit() as f32 - 0.5, rng.unit() as f32 - 0.5) * 40.0;
    input.add_mouse_delta(mouse);
    if rng.chance(0.001) {
        counts[2] += 1;
        return if rng.chance(0.5) { 0.5 } else { 0.0 };
    }
    0.004 + 0.046 * rng.unit()
}

/// One random change of the kind the panel makes; `false` if it was rejected.
fn change_setting(rng: &mut Rng, game: &mut Game) -> bool {
    let (name, values) = CHANGES[rng.below(CHANGES.len())];
    let value = values[rng.below(values.len())];
    game.world
        .resource_mut::<Settings>()
        .set(name, value)
        .is_ok()
}

/// Runs the soak from `settings` and returns its report (the command prints it).
pub fn soak(args: &SoakArgs, settings: Settings) -> Result<SoakReport, RunError> {
    let gpu = Gpu::headless().map_err(RunError::Gpu)?;
    let size = (args.width.clamp(16, 1024), args.height.clamp(16, 1024));
    let scene = default_scene();
    let mut game = Game::new(settings);
    spawn_scene(&mut game.world, &scene).map_err(RunError::Usage)?;
    let mut soak = Offscreen::with_game(&gpu, game, size).map_err(RunError::Gpu)?;
    let mut rng = Rng(super::broad::SplitMix(args.seed));
    let (mut times, mut samples) = (Vec::new(), Vec::new());
    let (mut bad, mut first_bad, mut changed, mut reloads) = (0, None, 0, 0);
    let mut counts = [0u32; 3];
    let start = Instant::now();
    let adapter = gpu.adapter_summary().0;
    let report = |frames: u32, times: &[f64], samples: &[MemorySample], counts: [u32; 5]| {
        let baseline = samples
            .iter()
            .find(|s| s.frame >= args.warmup.min(args.frames))
            .copied()
            .unwrap_or_default();
        let [bad, changed, reloads, spikes, first_bad] = counts;
        SoakReport {
            adapter: adapter.clone(),
            frames,
            seconds: start.elapsed().as_secs_f64(),
            frame_ms: Stat::of(times),
            non_finite_frames: bad,
            first_non_finite: (bad > 0).then_some(first_bad),
            settings_changed: changed,
            reloads,
            spikes,
            baseline,
            end: samples.last().copied().unwrap_or_default(),
            samples: samples.to_vec(),
        }
    };
    for frame in 0..args.frames {
        let t = Instant::now();
        let dt = play(&mut rng, soak.game(), &mut counts);
        let every = |n: u32| n > 0 && frame % n == n - 1;
        if every(args.change_every) && change_setting(&mut rng, soak.game()) {
            changed += 1;
        }
        if every(args.reload_every) {
            respawn_scene(&mut soak.game().world, &scene).map_err(RunError::Usage)?;
            reloads += 1;
        }
        soak.driver.step(dt);
        let ok = player_finite(soak.game());
        // As the window does: what is still loading is drawn as a stand-in.
        soak.driver.prepare(None, false);
        if !(ok && finite(soak.driver.scene())) {
            bad += 1;
            first_bad.get_or_insert(frame);
        }
        soak.driver.draw(None, &soak.target.output);
        gpu.wait_idle().map_err(RunError::Gpu)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
        if (frame + 1) % 100 == 0 || frame + 1 == args.frames || frame + 1 == args.warmup {
            samples.push(memory(&gpu, frame + 1));
        }
        let tally = [bad, changed, reloads, counts[2], first_bad.unwrap_or(0)];
        if args.progress_every > 0 && (frame + 1) % args.progress_every == 0 {
            progress(args, &report(frame + 1, &times, &samples, tally));
        }
    }
    let tally = [bad, changed, reloads, counts[2], first_bad.unwrap_or(0)];
    Ok(report(args.frames, &times, &samples, tally))
}

/// One progress line on stderr, and the report so far written to `--json` (a failed
/// write is reported and the run goes on: the final write reports it as an error).
fn progress(args: &SoakArgs, so_far: &SoakReport) {
    eprintln!(
        "soak: {} of {} frames, {:.0} s, resident {:.1} MiB ({:+.1} since the warm-up), \
         {} non-finite",
        so_far.frames,
        args.frames,
        so_far.seconds,
        so_far.end.rss_mib,
        so_far.rss_growth_mib(),
        so_far.non_finite_frames
    );
    if let Some(path) = &args.json {
        let written = serde_json::to_vec_pretty(so_far)
            .map_err(|e| e.to_string())
            .and_then(|bytes| crate::fs::write_atomically(path, &bytes));
        if let Err(e) = written {
            eprintln!("soak: could not write {}: {e}", path.display());
        }
    }
}

/// Resident growth after the warm-up that a reader would still call flat, MiB (the
/// soak test holds the same bound).
pub const FLAT_MIB: f64 = 4.0;

/// The README's row: frames without a non-finite pixel and the memory growth, against
/// the memory after the warm-up; met when both hold.
fn headline(r: &SoakReport) -> Headline {
    let gpu = r
        .gpu_growth_mib()
        .map_or(String::new(), |g| format!(", GPU {g:+.2} MiB"));
    let ok = r.non_finite_frames == 0 && r.rss_growth_mib() <= FLAT_MIB;
    Headline {
        figure: format!(
            "{} frames: {} non-finite, resident memory {:+.1} MiB{gpu} after the warm-up",
            r.frames,
            r.non_finite_frames,
            r.rss_growth_mib()
        ),
        against: format!("memory after {} frames", r.baseline.frame),
        spread: "—".into(),
        verdict: format!(
            "{} (0 non-finite, ≤ {FLAT_MIB} MiB)",
            if ok { "met" } else { "missed" }
        ),
    }
}

/// Runs the soak from `settings` (the defaults with `--set` applied), prints the
/// summary and writes JSON if asked; fails if a frame held NaN or infinity.
pub fn run(args: &SoakArgs, settings: Settings) -> Result<(), RunError> {
    let report = soak(args, settings)?;
    let gpu = |m: &MemorySample| {
        m.gpu_mib.map_or("–".to_string(), |g| {
            format!(
                "{g:.1} MiB in {} allocations",
                m.gpu_allocations.unwrap_or(0)
            )
        })
    };
    println!(
        "| frames | s | frame ms (median / max) | non-finite frames | settings changed | reloads | spikes |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    println!(
        "| {} | {:.0} | {:.2} / {:.1} | {} | {} | {} | {} |",
        report.frames,
        report.seconds,
        report.frame_ms.median,
        report.frame_ms.max,
        report.non_finite_frames,
        report.settings_changed,
        report.reloads,
        report.spikes
    );
    println!(
        "\nMemory after {} frames: {:.1} MiB resident, GPU {}; at the end ({}): {:.1} MiB \
         resident ({:+.1} MiB), GPU {} ({}).",
        report.baseline.frame,
        report.baseline.rss_mib,
        gpu(&report.baseline),
        report.end.frame,
        report.end.rss_mib,
        report.rss_growth_mib(),
        gpu(&report.end),
        report
            .gpu_growth_mib()
            .map_or("–".to_string(), |g| format!("{g:+.2} MiB")),
    );
    println!(
        "{} at {}×{}, the default scene, seed {}.",
        report.adapter, args.width, args.height, args.seed
    );
    if let Some(path) = &args.json {
        write_json(path, &report, &headline(&report)).map_err(RunError::Io)?;
    }
    if report.non_finite_frames > 0 {
        return Err(RunError::Usage(format!(
            "{} frames held NaN or infinity, the first at frame {:?}",
            report.non_finite_frames, report.first_non_finite
        )));
    }
    Ok(())
}
