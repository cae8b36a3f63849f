//! `vidda bench shaders --dir DIR`: the shipped shaders against edited copies, frame by
//! frame in one process, so a change of a few percent can be measured on a machine
//! whose speed drifts by more than that between runs.
//!
//! Two headless sessions of the same scene and settings share one GPU; the second
//! rebuilds its pipelines from the `.wgsl` files in DIR, laid out as `shaders/` is
//! (parts in its folders), over the shipped ones for the files DIR lacks. Each
//! round draws one frame of each, the order swapping every round, and the ratio of the
//! two frames' times is taken per round: a slow spell of the machine falls on both.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::harness::Harness;
use crate::game::Settings;
use crate::headless::{self, RenderOptions, RunError, Samples, Session, median, percentile};
use crate::render::shaders::{Builtin, Folder, Layered, ShaderFiles, compose};
use crate::render::{Gpu, RELOADABLE_SHADERS};
use crate::scene::default_scene;

/// Options of `vidda bench shaders`.
#[derive(clap::Args, Clone, Debug)]
pub struct ShaderBenchArgs {
    /// Folder of edited shaders (files named as in `shaders/`, parts in its folders
    /// such as `mesh/lighting.wgsl`; a missing one keeps the shipped file).
    #[arg(long)]
    pub dir: PathBuf,
    /// Rounds measured (each draws one frame of both), after 3 warm-up rounds.
    #[arg(long, default_value_t = 12)]
    pub frames: u32,
    /// Output width, pixels.
    #[arg(long, default_value_t = 1280)]
    pub width: u32,
    /// Output height, pixels.
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Also write the rows as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// Rounds drawn before measuring (textures decoding, pipelines warming, the clouds'
/// history filling).
const WARM_UP: u32 = 3;

/// One pass (or the whole frame) in both builds.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ShaderRow {
    /// Pass name, or "frame" for the CPU wall time of the whole frame.
    pub pass: String,
    /// Median ms with the shipped shaders.
    pub shipped_ms: f64,
    /// Median ms with the edited ones.
    pub edited_ms: f64,
    /// Median over rounds of edited / shipped.
    pub ratio: f64,
    /// The rounds' ratios at the 25th and 75th percentile.
    pub ratio_quartiles: [f64; 2],
}

/// Reads the edited shaders of `dir` into `session`: every shader composed from a file
/// that `dir` has, the others' files taken from the shipped ones; the shaders rebuilt.
fn load_edited(session: &mut Session, dir: &Path) -> Result<Vec<&'static str>, RunError> {
    let edited = Folder::new(dir);
    let files = Layered {
        over: &edited,
        under: &Builtin,
    };
    let mut used = Vec::new();
    for name in RELOADABLE_SHADERS {
        let shipped = compose(&Builtin, name).files;
        if shipped
            .iter()
            .all(|file| matches!(edited.read(file), Ok(None)))
        {
            continue;
        }
        session
            .driver
            .renderer
            .reload_shader(&files, name)
            .map_err(|e| RunError::Usage(format!("--dir: {e}")))?;
        used.push(name);
    }
    if used.is_empty() {
        return Err(RunError::Usage(format!(
            "--dir {}: no shader of shaders/ there ({}, or a part such as mesh/lighting.wgsl)",
            dir.display(),
            RELOADABLE_SHADERS.join(", ")
        )));
    }
    Ok(used)
}

/// The 25th, 50th and 75th percentile of the finite `values`.
fn quartiles(values: &[f64]) -> [f64; 3] {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    [25, 50, 75].map(|percent| percentile(&finite, percent))
}

/// A row from the two builds' per-round times of one pass.
fn row(pass: &str, shipped: &[f64], edited: &[f64]) -> ShaderRow {
    let ratios: Vec<f64> = shipped.iter().zip(edited).map(|(a, b)| b / a).collect();
    let [q1, ratio, q3] = quartiles(&ratios);
    ShaderRow {
        pass: pass.to_string(),
        shipped_ms: median(shipped),
        edited_ms: median(edited),
        ratio,
        ratio_quartiles: [q1, q3],
    }
}

/// Runs the comparison with `settings` on the default scene, prints a table and
/// optionally writes JSON.
pub fn run(args: &ShaderBenchArgs, settings: Settings) -> Result<(), RunError> {
    let (width, height) = (args.width, args.height);
    if !(1..=8192).contains(&width) || !(1..=8192).contains(&height) {
        return Err(RunError::Usage(format!(
            "--width {width} --height {height}: each must be 1 to 8192 pixels"
        )));
    }
    let gpu = Gpu::headless().map_err(RunError::Gpu)?;
    let opts = RenderOptions {
        width,
        height,
        frames: args.frames,
        dt: 1.0 / 60.0,
        scene: default_scene(),
        input: None,
        settings,
    };
    let mut sessions = [Session::new(&gpu, &opts)?, Session::new(&gpu, &opts)?];
    let used = load_edited(&mut sessions[1], &args.dir)?;
    let mut samples: [Samples; 2] = Default::default();
    let mut report = headless::RenderReport::default();
    // Both builds on one harness: a block is one frame of each, the order swapping
    // block by block. Every frame's times land in `samples`; the warm-up's are cut below.
    let harness = Harness {
        warmup: WARM_UP as usize,
        blocks: args.frames.max(1) as usize,
    };
    let mut drawn = [0u32; 2];
    harness.run(2, |i| {
        drawn[i] += 1;
        sessions[i].frame(&gpu, &opts, drawn[i] - 1, &mut samples[i], &mut report)
    })?;
    let keep = |v: &[f64]| v.get(WARM_UP as usize..).unwrap_or(&[]).to_vec();
    let mut rows = vec![row(
        "frame",
        &keep(&samples[0].frame_total),
        &keep(&samples[1].frame_total),
    )];
    for (pass, shipped) in &samples[0].gpu {
        let edited = samples[1]
            .gpu
            .get(pass)
            .map(|v| keep(v))
            .unwrap_or_default();
        rows.push(row(pass, &keep(shipped), &edited));
    }
    let images = [&sessions[0], &sessions[1]].map(|s| s.target.read(&gpu.device, &gpu.queue));
    gpu.errors.check().map_err(RunError::Gpu)?;
    let [a, b] = images;
    let (a, b) = (a.map_err(RunError::Io)?, b.map_err(RunError::Io)?);
    let differing = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .filter(|(x, y)| x != y)
        .count();
    let worst = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0);
    let (adapter, backend) = gpu.adapter_summary();
    print_table(&rows, args, &used, &adapter);
    println!(
        "Last frame: {differing} of {} channel values differ, by up to {worst} (of 255).",
        a.as_raw().len()
    );
    if let Some(path) = &args.json {
        let json = serde_json::json!({
            "adapter": adapter, "backend": backend, "edited": used,
            "differing_channels": differing, "max_channel_difference": worst, "rows": rows,
        });
        let bytes = serde_json::to_vec_pretty(&json).map_err(|e| RunError::Io(e.to_string()))?;
        crate::fs::write_atomically(path, &bytes).map_err(RunError::Io)?;
    }
    Ok(())
}

fn print_table(rows: &[ShaderRow], args: &ShaderBenchArgs, used: &[&str], adapter: &str) {
    println!(
        "vidda bench shaders — {} against the shipped shaders, default scene at {}x{} on \
         {adapter}: {} rounds after {WARM_UP} warm-up rounds, one frame of each per round \
         (the order swapping), GPU timestamps per pass and the CPU wall time of the frame; \
         the ratio is the median over rounds of edited / shipped",
        used.join(", "),
        args.width,
        args.height,
        args.frames.max(1),
    );
    println!(
        "{:<16} {:>12} {:>12} {:>8} {:>16}",
        "pass", "shipped ms", "edited ms", "ratio", "ratio p25–p75"
    );
    for r in rows {
        println!(
            "{:<16} {:>12.1} {:>12.1} {:>8.3} {:>16}",
            r.pass,
            r.shipped_ms,
            r.edited_ms,
            r.ratio,
            format!("{:.3}–{:.3}", r.ratio_quartiles[0], r.ratio_quartiles[1])
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratios_are_taken_per_round_not_from_the_medians() {
        // A machine that slows down half way: each round's pair shares the slowdown,
        // so the per-round ratio sees the edited build's 10 % saving in every round.
        let shipped = [100.0, 100.0, 100.0, 200.0, 200.0, 200.0];
        let edited = [90.0, 90.0, 90.0, 180.0, 180.0, 180.0];
        let r = row("scene", &shipped, &edited);
        assert!((r.ratio - 0.9).abs() < 1e-12, "{r:?}");
        assert_eq!(r.ratio_quartiles, [0.9, 0.9]);
        // The medians alone would say 200 against 180.
        assert_eq!((r.shipped_ms, r.edited_ms), (200.0, 180.0));
    }

    #[test]
    fn quartiles_skip_non_finite_ratios() {
        let q = quartiles(&[1.0, f64::NAN, 2.0, f64::INFINITY, 3.0, 4.0, 5.0]);
        assert_eq!(q, [2.0, 3.0, 4.0]);
        assert!(quartiles(&[]).iter().all(|v| v.is_nan()));
    }
}
