//! Exact (f64) measures of how far a triangulated sphere is from the true sphere.

use std::f64::consts::PI;

use glam::{DVec3, Vec3};

/// Triangles of an indexed mesh in f64; triangles with an index out of range are skipped.
pub fn indexed_triangles<'a>(
    positions: &'a [[f32; 3]],
    indices: &'a [u32],
) -> impl Iterator<Item = [DVec3; 3]> + 'a {
    indices.chunks_exact(3).filter_map(move |t| {
        let corner = |i: u32| positions.get(i as usize).map(|&p| Vec3::from(p).as_dvec3());
        Some([corner(t[0])?, corner(t[1])?, corner(t[2])?])
    })
}

/// Triangles of an un-indexed triangle soup (3 positions per triangle) in f64.
pub fn soup_triangles(positions: &[[f32; 3]]) -> impl Iterator<Item = [DVec3; 3]> + '_ {
    positions
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]].map(|p| Vec3::from(p).as_dvec3()))
}

/// Largest `radius − (distance from the origin to the nearest point of a flat triangle)`:
/// how far the faces sag inside the sphere. 0 for no triangles.
pub fn max_radial_error(triangles: impl IntoIterator<Item = [DVec3; 3]>, radius: f64) -> f64 {
    triangles
        .into_iter()
        .map(|t| radius - closest_point_to_origin(t).length())
        .fold(0.0, f64::max)
}

/// `|Σ triangle areas − 4πr²| / 4πr²`.
pub fn relative_area_error(triangles: impl IntoIterator<Item = [DVec3; 3]>, radius: f64) -> f64 {
    let area: f64 = triangles
        .into_iter()
        .map(|[a, b, c]| 0.5 * (b - a).cross(c - a).length())
        .sum();
    let exact = 4.0 * PI * radius * radius;
    (area - exact).abs() / exact
}

/// Point of the (filled) triangle nearest the origin, by its Voronoi regions (Ericson,
/// *Real-Time Collision Detection* §5.1.5); degenerate triangles fall back to their edges.
pub fn closest_point_to_origin([a, b, c]: [DVec3; 3]) -> DVec3 {
    let (ab, ac) = (b - a, c - a);
    let (d1, d2) = (-ab.dot(a), -ac.dot(a));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let (d3, d4) = (-ab.dot(b), -ac.dot(b));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let (d5, d6) = (-ab.dot(c), -ac.dot(c));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let sum = va + vb + vc;
    if sum > 0.0 {
        return a + ab * (vb / sum) + ac * (vc / sum);
    }
    // Zero area: the nearest point is on one of the three segments.
    [(a, b), (b, c), (c, a)]
        .map(|(p, q)| closest_on_segment(p, q))
        .into_iter()
        .fold(a, |best, p| {
            if p.length_squared() < best.length_squared() {
                p
            } else {
                best
            }
        })
}

/// Point of the segment `p..q` nearest the origin.
fn closest_on_segment(p: DVec3, q: DVec3) -> DVec3 {
    let d = q - p;
    let len2 = d.length_squared();
    if len2 == 0.0 {
        return p;
    }
    p + d * (-p.dot(d) / len2).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{Shape, octahedron_sphere_seed};

    fn tri(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [DVec3; 3] {
        [a, b, c].map(DVec3::from)
    }

    #[test]
    fn octahedron_face_plane_is_at_r_over_root_3() {
        // The level-0 octahedron's faces are the planes |x|+|y|+|z| = r, at r/√3.
        let r = 0.5;
        let p = octahedron_sphere_seed(0, false, false).positions;
        let err = max_radial_error(soup_triangles(&p), r);
        assert!((err - r * (1.0 - 1.0 / 3f64.sqrt())).abs() < 1e-7, "{err}");
        // Each face is equilateral with side r√2: area (√3/4)·2r² = (√3/2)r², 8 of them.
        let area = relative_area_error(soup_triangles(&p), r);
        let exact = (4.0 * 3f64.sqrt() * r * r - 4.0 * PI * r * r).abs() / (4.0 * PI * r * r);
        assert!((area - exact).abs() < 1e-7, "{area} vs {exact}");
    }

    #[test]
    fn closest_point_in_each_voronoi_region() {
        let cases = [
            // Interior: the foot of the perpendicular from the origin.
            (
                tri([1.0, -1.0, -1.0], [1.0, 1.0, -1.0], [1.0, 0.0, 2.0]),
                [1.0, 0.0, 0.0],
            ),
            // Vertex a.
            (
                tri([1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 1.0, 0.0]),
                [1.0, 0.0, 0.0],
            ),
            // Edge bc (b, c listed second and third).
            (
                tri([2.0, 0.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0]),
                [1.0, 0.0, 0.0],
            ),
            // Edge ab.
            (
                tri([1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [2.0, 0.0, 0.0]),
                [1.0, 0.0, 0.0],
            ),
            // Degenerate: all three corners on one line.
            (
                tri([1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [1.0, 3.0, 0.0]),
                [1.0, 0.0, 0.0],
            ),
            // Degenerate: a single point.
            (
                tri([0.0, 3.0, 4.0], [0.0, 3.0, 4.0], [0.0, 3.0, 4.0]),
                [0.0, 3.0, 4.0],
            ),
        ];
        for (t, want) in cases {
            let got = closest_point_to_origin(t);
            assert!(got.abs_diff_eq(DVec3::from(want), 1e-12), "{t:?}: {got}");
        }
    }

    #[test]
    fn icosahedron_beats_octahedron_at_equal_triangle_counts() {
        // Both errors fall as 1/triangles, so error × triangles compares equal budgets
        // (the numbers behind the choice documented on `sphere::icosphere`).
        let per_triangle = |sag: f64, area: f64, n: usize| (sag * n as f64, area * n as f64);
        for level in 1..=4 {
            let ico = Shape::Sphere {
                subdivisions: level,
            }
            .build();
            let ico_tris = || indexed_triangles(&ico.positions, &ico.indices);
            let (ico_sag, ico_area) = per_triangle(
                max_radial_error(ico_tris(), 0.5),
                relative_area_error(ico_tris(), 0.5),
                ico.triangle_count(),
            );
            let oct = octahedron_sphere_seed(level, false, false).positions;
            let (oct_sag, oct_area) = per_triangle(
                max_radial_error(soup_triangles(&oct), 0.5),
                relative_area_error(soup_triangles(&oct), 0.5),
                oct.len() / 3,
            );
            assert!(
                ico_sag < oct_sag,
                "level {level}: sag {ico_sag} vs {oct_sag}"
            );
            if level >= 2 {
                assert!(
                    ico_area < oct_area,
                    "level {level}: area {ico_area} vs {oct_area}"
                );
            }
        }
    }

    #[test]
    fn out_of_range_indices_are_skipped() {
        let positions = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(
            indexed_triangles(&positions, &[0, 1, 2, 0, 1, 3, 0]).count(),
            1
        );
    }
}
