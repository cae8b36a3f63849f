//! `vidda bench sphere`: accuracy and cost of our icosphere against the 2017 seed's
//! octahedron scheme, level by level.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use crate::headless::median;
use crate::headless::write_atomically;
use crate::mesh::accuracy::{
    indexed_triangles, max_radial_error, relative_area_error, soup_triangles,
};
use crate::mesh::sphere::{RADIUS, icosphere, icosphere_geometry};
use crate::mesh::{Shape, compute_tangents, octahedron_sphere_seed};

/// Subdivision levels measured.
const LEVELS: std::ops::RangeInclusive<u32> = 0..=6;

/// Timed runs per row after one warm-up run; the median is reported.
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
    /// the seed's is its whole build (it makes positions only, un-indexed).
    geometry_us: f64,
    /// `geometry_us` per triangle, ns.
    geometry_ns_per_triangle: f64,
    /// Median full build time, µs: ours is `Shape::Sphere::build()` (positions,
    /// normals, UVs, analytic tangents, indices); none for the seed, which makes
    /// nothing beyond its positions.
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
    let rows: Vec<Row> = LEVELS
        .zip(&times)
        .flat_map(|(level, &[geometry, full, seed])| {
            [
                icosphere_row(level, RUNS, geometry, full),
                seed_row(level, seed),
            ]
        })
        .collect();
    print_table(&rows);
    match json {
        Some(path) => write_json(path, &rows),
        None => Ok(()),
    }
}

/// Runs of one build in a row, after a warm-up run of its own, before the next build
/// takes its turn.
const BLOCK_RUNS: usize = 5;

/// Median µs of our positions + indices, our full build and the seed's build at every
/// level of [`LEVELS`], from `runs` timed runs each. The builds take turns in blocks of
/// [`BLOCK_RUNS`] (each after a warm-up run, so the allocator reaches its steady state
/// for that build's sizes): a burst of load on a shared machine then slows every row
/// alike rather than the one being measured.
fn interleaved_times(runs: usize) -> Vec<[f64; 3]> {
    let levels: Vec<u32> = LEVELS.collect();
    let mut times = vec![[const { Vec::new() }; 3]; levels.len()];
    for _ in 0..runs.max(1).div_ceil(BLOCK_RUNS) {
        for (&level, slots) in levels.iter().zip(&mut times) {
            let shape = Shape::Sphere {
                subdivisions: level,
            };
            let builds: [&dyn Fn() -> usize; 3] = [
                &|| black_box(icosphere_geometry(level)).vertex_count(),
                &|| black_box(shape.build()).vertex_count(),
                &|| black_box(octahedron_sphere_seed(level)).len(),
            ];
            for (build, slot) in builds.iter().zip(slots.iter_mut()) {
                black_box(build());
                for _ in 0..BLOCK_RUNS {
                    let start = Instant::now();
                    black_box(build());
                    slot.push(start.elapsed().as_secs_f64() * 1e6);
                }
            }
        }
    }
    times
        .iter()
        .map(|slots| slots.each_ref().map(|t| median(t)))
        .collect()
}

/// Our sphere at `level`, with its measured times (µs) of positions + indices and of
/// the full `Shape::Sphere::build()`; the MikkTSpace variant is timed here.
fn icosphere_row(level: u32, runs: usize, geometry_us: f64, build_us: f64) -> Row {
    let shape = Shape::Sphere {
        subdivisions: level,
    };
    let with_mikktspace_us = timed_micros(runs, || {
        let mut mesh = icosphere(level);
        compute_tangents(&mut mesh);
        black_box(mesh).vertex_count()
    });
    let mesh = shape.build();
    let triangles = || indexed_triangles(&mesh.positions, &mesh.indices);
    Row {
        scheme: "icosphere",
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

/// The seed's un-indexed octahedron scheme, positions only, with its measured time (µs).
fn seed_row(level: u32, geometry_us: f64) -> Row {
    let positions = octahedron_sphere_seed(level);
    let triangles = positions.len() / 3;
    Row {
        scheme: "octahedron-seed",
        level,
        triangles,
        vertices: positions.len(),
        distinct_positions: distinct(&positions),
        max_radial_error: max_radial_error(soup_triangles(&positions), RADIUS),
        relative_area_error: relative_area_error(soup_triangles(&positions), RADIUS),
        geometry_us,
        geometry_ns_per_triangle: geometry_us * 1e3 / triangles as f64,
        build_us: None,
        build_ns_per_triangle: None,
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

/// Median wall time of `runs` calls of `f` after one untimed warm-up call, µs.
fn timed_micros(runs: usize, mut f: impl FnMut() -> usize) -> f64 {
    black_box(f());
    let times: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let start = Instant::now();
            black_box(f());
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    median(&times)
}

/// Our time over the seed's at the same triangle count, for each level of ours: the
/// seed's time per triangle times our count, taking the lower per-triangle time of the
/// seed's two levels that bracket our count (its time per triangle is nearly flat, but
/// its largest level can pay for fresh pages: the lower one is the harder bar; a level
/// of ours above the seed's largest gets no ratio). Returns
/// our level, the seed's level used, and the ratios of our positions + indices and of
/// our full build to it.
fn equal_triangle_ratios(rows: &[Row]) -> Vec<(u32, u32, f64, f64)> {
    let seeds: Vec<&Row> = rows.iter().filter(|r| r.build_us.is_none()).collect();
    rows.iter()
        .filter_map(|ours| {
            let full = ours.build_us?;
            // Both brackets or none: one alone would be an extrapolation.
            let below = seeds.iter().rev().find(|s| s.triangles <= ours.triangles)?;
            let above = seeds.iter().find(|s| s.triangles >= ours.triangles)?;
            let cheaper = |a: &&&Row, b: &&&Row| {
                a.geometry_ns_per_triangle
                    .total_cmp(&b.geometry_ns_per_triangle)
            };
            let seed = [below, above].into_iter().min_by(cheaper)?;
            let seed_us = seed.geometry_ns_per_triangle * ours.triangles as f64 * 1e-3;
            Some((
                ours.level,
                seed.level,
                ours.geometry_us / seed_us,
                full / seed_us,
            ))
        })
        .collect()
}

fn print_table(rows: &[Row]) {
    println!(
        "Sphere tessellation, radius {RADIUS}: errors exact in f64; times: median of {RUNS} \
         runs, one thread, in blocks of {BLOCK_RUNS} after a warm-up run, the builds and \
         levels taking turns block by block"
    );
    println!(
        "  icosphere: geometry = icosphere_geometry(): positions and indices only (the full \
         build's, tested); full = Shape::Sphere build(): positions, normals, UVs, analytic \
         tangents, indices; mikk = the same with MikkTSpace tangents"
    );
    println!(
        "  octahedron-seed: positions only, un-indexed (3 vertices per triangle), so its \
         build is its geometry; distinct = vertices it would have if indexed"
    );
    println!(
        "{:<16} {:>5} {:>9} {:>9} {:>9} {:>14} {:>13} {:>8} {:>7} {:>9} {:>7} {:>11}",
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
    for r in rows {
        println!(
            "{:<16} {:>5} {:>9} {:>9} {:>9} {:>14.3e} {:>13.3e} {:>8.1} {:>7.1} {:>9} {:>7} {:>11}",
            r.scheme,
            r.level,
            r.triangles,
            r.vertices,
            r.distinct_positions,
            r.max_radial_error,
            r.relative_area_error,
            r.geometry_us,
            r.geometry_ns_per_triangle,
            or_dash(r.build_us),
            or_dash(r.build_ns_per_triangle),
            or_dash(r.with_mikktspace_us)
        );
    }
    println!(
        "The vertex saving comes from indexing: the seed's mesh indexed would have about as \
         many vertices per triangle as ours (the distinct column)."
    );
    println!(
        "Time against the seed's build at an equal triangle count (the lower seed ns/triangle \
         of its two levels around our count; the goal is ≤ 1): positions + indices (like \
         for like), and our full build:"
    );
    let verdict = |ratio: f64| if ratio <= 1.0 { "met" } else { "NOT met" };
    for (level, seed_level, geometry, full) in equal_triangle_ratios(rows) {
        println!(
            "  icosphere level {level} vs seed level {seed_level}: positions + indices \
             {geometry:.2}× — {}; full build {full:.2}× — {}",
            verdict(geometry),
            verdict(full)
        );
    }
}

/// Writes `rows` as pretty JSON to `path`, atomically (see [`write_atomically`]).
fn write_json(path: &Path, rows: &[Row]) -> Result<(), String> {
    let text = serde_json::to_string_pretty(rows).map_err(|e| format!("serializing rows: {e}"))?;
    write_atomically(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_report_counts_and_exact_level_zero_errors() {
        let (ico, seed) = (icosphere_row(0, 1, 1.0, 2.0), seed_row(0, 0.5));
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
        assert!(ico.build_us.is_some_and(|us| us >= 0.0) && seed.build_us.is_none());
        assert_eq!(seed.distinct_positions, 6, "an octahedron has 6 corners");
        assert_eq!(ico.distinct_positions, 12, "an icosahedron has 12");
    }

    #[test]
    fn ratios_use_the_cheaper_bracketing_seed_level_and_never_extrapolate() {
        let row = |level, triangles, geometry_ns: f64, full: Option<f64>| Row {
            scheme: if full.is_some() {
                "icosphere"
            } else {
                "octahedron-seed"
            },
            level,
            triangles,
            vertices: 0,
            distinct_positions: 0,
            max_radial_error: 0.0,
            relative_area_error: 0.0,
            geometry_us: geometry_ns * triangles as f64 * 1e-3,
            geometry_ns_per_triangle: geometry_ns,
            build_us: full,
            build_ns_per_triangle: None,
            with_mikktspace_us: full,
        };
        let rows = [
            row(5, 8192, 3.0, None),
            row(5, 20480, 6.0, Some(20480.0 * 12.0 * 1e-3)),
            row(6, 32768, 40.0, None),
            row(6, 81920, 1.0, Some(1.0)),
        ];
        // Level 5 lies between the seed's 5 (3 ns) and 6 (40 ns): the 3 ns is the bar.
        let ratios = equal_triangle_ratios(&rows);
        assert_eq!(ratios.len(), 1, "level 6 has no seed level above it");
        let (level, seed, geometry, full) = ratios[0];
        assert_eq!((level, seed), (5, 5));
        assert!(
            (geometry - 2.0).abs() < 1e-9 && (full - 4.0).abs() < 1e-9,
            "{ratios:?}"
        );
    }

    #[test]
    fn json_is_written_atomically_and_parses_back() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("sphere.json");
        let rows = vec![seed_row(0, 0.5)];
        write_json(&path, &rows).expect("write");
        let text = std::fs::read_to_string(&path).expect("read back");
        let parsed: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
        assert_eq!(parsed[0]["scheme"], "octahedron-seed");
        assert_eq!(parsed[0]["triangles"], 8);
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
