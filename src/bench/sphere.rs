//! `vidda bench sphere`: accuracy and cost of our icosphere against the 2017 seed's
//! octahedron scheme, level by level.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use crate::headless::write_atomically;
use crate::mesh::accuracy::{
    indexed_triangles, max_radial_error, relative_area_error, soup_triangles,
};
use crate::mesh::sphere::{RADIUS, icosphere};
use crate::mesh::{Shape, octahedron_sphere_seed};

/// Subdivision levels measured.
const LEVELS: std::ops::RangeInclusive<u32> = 0..=6;

/// Timed runs per row; the median is reported.
const RUNS: usize = 9;

/// One scheme at one subdivision level.
#[derive(Clone, Debug, serde::Serialize)]
struct Row {
    /// `icosphere` (ours, `Shape::Sphere`) or `octahedron-seed`.
    scheme: &'static str,
    level: u32,
    triangles: usize,
    vertices: usize,
    /// Largest sag of a flat face inside the sphere, in model units (radius 0.5).
    max_radial_error: f64,
    /// `|Σ areas − 4πr²| / 4πr²`.
    relative_area_error: f64,
    /// Median generation time in microseconds (see `timed`).
    generation_us: f64,
    /// Median time of the geometry alone (no tangents), microseconds: the fair
    /// comparison between the schemes.
    geometry_us: f64,
    /// What the time covers.
    timed: &'static str,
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
    let generation_us = median_micros(runs, || black_box(shape.build()).vertex_count());
    let geometry_us = median_micros(runs, || black_box(icosphere(level)).vertex_count());
    let mesh = shape.build();
    let triangles = || indexed_triangles(&mesh.positions, &mesh.indices);
    Row {
        scheme: "icosphere",
        level,
        triangles: mesh.triangle_count(),
        vertices: mesh.vertex_count(),
        max_radial_error: max_radial_error(triangles(), RADIUS),
        relative_area_error: relative_area_error(triangles(), RADIUS),
        generation_us,
        geometry_us,
        timed: "build() incl. tangents",
    }
}

/// The seed's un-indexed octahedron scheme, positions only, timed.
fn seed_row(level: u32, runs: usize) -> Row {
    let generation_us = median_micros(runs, || black_box(octahedron_sphere_seed(level)).len());
    let positions = octahedron_sphere_seed(level);
    Row {
        scheme: "octahedron-seed",
        level,
        triangles: positions.len() / 3,
        vertices: positions.len(),
        max_radial_error: max_radial_error(soup_triangles(&positions), RADIUS),
        relative_area_error: relative_area_error(soup_triangles(&positions), RADIUS),
        generation_us,
        geometry_us: generation_us,
        timed: "positions only",
    }
}

/// Median wall time of `runs` calls of `f`, in microseconds.
fn median_micros(runs: usize, mut f: impl FnMut() -> usize) -> f64 {
    let mut times: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let start = Instant::now();
            black_box(f());
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn print_table(rows: &[Row]) {
    println!(
        "Sphere tessellation, radius {RADIUS}: errors exact in f64; time = median of {RUNS} runs"
    );
    println!("  icosphere: shared vertices; geometry = positions, normals, UVs, indices;");
    println!("             full = Shape::Sphere build(), adding MikkTSpace tangents");
    println!("  octahedron-seed: positions only, un-indexed (3 vertices per triangle)");
    println!(
        "{:<16} {:>5} {:>9} {:>9} {:>16} {:>16} {:>13} {:>10}",
        "scheme",
        "level",
        "triangles",
        "vertices",
        "max radial err",
        "rel area err",
        "geometry µs",
        "full µs"
    );
    for r in rows {
        println!(
            "{:<16} {:>5} {:>9} {:>9} {:>16.3e} {:>16.3e} {:>13.1} {:>10.1}",
            r.scheme,
            r.level,
            r.triangles,
            r.vertices,
            r.max_radial_error,
            r.relative_area_error,
            r.geometry_us,
            r.generation_us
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
        assert!(ico.generation_us >= 0.0 && seed.generation_us >= 0.0);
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
