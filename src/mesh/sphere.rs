//! The UV sphere's geometry: a subdivided icosahedron, and the 2017 seed's octahedron scheme.
//!
//! Why the icosahedron: see [`icosphere`].

#[cfg(test)]
use std::f64::consts::PI;
use std::f64::consts::TAU;

use std::sync::OnceLock;

use glam::DVec3;

use super::{MAX_SPHERE_SUBDIVISIONS, MeshData};

mod angle;
mod grid;
mod rows;
mod seed;
mod wedge;
pub use seed::{SeedSphere, octahedron_sphere_seed};
use wedge::Wedge;

/// Radius of the generated spheres.
pub const RADIUS: f64 = 0.5;

/// Base-mesh indices of the poles; subdivision keeps base vertices at their indices.
const NORTH: u32 = 0;
const SOUTH: u32 = 1;

/// [`icosahedron`]'s faces come in five turns of this many: face `f` is face
/// `f % TURN_FACES` turned by `f / TURN_FACES` fifths of a turn about +Y.
#[cfg(test)]
const TURN_FACES: usize = 4;

/// Number of vertices [`icosphere`] emits at `level` (after clamping).
///
/// The shared vertices of a subdivided icosahedron are `10·4^n + 2`. On top of that each
/// pole, which touches 5 triangles at every level, is split into 5 per-triangle copies (+8),
/// and the UV seam, the base-edge path N→U0→L4→S of `3·2^n` edges, duplicates its
/// `3·2^n − 1` non-pole vertices.
pub fn icosphere_vertex_count(level: u32) -> usize {
    let n = level.min(MAX_SPHERE_SUBDIVISIONS);
    10 * 4usize.pow(n) + 3 * 2usize.pow(n) + 9
}

/// Number of triangles [`icosphere`] emits at `level` (after clamping): `20·4^n`.
pub fn icosphere_triangle_count(level: u32) -> usize {
    20 * 4usize.pow(level.min(MAX_SPHERE_SUBDIVISIONS))
}

/// Sphere of radius 0.5 from an icosahedron whose triangles are split into 4 `level` times
/// (clamped to [`MAX_SPHERE_SUBDIVISIONS`]), midpoints pushed onto the sphere at each level,
/// with analytic tangents (see [`longitude_tangent`]).
///
/// Chosen over the seed's octahedron (split flat, projected once, as its code does) by
/// measurement (`vidda bench sphere`: the exact f64 sag of the flat faces inside the
/// sphere of radius 0.5, and the total area relative to 4πr²). Both errors fall as
/// 1/triangles, so error × triangles compares the two at an equal triangle count:
///
/// | base        | level | triangles | max sag  | sag × tris | area error | area × tris |
/// |-------------|-------|-----------|----------|------------|------------|-------------|
/// | icosahedron | 4     | 5 120     | 5.690e-4 | 2.91       | 1.195e-3   | 6.12        |
/// | octahedron  | 4     | 2 048     | 1.942e-3 | 3.98       | 3.274e-3   | 6.71        |
/// | icosahedron | 6     | 81 920    | 3.563e-5 | 2.92       | 7.476e-5   | 6.12        |
/// | octahedron  | 6     | 32 768    | 1.220e-4 | 4.00       | 2.055e-4   | 6.73        |
///
/// So for the same triangle budget the icosahedron sags 27% less and misses 9% less area
/// (from level 1 for the sag and level 2 for the area; the two coarsest levels are too
/// coarse to matter). The maximum sag is set by the largest triangles: the octahedron's
/// faces sit deeper inside the sphere (`d/R` = 0.577 against 0.795), so projecting them
/// stretches face centres more against corners (area ratio `(R/d)^3` ≈ 5.2 against 2.0)
/// and its triangles are less even.
///
/// UVs are equirectangular: `u` = longitude (0 and 1 at −Z, 0.5 at +Z, growing towards
/// +X from +Z), `v` = 0 at the north pole (+Y) to 1 at the south pole. The seam is a path of
/// base edges close to the −Z meridian whose vertices are duplicated, so `u` is continuous
/// over every triangle; the triangles beside it reach `u` of −0.05 or 1.05, so sample with a
/// repeating address mode in `u`. Each pole is one vertex per triangle with `u` the mean of
/// that triangle's other two, so the UV triangle there is not degenerate.
///
/// Each base face is subdivided as a triangular grid of `2^level` steps per edge, filled
/// coarse to fine with the same midpoints (and so the same points, bit for bit) as
/// splitting triangles level by level. Only one wedge of four base faces, pole to pole,
/// is subdivided and given UVs and tangents (see `sphere/wedge.rs`): the other four
/// fifths of the sphere are its vertices turned about +Y (`u` + 1/5 per turn, no
/// trigonometry), each vertex's five copies in a row, and its triangles renumbered.
/// The wedge's west edge is the UV seam and its east edge the next wedge's west edge,
/// so no edge map is needed.
/// Its `u` and `v` come from a polynomial `atan2` within 1e-12 rad of the C library's.
/// Normals are the f64 unit directions rounded to f32, positions half of them.
pub fn icosphere(level: u32) -> MeshData {
    build(level, true)
}

/// [`icosphere`]'s positions and indices alone (the same ones, tested), with empty
/// normals, UVs and tangents: what `vidda bench sphere` compares with the seed's
/// positions-only scheme.
pub fn icosphere_geometry(level: u32) -> MeshData {
    build(level, false)
}

/// The icosphere at `level`, with or without the vertex attributes.
fn build(level: u32, attributes: bool) -> MeshData {
    // The icosahedron, the unsubdivided wedge (level 0's two points off the poles,
    // their UVs and its four triangles), the five turns and the half turn (the pole
    // copies' tangents) do not depend on the level: constant data, made once per
    // process (the seed's octahedron, positions and UVs, is a literal table). Every
    // build still makes all of its own vertices' attributes and its indices.
    type Base = (
        Vec<DVec3>,
        Vec<[u32; 3]>,
        Wedge,
        [(f64, f64); 5],
        (f64, f64),
    );
    static BASE: OnceLock<Base> = OnceLock::new();
    let (corners, faces, unsplit, turns, half_turn) = BASE.get_or_init(|| {
        let (corners, faces) = icosahedron();
        let unsplit = Wedge::new(1, &corners, &faces);
        let turns = std::array::from_fn(|k| (TAU / 5.0 * k as f64).sin_cos());
        (corners, faces, unsplit, turns, (TAU / 10.0).sin_cos())
    });
    match 1usize << level.min(MAX_SPHERE_SUBDIVISIONS) {
        1 => unsplit.mesh(turns, *half_turn, attributes),
        n => Wedge::new(n, corners, faces).mesh(turns, *half_turn, attributes),
    }
}

/// Unit tangent along increasing `u` (longitude) at the unit direction `p`, off the Y
/// axis: `∂p/∂φ` normalised, `(z, 0, −x) / √(x² + z²)` for `φ = atan2(x, z)`, in f64 so
/// it can be turned with its vertex; `inv` is [`inverse_radius_xz`] of `p` (the same
/// for each turn of `p` about +Y). With `w = +1` the bitangent `cross(n, t)` points
/// north (+Y), towards decreasing `v`, as MikkTSpace's would. At a pole `∂p/∂φ`
/// vanishes: a pole copy takes the meridian of its own `u` instead (`sphere/wedge.rs`).
#[inline]
fn longitude_tangent(p: DVec3, inv: f64) -> DVec3 {
    DVec3::new(p.z * inv, 0.0, -p.x * inv)
}

/// `1 / √(x² + z²)`: the inverse distance of `p` from the Y axis.
#[inline]
fn inverse_radius_xz(p: DVec3) -> f64 {
    1.0 / (p.x * p.x + p.z * p.z).sqrt()
}

/// Unit icosahedron with vertices at the poles (indices [`NORTH`], [`SOUTH`]), an upper
/// ring U0..U4 at longitudes 18° + 72°k and a lower ring L0..L4 at 54° + 72°k, measured from
/// −Z towards −X. No face centroid then lies on the −Z meridian, so every face is clearly on
/// one side of the UV seam. Faces are counter-clockwise seen from outside, in five
/// groups of [`TURN_FACES`], each the previous one turned by 72° about +Y.
fn icosahedron() -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let y = 1.0 / 5f64.sqrt();
    let ring = |degrees: f64, y: f64| {
        let (sin, cos) = degrees.to_radians().sin_cos();
        DVec3::new(-2.0 * y.abs() * sin, y, -2.0 * y.abs() * cos)
    };
    let mut points = vec![DVec3::Y, DVec3::NEG_Y];
    points.extend((0..5).map(|k| ring(18.0 + 72.0 * k as f64, y)));
    points.extend((0..5).map(|k| ring(54.0 + 72.0 * k as f64, -y)));
    let (up, low) = (|k: u32| 2 + k % 5, |k: u32| 7 + k % 5);
    let mut faces = Vec::with_capacity(20);
    for k in 0..5 {
        faces.push([NORTH, up(k), up(k + 1)]);
        faces.push([up(k), low(k), up(k + 1)]);
        faces.push([low(k), low(k + 1), up(k + 1)]);
        faces.push([SOUTH, low(k + 1), low(k)]);
    }
    for f in &mut faces {
        let [a, b, c] = f.map(|i| points[i as usize]);
        if (b - a).cross(c - a).dot(a + b + c) < 0.0 {
            f.swap(1, 2);
        }
    }
    (points, faces)
}

/// `u` of a direction: 0 at −Z, 0.5 at +Z, growing towards +X from +Z; in [0, 1]
/// (the library's `atan2`: the tests' reference for the generator's own).
#[cfg(test)]
pub(super) fn longitude_u(p: DVec3) -> f64 {
    p.x.atan2(p.z) / TAU + 0.5
}

/// `v` of a unit direction: 0 at +Y, 1 at −Y (the generator gets it from `atan2`).
#[cfg(test)]
pub(super) fn latitude_v(p: DVec3) -> f64 {
    p.y.clamp(-1.0, 1.0).acos() / PI
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Shape;
    use glam::Vec3;

    /// Radial direction of a generated vertex, to compare against the ideal sphere.
    fn direction(p: [f32; 3]) -> Vec3 {
        Vec3::from(p).normalize()
    }

    #[test]
    fn level_zero_from_the_wedge_made_once_is_a_fresh_wedge_s_mesh() {
        let (corners, faces) = icosahedron();
        let turns = std::array::from_fn(|k| (TAU / 5.0 * k as f64).sin_cos());
        let half_turn = (TAU / 10.0).sin_cos();
        for attributes in [true, false] {
            let fresh = Wedge::new(1, &corners, &faces).mesh(&turns, half_turn, attributes);
            assert_eq!(build(0, attributes), fresh, "attributes: {attributes}");
            assert_eq!(
                build(0, attributes),
                fresh,
                "built again from the same wedge"
            );
        }
    }

    #[test]
    fn counts_match_the_formulas() {
        let expected = [(22, 20), (55, 80), (181, 320), (673, 1280), (2617, 5120)];
        for (level, (vertices, triangles)) in (0..).zip(expected) {
            let m = icosphere(level);
            assert_eq!(m.vertex_count(), vertices, "level {level} vertices");
            assert_eq!(
                m.vertex_count(),
                icosphere_vertex_count(level),
                "level {level}"
            );
            assert_eq!(m.triangle_count(), triangles, "level {level} triangles");
            assert_eq!(
                m.triangle_count(),
                icosphere_triangle_count(level),
                "level {level}"
            );
        }
    }

    #[test]
    fn vertices_lie_on_the_sphere_with_radial_normals() {
        for level in 0..=4 {
            let m = icosphere(level);
            for (p, n) in m.positions.iter().zip(&m.normals) {
                let r = Vec3::from(*p).as_dvec3().length();
                assert!((r - RADIUS).abs() < 1e-6, "level {level}: radius {r}");
                assert!(
                    direction(*p).abs_diff_eq(Vec3::from(*n), 1e-6),
                    "normal of {p:?}"
                );
            }
        }
    }

    #[test]
    fn geometry_alone_is_the_full_builds_positions_and_indices() {
        // The bench compares it with the seed's positions-only scheme: it must be the
        // same mesh, not a cheaper one.
        for level in 0..=6 {
            let (full, geometry) = (icosphere(level), icosphere_geometry(level));
            assert_eq!(geometry.positions, full.positions, "level {level}");
            assert_eq!(geometry.indices, full.indices, "level {level}");
            let attributes = [
                geometry.normals.len(),
                geometry.uvs.len(),
                geometry.tangents.len(),
            ];
            assert_eq!(
                attributes, [0; 3],
                "level {level}: positions and indices only"
            );
        }
    }

    #[test]
    fn vertices_are_shared() {
        // About one vertex per two triangles, against three for a triangle soup.
        let m = icosphere(3);
        let (v, t) = (m.vertex_count(), m.triangle_count());
        assert!(v * 5 < t * 3, "{v} vertices for {t} triangles");
    }

    #[test]
    fn u_is_continuous_over_every_triangle() {
        // Level 0 has a path of its own (no grid), so every level from 0 is checked.
        for level in 0..=4 {
            let m = icosphere(level);
            for t in m.indices.chunks_exact(3) {
                let us = [t[0], t[1], t[2]].map(|i| m.uvs[i as usize][0]);
                let spread = us.iter().cloned().fold(f32::MIN, f32::max)
                    - us.iter().cloned().fold(f32::MAX, f32::min);
                assert!(spread < 0.25, "level {level}: triangle {t:?} has u {us:?}");
                assert!(us.iter().all(|u| (-0.06..=1.06).contains(u)), "u {us:?}");
            }
        }
    }

    #[test]
    fn uvs_match_longitude_and_latitude() {
        for m in (0..=3).map(icosphere) {
            uvs_match_directions(&m);
        }
    }

    /// Every vertex's `v` is its latitude and, off the poles, its `u` its longitude.
    fn uvs_match_directions(m: &MeshData) {
        for (p, uv) in m.positions.iter().zip(&m.uvs) {
            let d = direction(*p).as_dvec3();
            assert!((latitude_v(d) as f32 - uv[1]).abs() < 1e-6, "v of {p:?}");
            if d.y.abs() < 1.0 - 1e-9 {
                // Equal up to the whole turn added on one side of the seam.
                let du = longitude_u(d) as f32 - uv[0];
                assert!((du - du.round()).abs() < 1e-6, "u of {p:?}: {uv:?}");
            }
        }
    }

    #[test]
    fn poles_have_one_copy_per_triangle() {
        for level in 0..=2 {
            let m = icosphere(level);
            let poles: Vec<u32> = (0u32..)
                .zip(&m.positions)
                .filter(|(_, p)| p[1].abs() == RADIUS as f32)
                .map(|(i, _)| i)
                .collect();
            assert_eq!(
                poles.len(),
                10,
                "level {level}: 5 triangles meet at each pole"
            );
            let uses = |i: &u32| m.indices.iter().filter(|&j| j == i).count();
            assert!(
                poles.iter().all(|i| uses(i) == 1),
                "level {level}: one triangle each"
            );
            // Its u is the mean of its triangle's other two corners' (the meridian
            // between them), so the UV triangle there is not degenerate.
            for t in m.indices.chunks_exact(3) {
                let Some(k) = (0..3).find(|&k| poles.contains(&t[k])) else {
                    continue;
                };
                let u = |k: usize| m.uvs[t[k % 3] as usize][0];
                let mean = 0.5 * (u(k + 1) + u(k + 2));
                assert!((u(k) - mean).abs() < 1e-6, "level {level}: pole u {}", u(k));
            }
        }
    }

    #[test]
    fn tight_against_the_ideal_bounds() {
        // +X (say) lies in some face, so a vertex is within the longest edge's angle of it.
        for level in 0..=4 {
            let m = icosphere(level);
            let longest = m
                .indices
                .chunks_exact(3)
                .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
                .map(|(a, b)| {
                    direction(m.positions[a as usize])
                        .angle_between(direction(m.positions[b as usize]))
                })
                .fold(0.0, f32::max);
            let slack = 0.5 * (1.0 - longest.cos()) + 1e-6;
            let (lo, hi) = m.bounds();
            assert!(
                lo.cmple(Vec3::splat(-0.5 + slack)).all(),
                "level {level}: {lo}"
            );
            assert!(
                hi.cmpge(Vec3::splat(0.5 - slack)).all(),
                "level {level}: {hi}"
            );
        }
    }

    #[test]
    fn tangents_are_the_analytic_longitude_direction() {
        // Before: the generator left tangents empty and MikkTSpace filled them.
        for level in 0..=3 {
            analytic_tangents(&icosphere(level));
        }
    }

    /// Every tangent is the unit `∂p/∂φ` (a pole copy's: its own meridian's), `w` = +1.
    fn analytic_tangents(m: &MeshData) {
        assert_eq!(
            m.tangents.len(),
            m.vertex_count(),
            "the generator makes them"
        );
        for (i, (p, t)) in m.positions.iter().zip(&m.tangents).enumerate() {
            let d = direction(*p).as_dvec3();
            let xyz = glam::DVec3::new(t[0].into(), t[1].into(), t[2].into());
            assert!((xyz.length() - 1.0).abs() < 1e-6 && t[3] == 1.0, "{t:?}");
            assert!(xyz.dot(d).abs() < 1e-6 && xyz.y == 0.0, "vertex {i}: {t:?}");
            if d.y.abs() < 1.0 - 1e-9 {
                // ∂p/∂φ by central differences of the longitude, in f64.
                let (r, phi, e) = (d.x.hypot(d.z), d.x.atan2(d.z), 1e-6);
                let at = |phi: f64| DVec3::new(r * phi.sin(), d.y, r * phi.cos());
                let want = (at(phi + e) - at(phi - e)).normalize();
                assert!((xyz - want).length() < 1e-5, "vertex {i}: {xyz} vs {want}");
            } else {
                // A pole copy follows the meridian of its own u.
                let phi = TAU * (f64::from(m.uvs[i][0]) - 0.5);
                let want = DVec3::new(phi.cos(), 0.0, -phi.sin());
                assert!((xyz - want).length() < 1e-5, "pole {i}: {xyz} vs {want}");
            }
        }
    }

    /// Worst and mean angle (degrees) between the analytic and the MikkTSpace tangents,
    /// over vertices away from the poles (|y| ≤ 0.9 r) and the seam (u within 0.02).
    fn mikktspace_angles(level: u32) -> (f32, f32) {
        let analytic = icosphere(level);
        let mut mikk = analytic.clone();
        crate::mesh::compute_tangents(&mut mikk);
        let (mut worst, mut sum, mut count) = (0.0f32, 0.0f32, 0);
        for (i, (a, b)) in analytic.tangents.iter().zip(&mikk.tangents).enumerate() {
            let d = direction(analytic.positions[i]);
            let u = analytic.uvs[i][0].rem_euclid(1.0);
            if d.y.abs() > 0.9 || !(0.02..=0.98).contains(&u) {
                continue;
            }
            assert_eq!(a[3], b[3], "level {level} vertex {i}: bitangent sign");
            let angle = Vec3::from_slice(a).angle_between(Vec3::from_slice(b));
            (worst, sum, count) = (worst.max(angle), sum + angle, count + 1);
        }
        (worst.to_degrees(), (sum / count.max(1) as f32).to_degrees())
    }

    #[test]
    fn analytic_tangents_agree_with_mikktspace_away_from_seam_and_poles() {
        // MikkTSpace averages the flat faces around a vertex, so it differs from the
        // exact direction by about the faces' angular size, halving with each level
        // (measured: worst 1.8° at level 5, 0.95° at 6; mean 0.012° and 0.003°).
        let (worst5, mean5) = mikktspace_angles(5);
        let (worst6, mean6) = mikktspace_angles(6);
        assert!(
            worst5 < 2.5 && mean5 < 0.05,
            "level 5: worst {worst5}°, mean {mean5}°"
        );
        assert!(
            worst6 < 0.6 * worst5 && mean6 < 0.5 * mean5,
            "MikkTSpace converges to the analytic tangents: level 6 worst {worst6}°, mean {mean6}°"
        );
    }

    #[test]
    fn large_subdivisions_clamp_without_panicking() {
        let m = Shape::Sphere {
            subdivisions: u32::MAX,
        }
        .build();
        assert_eq!(
            m.triangle_count(),
            icosphere_triangle_count(MAX_SPHERE_SUBDIVISIONS)
        );
        assert_eq!(
            m.vertex_count(),
            icosphere_vertex_count(MAX_SPHERE_SUBDIVISIONS)
        );
        let seed = octahedron_sphere_seed(99, true, false);
        let count = 3 * 8 * 4usize.pow(MAX_SPHERE_SUBDIVISIONS);
        assert_eq!((seed.positions.len(), seed.uvs.len()), (count, count));
    }
}
