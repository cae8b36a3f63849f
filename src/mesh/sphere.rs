//! The UV sphere's geometry: a subdivided icosahedron, and the 2017 seed's octahedron scheme.
//!
//! Why the icosahedron: see [`icosphere`].

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

use glam::DVec3;

use super::{MAX_SPHERE_SUBDIVISIONS, MeshData};

/// Radius of the generated spheres.
pub const RADIUS: f64 = 0.5;

/// Base-mesh indices of the poles; subdivision keeps base vertices at their indices.
const NORTH: u32 = 0;
const SOUTH: u32 = 1;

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
/// (clamped to [`MAX_SPHERE_SUBDIVISIONS`]), midpoints pushed onto the sphere at each level.
/// Tangents are left empty: `Shape::Sphere { .. }.build()` adds them.
///
/// Chosen over the seed's octahedron by measurement (`vidda bench sphere`: the exact f64
/// sag of the flat faces inside the sphere of radius 0.5, and the total area relative to
/// 4πr²). Both errors fall as 1/triangles, so error × triangles compares the two at an
/// equal triangle count:
///
/// | base        | level | triangles | max sag  | sag × tris | area error | area × tris |
/// |-------------|-------|-----------|----------|------------|------------|-------------|
/// | icosahedron | 4     | 5 120     | 5.690e-4 | 2.91       | 1.195e-3   | 6.12        |
/// | octahedron  | 4     | 2 048     | 1.942e-3 | 3.98       | 3.174e-3   | 6.50        |
/// | icosahedron | 6     | 81 920    | 3.563e-5 | 2.92       | 7.476e-5   | 6.12        |
/// | octahedron  | 6     | 32 768    | 1.221e-4 | 4.00       | 1.989e-4   | 6.52        |
///
/// So for the same triangle budget the icosahedron sags 27% less and misses 6% less area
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
/// that triangle's other two, so MikkTSpace has a non-degenerate UV triangle there.
pub fn icosphere(level: u32) -> MeshData {
    let level = level.min(MAX_SPHERE_SUBDIVISIONS);
    let (mut points, base_faces) = icosahedron();
    let reference_u: Vec<f64> = base_faces
        .iter()
        .map(|f| longitude_u(f.iter().map(|&i| points[i as usize]).sum()))
        .collect();
    let mut faces = base_faces;
    for _ in 0..level {
        faces = subdivide(&mut points, &faces);
    }
    unwrap_uvs(&points, &faces, &reference_u, level)
}

/// The 2017 seed's sphere: an un-indexed octahedron whose every triangle is split into 4
/// and normalised `level` times (clamped to [`MAX_SPHERE_SUBDIVISIONS`]), in f32, scaled
/// to radius 0.5. Positions only, 3 per triangle; kept for `vidda bench sphere`.
pub fn octahedron_sphere_seed(level: u32) -> Vec<[f32; 3]> {
    let mut triangles = super::shapes::octahedron_faces().to_vec();
    for _ in 0..level.min(MAX_SPHERE_SUBDIVISIONS) {
        triangles = triangles
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (
                    (a + b).normalize(),
                    (b + c).normalize(),
                    (c + a).normalize(),
                );
                [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            })
            .collect();
    }
    triangles
        .iter()
        .flatten()
        .map(|p| (*p * RADIUS as f32).to_array())
        .collect()
}

/// Unit icosahedron with vertices at the poles (indices [`NORTH`], [`SOUTH`]), an upper
/// ring U0..U4 at longitudes 18° + 72°k and a lower ring L0..L4 at 54° + 72°k, measured from
/// −Z towards −X. No face centroid then lies on the −Z meridian, so every face is clearly on
/// one side of the UV seam. Faces are counter-clockwise seen from outside.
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

/// Splits every face into 4 through its edge midpoints (shared between the two faces of an
/// edge), projected onto the unit sphere. Face `i`'s children are `4i..4i + 4`, so after
/// `n` levels base face `f` owns faces `f·4^n..(f + 1)·4^n`.
fn subdivide(points: &mut Vec<DVec3>, faces: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut midpoints: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 3 / 2);
    let mut midpoint = |a: u32, b: u32| {
        *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
            points.push((points[a as usize] + points[b as usize]).normalize());
            (points.len() - 1) as u32
        })
    };
    let mut out = Vec::with_capacity(faces.len() * 4);
    for &[a, b, c] in faces {
        let (ab, bc, ca) = (midpoint(a, b), midpoint(b, c), midpoint(c, a));
        out.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    out
}

/// `u` of a direction: 0 at −Z, 0.5 at +Z, growing towards +X from +Z; in [0, 1].
fn longitude_u(p: DVec3) -> f64 {
    p.x.atan2(p.z) / TAU + 0.5
}

/// `v` of a unit direction: 0 at +Y, 1 at −Y.
fn latitude_v(p: DVec3) -> f64 {
    p.y.clamp(-1.0, 1.0).acos() / PI
}

/// Vertices being emitted, with each source point's copies per `u` branch (−1, 0, +1).
struct UvSphere<'a> {
    points: &'a [DVec3],
    mesh: MeshData,
    copies: Vec<[u32; 3]>,
}

impl UvSphere<'_> {
    fn push(&mut self, p: DVec3, u: f64) -> u32 {
        let m = &mut self.mesh;
        m.positions.push((p * RADIUS).as_vec3().to_array());
        m.normals.push(p.as_vec3().normalize().to_array());
        m.uvs.push([u as f32, latitude_v(p) as f32]);
        (m.positions.len() - 1) as u32
    }

    /// Index of point `i` with its `u` on the branch nearest `reference_u`, and that `u`.
    fn on_branch(&mut self, i: u32, reference_u: f64) -> (u32, f64) {
        let p = self.points[i as usize];
        let raw = longitude_u(p);
        // Faces span well under half a turn, so the shift is −1, 0 or +1.
        let shift = (reference_u - raw).round().clamp(-1.0, 1.0);
        let (slot, u) = ((shift + 1.0) as usize, raw + shift);
        let mut index = self.copies[i as usize][slot];
        if index == u32::MAX {
            index = self.push(p, u);
            self.copies[i as usize][slot] = index;
        }
        (index, u)
    }
}

/// Emits the final vertices: each face takes the `u` branch of its base face, so `u` jumps
/// only across base edges between faces on either side of −Z; poles get one copy per face.
fn unwrap_uvs(points: &[DVec3], faces: &[[u32; 3]], reference_u: &[f64], level: u32) -> MeshData {
    let mut sphere = UvSphere {
        points,
        mesh: MeshData {
            positions: Vec::new(),
            normals: Vec::new(),
            uvs: Vec::new(),
            colors: None,
            tangents: Vec::new(),
            indices: Vec::with_capacity(faces.len() * 3),
        },
        copies: vec![[u32::MAX; 3]; points.len()],
    };
    for (t, face) in faces.iter().enumerate() {
        let base_u = reference_u[t >> (2 * level)];
        let mut corners = [(u32::MAX, 0.0); 3];
        for (corner, &i) in corners.iter_mut().zip(face) {
            if i != NORTH && i != SOUTH {
                *corner = sphere.on_branch(i, base_u);
            }
        }
        for k in 0..3 {
            if face[k] == NORTH || face[k] == SOUTH {
                let u = 0.5 * (corners[(k + 1) % 3].1 + corners[(k + 2) % 3].1);
                corners[k].0 = sphere.push(points[face[k] as usize], u);
            }
        }
        sphere.mesh.indices.extend(corners.map(|(i, _)| i));
    }
    sphere.mesh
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
    fn vertices_are_shared() {
        // About one vertex per two triangles, against three for a triangle soup.
        let m = icosphere(3);
        let (v, t) = (m.vertex_count(), m.triangle_count());
        assert!(v * 5 < t * 3, "{v} vertices for {t} triangles");
    }

    #[test]
    fn u_is_continuous_over_every_triangle() {
        let m = icosphere(4);
        for t in m.indices.chunks_exact(3) {
            let us = [t[0], t[1], t[2]].map(|i| m.uvs[i as usize][0]);
            let spread = us.iter().cloned().fold(f32::MIN, f32::max)
                - us.iter().cloned().fold(f32::MAX, f32::min);
            assert!(spread < 0.25, "triangle {t:?} has u {us:?}");
            assert!(us.iter().all(|u| (-0.06..=1.06).contains(u)), "u {us:?}");
        }
    }

    #[test]
    fn uvs_match_longitude_and_latitude() {
        let m = icosphere(3);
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
        let m = icosphere(2);
        let poles = m
            .positions
            .iter()
            .filter(|p| p[1].abs() == RADIUS as f32)
            .count();
        assert_eq!(poles, 10, "5 triangles meet at each pole");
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
        assert_eq!(
            octahedron_sphere_seed(99).len(),
            3 * 8 * 4usize.pow(MAX_SPHERE_SUBDIVISIONS)
        );
    }

    #[test]
    fn seed_scheme_is_an_octahedron_on_the_sphere() {
        for level in 0..=3 {
            let p = octahedron_sphere_seed(level);
            assert_eq!(p.len(), 3 * 8 * 4usize.pow(level), "level {level}");
            for q in &p {
                let r = Vec3::from(*q).length();
                assert!((r - 0.5).abs() < 1e-6, "level {level}: radius {r}");
            }
        }
    }
}
