//! Broad-phase benchmark: one player step's swept query against worlds of `n` static
//! boxes, grid ([`BroadPhase`]) against brute force ([`brute_force_query`]).
//!
//! The alternatives measured when choosing the structure, same worlds and queries
//! (µs per query, median of 7 × 4096; build ms in brackets; release build on a shared
//! 2-core Xeon VM, ±30 % run to run; ≈ 2.9 hits per query):
//!
//! | boxes | grid 1 m     | grid 2 m    | grid 4 m    | grid 8 m    | BVH         | SAP on x   |
//! |-------|--------------|-------------|-------------|-------------|-------------|------------|
//! | 10k   | 0.84 (32)    | 0.49 (4.9)  | 0.54 (2.6)  | 0.97 (2.0)  | 0.77 (4.6)  | 3.0 (0.9)  |
//! | 100k  | 1.23 (404)   | 0.74 (78)   | 0.67 (42)   | 1.10 (24)   | 1.18 (57)   | 9.4 (11)   |
//! | 1M    | 1.47 (5 555) | 0.74 (1507) | 0.69 (655)  | 1.24 (417)  | 1.36 (513)  | 28 (136)   |
//!
//! BVH: median split on the longest axis, 4 boxes per leaf, static (no incremental
//! update). SAP: boxes sorted by `min.x`, binary search then a scan of the strip, which
//! holds ≈ √n boxes. Brute force is 135 / 1 430 / 14 600 µs. The grid's hand-written cell
//! hasher against std's SipHash: queries within the noise, 1M builds 10–30 % faster.

use std::hint::black_box;
use std::time::Instant;

use glam::Vec3;

use crate::game::physics::aabb::Aabb;
use crate::game::physics::broad::{BroadPhase, DEFAULT_CELL_SIZE, brute_force_query};

/// World sizes the suite measures by default.
pub const DEFAULT_COUNTS: [usize; 4] = [100, 10_000, 100_000, 1_000_000];

/// Half extents of the player's body (0.6 × 1.8 × 0.6 m).
const PLAYER_HALF: Vec3 = Vec3::new(0.3, 0.9, 0.3);
/// One fixed step at 64 Hz.
const STEP_S: f32 = 1.0 / 64.0;
/// Fastest player speed swept in one step, m/s.
const MAX_SPEED: f32 = 10.0;
/// Contact skin added around the swept box, metres.
const SKIN: f32 = 0.02;
/// Floor area per box, m²: a player's region touches about three boxes and the floor.
const AREA_PER_BOX: f32 = 2.0;
/// Smallest and largest box edge, metres.
const BOX_EDGES: (f32, f32) = (0.3, 3.0);
/// Queries per timed run of the grid.
const QUERIES: usize = 4096;
/// Timed runs per row; the median is reported.
const RUNS: usize = 7;
/// Box tests one brute-force run may spend; at large `n` it times fewer queries.
const BRUTE_BOX_TESTS: usize = 16_000_000;
/// Seed of the world and query generators, so every run measures the same scene.
const SEED: u64 = 0x5EED_B0C5;

/// One world size, measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BroadRow {
    /// Static boxes in the world, the floor included.
    pub boxes: usize,
    /// Median grid query time per player step, µs.
    pub broad_us_per_query: f64,
    /// Median brute-force query time per player step, µs.
    pub brute_us_per_query: f64,
    /// `brute_us_per_query / broad_us_per_query`.
    pub speedup: f64,
    /// Time to insert every box into an empty grid, ms.
    pub build_ms: f64,
    /// Mean number of ids one query returns (identical for both methods).
    pub avg_candidates: f64,
}

/// SplitMix64: a tiny deterministic generator, enough for benchmark scenes.
#[derive(Clone, Debug)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `lo..hi`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        // 24 random bits: every value is an exact f32 in [0, 1).
        let unit = (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
        lo + (hi - lo) * unit
    }
}

/// A square world for `n` boxes: one floor slab (id 0, a "large" box) and `n − 1` boxes
/// with edges 0.3..3 m on or above it. Returns the boxes and the square's side in metres.
pub fn random_world(n: usize, seed: u64) -> (Vec<(u32, Aabb)>, f32) {
    let side = (n.max(1) as f32 * AREA_PER_BOX).sqrt();
    let mut rng = SplitMix(seed);
    let floor = Aabb::new(Vec3::new(0.0, -0.2, 0.0), Vec3::new(side, 0.0, side));
    let mut boxes = Vec::with_capacity(n);
    boxes.push((0, floor));
    for id in 1..n as u32 {
        let (lo, hi) = BOX_EDGES;
        let size = Vec3::new(rng.range(lo, hi), rng.range(lo, hi), rng.range(lo, hi));
        // Most boxes stand on the floor; some are stacked or floating.
        let y = if rng.range(0.0, 1.0) < 0.7 {
            0.0
        } else {
            rng.range(0.0, 3.0)
        };
        let min = Vec3::new(rng.range(0.0, side), y, rng.range(0.0, side));
        boxes.push((id, Aabb::new(min, min + size)));
    }
    (boxes, side)
}

/// `count` player steps in a world of side `side`: the body's box swept by one 64 Hz
/// step at a random velocity up to 10 m/s, grown by the contact skin.
pub fn player_regions(count: usize, side: f32, seed: u64) -> Vec<Aabb> {
    let mut rng = SplitMix(seed ^ 0xA5A5_A5A5);
    (0..count)
        .map(|_| {
            // Most steps walk on the floor; the rest are mid-jump or on top of boxes.
            let y = if rng.range(0.0, 1.0) < 0.6 {
                0.0
            } else {
                rng.range(0.0, 2.0)
            };
            let feet = Vec3::new(rng.range(0.0, side), y, rng.range(0.0, side));
            let dir = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            let velocity = dir.normalize_or_zero() * rng.range(0.0, MAX_SPEED);
            Aabb::from_center_half_extents(feet + Vec3::Y * PLAYER_HALF.y, PLAYER_HALF)
                .swept(velocity * STEP_S)
                .expanded(Vec3::splat(SKIN))
        })
        .collect()
}

/// For each `n` in `counts`: the grid and brute force answering player steps' swept
/// queries ([`player_regions`]) in the world of [`random_world`]`(n)`, same seed every run.
/// Brute force is timed over fewer queries at large `n` (see `BRUTE_BOX_TESTS`).
pub fn measure(counts: &[usize]) -> Vec<BroadRow> {
    counts.iter().map(|&n| measure_one(n)).collect()
}

fn measure_one(n: usize) -> BroadRow {
    let (boxes, side) = random_world(n, SEED);
    let regions = player_regions(QUERIES, side, SEED);
    let (grid, build_ms) = build_timed(&boxes);
    let mut out = Vec::with_capacity(64);
    let broad_us_per_query = median(RUNS, || {
        per_query_us(&regions, |r| {
            grid.query(r, &mut out);
            out.len()
        })
    });
    let brute_queries = (BRUTE_BOX_TESTS / boxes.len().max(1)).clamp(16, QUERIES);
    let brute_us_per_query = median(3, || {
        per_query_us(&regions[..brute_queries], |r| {
            brute_force_query(&boxes, r, &mut out);
            out.len()
        })
    });
    let total: usize = regions
        .iter()
        .map(|r| {
            grid.query(r, &mut out);
            out.len()
        })
        .sum();
    BroadRow {
        boxes: boxes.len(),
        broad_us_per_query,
        brute_us_per_query,
        speedup: brute_us_per_query / broad_us_per_query,
        build_ms,
        avg_candidates: total as f64 / regions.len() as f64,
    }
}

/// A grid of [`DEFAULT_CELL_SIZE`] holding `boxes`, and how long inserting them took.
fn build_timed(boxes: &[(u32, Aabb)]) -> (BroadPhase<u32>, f64) {
    let start = Instant::now();
    let mut grid = BroadPhase::new(DEFAULT_CELL_SIZE);
    for &(id, aabb) in boxes {
        grid.insert(id, aabb);
    }
    let ms = start.elapsed().as_secs_f64() * 1e3;
    (grid, ms)
}

/// Mean time of `query` over `regions`, µs per region.
fn per_query_us(regions: &[Aabb], mut query: impl FnMut(&Aabb) -> usize) -> f64 {
    let start = Instant::now();
    let mut found = 0;
    for r in regions {
        found += query(black_box(r));
    }
    black_box(found);
    start.elapsed().as_secs_f64() * 1e6 / regions.len().max(1) as f64
}

/// Median of `runs` results of `f`.
fn median(runs: usize, mut f: impl FnMut() -> f64) -> f64 {
    let mut values: Vec<f64> = (0..runs.max(1)).map(|_| f()).collect();
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

/// Prints `rows` as a table under a header naming what is timed.
pub fn print_table(rows: &[BroadRow]) {
    println!(
        "Broad phase: one player step's query = 0.6×1.8×0.6 m box swept by ≤{MAX_SPEED} m/s × \
         1/64 s, +{SKIN} m skin"
    );
    println!(
        "  world: floor slab + boxes of {}..{} m edges, {AREA_PER_BOX} m² of floor per box",
        BOX_EDGES.0, BOX_EDGES.1
    );
    println!(
        "  grid: {DEFAULT_CELL_SIZE} m cells; µs = median of {RUNS} runs of {QUERIES} queries \
         (brute force: ≤{BRUTE_BOX_TESTS} box tests per run)"
    );
    println!(
        "{:>9} {:>12} {:>12} {:>10} {:>10} {:>11}",
        "boxes", "grid µs", "brute µs", "speedup", "build ms", "candidates"
    );
    for r in rows {
        println!(
            "{:>9} {:>12.3} {:>12.2} {:>9.0}× {:>10.2} {:>11.2}",
            r.boxes,
            r.broad_us_per_query,
            r.brute_us_per_query,
            r.speedup,
            r.build_ms,
            r.avg_candidates
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measure_small_world_is_finite_and_agrees_with_brute_force() {
        let rows = measure(&[100]);
        assert_eq!(rows.len(), 1);
        let r = &rows[0];
        assert_eq!(r.boxes, 100);
        for v in [
            r.broad_us_per_query,
            r.brute_us_per_query,
            r.speedup,
            r.build_ms,
            r.avg_candidates,
        ] {
            assert!(v.is_finite() && v >= 0.0, "{r:?}");
        }
        assert!(r.avg_candidates >= 1.0, "the floor is under every player");
        // Same world, same queries: the grid returns exactly the brute-force ids.
        let (boxes, side) = random_world(100, SEED);
        let (grid, _) = build_timed(&boxes);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let (mut total_a, mut total_b) = (0, 0);
        for region in player_regions(QUERIES, side, SEED) {
            grid.query(&region, &mut a);
            brute_force_query(&boxes, &region, &mut b);
            assert_eq!(a, b, "{region:?}");
            (total_a, total_b) = (total_a + a.len(), total_b + b.len());
        }
        assert_eq!(total_a, total_b);
        assert!((r.avg_candidates - total_b as f64 / QUERIES as f64).abs() < 1e-12);
    }

    #[test]
    fn split_mix_is_deterministic_and_in_range() {
        let (mut a, mut b) = (SplitMix(7), SplitMix(7));
        for _ in 0..1000 {
            let v = a.range(-2.0, 3.0);
            assert_eq!(v, b.range(-2.0, 3.0));
            assert!((-2.0..3.0).contains(&v));
        }
    }
}
