//! The shadow bench's table and its sentence on method.

use super::{NEAR_SPLIT, ShadowReport};
use crate::bench::shadow_reference::{SPOT_FLOOR, Tally};
use crate::headless::Stat;

/// `share % (pixels)` of one class.
fn tally(t: Tally) -> String {
    format!("{:.2} ({})", t.percent(), t.pixels)
}

/// Prints the table and the method sentence.
pub(super) fn print_report(r: &ShadowReport) {
    let ms = |s: Option<Stat>| s.map_or("–".to_string(), |s| format!("{:.1}", s.median));
    println!(
        "\n| map | taps | shadow pass GPU ms | scene pass GPU ms | frame GPU ms | sun: wrong in \
         shadow % (px) | at edges % (px) | all % | spot: wrong in shadow % (px) | at edges % \
         (px) | all % |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for row in &r.rows {
        let (sun, spot) = (&row.mistakes.sun.classes, &row.mistakes.spot.classes);
        println!(
            "| {}² | {} | {} | {} | {} | {} | {} | {:.2} | {} | {} | {:.2} |",
            row.resolution,
            row.pcf,
            ms(row.cost.shadow_pass_ms),
            ms(row.cost.scene_pass_ms),
            ms(row.cost.gpu_ms),
            tally(sun.shadowed),
            tally(sun.edge),
            sun.all().percent(),
            tally(spot.shadowed),
            tally(spot.edge),
            spot.all().percent(),
        );
    }
    println!(
        "\nDefault frame: {} GPU ms with shadows, {} without: shadows take {} % of it, per \
         block (wall {:.1} vs {:.1} ms).",
        ms(r.default.gpu_ms),
        ms(r.without.gpu_ms),
        r.default_share_percent.text(1),
        r.default.frame_ms.median,
        r.without.frame_ms.median,
    );
    println!(
        "{} at {}×{}, default scene from the spawn, medians of {} blocks after warm-up, a \
         block being one frame of every row and of the default frame with and without \
         shadows, the order rotating block by block; wrong = map visibility on the other \
         side of ½ from an f64 ray test against the casters' triangles, at every second \
         pixel each way: for the sun, pixels facing it within 90 % of the shadow distance \
         (the debug view's visibility); for the spot, pixels it lights (at least {:.0} % of \
         its brightest), its visibility read from three frames with it as the only light \
         (with its map, shadows off, without it); edges: samples whose ray test differs from \
         a neighbour's 2 px away; in shadow / lit: the others; near/far split at {NEAR_SPLIT} \
         m in the JSON.",
        r.adapter,
        r.size[0],
        r.size[1],
        r.frames,
        100.0 * SPOT_FLOOR
    );
}
