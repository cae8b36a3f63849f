//! The cloud bench's tables and sentences on method.

use super::{CloudReport, SAMPLE_COLUMNS, SAMPLE_ROWS, TEMPORAL_FRAMES};

/// Prints the table, its sentence on method, the noise times and the frame share.
pub(super) fn print_report(report: &CloudReport, frames: u32) {
    println!(
        "\n| steps | resolution | cloud pass GPU ms | min–max | RMSE, % of mean cloud luminance |"
    );
    println!("| --- | --- | --- | --- | --- |");
    for r in &report.rows {
        println!(
            "| {} | {} | {:.1} | {:.1}–{:.1} | {:.2} |",
            r.steps, r.resolution, r.gpu_ms, r.gpu_spread.min, r.gpu_spread.max, r.rmse_percent
        );
    }
    println!(
        "\n{}x{} on {}, open sky 25° up, {} light steps; GPU timestamps, median of {frames} \
         blocks after a warm-up round, a block being one frame of every row in an order \
         that rotates block by block (the temporal rows then draw untimed frames up to \
         {TEMPORAL_FRAMES}); error of {} sample pixels (one per cell of a \
         {SAMPLE_COLUMNS} × {SAMPLE_ROWS} grid) against the f64 model marched with 2048 steps and \
         64 towards the sun (no jitter, no early exit), composited over the same sky.",
        report.size[0],
        report.size[1],
        report.adapter,
        report.light_steps,
        SAMPLE_COLUMNS * SAMPLE_ROWS
    );
    if report.frame_passes.is_empty() {
        return;
    }
    println!(
        "Noise 128³ + 32³: generated in {:.0} ms (median of 3), loaded from the cache in {:.1} ms (median of 5).",
        report.noise_generate_ms, report.noise_cached_ms
    );
    let total: f64 = report.frame_passes.iter().map(|p| p.1).sum();
    let clouds = report
        .frame_passes
        .iter()
        .find(|p| p.0 == "clouds")
        .map_or(0.0, |p| p.1);
    println!(
        "Default scene with clouds, bloom and HUD: frame {:.1} ms; clouds {:.1} ms = {:.0} % of GPU pass time ({}).",
        report.frame_ms,
        clouds,
        100.0 * clouds / total.max(1e-9),
        report
            .frame_passes
            .iter()
            .map(|(n, ms)| format!("{n} {ms:.1}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
}
