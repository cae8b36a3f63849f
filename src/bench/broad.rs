//! Broad-phase benchmark: one player step's swept query against worlds of `n` static
//! boxes, grid ([`BroadPhase`]) against brute force ([`brute_force_query`]).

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

/// Measures a player-sized swept query (≈ 0.6×1.8×0.6 m box swept by one 64 Hz step at up to 10 m/s, plus skin) in a world of `n` random static boxes (sizes 0.3..3 m, density so a player sees a handful of neighbours; say boxes spread over a square area proportional to n, on a floor), for each n.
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

#[cfg(test)]
mod scratch {
    use super::*;

    fn time_queries(regions: &[Aabb], mut q: impl FnMut(&Aabb) -> usize) -> (f64, f64) {
        let mut total = 0usize;
        let us = median(RUNS, || {
            per_query_us(regions, |r| {
                let n = q(r);
                total += n;
                n
            })
        });
        (us, total as f64 / (regions.len() * RUNS) as f64)
    }

    /// Sweep and prune on x: sorted by min.x, binary search, scan.
    struct Sap {
        xs: Vec<f32>,
        boxes: Vec<(u32, Aabb)>,
        max_w: f32,
        large: Vec<(u32, Aabb)>,
    }
    impl Sap {
        fn new(input: &[(u32, Aabb)]) -> Self {
            let (large, mut small): (Vec<_>, Vec<_>) = input
                .iter()
                .copied()
                .partition(|(_, b)| b.size().x > 16.0 || b.size().z > 16.0);
            small.sort_by(|a, b| a.1.min.x.total_cmp(&b.1.min.x));
            let max_w = small.iter().map(|(_, b)| b.size().x).fold(0.0, f32::max);
            Self {
                xs: small.iter().map(|(_, b)| b.min.x).collect(),
                boxes: small,
                max_w,
                large,
            }
        }
        fn query(&self, r: &Aabb, out: &mut Vec<u32>) {
            out.clear();
            for (id, b) in &self.large {
                if b.intersects_or_touches(r) {
                    out.push(*id)
                }
            }
            let start = self.xs.partition_point(|&x| x < r.min.x - self.max_w);
            for (i, &x) in self.xs[start..].iter().enumerate() {
                if x > r.max.x {
                    break;
                }
                let (id, b) = &self.boxes[start + i];
                if b.intersects_or_touches(r) {
                    out.push(*id)
                }
            }
            out.sort_unstable();
        }
    }

    /// Static BVH, median split on the longest axis, 4 boxes per leaf.
    struct Bvh {
        nodes: Vec<(Aabb, u32, u32)>,
        items: Vec<(u32, Aabb)>,
    } // (bounds, first/left, count; count 0 = inner with left child at first, right = first+1)
    impl Bvh {
        fn new(input: &[(u32, Aabb)]) -> Self {
            let mut s = Self {
                nodes: Vec::new(),
                items: input.to_vec(),
            };
            s.nodes.push((input[0].1, 0, 0));
            s.build(0, 0, input.len());
            s
        }
        fn build(&mut self, node: usize, lo: usize, hi: usize) {
            let bounds = self.items[lo..hi]
                .iter()
                .fold(self.items[lo].1, |a, (_, b)| a.union(b));
            if hi - lo <= 4 {
                self.nodes[node] = (bounds, lo as u32, (hi - lo) as u32);
                return;
            }
            let size = bounds.size();
            let axis = if size.x >= size.y && size.x >= size.z {
                0
            } else if size.y >= size.z {
                1
            } else {
                2
            };
            let mid = (lo + hi) / 2;
            self.items[lo..hi].select_nth_unstable_by(mid - lo, |a, b| {
                a.1.center()[axis].total_cmp(&b.1.center()[axis])
            });
            let left = self.nodes.len();
            self.nodes.push((bounds, 0, 0));
            self.nodes.push((bounds, 0, 0));
            self.nodes[node] = (bounds, left as u32, 0);
            self.build(left, lo, mid);
            self.build(left + 1, mid, hi);
        }
        fn query(&self, r: &Aabb, out: &mut Vec<u32>) {
            out.clear();
            let mut stack = [0u32; 64];
            let mut sp = 1;
            while sp > 0 {
                sp -= 1;
                let (b, first, count) = self.nodes[stack[sp] as usize];
                if !b.intersects_or_touches(r) {
                    continue;
                }
                if count == 0 {
                    stack[sp] = first;
                    stack[sp + 1] = first + 1;
                    sp += 2;
                } else {
                    for (id, bb) in &self.items[first as usize..(first + count) as usize] {
                        if bb.intersects_or_touches(r) {
                            out.push(*id)
                        }
                    }
                }
            }
            out.sort_unstable();
        }
    }

    #[test]
    #[ignore]
    fn table() {
        let rows = measure(&DEFAULT_COUNTS);
        print_table(&rows);
    }

    #[test]
    #[ignore]
    fn alternatives() {
        for n in [10_000usize, 100_000, 1_000_000] {
            let (boxes, side) = random_world(n, SEED);
            let regions = player_regions(QUERIES, side, SEED);
            let mut out = Vec::new();
            for cell in [1.0f32, 2.0, 4.0, 8.0] {
                let t = Instant::now();
                let mut g = BroadPhase::new(cell);
                for &(id, b) in &boxes {
                    g.insert(id, b);
                }
                let build = t.elapsed().as_secs_f64() * 1e3;
                let (us, c) = time_queries(&regions, |r| {
                    g.query(r, &mut out);
                    out.len()
                });
                println!(
                    "n={n} grid cell={cell}: {us:.3} us/query, cand {c:.2}, build {build:.1} ms"
                );
            }
            let t = Instant::now();
            let sap = Sap::new(&boxes);
            let build = t.elapsed().as_secs_f64() * 1e3;
            let (us, c) = time_queries(&regions, |r| {
                sap.query(r, &mut out);
                out.len()
            });
            println!("n={n} sap-x: {us:.3} us/query, cand {c:.2}, build {build:.1} ms");
            let t = Instant::now();
            let bvh = Bvh::new(&boxes);
            let build = t.elapsed().as_secs_f64() * 1e3;
            let (us, c) = time_queries(&regions, |r| {
                bvh.query(r, &mut out);
                out.len()
            });
            println!("n={n} bvh: {us:.3} us/query, cand {c:.2}, build {build:.1} ms");
        }
    }
}
#[cfg(test)]
mod dbg {
    use super::*;
    #[test]
    #[ignore]
    fn dbg() {
        let (boxes, side) = random_world(10000, SEED);
        let regions = player_regions(5, side, SEED);
        println!("side {side} {:?}", &boxes[1..4]);
        println!("{:?}", regions);
        let mean: Vec3 = boxes[1..].iter().map(|(_, b)| b.size()).sum::<Vec3>() / 9999.0;
        let c: Vec3 = boxes[1..].iter().map(|(_, b)| b.center()).sum::<Vec3>() / 9999.0;
        println!("mean size {mean} center {c}");
        let regions = player_regions(4096, side, SEED);
        let mut fp = 0;
        let mut full = 0;
        for r in &regions {
            for (_, b) in &boxes[1..] {
                if b.min.x <= r.max.x
                    && r.min.x <= b.max.x
                    && b.min.z <= r.max.z
                    && r.min.z <= b.max.z
                {
                    fp += 1;
                    if b.intersects_or_touches(r) {
                        full += 1;
                    }
                }
            }
        }
        println!(
            "footprint {} full {}",
            fp as f64 / 4096.0,
            full as f64 / 4096.0
        );
    }
}
