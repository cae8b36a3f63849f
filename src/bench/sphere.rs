//! `vidda bench sphere`: accuracy and cost of our icosphere against the 2017 seed's
//! octahedron scheme, level by level.

use super::headline::Headline;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use super::harness::Harness;
use crate::mesh::accuracy::{
    indexed_triangles, max_radial_error, relative_area_error, soup_triangles,
};
use crate::mesh::sphere::{RADIUS, icosphere, icosphere_geometry};
use crate::mesh::{Shape, compute_tangents, octahedron_sphere_seed};

mod ratios;
use ratios::{equal_error_ratios, equal_triangle_ratios};

/// Subdivision levels measured.
const LEVELS: std::ops::RangeInclusive<u32> = 0..=6;

/// Blocks per build after one warm-up round (see [`Harness`]); the median is reported.
const RUNS: usize = 15;

/// One scheme at one subdivision level.
#[derive(Clone, Debug, serde::Serialize)]
struct Row {
    /// `icosphere` (ours, `Shape::Sphere`) or `octahedron-seed`.
    scheme: &'static str,
    level: u32,
    triangles: usize,
    /// Vertices as built: ours are indexed (shared), the seed's are 3 per triangle.
    vertices: usize,
    /// Distinct positions: the vertices the mesh would have if indexed.
    distinct_positions: usize,
    /// Largest sag of a flat face inside the sphere, in model units (radius 0.5).
    max_radial_error: f64,
    /// `|Σ areas − 4πr²| / 4πr²`.
    relative_area_error: f64,
    /// Median time to build the positions and indices alone, µs: ours is
    /// `icosphere_geometry` (the same positions and indices as the full build, tested),
    /// the seed's is its build without the UV list (positions only, un-indexed).
    geometry_us: f64,
    /// `geometry_us` per triangle, ns.
    geometry_ns_per_triangle: f64,
    /// Median full build time, µs: ours is `Shape::Sphere::build()` (positions,
    /// normals, UVs, analytic tangents, indices), the seed's its code's whole build
    /// (positions and UVs, split level by level, projected at the end).
    build_us: Option<f64>,
    /// `build_us` per triangle, ns.
    build_ns_per_triangle: Option<f64>,
    /// Ours with MikkTSpace tangents instead of the analytic ones (what shipped before),
    /// µs; none for the seed, which had no tangents.
    with_mikktspace_us: Option<f64>,
}

/// Measures both schemes at levels 0..=6, prints a table, and with `json` also writes the
/// rows there as a JSON array (atomically: a temporary file in the same folder, renamed).
pub fn run(json: Option<&Path>) -> Result<(), String> {
    let times = interleaved_times(RUNS);
    let mut rows: Vec<Row> = LEVELS
        .zip(&times)
        .flat_map(|(level, t)| {
            [
                icosphere_row(ICOSPHERE, level, [t[0], t[1], t[2]]),
                seed_row(level, SEED, t[3], t[4]),
                seed_row(level, TUNED, t[5], t[6]),
            ]
        })
        .collect();
    let t = alone_times(ALONE_ROUNDS);
    rows.extend([
        icosphere_row(ICOSPHERE_ALONE, 0, [t[0], t[1], t[2]]),
        seed_row(0, SEED_ALONE, t[3], t[4]),
        seed_row(1, SEED_ALONE, t[5], t[6]),
    ]);
    print_table(&rows);
    match json {
        Some(path) => write_json(path, &rows),
        None => Ok(()),
    }
}

/// Ours, `Shape::Sphere`.
const ICOSPHERE: &str = "icosphere";
/// The seed's scheme as its code builds it (lists grown push by push).
const SEED: &str = "octahedron-seed";
/// The same scheme and values written for speed (lists made at their final size).
const TUNED: &str = "octahedron-tuned";
/// Our level 0, measured alone (see [`alone_times`]).
const ICOSPHERE_ALONE: &str = "icosphere-alone";
/// The seed's levels 0 and 1, which bracket our level 0, measured alone with it.
const SEED_ALONE: &str = "octahedron-seed-alone";

/// Blocks of [`alone_times`]; the median is reported.
const ALONE_ROUNDS: usize = 101;

/// Builds timed per level: our positions + indices, our full build, ours with
/// MikkTSpace tangents, then the seed's positions and whole build, then the same of
/// [`TUNED`].
const BUILDS: usize = 7;

/// One build under test: the vertex count it made, so it cannot be optimised away.
type Build = Box<dyn Fn() -> usize>;

/// Our three builds of `level`, in the order of [`BUILDS`].
fn our_builds(level: u32) -> [Build; 3] {
    let shape = Shape::Sphere {
        subdivisions: level,
    };
    [
        Box::new(move || black_box(icosphere_geometry(level)).vertex_count()),
        Box::new(move || black_box(shape.build()).vertex_count()),
        Box::new(move || {
            let mut mesh = icosphere(level);
            compute_tangents(&mut mesh);
            black_box(mesh).vertex_count()
        }),
    ]
}

/// The seed's positions alone and whole build at `level`, as coded (`tuned` false) or
/// with its lists made at their final size.
fn seed_builds(level: u32, tuned: bool) -> [Build; 2] {
    [false, true].map(|uvs| -> Build {
        Box::new(move || {
            let mesh = black_box(octahedron_sphere_seed(level, uvs, tuned));
            mesh.positions.len() + mesh.uvs.len()
        })
    })
}

/// Median µs of every build of `builds` on [`Harness`] (one warm-up round, `blocks`
/// blocks, the order rotating): a sample is one batch (see [`batch_for`]) after one
/// untimed call, which brings the allocator back to this build's sizes after the
/// others'.
fn timed(builds: &[Build], blocks: usize) -> Vec<f64> {
    let batches: Vec<usize> = builds.iter().map(|b| batch_for(b.as_ref())).collect();
    let harness = Harness { warmup: 1, blocks };
    let times = harness.run_plain(builds.len(), |k| {
        black_box(builds[k]());
        batch_micros(builds[k].as_ref(), batches[k])
    });
    (0..builds.len()).map(|k| times.median(k)).collect()
}

/// Median µs of the [`BUILDS`] builds at every level of [`LEVELS`], all of them taking
/// turns on one harness: a burst of load on a shared machine then slows every row alike
/// rather than the one being measured.
fn interleaved_times(blocks: usize) -> Vec<[f64; BUILDS]> {
    let builds: Vec<Build> = LEVELS
        .flat_map(|level| {
            let [g, f, m] = our_builds(level);
            let [sg, sf] = seed_builds(level, false);
            let [tg, tf] = seed_builds(level, true);
            [g, f, m, sg, sf, tg, tf]
        })
        .collect();
    timed(&builds, blocks)
        .chunks_exact(BUILDS)
        .map(|t| std::array::from_fn(|j| t[j]))
        .collect()
}

/// Median µs of our three level-0 builds and of the seed's positions and whole build at
/// its levels 0 and 1, measured by themselves on a harness of their own with nothing
/// else between: a level-0 build is mostly fixed costs (allocations, a few calls), and
/// among the larger levels it runs after their traces in the caches and the allocator.
fn alone_times(blocks: usize) -> [f64; BUILDS] {
    let [g, f, m] = our_builds(0);
    let [s0g, s0f] = seed_builds(0, false);
    let [s1g, s1f] = seed_builds(1, false);
    let t = timed(&[g, f, m, s0g, s0f, s1g, s1f], blocks);
    std::array::from_fn(|j| t[j])
}

/// Our sphere at `level` (`scheme` names how it was timed), with its measured times
/// (µs) of positions + indices, of the full `Shape::Sphere::build()` and of the build
/// with MikkTSpace tangents.
fn icosphere_row(
    scheme: &'static str,
    level: u32,
    [geometry_us, build_us, with_mikktspace_us]: [f64; 3],
) -> Row {
    let shape = Shape::Sphere {
        subdivisions: level,
    };
    let mesh = shape.build();
    let triangles = || indexed_triangles(&mesh.positions, &mesh.indices);
    Row {
        scheme,
        level,
        triangles: mesh.triangle_count(),
        vertices: mesh.vertex_count(),
        distinct_positions: distinct(&mesh.positions),
        max_radial_error: max_radial_error(triangles(), RADIUS),
        relative_area_error: relative_area_error(triangles(), RADIUS),
        geometry_us,
        geometry_ns_per_triangle: geometry_us * 1e3 / mesh.triangle_count() as f64,
        build_us: Some(build_us),
        build_ns_per_triangle: Some(build_us * 1e3 / mesh.triangle_count() as f64),
        with_mikktspace_us: Some(with_mikktspace_us),
    }
}

/// The seed's un-indexed octahedron scheme ([`SEED`] or [`TUNED`]) with its measured
/// times (µs): positions alone and the whole build (positions and UVs).
fn seed_row(level: u32, scheme: &'static str, geometry_us: f64, build_us: f64) -> Row {
    let positions = octahedron_sphere_seed(level, false, false).positions;
    let triangles = positions.len() / 3;
    Row {
        scheme,
        level,
        triangles,
        vertices: positions.len(),
        distinct_positions: distinct(&positions),
        max_radial_error: max_radial_error(soup_triangles(&positions), RADIUS),
        relative_area_error: relative_area_error(soup_triangles(&positions), RADIUS),
        geometry_us,
        geometry_ns_per_triangle: geometry_us * 1e3 / triangles as f64,
        build_us: Some(build_us),
        build_ns_per_triangle: Some(build_us * 1e3 / triangles as f64),
        with_mikktspace_us: None,
    }
}

/// Number of distinct positions (bit for bit).
fn distinct(positions: &[[f32; 3]]) -> usize {
    let mut bits: Vec<[u32; 3]> = positions.iter().map(|p| p.map(f32::to_bits)).collect();
    bits.sort_unstable();
    bits.dedup();
    bits.len()
}

/// Shortest time one timed run may take, µs: a coarse level builds in a fraction of a
/// microsecond, where reading the clock twice would be a large part of the sample.
const MIN_SAMPLE_US: f64 = 20.0;

/// How many calls of `build` one timed run makes so that it lasts [`MIN_SAMPLE_US`]
/// (at least one), from warm-up calls, which also bring the allocator to its steady
/// state for the build's sizes.
fn batch_for(build: &dyn Fn() -> usize) -> usize {
    black_box(build());
    let start = Instant::now();
    let mut calls = 0;
    while calls < 1000 && start.elapsed().as_secs_f64() * 1e6 < MIN_SAMPLE_US {
        black_box(build());
        calls += 1;
    }
    calls.max(1)
}

/// One timed run: `batch` calls of `build`, µs per call.
fn batch_micros(build: &dyn Fn() -> usize, batch: usize) -> f64 {
    let start = Instant::now();
    for _ in 0..batch {
        black_box(build());
    }
    start.elapsed().as_secs_f64() * 1e6 / batch as f64
}

fn print_table(rows: &[Row]) {
    println!(
        "Sphere tessellation, radius {RADIUS}: errors exact in f64; times: median of {RUNS} \
         blocks after a warm-up round, one thread, every build of every level taking one \
         sample per block in an order that rotates block by block (a sample: one untimed \
         call, then as many builds as last {MIN_SAMPLE_US} µs, at least one)"
    );
    println!(
        "  icosphere: geometry = icosphere_geometry(): positions and indices only (the full \
         build's, tested); full = Shape::Sphere build(): positions, normals, UVs, analytic \
         tangents, indices; mikk = the same with MikkTSpace tangents"
    );
    println!(
        "  octahedron-seed, as its code builds it: the diamond's positions and UVs split \
         level by level at flat midpoints, positions projected once at the end, un-indexed \
         (3 vertices per triangle); geometry = the positions alone, full = with the UVs; \
         distinct = vertices it would have if indexed; octahedron-tuned: the same scheme \
         and values (tested), each list made at its final size and filled a triangle at a \
         time (the seed's grows push by push)"
    );
    println!(
        "  -alone rows: our level 0 and the seed's levels 0 and 1 measured by themselves, \
         the same way on a harness of their own, median of {ALONE_ROUNDS} blocks"
    );
    println!(
        "{:<22} {:>5} {:>9} {:>9} {:>9} {:>14} {:>13} {:>8} {:>7} {:>9} {:>7} {:>11}",
        "scheme",
        "level",
        "triangles",
        "vertices",
        "distinct",
        "max radial err",
        "rel area err",
        "geom µs",
        "ns/tri",
        "full µs",
        "ns/tri",
        "mikk µs"
    );
    let or_dash = |v: Option<f64>| v.map_or_else(|| "—".to_string(), |v| format!("{v:.1}"));
    // The coarse levels build in well under a microsecond: two decimals there.
    let micros = |v: f64| {
        if v < 10.0 {
            format!("{v:.2}")
        } else {
            format!("{v:.1}")
        }
    };
    for r in rows {
        println!(
            "{:<22} {:>5} {:>9} {:>9} {:>9} {:>14.3e} {:>13.3e} {:>8} {:>7.1} {:>9} {:>7} {:>11}",
            r.scheme,
            r.level,
            r.triangles,
            r.vertices,
            r.distinct_positions,
            r.max_radial_error,
            r.relative_area_error,
            micros(r.geometry_us),
            r.geometry_ns_per_triangle,
            r.build_us.map_or_else(|| "—".to_string(), micros),
            or_dash(r.build_ns_per_triangle),
            or_dash(r.with_mikktspace_us)
        );
    }
    println!(
        "The vertex saving comes from indexing: the seed's mesh indexed would have about as \
         many vertices per triangle as ours (the distinct column)."
    );
    println!(
        "Time against the seed's scheme at an equal triangle count (the lower ns/triangle of \
         its two levels around our count), as measured: our positions + indices against its \
         positions, our full build against its whole build:"
    );
    let pairs = [
        (ICOSPHERE, SEED),
        (ICOSPHERE, TUNED),
        (ICOSPHERE_ALONE, SEED_ALONE),
    ];
    for (ours, seed) in pairs {
        for (level, (seed_g, geometry), (seed_f, full)) in equal_triangle_ratios(rows, ours, seed) {
            println!(
                "  {ours} level {level} vs {seed}: positions + indices {geometry:.2}× \
                 (its level {seed_g}); full build {full:.2}× (its level {seed_f})"
            );
        }
    }
    println!(
        "Full build against the seed's at an equal error (its coarsest level that sags no \
         deeper and misses no more area than ours: what the triangles buy):"
    );
    for (ours, seed) in pairs {
        let ratios: Vec<String> = equal_error_ratios(rows, ours, seed)
            .iter()
            .map(|(level, seed_level, ratio)| {
                format!("level {level} {ratio:.2}× (its {seed_level})")
            })
            .collect();
        println!("  {ours} vs {seed}: {}", ratios.join(", "));
    }
}

/// Writes `rows` and their headline as pretty JSON to `path`, atomically.
fn write_json(path: &Path, rows: &[Row]) -> Result<(), String> {
    let json = serde_json::json!({ "rows": rows });
    super::headline::write_json(path, &json, &headline(rows))
}

/// The README's row: our full build's time against the seed's as coded, at an equal
/// triangle count, over every level (no goal: the build is a start-up cost).
fn headline(rows: &[Row]) -> Headline {
    let full: Vec<f64> = equal_triangle_ratios(rows, ICOSPHERE, SEED)
        .iter()
        .map(|(_, _, (_, full))| *full)
        .collect();
    let (lo, hi) = full
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| {
            (lo.min(r), hi.max(r))
        });
    let figure = if full.is_empty() {
        "no level compared".to_string()
    } else {
        format!("full build {lo:.2}–{hi:.2}× the seed's time at an equal triangle count")
    };
    Headline {
        figure,
        against: "the seed's octahedron scheme as coded".into(),
        spread: "—".into(),
        verdict: "no goal (built once, at start-up)".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_report_counts_and_exact_level_zero_errors() {
        let (ico, seed) = (
            icosphere_row(ICOSPHERE, 0, [1.0, 2.0, 3.0]),
            seed_row(0, SEED, 0.5, 0.7),
        );
        assert_eq!((ico.triangles, seed.triangles, seed.vertices), (20, 8, 24));
        // Octahedron faces lie at r/√3; icosahedron faces at r·0.7947 (its inradius ratio).
        assert!((seed.max_radial_error - RADIUS * (1.0 - 1.0 / 3f64.sqrt())).abs() < 1e-7);
        let inradius =
            (3f64.sqrt() / 12.0) * (3.0 + 5f64.sqrt()) / (10.0 + 2.0 * 5f64.sqrt()).sqrt() * 4.0;
        assert!(
            (ico.max_radial_error - RADIUS * (1.0 - inradius)).abs() < 1e-6,
            "{}",
            ico.max_radial_error
        );
        assert!(ico.geometry_us >= 0.0 && seed.geometry_us >= 0.0);
        assert!(ico.build_us.is_some_and(|us| us >= 0.0) && seed.build_us == Some(0.7));
        assert_eq!(seed.distinct_positions, 6, "an octahedron has 6 corners");
        assert_eq!(ico.distinct_positions, 12, "an icosahedron has 12");
    }

    #[test]
    fn json_is_written_atomically_and_parses_back() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("sphere.json");
        let rows = vec![seed_row(0, SEED, 0.5, 0.7)];
        write_json(&path, &rows).expect("write");
        let text = std::fs::read_to_string(&path).expect("read back");
        let parsed: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
        assert_eq!(parsed["rows"][0]["scheme"], "octahedron-seed");
        assert_eq!(parsed["rows"][0]["triangles"], 8);
        assert!(parsed["headline"]["figure"].is_string());
        assert!(
            !dir.path().join(".sphere.json.tmp").exists(),
            "temporary file renamed away"
        );
    }

    #[test]
    fn json_to_a_missing_folder_is_an_error_not_a_panic() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("no-such-dir").join("out.json");
        assert!(write_json(&path, &[]).is_err());
    }
}
