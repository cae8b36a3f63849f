//! How our sphere's build time compares with the seed's scheme: at an equal triangle
//! count and at an equal error (what the triangles buy).

use super::Row;

/// The seed's level compared with, and our time over its.
pub(super) type Ratio = (u32, f64);

/// Our time over the seed's at the same triangle count, for each level of ours: the
/// seed's time per triangle times our count, taking the lower per-triangle time of the
/// seed's two levels that bracket our count (its time per triangle is nearly flat, but
/// its largest level can pay for fresh pages: the lower one is the harder bar; a level
/// of ours above the seed's largest gets no ratio). Returns our level, and for our
/// positions + indices against the seed's positions and for our full build against its
/// whole build, the seed's level used and the ratio; our rows of scheme `ours` against
/// the rows of `seed`.
pub(super) fn equal_triangle_ratios(
    rows: &[Row],
    ours: &str,
    seed: &str,
) -> Vec<(u32, Ratio, Ratio)> {
    let seeds: Vec<&Row> = rows.iter().filter(|r| r.scheme == seed).collect();
    let ratio = |ours: &Row, ours_us: f64, seed_ns: fn(&Row) -> Option<f64>| {
        // Both brackets or none: one alone would be an extrapolation.
        let below = seeds.iter().rev().find(|s| s.triangles <= ours.triangles)?;
        let above = seeds.iter().find(|s| s.triangles >= ours.triangles)?;
        let (ns, seed) = [below, above]
            .into_iter()
            .filter_map(|s| Some((seed_ns(s)?, s.level)))
            .min_by(|a, b| a.0.total_cmp(&b.0))?;
        Some((seed, ours_us / (ns * ours.triangles as f64 * 1e-3)))
    };
    rows.iter()
        .filter(|r| r.scheme == ours)
        .filter_map(|ours| {
            let geometry = ratio(ours, ours.geometry_us, |s| Some(s.geometry_ns_per_triangle))?;
            let full = ratio(ours, ours.build_us?, |s| s.build_ns_per_triangle)?;
            Some((ours.level, geometry, full))
        })
        .collect()
}

/// Our full build's time over the seed's at an equal error, for each level of ours:
/// against the seed's coarsest level whose faces sag no deeper and miss no more area
/// than ours (so a sphere at least as good), its whole build. Returns our level, the
/// seed's level and the ratio; none where no level of the seed measured is as good.
pub(super) fn equal_error_ratios(rows: &[Row], ours: &str, seed: &str) -> Vec<(u32, u32, f64)> {
    rows.iter()
        .filter(|r| r.scheme == ours)
        .filter_map(|ours| {
            let good = rows.iter().filter(|s| s.scheme == seed).find(|s| {
                s.max_radial_error <= ours.max_radial_error
                    && s.relative_area_error <= ours.relative_area_error
            })?;
            Some((ours.level, good.level, ours.build_us? / good.build_us?))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row of `scheme` at `level` with `triangles`, its errors, and its times per
    /// triangle (ns) of the positions and of the whole build.
    fn row(
        scheme: &'static str,
        level: u32,
        triangles: usize,
        errors: (f64, f64),
        geometry_ns: f64,
        build_ns: f64,
    ) -> Row {
        Row {
            scheme,
            level,
            triangles,
            vertices: 0,
            distinct_positions: 0,
            max_radial_error: errors.0,
            relative_area_error: errors.1,
            geometry_us: geometry_ns * triangles as f64 * 1e-3,
            geometry_ns_per_triangle: geometry_ns,
            build_us: Some(build_ns * triangles as f64 * 1e-3),
            build_ns_per_triangle: Some(build_ns),
            with_mikktspace_us: None,
        }
    }

    #[test]
    fn ratios_use_the_cheaper_bracketing_seed_level_and_never_extrapolate() {
        let row = |scheme, level, triangles, geometry_ns, build_ns| {
            row(scheme, level, triangles, (0.0, 0.0), geometry_ns, build_ns)
        };
        let rows = [
            row("octahedron-seed", 5, 8192, 3.0, 10.0),
            row("icosphere", 5, 20480, 6.0, 16.0),
            row("octahedron-seed", 6, 32768, 40.0, 8.0),
            row("icosphere", 6, 81920, 1.0, 1.0),
        ];
        // Level 5 lies between the seed's 5 and 6: the cheaper of the two is the bar,
        // for each column on its own (positions: level 5's 3 ns; whole: level 6's 8 ns).
        let ratios = equal_triangle_ratios(&rows, "icosphere", "octahedron-seed");
        assert_eq!(ratios.len(), 1, "level 6 has no seed level above it");
        let (level, (seed_g, geometry), (seed_f, full)) = ratios[0];
        assert_eq!((level, seed_g, seed_f), (5, 5, 6));
        assert!(
            (geometry - 2.0).abs() < 1e-9 && (full - 2.0).abs() < 1e-9,
            "{ratios:?}"
        );
    }

    #[test]
    fn equal_error_takes_the_seed_s_coarsest_level_as_good_in_both_errors() {
        let rows = [
            row("octahedron-seed", 0, 8, (0.21, 0.45), 1.0, 10.0),
            // Sags less than ours but misses more area: not as good.
            row("octahedron-seed", 1, 32, (0.09, 0.30), 1.0, 10.0),
            row("octahedron-seed", 2, 128, (0.03, 0.05), 1.0, 10.0),
            row("icosphere", 0, 20, (0.10, 0.24), 1.0, 16.0),
            // Better than every seed level measured: no ratio.
            row("icosphere", 1, 80, (0.01, 0.02), 1.0, 1.0),
        ];
        let ratios = equal_error_ratios(&rows, "icosphere", "octahedron-seed");
        assert_eq!(ratios.len(), 1, "{ratios:?}");
        let (level, seed, ratio) = ratios[0];
        assert_eq!((level, seed), (0, 2));
        // 20 × 16 ns against 128 × 10 ns.
        assert!((ratio - 0.25).abs() < 1e-12, "{ratio}");
    }
}
