//! Broad-phase benchmark: one player step's swept query against worlds of static boxes,
//! with and without a world-sized floor slab, the grid ([`BroadPhase`]) against the
//! alternatives a reader would try: a bounding-volume hierarchy of our own ([`Bvh`],
//! binned SAH, built once), parry3d's BVH (the crate a user would pick; the `parry`
//! feature) and a linear scan of a prebuilt box list with the same exact test. All
//! answer the same queries with the same ids; each is timed alone (build, ns per query)
//! and inside a whole player step that uses its answer (push-out, slide with step-up,
//! ground probe).

use std::hint::black_box;
use std::time::Instant;

use glam::{DVec3, Vec3};

use super::harness::{Blocks, Harness, Spread};
use super::verdict::{Better, Verdict, verdict};
use crate::game::physics::aabb::Aabb;
use crate::game::physics::broad::{BroadPhase, DEFAULT_CELL_SIZE};
use crate::game::physics::colliders::to_local;
use crate::game::physics::controller::{Obstacles, push_out, step_move};
use crate::headless::median;

mod bvh;
#[cfg(feature = "parry")]
mod parry;
mod table;
mod worlds;
pub use bvh::Bvh;
pub use table::print_table;
use worlds::{BOX_EDGES, MAX_SPEED, PLAYER_HALF, SKIN, STEP_S, STOREYS};
pub use worlds::{SplitMix, large_world, player_regions, random_world, without_slab};

/// World sizes the suite measures, up to `--max-boxes`.
pub const DEFAULT_COUNTS: [usize; 3] = [10_000, 100_000, 1_000_000];

/// Floor area per box of the sparse world, m².
pub const SPARSE_AREA: f32 = 100.0;
/// Floor area per box of the dense world, m²: a step's region touches about three boxes.
pub const DENSE_AREA: f32 = 2.0;
/// Queries per timed run, each at a different random place.
const QUERIES: usize = 4096;
/// Free places per world where the whole step is timed (one run steps at each).
const STEPS: usize = 1024;
/// Blocks of query and step runs per structure (after a warm-up round); the median
/// counts.
const RUNS: usize = 35;
/// Blocks of builds per structure; the median counts.
const BUILDS: usize = 7;
/// Box tests one linear-scan run may spend; at large `n` it answers fewer queries.
const SCAN_BOX_TESTS: usize = 32_000_000;
/// Blocks of the linear scan (after a warm-up run).
const SCAN_RUNS: usize = 5;
/// Seed of the world and query generators, so every run measures the same scene.
const SEED: u64 = 0x5EED_B0C5;

/// One structure on one world, measured.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BroadRow {
    /// `sparse`, `dense` or `large` (see [`print_table`]).
    pub world: &'static str,
    /// Whether the world has its world-sized floor slab (the large world has floors of
    /// its own and none).
    pub slab: bool,
    /// Static boxes in the world, the slab included.
    pub boxes: usize,
    /// `grid`, `BVH` (ours), `parry3d BVH`, `linear scan`, or `grid, 1 level` (large
    /// boxes in a list).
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
    /// The grid's time over our BVH's, block by block (on the grid's rows only).
    pub vs_bvh: Option<Comparison>,
    /// The grid's time over parry3d's BVH's (grid rows, with the `parry` feature).
    pub vs_parry: Option<Comparison>,
}

/// One structure's time over another's, per block, as spreads over the blocks.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Comparison {
    /// Query time ratio.
    pub query: Spread,
    /// Build time ratio.
    pub build: Spread,
    /// Whole-step time ratio.
    pub step: Spread,
    /// The goal, query and build no slower: met only when every block of both is
    /// (see [`verdict`]).
    pub verdict: Verdict,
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
    #[cfg(feature = "parry")]
    Parry(parry::ParryBvh),
    Scan(&'a [(u32, Aabb)]),
}

impl Built<'_> {
    fn query(&self, region: &Aabb, out: &mut Vec<u32>) {
        match self {
            Built::Grid(grid) => grid.query(region, out),
            Built::Bvh(bvh) => bvh.query(region, out),
            #[cfg(feature = "parry")]
            Built::Parry(bvh) => bvh.query(region, out),
            Built::Scan(boxes) => scan_query(boxes, region, out),
        }
    }
}

/// Our BVH's name in the tables.
const OUR_BVH: &str = "BVH";
/// parry3d's BVH's name in the tables.
const PARRY_BVH: &str = "parry3d BVH";

/// A way to build a structure under test.
type Builder<'a> = Box<dyn Fn() -> Built<'a> + 'a>;

/// Builds every structure of `kinds` on a [`Harness`], one build of each per block
/// ([`BUILDS`] blocks): the last build of each, and the build ms per block.
fn build_all<'a>(kinds: &[(&'static str, Builder<'a>)]) -> (Vec<Built<'a>>, Blocks<f64>) {
    let mut built: Vec<Option<Built>> = kinds.iter().map(|_| None).collect();
    let builds = Harness {
        warmup: 0,
        blocks: BUILDS,
    }
    .run_plain(kinds.len(), |k| {
        built[k] = None;
        let start = Instant::now();
        built[k] = Some((kinds[k].1)());
        start.elapsed().as_secs_f64() * 1e3
    });
    (built.into_iter().flatten().collect(), builds)
}

/// Per structure of `built`, its blocks of ns per query and ns per step: the indexed
/// ones on one [`Harness`] ([`RUNS`] blocks of one run of each after a warm-up round,
/// the order rotating), then the scan, which streams every box through the caches, on
/// a harness of its own ([`SCAN_RUNS`] blocks, fewer queries at large `n`).
fn run_all(
    built: &[Built],
    boxes: &[(u32, Aabb)],
    regions: &[Aabb],
    places: &[(DVec3, Vec3)],
) -> Vec<[Vec<f64>; 2]> {
    let (mut out, mut ids) = (Vec::with_capacity(64), Vec::new());
    let scanned = (SCAN_BOX_TESTS / boxes.len().max(1)).clamp(16, QUERIES);
    let mut time = |k: usize| -> [f64; 2] {
        let b = &built[k];
        let (regions, places) = match b {
            Built::Scan(_) => (
                &regions[..scanned],
                &places[..places.len().min((scanned / 4).clamp(8, 64))],
            ),
            _ => (regions, places),
        };
        let q = query_run(regions, |r| {
            b.query(r, &mut out);
            out.len()
        });
        [q, step_run(boxes, places, &mut ids, |r, o| b.query(r, o))]
    };
    let (indexed, scans): (Vec<usize>, Vec<usize>) =
        (0..built.len()).partition(|&k| !matches!(built[k], Built::Scan(_)));
    let mut per = vec![[Vec::new(), Vec::new()]; built.len()];
    for (ks, blocks) in [(indexed, RUNS), (scans, SCAN_RUNS)] {
        let runs = Harness { warmup: 1, blocks }.run_plain(ks.len(), |i| time(ks[i]));
        for (i, &k) in ks.iter().enumerate() {
            per[k] = [0, 1].map(|c| runs.of(i).iter().map(|r| r[c]).collect());
        }
    }
    per
}

/// Measures every structure on one world: builds ([`build_all`]), then queries and
/// whole steps ([`run_all`]). Each figure is the median over its blocks, and the grid's
/// row carries its per-block ratios against both BVHs.
fn measure_world(
    (world, slab): (&'static str, bool),
    boxes: &[(u32, Aabb)],
    side: f32,
    storeys: &[f32],
) -> Vec<BroadRow> {
    let regions = player_regions(QUERIES, side, storeys, SEED);
    let kinds = structures(world, boxes);
    let (built, builds) = build_all(&kinds);
    // Every structure returns the same ids (a test checks it): the first one answers.
    let mut out = Vec::new();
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
    let runs = run_all(&built, boxes, &regions, &places);
    let find = |name: &str| kinds.iter().position(|(n, _)| *n == name);
    let (bvh, parry) = (find(OUR_BVH), find(PARRY_BVH));
    kinds
        .iter()
        .zip(&built)
        .enumerate()
        .map(|(k, (&(structure, _), b))| BroadRow {
            world,
            slab,
            boxes: boxes.len(),
            structure,
            build_ms: match b {
                Built::Scan(_) => 0.0,
                _ => builds.median(k),
            },
            query_ns: median(&runs[k][0]),
            hits_per_query: hits,
            step_ns: median(&runs[k][1]),
            vs_bvh: bvh
                .filter(|_| structure == "grid")
                .map(|j| compare(&runs[k], &runs[j], (&builds, k, j))),
            vs_parry: parry
                .filter(|_| structure == "grid")
                .map(|j| compare(&runs[k], &runs[j], (&builds, k, j))),
        })
        .collect()
}

/// Structure `a` against `b` from their query and step blocks, and their builds
/// (`builds.0` holds structure `builds.1`'s and `builds.2`'s).
fn compare(
    a: &[Vec<f64>; 2],
    b: &[Vec<f64>; 2],
    builds: (&Blocks<f64>, usize, usize),
) -> Comparison {
    let query = per_block(&a[0], &b[0]);
    let build = builds.0.ratios(builds.1, builds.2);
    Comparison {
        query: Spread::of(&query),
        build: Spread::of(&build),
        step: Spread::of(&per_block(&a[1], &b[1])),
        verdict: verdict(&query, 1.0, Better::Lower).and(verdict(&build, 1.0, Better::Lower)),
    }
}

/// Per block, `a` over `b`.
fn per_block(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(a, b)| a / b).collect()
}

/// The structures measured on `world`, by name, each with how to build it.
fn structures<'a>(world: &str, boxes: &'a [(u32, Aabb)]) -> Vec<(&'static str, Builder<'a>)> {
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
    kinds.push((OUR_BVH, Box::new(|| Built::Bvh(Bvh::build(boxes)))));
    #[cfg(feature = "parry")]
    kinds.push((
        PARRY_BVH,
        Box::new(|| Built::Parry(parry::ParryBvh::build(boxes))),
    ));
    kinds.push(("linear scan", Box::new(|| Built::Scan(boxes))));
    kinds
}

/// For each `n` in `counts`: every structure on the sparse and the dense world of `n`
/// boxes, each with its world-sized floor slab and without it (the same boxes else),
/// and on a level of `n / 10` large floors and walls; same seed every run.
pub fn measure(counts: &[usize]) -> Vec<BroadRow> {
    let mut rows = Vec::new();
    for &n in counts {
        for (world, area) in [("sparse", SPARSE_AREA), ("dense", DENSE_AREA)] {
            let (boxes, side) = random_world(n, area, SEED);
            rows.extend(measure_world((world, true), &boxes, side, &[0.0]));
            let bare = without_slab(&boxes);
            rows.extend(measure_world((world, false), &bare, side, &[0.0]));
        }
        let (boxes, side) = large_world((n / 10).max(10), SEED);
        rows.extend(measure_world(("large", false), &boxes, side, &STOREYS));
    }
    rows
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
        let (sparse, s_side) = random_world(3000, SPARSE_AREA, SEED);
        let (dense, d_side) = random_world(3000, DENSE_AREA, SEED);
        let (large, l_side) = large_world(400, SEED);
        let worlds = [
            ("sparse", without_slab(&sparse), s_side, &[0.0][..]),
            ("sparse", sparse, s_side, &[0.0][..]),
            ("dense", without_slab(&dense), d_side, &[0.0][..]),
            ("dense", dense, d_side, &[0.0][..]),
            ("large", large, l_side, &STOREYS[..]),
        ];
        for (world, boxes, side, storeys) in worlds {
            assert!(
                boxes
                    .iter()
                    .enumerate()
                    .all(|(i, (id, _))| *id as usize == i),
                "ids are positions"
            );
            let kinds = structures(world, &boxes);
            let names: Vec<&str> = kinds.iter().map(|(n, _)| *n).collect();
            assert_eq!(
                names.contains(&PARRY_BVH),
                cfg!(feature = "parry"),
                "{names:?}"
            );
            let built: Vec<Built> = kinds.iter().map(|(_, build)| build()).collect();
            let (mut got, mut want) = (Vec::new(), Vec::new());
            for region in player_regions(512, side, storeys, SEED) {
                brute_force_query(&boxes, &region, &mut want);
                for (name, b) in names.iter().zip(&built) {
                    b.query(&region, &mut got);
                    assert_eq!(sorted(got.clone()), want, "{name} on {world}: {region:?}");
                }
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
        // Grid, our BVH, parry3d's (with the feature) and the scan; the large world adds
        // the one-level grid. Four random worlds (sparse and dense, slab or not).
        let per = 3 + usize::from(cfg!(feature = "parry"));
        assert_eq!(rows.len(), 4 * per + per + 1);
        let bare: Vec<&BroadRow> = rows
            .iter()
            .filter(|r| r.world != "large" && !r.slab)
            .collect();
        assert_eq!(bare.len(), 2 * per, "without the slab");
        assert!(
            bare.iter().all(|r| r.boxes == 199),
            "the same boxes less the slab"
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
