//! The icosphere's grid: each base face subdivided as a triangular grid, its points
//! numbered so shared vertices need no edge map.

use glam::DVec3;

use super::{NORTH, RADIUS, SOUTH, TURN_FACES, latitude_v, longitude_u, sphere_tangent};
use crate::mesh::MeshData;

/// Numbers the grid points shared between base faces once: the 12 base vertices, then
/// `n − 1` points per base edge.
pub(super) struct PointNumbers {
    /// `edges[a][b]`: index of the base edge between vertices `a` and `b`.
    edges: [[u32; 12]; 12],
    n: usize,
    /// Base edges (30).
    edge_count: usize,
}

impl PointNumbers {
    pub(super) fn new(faces: &[[u32; 3]], n: usize) -> Self {
        let mut edges = [[u32::MAX; 12]; 12];
        let mut next = 0;
        for f in faces {
            for k in 0..3 {
                let (a, b) = (f[k] as usize, f[(k + 1) % 3] as usize);
                if edges[a][b] == u32::MAX {
                    (edges[a][b], edges[b][a]) = (next, next);
                    next += 1;
                }
            }
        }
        Self {
            edges,
            n,
            edge_count: next as usize,
        }
    }

    /// Number of the point `t` steps (0 < t < n) from base vertex `a` towards `b`.
    fn on_edge(&self, a: u32, b: u32, t: usize) -> u32 {
        let along = if a < b { t } else { self.n - t };
        let edge = self.edges[a as usize][b as usize] as usize;
        (12 + edge * (self.n - 1) + along - 1) as u32
    }

    /// Points on base edges and corners: numbers below this.
    pub(super) fn boundary(&self) -> usize {
        12 + self.edge_count * (self.n - 1)
    }
}

/// One base face's grid, `n` steps per edge: point `(i, j)` is
/// `a + i·(b − a)/n + j·(c − a)/n` before projection, for `i + j ≤ n`.
pub(super) struct FaceGrid {
    n: usize,
    points: Vec<DVec3>,
    /// Each point's vertex on the face's `u` branch and that `u` (poles: `u32::MAX`).
    vertices: Vec<(u32, f64)>,
    /// `(u, v)` of the interior points of the first [`TURN_FACES`] faces.
    class_uv: Vec<Vec<(f64, f64)>>,
}

impl FaceGrid {
    pub(super) fn new(n: usize) -> Self {
        let size = (n + 1) * (n + 1);
        Self {
            n,
            points: vec![DVec3::ZERO; size],
            vertices: vec![(u32::MAX, 0.0); size],
            class_uv: vec![vec![(0.0, 0.0); size]; TURN_FACES],
        }
    }

    fn at(&self, i: usize, j: usize) -> usize {
        i * (self.n + 1) + j
    }

    /// Subdivides base face `f` (`face`, at unit directions `corners`) into the mesh.
    pub(super) fn emit(
        &mut self,
        sphere: &mut UvSphere,
        numbers: &PointNumbers,
        (f, face): (usize, &[u32; 3]),
        corners: [DVec3; 3],
    ) {
        let reference_u = longitude_u(corners.iter().sum());
        self.fill(corners);
        self.assign_vertices(sphere, numbers, (f, face), reference_u);
        self.triangles(sphere);
    }

    /// Fills the grid coarse to fine: each new point is the normalised sum of the two
    /// ends of the coarser edge it halves, exactly as a level-by-level split makes it.
    fn fill(&mut self, [a, b, c]: [DVec3; 3]) {
        let n = self.n;
        let (ia, ib, ic) = (self.at(0, 0), self.at(n, 0), self.at(0, n));
        (self.points[ia], self.points[ib], self.points[ic]) = (a, b, c);
        let mut coarse = n;
        while coarse > 1 {
            let h = coarse / 2;
            for i in (0..=n).step_by(h) {
                for j in (0..=n - i).step_by(h) {
                    let (odd_i, odd_j) = ((i / h) % 2 == 1, (j / h) % 2 == 1);
                    let ends = match (odd_i, odd_j) {
                        (false, false) => continue,
                        (true, true) => (self.at(i + h, j - h), self.at(i - h, j + h)),
                        (true, false) => (self.at(i - h, j), self.at(i + h, j)),
                        (false, true) => (self.at(i, j - h), self.at(i, j + h)),
                    };
                    let p = (self.points[ends.0] + self.points[ends.1]).normalize();
                    let k = self.at(i, j);
                    self.points[k] = p;
                }
            }
            coarse = h;
        }
    }

    /// Gives every grid point but the poles its vertex on the face's `u` branch: points
    /// on base edges through [`UvSphere::on_branch`] (they may need a copy per branch),
    /// points inside the face directly (no other face has them).
    fn assign_vertices(
        &mut self,
        sphere: &mut UvSphere,
        numbers: &PointNumbers,
        (f, face): (usize, &[u32; 3]),
        reference_u: f64,
    ) {
        let n = self.n;
        let [a, b, c] = *face;
        for i in 0..=n {
            for j in 0..=n - i {
                let k = self.at(i, j);
                let p = self.points[k];
                let number = match (i, j) {
                    (0, 0) => a,
                    (i, 0) if i == n => b,
                    (0, j) if j == n => c,
                    (i, 0) => numbers.on_edge(a, b, i),
                    (0, j) => numbers.on_edge(a, c, j),
                    (i, j) if i + j == n => numbers.on_edge(b, c, j),
                    _ => {
                        let (raw, v) = self.interior_uv(f, k);
                        let u = raw + branch_shift(reference_u, raw);
                        self.vertices[k] = (sphere.push(p, u, v), u);
                        continue;
                    }
                };
                self.vertices[k] = if number == NORTH || number == SOUTH {
                    (u32::MAX, 0.0)
                } else {
                    sphere.on_branch(number, p, reference_u)
                };
            }
        }
    }

    /// Longitude `u` (in [0, 1]) and `v` of interior grid point `k` of face `f`. Face
    /// `f` is face `f % TURN_FACES` turned by `f / TURN_FACES` fifths of a turn about
    /// +Y (see [`icosahedron`]), which adds a fifth to `u` and keeps `v`: only the first
    /// five faces pay for the trigonometry, the rest reuse it.
    fn interior_uv(&mut self, f: usize, k: usize) -> (f64, f64) {
        let (class, turns) = (f % TURN_FACES, f / TURN_FACES);
        if turns == 0 {
            let p = self.points[k];
            self.class_uv[class][k] = (longitude_u(p), latitude_v(p));
            return self.class_uv[class][k];
        }
        let (u, v) = self.class_uv[class][k];
        let turned = u + 0.2 * turns as f64;
        (if turned >= 1.0 { turned - 1.0 } else { turned }, v)
    }

    /// Emits the grid's triangles, counter-clockwise like the base face.
    fn triangles(&self, sphere: &mut UvSphere) {
        let n = self.n;
        let index = |k: usize| self.vertices[k].0;
        for i in 0..n {
            for j in 0..n - i {
                let up = [self.at(i, j), self.at(i + 1, j), self.at(i, j + 1)];
                let corners = up.map(index);
                if corners.contains(&u32::MAX) {
                    sphere.triangle(up, self);
                } else {
                    sphere.mesh.indices.extend_from_slice(&corners);
                }
                if i + j + 1 < n {
                    let down = [self.at(i + 1, j), self.at(i + 1, j + 1), self.at(i, j + 1)];
                    sphere.mesh.indices.extend_from_slice(&down.map(index));
                }
            }
        }
    }
}

/// The shift (−1, 0 or +1 turns) that brings `u` nearest `reference_u`: faces span well
/// under half a turn, so no other is needed.
fn branch_shift(reference_u: f64, u: f64) -> f64 {
    let d = reference_u - u;
    if d > 0.5 {
        1.0
    } else if d < -0.5 {
        -1.0
    } else {
        0.0
    }
}

/// The mesh being emitted, with the vertex of each base-edge point per `u` branch.
pub(super) struct UvSphere {
    pub(super) mesh: MeshData,
    /// For points on base edges, by [`PointNumbers`] number, the vertex on each branch
    /// (−1, 0, +1 turns): only these lie on more than one face.
    copies: Vec<[u32; 3]>,
}

impl UvSphere {
    pub(super) fn with_capacity(boundary: usize, vertices: usize, triangles: usize) -> Self {
        Self {
            mesh: MeshData {
                positions: Vec::with_capacity(vertices),
                normals: Vec::with_capacity(vertices),
                uvs: Vec::with_capacity(vertices),
                colors: None,
                tangents: Vec::with_capacity(vertices),
                indices: Vec::with_capacity(triangles * 3),
            },
            copies: vec![[u32::MAX; 3]; boundary],
        }
    }

    fn push(&mut self, p: DVec3, u: f64, v: f64) -> u32 {
        let m = &mut self.mesh;
        m.positions.push((p * RADIUS).as_vec3().to_array());
        m.normals.push(p.as_vec3().normalize().to_array());
        m.uvs.push([u as f32, v as f32]);
        m.tangents.push(sphere_tangent(p, u));
        (m.positions.len() - 1) as u32
    }

    /// The vertex of base-edge point `number` (direction `p`) with its `u` on the branch
    /// nearest `reference_u`, and that `u`.
    fn on_branch(&mut self, number: u32, p: DVec3, reference_u: f64) -> (u32, f64) {
        let raw = longitude_u(p);
        let shift = branch_shift(reference_u, raw);
        let u = raw + shift;
        let slot = (shift + 1.0) as usize;
        let mut index = self.copies[number as usize][slot];
        if index == u32::MAX {
            index = self.push(p, u, latitude_v(p));
            self.copies[number as usize][slot] = index;
        }
        (index, u)
    }

    /// Emits the triangle of grid points `corners` with a pole among them: the pole gets
    /// a copy of its own with `u` the mean of the other two.
    fn triangle(&mut self, corners: [usize; 3], grid: &FaceGrid) {
        let vertex = corners.map(|k| grid.vertices[k]);
        let mut out = vertex.map(|(index, _)| index);
        for k in 0..3 {
            if out[k] == u32::MAX {
                let u = 0.5 * (vertex[(k + 1) % 3].1 + vertex[(k + 2) % 3].1);
                let p = grid.points[corners[k]];
                out[k] = self.push(p, u, latitude_v(p));
            }
        }
        self.mesh.indices.extend(out);
    }
}

#[cfg(test)]
mod tests {
    use super::super::icosahedron;
    use super::*;
    use crate::mesh::sphere::icosphere;
    use std::f64::consts::TAU;

    /// Level-by-level splitting with an edge map, as the generator did before the grid:
    /// the sorted corner positions of every triangle, bit for bit.
    fn split_level_by_level(level: u32) -> Vec<[[u32; 3]; 3]> {
        let (mut points, mut faces) = icosahedron();
        for _ in 0..level {
            let mut halves = std::collections::HashMap::new();
            let mut half = |a: u32, b: u32| {
                *halves.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    points.push((points[a as usize] + points[b as usize]).normalize());
                    (points.len() - 1) as u32
                })
            };
            faces = faces
                .iter()
                .flat_map(|&[a, b, c]| {
                    let (ab, bc, ca) = (half(a, b), half(b, c), half(c, a));
                    [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
                })
                .collect();
        }
        let key = |i: u32| {
            ((points[i as usize] * RADIUS).as_vec3())
                .to_array()
                .map(f32::to_bits)
        };
        sorted_corners(faces.iter().map(|f| f.map(key)))
    }

    /// Triangles as corner bit patterns, each rotated to start at its smallest corner
    /// (winding kept), sorted.
    fn sorted_corners(triangles: impl Iterator<Item = [[u32; 3]; 3]>) -> Vec<[[u32; 3]; 3]> {
        let mut out: Vec<_> = triangles
            .map(|t| {
                let first = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
                [t[first], t[(first + 1) % 3], t[(first + 2) % 3]]
            })
            .collect();
        out.sort_unstable();
        out
    }

    #[test]
    fn faces_are_five_turns_of_the_first_four() {
        // `interior_uv` relies on it: face f's corners are face f % 4's turned by
        // (f / 4) fifths of a turn, corner by corner.
        let (points, faces) = icosahedron();
        for (f, face) in faces.iter().enumerate() {
            let turn = glam::DQuat::from_rotation_y(TAU / 5.0 * (f / TURN_FACES) as f64);
            for (&i, &j) in face.iter().zip(&faces[f % TURN_FACES]) {
                let (p, q) = (points[i as usize], turn * points[j as usize]);
                assert!((p - q).length() < 1e-12, "face {f}: {p} vs {q}");
            }
        }
    }

    #[test]
    fn the_grid_makes_the_same_triangles_as_splitting_level_by_level() {
        for level in 0..=5 {
            let m = icosphere(level);
            let bits = |i: &u32| m.positions[*i as usize].map(f32::to_bits);
            let grid = sorted_corners(
                m.indices
                    .chunks_exact(3)
                    .map(|t| [bits(&t[0]), bits(&t[1]), bits(&t[2])]),
            );
            assert_eq!(grid, split_level_by_level(level), "level {level}");
        }
    }
}
