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
use crate::mesh::sphere::{RADIUS, icosphere};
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
    /// Median build time, µs: ours is `Shape::Sphere::build()` (positions, normals, UVs,
    /// analytic tangents, indices), the seed's is its positions.
    build_us: f64,
    /// `build_us` per triangle, ns.
    build_ns_per_triangle: f64,
    /// Ours with MikkTSpace tangents instead of the analytic ones (what shipped before),
    /// µs; none for the seed, which had no tangents.
    with_mikktspace_us: Option<f64>,
}

/// Measures both schemes at levels 0..=6, prints a table, and with `json` also writes the
/// rows there as a JSON array (atomically: a temporary file in the same folder, renamed).
pub fn run(json: Option<&Path>) -> Result<(), String> {
    let rows: Vec<Row> = LEVELS
        .flat_map(|level| [icosphere_row(level, RUNS), seed_row(level, RUNS)])
        .collect();
    print_table(&rows);
    match json {
        Some(path) => write_json(path, &rows),
        None => Ok(()),
    }
}

/// Our sphere: `Shape::Sphere::build()`, tangents included, timed.
fn icosphere_row(level: u32, runs: usize) -> Row {
    let shape = Shape::Sphere {
        subdivisions: level,
    };
    let build_us = timed_micros(runs, || black_box(shape.build()).vertex_count());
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
        build_us,
        build_ns_per_triangle: build_us * 1e3 / mesh.triangle_count() as f64,
        with_mikktspace_us: Some(with_mikktspace_us),
    }
}

/// The seed's un-indexed octahedron scheme, positions only, timed.
fn seed_row(level: u32, runs: usize) -> Row {
    let build_us = timed_micros(runs, || black_box(octahedron_sphere_seed(level)).len());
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
        build_us,
        build_ns_per_triangle: build_us * 1e3 / triangles as f64,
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

/// Our build time over the seed's at the same triangle count, for each level of ours:
/// the seed's time per triangle at its level with the next larger triangle count
/// (its time grows linearly with the count) times our count.
fn equal_triangle_ratios(rows: &[Row]) -> Vec<(u32, usize, f64)> {
    let seeds: Vec<&Row> = rows
        .iter()
        .filter(|r| r.with_mikktspace_us.is_none())
        .collect();
    rows.iter()
        .filter(|r| r.with_mikktspace_us.is_some())
        .filter_map(|ours| {
            let seed = seeds.iter().find(|s| s.triangles >= ours.triangles)?;
            let seed_us = seed.build_ns_per_triangle * ours.triangles as f64 * 1e-3;
            Some((ours.level, seed.level as usize, ours.build_us / seed_us))
        })
        .collect()
}

fn print_table(rows: &[Row]) {
    println!(
        "Sphere tessellation, radius {RADIUS}: errors exact in f64; times: median of {RUNS} \
         runs after a warm-up run, one thread"
    );
    println!(
        "  icosphere: Shape::Sphere build(): positions, normals, UVs, analytic tangents, \
         indices (shared vertices); mikk = the same with MikkTSpace tangents"
    );
    println!(
        "  octahedron-seed: positions only, un-indexed (3 vertices per triangle); \
         distinct = vertices it would have if indexed"
    );
    println!(
        "{:<16} {:>5} {:>9} {:>9} {:>9} {:>14} {:>13} {:>11} {:>9} {:>11}",
        "scheme",
        "level",
        "triangles",
        "vertices",
        "distinct",
        "max radial err",
        "rel area err",
        "build µs",
        "ns/tri",
        "mikk µs"
    );
    for r in rows {
        let mikk = r
            .with_mikktspace_us
            .map_or_else(|| "—".to_string(), |us| format!("{us:.1}"));
        println!(
            "{:<16} {:>5} {:>9} {:>9} {:>9} {:>14.3e} {:>13.3e} {:>11.1} {:>9.1} {:>11}",
            r.scheme,
            r.level,
            r.triangles,
            r.vertices,
            r.distinct_positions,
            r.max_radial_error,
            r.relative_area_error,
            r.build_us,
            r.build_ns_per_triangle,
            mikk
        );
    }
    println!(
        "The vertex saving comes from indexing: the seed's mesh indexed would have about as \
         many vertices per triangle as ours (the distinct column)."
    );
    println!(
        "Build time against the seed's at an equal triangle count (the seed's ns/triangle \
         from its level with the next larger count; the goal is ≤ 1):"
    );
    for (level, seed_level, ratio) in equal_triangle_ratios(rows) {
        let verdict = if ratio <= 1.0 { "met" } else { "NOT met" };
        println!("  icosphere level {level} vs seed level {seed_level}: {ratio:.2}× — {verdict}");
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
        let (ico, seed) = (icosphere_row(0, 1), seed_row(0, 1));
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
        assert!(ico.build_us >= 0.0 && seed.build_us >= 0.0);
        assert_eq!(seed.distinct_positions, 6, "an octahedron has 6 corners");
        assert_eq!(ico.distinct_positions, 12, "an icosahedron has 12");
    }

    #[test]
    fn json_is_written_atomically_and_parses_back() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("sphere.json");
        let rows = vec![seed_row(0, 1)];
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
