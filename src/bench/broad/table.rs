//! The broad-phase bench's table: what was timed and how, the rows, and the grid
//! against each BVH with its verdict.

use super::{
    BOX_EDGES, BUILDS, BroadRow, DENSE_AREA, MAX_SPEED, OUR_BVH, PARRY_BVH, QUERIES, RUNS,
    SCAN_BOX_TESTS, SCAN_RUNS, SKIN, SPARSE_AREA, STEPS,
};
use crate::game::physics::broad::{BroadPhase, DEFAULT_CELL_SIZE};

/// Prints `rows` as a table under a header naming what is timed, then the grid's time
/// against the BVH's per world.
pub fn print_table(rows: &[BroadRow]) {
    println!(
        "\nBroad phase: one player step's query = 0.6×1.8×0.6 m box swept by ≤{MAX_SPEED} m/s × \
         1/64 s, +{SKIN} m skin; {QUERIES} queries"
    );
    println!(
        "  sparse: boxes of {}..{} m edges, 1 per {SPARSE_AREA} m²; dense: 1 per {DENSE_AREA} \
         m²; each with a world-sized floor slab (slab: yes) and the same boxes without it; \
         large: 20–80 m floors on 3 storeys and 30–120 m walls, 1 per 400 m²",
        BOX_EDGES.0, BOX_EDGES.1
    );
    println!(
        "  medians over blocks: {RUNS} blocks after a warm-up round, each one run (all \
         {QUERIES} queries) of every indexed structure, the order rotating block by block; the \
         scan on its own after them ({SCAN_RUNS} blocks, ≤{SCAN_BOX_TESTS} box tests each); \
         build: {BUILDS} blocks of one build each; step: a whole player step (query, push-out, \
         slide + step-up, ground probe) at {STEPS} free places (8..64 for the scan)"
    );
    println!(
        "  grid: {DEFAULT_CELL_SIZE} m cells, {} levels ×8 coarser; BVH: this module's, binned \
         SAH, 4 per leaf; parry3d BVH: parry3d {}'s Bvh, binned build, intersect_aabb; linear \
         scan: the prebuilt list, same closed-interval test; every structure returns the same \
         ids (tested)",
        BroadPhase::<u32>::LEVELS,
        if cfg!(feature = "parry") {
            "0.31"
        } else {
            "(not built: the `parry` feature is off)"
        }
    );
    println!(
        "{:<7} {:>4} {:>8} {:<14} {:>10} {:>11} {:>8} {:>10}",
        "world", "slab", "boxes", "structure", "build ms", "query ns", "hits", "step ns"
    );
    let yes = |slab: bool| if slab { "yes" } else { "no" };
    for r in rows {
        println!(
            "{:<7} {:>4} {:>8} {:<14} {:>10.2} {:>11.1} {:>8.2} {:>10.0}",
            r.world,
            yes(r.slab),
            r.boxes,
            r.structure,
            r.build_ms,
            r.query_ns,
            r.hits_per_query,
            r.step_ns
        );
    }
    println!(
        "Grid against each BVH (time ratios per block, median (min–max) over the blocks; < 1: \
         the grid is faster; the goal is ≤ 1 for query and build: met when every block of \
         both is, within noise when the blocks fall on both sides, missed when none is):"
    );
    for grid in rows.iter() {
        for (name, c) in [(OUR_BVH, grid.vs_bvh), (PARRY_BVH, grid.vs_parry)] {
            let Some(c) = c else { continue };
            println!(
                "  {:<7} slab {:<3} {:>8} vs {name:<11}: query {}, build {}, step {} — {}",
                grid.world,
                yes(grid.slab),
                grid.boxes,
                c.query.times(2),
                c.build.times(2),
                c.step.times(2),
                c.verdict
            );
        }
    }
}
