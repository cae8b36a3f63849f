//! Broad-phase benchmark: one player step's swept query against worlds of static boxes,
//! the grid ([`BroadPhase`]) against the two simple alternatives a reader would try
//! first: a bounding-volume hierarchy ([`Bvh`], binned SAH, built once) and a linear
//! scan of a prebuilt box list with the same exact test. All three answer the same
//! queries with the same ids; each is timed alone (build, ns per query) and inside a
//! whole player step that uses its answer (push-out, slide with step-up, ground probe).

use std::hint::black_box;
use std::time::Instant;

use glam::{DVec3, Vec3};

use crate::game::physics::aabb::Aabb;
use crate::game::physics::broad::{BroadPhase, DEFAULT_CELL_SIZE};
use crate::game::physics::colliders::to_local;
use crate::game::physics::controller::{Obstacles, push_out, step_move};
use crate::headless::median;

mod bvh;
pub use bvh::Bvh;

/// World sizes the suite measures, up to `--max-boxes`.
pub const DEFAULT_COUNTS: [usize; 3] = [10_000, 100_000, 1_000_000];

/// Half extents of the player's body (0.6 × 1.8 × 0.6 m).
const PLAYER_HALF: Vec3 = Vec3::new(0.3, 0.9, 0.3);
/// One fixed step at 64 Hz.
const STEP_S: f32 = 1.0 / 64.0;
/// Fastest player speed swept in one step, m/s.
const MAX_SPEED: f32 = 10.0;
/// Contact skin added around the swept box, metres.
const SKIN: f32 = 0.02;
/// Floor area per box of the sparse world, m².
pub const SPARSE_AREA: f32 = 100.0;
/// Floor area per box of the dense world, m²: a step's region touches about three boxes.
pub const DENSE_AREA: f32 = 2.0;
/// Smallest and largest box edge, metres.
const BOX_EDGES: (f32, f32) = (0.3, 3.0);
/// Queries per timed run, each at a different random place.
const QUERIES: usize = 4096;
/// Free places per world where the whole step is timed (one run steps at each).
const STEPS: usize = 1024;
/// Timed runs per structure (after untimed warm-up runs); the median counts.
const RUNS: usize = 35;
/// Runs of one structure in a row before the next takes its turn.
const BLOCK_RUNS: usize = 7;
/// Timed builds per structure; the median counts.
const BUILDS: usize = 7;
/// Box tests one linear-scan run may spend; at large `n` it answers fewer queries.
const SCAN_BOX_TESTS: usize = 32_000_000;
/// Timed runs of the linear scan (after a warm-up run).
const SCAN_RUNS: usize = 5;
/// Seed of the world and query generators, so every run measures the same scene.
const SEED: u64 = 0x5EED_B0C5;

/// One structure on one world, measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BroadRow {
    /// `sparse`, `dense` or `large` (see [`print_table`]).
    pub world: &'static str,
    /// Static boxes in the world, the floor included.
    pub boxes: usize,
    /// `grid`, `BVH`, `linear scan`, or `grid, 1 level` (large boxes in a list).
    pub structure: &'static str,
    /// Median time to build the structure from the box list, ms (0 for the scan: its
    /// list is the input).
    pub build_ms: f64,
    /// Median time of one step's query alone, ns.
    pub query_ns: f64,
    /// Mean ids one query returns (the same for every structure).
    pub hits_per_query: f64,
    /// Median time of a whole player step using this structure's answer, ns.
    pub step_ns: f64,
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

/// A square world for `n` boxes, `area` m² of floor per box: one floor slab (id 0) and
/// `n − 1` boxes with edges 0.3..3 m on or above it. Returns the boxes and the side.
pub fn random_world(n: usize, area: f32, seed: u64) -> (Vec<(u32, Aabb)>, f32) {
    let side = (n.max(1) as f32 * area).sqrt();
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

/// Floor heights of the large world, metres.
const STOREYS: [f32; 3] = [0.0, 4.0, 8.0];

/// A level built of large pieces: `n` floors (20–80 m square, 0.3 m thick, on storeys
/// 4 m apart) and long walls (30–120 m × 3 m × 0.3 m), about one piece per 400 m² of
/// plan, most of them too big for the grid's finest cells.
pub fn large_world(n: usize, seed: u64) -> (Vec<(u32, Aabb)>, f32) {
    let side = (n.max(1) as f32 * 400.0).sqrt();
    let mut rng = SplitMix(seed ^ 0x1A26_E000);
    let boxes = (0..n as u32)
        .map(|id| {
            let storey = STOREYS[(rng.range(0.0, 3.0) as usize).min(2)];
            let at = Vec3::new(rng.range(0.0, side), storey, rng.range(0.0, side));
            let aabb = if id % 2 == 0 {
                let w = rng.range(20.0, 80.0);
                let d = rng.range(20.0, 80.0);
                Aabb::new(at - Vec3::Y * 0.3, at + Vec3::new(w, 0.0, d))
            } else if rng.range(0.0, 1.0) < 0.5 {
                Aabb::new(at, at + Vec3::new(rng.range(30.0, 120.0), 3.0, 0.3))
            } else {
                Aabb::new(at, at + Vec3::new(0.3, 3.0, rng.range(30.0, 120.0)))
            };
            (id, aabb)
        })
        .collect();
    (boxes, side)
}

/// `count` player steps in a world of side `side`: the body's box swept by one 64 Hz
/// step at a random velocity up to 10 m/s, grown by the skin. Most stand on one of
/// `storeys` (floor heights); the rest are mid-jump or on boxes, up to 2 m above the top.
pub fn player_regions(count: usize, side: f32, storeys: &[f32], seed: u64) -> Vec<Aabb> {
    let mut rng = SplitMix(seed ^ 0xA5A5_A5A5);
    let top = storeys.iter().copied().fold(0.0, f32::max) + 2.0;
    (0..count)
        .map(|_| {
            let y = if rng.range(0.0, 1.0) < 0.6 {
                let pick = rng.range(0.0, storeys.len() as f32) as usize;
                storeys[pick.min(storeys.len() - 1)]
            } else {
                rng.range(0.0, top)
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

/// The linear scan: every box of a prebuilt list through the same closed-interval test.
pub fn scan_query(boxes: &[(u32, Aabb)], region: &Aabb, out: &mut Vec<u32>) {
    out.clear();
    out.extend(
        boxes
            .iter()
            .filter(|(_, b)| b.intersects_or_touches(region))
            .map(|&(id, _)| id),
    );
}

/// A grid of [`DEFAULT_CELL_SIZE`] holding `boxes`, `levels` grid levels deep.
pub fn build_grid(boxes: &[(u32, Aabb)], levels: usize) -> BroadPhase<u32> {
    let mut grid = BroadPhase::with_levels(DEFAULT_CELL_SIZE, levels);
    grid.reserve(boxes.len());
    grid.extend(boxes.iter().copied());
    grid
}

/// ns per call of `query` over `regions`, one timed run.
fn query_run(regions: &[Aabb], mut query: impl FnMut(&Aabb) -> usize) -> f64 {
    let start = Instant::now();
    let mut found = 0;
    for r in regions {
        found += query(black_box(r));
    }
    black_box(found);
    start.elapsed().as_secs_f64() * 1e9 / regions.len().max(1) as f64
}

/// Free places for a player step: feet a centimetre above one of `storeys` (a floor's
/// top, where there is one), a body that overlaps nothing, and a walk of up to 10 m/s
/// for one step with gravity's first drop.
fn step_places(
    boxes: &[(u32, Aabb)],
    side: f32,
    storeys: &[f32],
    count: usize,
    seed: u64,
    mut query: impl FnMut(&Aabb, &mut Vec<u32>),
) -> Vec<(DVec3, Vec3)> {
    let mut rng = SplitMix(seed ^ 0x57E9);
    let mut out = Vec::new();
    let mut hits = Vec::new();
    for _ in 0..count * 20 {
        if out.len() == count {
            break;
        }
        let storey =
            storeys[(rng.range(0.0, storeys.len() as f32) as usize).min(storeys.len() - 1)];
        let feet = Vec3::new(rng.range(0.0, side), storey + 0.01, rng.range(0.0, side));
        let body = Aabb::from_center_half_extents(feet + Vec3::Y * PLAYER_HALF.y, PLAYER_HALF);
        query(&body, &mut hits);
        if hits.iter().any(|&id| boxes[id as usize].1.overlaps(&body)) {
            continue;
        }
        let dir = Vec3::new(rng.range(-1.0, 1.0), 0.0, rng.range(-1.0, 1.0));
        let motion = dir.normalize_or_zero() * rng.range(0.0, MAX_SPEED) * STEP_S
            - Vec3::Y * 0.5 * 9.81 * STEP_S * STEP_S;
        out.push((feet.as_dvec3(), motion));
    }
    out
}

/// ns per whole player step that gets its obstacles from `query`, one timed run: the
/// query, the boxes it names moved to the player's frame, push-out, slide with step-up
/// and the ground probe (the shipped step, less the regather of a long push-out).
fn step_run(
    boxes: &[(u32, Aabb)],
    places: &[(DVec3, Vec3)],
    ids: &mut Vec<u32>,
    mut query: impl FnMut(&Aabb, &mut Vec<u32>),
) -> f64 {
    let body = Aabb::from_center_half_extents(Vec3::Y * PLAYER_HALF.y, PLAYER_HALF);
    let start = Instant::now();
    for &(feet, motion) in places {
        let reach = Obstacles::reach(&body, motion, 0.3);
        query(&reach.translated(feet.as_vec3()), ids);
        let obstacles =
            Obstacles::from_boxes(ids.iter().map(|&id| to_local(&boxes[id as usize].1, feet)));
        let push = push_out(&obstacles, &body).unwrap_or(Vec3::ZERO);
        let mut v = motion / STEP_S;
        let moved = step_move(&obstacles, &body.translated(push), motion, &mut v, 0.3);
        black_box(obstacles.ground_below(&body.translated(push + moved.offset)));
    }
    start.elapsed().as_secs_f64() * 1e9 / places.len().max(1) as f64
}

/// A structure under test, built.
enum Built<'a> {
    Grid(BroadPhase<u32>),
    Bvh(Bvh),
    Scan(&'a [(u32, Aabb)]),
}

impl Built<'_> {
    fn query(&self, region: &Aabb, out: &mut Vec<u32>) {
        match self {
            Built::Grid(grid) => grid.query(region, out),
            Built::Bvh(bvh) => bvh.query(region, out),
            Built::Scan(boxes) => scan_query(boxes, region, out),
        }
    }
}

/// A way to build a structure under test.
type Builder<'a> = Box<dyn Fn() -> Built<'a> + 'a>;

/// Measures every structure on one world. Runs of the structures are interleaved (one
/// run of each, then again), so a burst of load on a shared machine slows all of them
/// rather than one; each figure is the median of its runs, after a warm-up run.
fn measure_world(
    world: &'static str,
    boxes: &[(u32, Aabb)],
    side: f32,
    storeys: &[f32],
) -> Vec<BroadRow> {
    let regions = player_regions(QUERIES, side, storeys, SEED);
    let mut out = Vec::with_capacity(64);
    let levels = BroadPhase::<u32>::LEVELS;
    let mut kinds: Vec<(&'static str, Builder)> = vec![(
        "grid",
        Box::new(move || Built::Grid(build_grid(boxes, levels))),
    )];
    if world == "large" {
        kinds.push((
            "grid, 1 level",
            Box::new(|| Built::Grid(build_grid(boxes, 1))),
        ));
    }
    kinds.push(("BVH", Box::new(|| Built::Bvh(Bvh::build(boxes)))));
    kinds.push(("linear scan", Box::new(|| Built::Scan(boxes))));
    let mut builds = vec![Vec::new(); kinds.len()];
    let mut built: Vec<Option<Built>> = kinds.iter().map(|_| None).collect();
    for _ in 0..BUILDS {
        for (k, (_, build)) in kinds.iter().enumerate() {
            built[k] = None;
            let start = Instant::now();
            built[k] = Some(build());
            builds[k].push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    let built: Vec<Built> = built.into_iter().flatten().collect();
    // Every structure returns the same ids (a test checks it): the first one answers.
    let total: usize = regions
        .iter()
        .map(|r| {
            built[0].query(r, &mut out);
            out.len()
        })
        .sum();
    let hits = total as f64 / regions.len() as f64;
    let places = step_places(boxes, side, storeys, STEPS, SEED, |r, o| {
        built[0].query(r, o)
    });
    let (mut queries, mut steps) = (vec![Vec::new(); built.len()], vec![Vec::new(); built.len()]);
    let mut ids = Vec::new();
    // The indexed structures take turns, a block of runs each; the scan streams every
    // box through the caches, so it runs on its own afterwards (fewer runs at large n).
    let scan = built.iter().position(|b| matches!(b, Built::Scan(_)));
    let scanned = (SCAN_BOX_TESTS / boxes.len().max(1)).clamp(16, QUERIES);
    let mut time = |k: usize, kept: bool| {
        let b = &built[k];
        let (regions, places) = match b {
            Built::Scan(_) => (
                &regions[..scanned],
                &places[..places.len().min((scanned / 4).clamp(8, 64))],
            ),
            _ => (&regions[..], &places[..]),
        };
        let q = query_run(regions, |r| {
            b.query(r, &mut out);
            out.len()
        });
        let s = step_run(boxes, places, &mut ids, |r, o| b.query(r, o));
        if kept {
            queries[k].push(q);
            steps[k].push(s);
        }
    };
    for _ in 0..RUNS.div_ceil(BLOCK_RUNS) {
        for k in (0..built.len()).filter(|&k| Some(k) != scan) {
            // Each block begins with a warm-up run that is not kept.
            for run in 0..=BLOCK_RUNS {
                time(k, run > 0);
            }
        }
    }
    if let Some(k) = scan {
        for run in 0..=SCAN_RUNS {
            time(k, run > 0);
        }
    }
    kinds
        .iter()
        .zip(&built)
        .enumerate()
        .map(|(k, (&(structure, _), b))| BroadRow {
            world,
            boxes: boxes.len(),
            structure,
            build_ms: match b {
                Built::Scan(_) => 0.0,
                _ => median(&builds[k]),
            },
            query_ns: median(&queries[k]),
            hits_per_query: hits,
            step_ns: median(&steps[k]),
        })
        .collect()
}

/// For each `n` in `counts`: every structure on the sparse and the dense world of `n`
/// boxes, and on a level of `n / 10` large floors and walls; same seed every run.
pub fn measure(counts: &[usize]) -> Vec<BroadRow> {
    let mut rows = Vec::new();
    for &n in counts {
        for (world, area) in [("sparse", SPARSE_AREA), ("dense", DENSE_AREA)] {
            let (boxes, side) = random_world(n, area, SEED);
            rows.extend(measure_world(world, &boxes, side, &[0.0]));
        }
        let (boxes, side) = large_world((n / 10).max(10), SEED);
        rows.extend(measure_world("large", &boxes, side, &STOREYS));
    }
    rows
}

/// Prints `rows` as a table under a header naming what is timed, then the grid's time
/// against the BVH's per world.
pub fn print_table(rows: &[BroadRow]) {
    println!(
        "\nBroad phase: one player step's query = 0.6×1.8×0.6 m box swept by ≤{MAX_SPEED} m/s × \
         1/64 s, +{SKIN} m skin; {QUERIES} queries"
    );
    println!(
        "  sparse: floor slab + boxes of {}..{} m edges, 1 per {SPARSE_AREA} m²; dense: 1 per \
         {DENSE_AREA} m²; large: 20–80 m floors on 3 storeys and 30–120 m walls, 1 per 400 m²",
        BOX_EDGES.0, BOX_EDGES.1
    );
    println!(
        "  medians of {RUNS} runs, in blocks of {BLOCK_RUNS} after a warm-up run, grid and BVH \
         blocks taking turns, the scan alone after them ({SCAN_RUNS} runs, ≤{SCAN_BOX_TESTS} box \
         tests each); build: median of {BUILDS}; step: a whole player step (query, push-out, \
         slide + step-up, ground probe) at {STEPS} free places (8..64 for the scan)"
    );
    println!(
        "  grid: {DEFAULT_CELL_SIZE} m cells, {} levels ×8 coarser; BVH: this module's, binned \
         SAH, 4 per leaf (no BVH crate is a dependency); linear scan: the prebuilt list, same \
         closed-interval test; every structure returns the same ids (tested)",
        BroadPhase::<u32>::LEVELS
    );
    println!(
        "{:<7} {:>8} {:<14} {:>10} {:>11} {:>8} {:>10}",
        "world", "boxes", "structure", "build ms", "query ns", "hits", "step ns"
    );
    for r in rows {
        println!(
            "{:<7} {:>8} {:<14} {:>10.2} {:>11.1} {:>8.2} {:>10.0}",
            r.world, r.boxes, r.structure, r.build_ms, r.query_ns, r.hits_per_query, r.step_ns
        );
    }
    println!(
        "Grid against the BVH (time ratios, < 1: the grid is faster; the goal is ≤ 1 for query \
         and build; ratios move ±20 % run to run on a shared machine):"
    );
    for grid in rows.iter().filter(|r| r.structure == "grid") {
        let Some(bvh) = rows
            .iter()
            .find(|r| r.structure == "BVH" && r.world == grid.world && r.boxes == grid.boxes)
        else {
            continue;
        };
        let ratio = |a: f64, b: f64| a / b.max(1e-12);
        let query = ratio(grid.query_ns, bvh.query_ns);
        let build = ratio(grid.build_ms, bvh.build_ms);
        let verdict = if query <= 1.0 && build <= 1.0 {
            "goal met"
        } else {
            "goal NOT met"
        };
        println!(
            "  {:<7} {:>8}: query {:.2}×, build {:.2}×, step {:.2}× — {verdict}",
            grid.world,
            grid.boxes,
            query,
            build,
            ratio(grid.step_ns, bvh.step_ns)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::physics::broad::brute_force_query;

    fn sorted(mut v: Vec<u32>) -> Vec<u32> {
        v.sort_unstable();
        v
    }

    #[test]
    fn every_structure_returns_the_oracle_ids() {
        for (boxes, side, storeys) in [
            {
                let (b, s) = random_world(3000, SPARSE_AREA, SEED);
                (b, s, &[0.0][..])
            },
            {
                let (b, s) = random_world(3000, DENSE_AREA, SEED);
                (b, s, &[0.0][..])
            },
            {
                let (b, s) = large_world(400, SEED);
                (b, s, &STOREYS[..])
            },
        ] {
            let grid = build_grid(&boxes, BroadPhase::<u32>::LEVELS);
            let flat = build_grid(&boxes, 1);
            let bvh = Bvh::build(&boxes);
            let (mut got, mut want) = (Vec::new(), Vec::new());
            for region in player_regions(512, side, storeys, SEED) {
                brute_force_query(&boxes, &region, &mut want);
                grid.query(&region, &mut got);
                assert_eq!(got, want, "grid {region:?}");
                flat.query(&region, &mut got);
                assert_eq!(got, want, "one-level grid {region:?}");
                bvh.query(&region, &mut got);
                assert_eq!(sorted(got.clone()), want, "BVH {region:?}");
                scan_query(&boxes, &region, &mut got);
                assert_eq!(got, want, "scan {region:?}");
            }
        }
    }

    #[test]
    fn hits_per_query_are_about_three_dense_and_under_one_sparse() {
        let mut out = Vec::new();
        let mut mean = |area| {
            let (boxes, side) = random_world(20_000, area, SEED);
            let regions = player_regions(2000, side, &[0.0], SEED);
            let total: usize = regions
                .iter()
                .map(|r| {
                    scan_query(&boxes, r, &mut out);
                    out.len()
                })
                .sum();
            total as f64 / regions.len() as f64
        };
        let (sparse, dense) = (mean(SPARSE_AREA), mean(DENSE_AREA));
        assert!((0.4..1.0).contains(&sparse), "sparse: {sparse}");
        assert!((2.5..4.0).contains(&dense), "dense: {dense}");
    }

    #[test]
    fn measure_a_small_world_gives_finite_rows() {
        let rows = measure(&[200]);
        assert_eq!(
            rows.len(),
            3 + 3 + 4,
            "three structures per world, four for large"
        );
        for r in &rows {
            for v in [r.build_ms, r.query_ns, r.hits_per_query, r.step_ns] {
                assert!(v.is_finite() && v >= 0.0, "{r:?}");
            }
        }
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
