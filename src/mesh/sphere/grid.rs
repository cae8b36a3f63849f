//! The icosphere's grid: each base face subdivided as a triangular grid, its points
//! numbered ([`PointNumbers`]) so shared vertices need no edge map.

use glam::DVec3;

use std::f64::consts::{PI, TAU};

use super::numbers::{PointNumbers, raw_u};
use super::{NORTH, RADIUS, SOUTH, TURN_FACES, angle, off_axis_tangent, sphere_tangent};
use crate::mesh::MeshData;

/// One base face's grid, `n` steps per edge: point `(i, j)` is
/// `a + i·(b − a)/n + j·(c − a)/n` before projection, for `i + j ≤ n`.
pub(super) struct FaceGrid {
    n: usize,
    points: Vec<DVec3>,
    /// Each point's vertex on the face's `u` branch (poles: `u32::MAX`).
    vertices: Vec<u32>,
    /// The face being emitted and its [`PointNumbers::reference_u`].
    face: usize,
    reference_u: f64,
    /// `(u, v)` of every point of the first [`TURN_FACES`] faces, `u` in [0, 1].
    /// One block of `(n + 1)²` per class face, indexed like `points`.
    class_uv: Vec<(f64, f64)>,
}

impl FaceGrid {
    /// A grid of `n` steps per edge; with `attributes` false it keeps no `(u, v)`.
    pub(super) fn new(n: usize, attributes: bool) -> Self {
        let size = (n + 1) * (n + 1);
        Self {
            n,
            points: vec![DVec3::ZERO; size],
            vertices: vec![u32::MAX; size],
            face: 0,
            reference_u: 0.0,
            class_uv: vec![(0.0, 0.0); if attributes { TURN_FACES * size } else { 0 }],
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
        let reference_u = numbers.reference_u[f];
        (self.face, self.reference_u) = (f, reference_u);
        self.fill(corners);
        if f < TURN_FACES && sphere.attributes {
            self.measure_class_uv(f);
        }
        self.assign_boundary(sphere, numbers, (f, face), reference_u);
        self.assign_interior(sphere, f, reference_u);
        self.triangles(sphere);
    }

    /// Fills the grid coarse to fine: each new point is the normalised sum of the two
    /// ends of the coarser edge it halves, exactly as a level-by-level split makes it.
    /// Within a level the points are independent, so each kind (halving a vertical,
    /// horizontal or diagonal coarse edge) gets a loop of its own over row slices.
    fn fill(&mut self, [a, b, c]: [DVec3; 3]) {
        let n = self.n;
        let (ia, ib, ic) = (self.at(0, 0), self.at(n, 0), self.at(0, n));
        let points = &mut self.points;
        (points[ia], points[ib], points[ic]) = (a, b, c);
        let mut h = n / 2;
        while h >= 1 {
            for i in (0..=n).step_by(h) {
                fill_row(points, n, i, h);
            }
            h /= 2;
        }
    }

    /// `(u, v)` of every point of class face `f` (one of the first [`TURN_FACES`]),
    /// `v = atan2(√(x² + z²), y)/π` (the same as `acos(y)/π` on the unit sphere).
    fn measure_class_uv(&mut self, f: usize) {
        let n = self.n;
        for i in 0..=n {
            for k in self.at(i, 0)..=self.at(i, n - i) {
                let p = self.points[k];
                let u = angle::atan2(p.x, p.z) / TAU + 0.5;
                let v = angle::atan2((p.x * p.x + p.z * p.z).sqrt(), p.y) / PI;
                self.class_uv[f * (n + 1) * (n + 1) + k] = (u, v);
            }
        }
    }

    /// `(u, v)` of point `k` of face `f`, `u` in [0, 1]. Face `f` is face
    /// `f % TURN_FACES` turned by `f / TURN_FACES` fifths of a turn about +Y (see
    /// [`icosahedron`]), which adds a fifth to `u` and keeps `v`: only the first four
    /// faces pay for the trigonometry, the rest reuse it.
    #[inline]
    fn uv(&self, f: usize, k: usize) -> (f64, f64) {
        let (class, turns) = (f % TURN_FACES, f / TURN_FACES);
        let (u, v) = self.class_uv[class * (self.n + 1) * (self.n + 1) + k];
        let turned = u + 0.2 * turns as f64;
        (if turned >= 1.0 { turned - 1.0 } else { turned }, v)
    }

    /// `u` of point `k` on the branch of the face being emitted.
    fn branch_u(&self, k: usize) -> f64 {
        let raw = self.uv(self.face, k).0;
        raw + branch_shift(self.reference_u, raw)
    }

    /// Gives the corners and the points on base edges their vertex on the face's `u`
    /// branch. Corners and seam edges go through [`UvSphere::on_branch`] (a copy per
    /// branch); the first face to reach any other edge makes its points' vertices in a
    /// row, and the face beside it takes the same ones. Poles get theirs per triangle.
    fn assign_boundary(
        &mut self,
        sphere: &mut UvSphere,
        numbers: &PointNumbers,
        (f, face): (usize, &[u32; 3]),
        reference_u: f64,
    ) {
        let n = self.n;
        let [a, b, c] = *face;
        for (k, number) in [(self.at(0, 0), a), (self.at(n, 0), b), (self.at(0, n), c)] {
            self.vertices[k] = if number == NORTH || number == SOUTH {
                u32::MAX
            } else {
                let raw = numbers.corner_u[number as usize];
                sphere.on_branch(number, self.points[k], raw, reference_u)
            };
        }
        let row = n + 1;
        let point = |side: usize, t: usize| match side {
            0 => t * row,
            1 => t,
            _ => (n - t) * row + t,
        };
        for (side, (from, to)) in [(a, b), (a, c), (b, c)].into_iter().enumerate() {
            let edge = numbers.edge(from, to);
            if numbers.seam[edge] {
                for t in 1..n {
                    let k = point(side, t);
                    let number = numbers.on_edge(from, to, t);
                    let (p, raw) = (self.points[k], raw_u(self.points[k]));
                    self.vertices[k] = sphere.on_branch(number, p, raw, reference_u);
                }
                continue;
            }
            if sphere.edge_first[edge] == u32::MAX {
                sphere.edge_first[edge] = sphere.mesh.positions.len() as u32;
                for along in 1..n {
                    let k = point(side, if from < to { along } else { n - along });
                    let (u, v) = if sphere.attributes {
                        let (raw, v) = self.uv(f, k);
                        (raw + branch_shift(reference_u, raw), v)
                    } else {
                        (0.0, 0.0)
                    };
                    sphere.push(self.points[k], u, v);
                }
            }
            let first = sphere.edge_first[edge];
            for t in 1..n {
                let along = numbers.along(from, to, t) as u32;
                self.vertices[point(side, t)] = first + along - 1;
            }
        }
    }

    /// Gives every point inside the face a vertex of its own (no other face has them),
    /// a row at a time: each attribute is one `extend` over the row, which checks the
    /// capacity once rather than per vertex.
    fn assign_interior(&mut self, sphere: &mut UvSphere, f: usize, reference_u: f64) {
        let n = self.n;
        let (class, turns) = (f % TURN_FACES, f / TURN_FACES);
        let turn = 0.2 * turns as f64;
        // Empty when the grid keeps no `(u, v)` (geometry only): no row reads it then.
        let class_uv = self
            .class_uv
            .get(class * (n + 1) * (n + 1)..)
            .unwrap_or(&[]);
        let m = &mut sphere.mesh;
        for i in 1..n.saturating_sub(1) {
            let row = self.at(i, 1)..self.at(i, n - i);
            let points = &self.points[row.clone()];
            let first = m.positions.len() as u32;
            m.positions
                .extend(points.iter().map(|&p| (p * RADIUS).as_vec3().to_array()));
            for (vertex, index) in self.vertices[row.clone()].iter_mut().zip(first..) {
                *vertex = index;
            }
            if !sphere.attributes {
                continue;
            }
            // Already unit in f64: rounding to f32 is as close to unit as re-normalising.
            m.normals
                .extend(points.iter().map(|&p| p.as_vec3().to_array()));
            m.tangents
                .extend(points.iter().map(|&p| off_axis_tangent(p)));
            m.uvs.extend(class_uv[row.clone()].iter().map(|&(u, v)| {
                let turned = u + turn;
                let raw = if turned >= 1.0 { turned - 1.0 } else { turned };
                [(raw + branch_shift(reference_u, raw)) as f32, v as f32]
            }));
        }
    }

    /// Emits the grid's triangles, counter-clockwise like the base face, row by row;
    /// then gives a pole corner (only ever in the first or last triangle of row 0 or
    /// the one triangle of row `n − 1`) a copy of its own.
    fn triangles(&self, sphere: &mut UvSphere) {
        let n = self.n;
        let indices = &mut sphere.mesh.indices;
        let start = indices.len();
        for i in 0..n {
            let row = &self.vertices[self.at(i, 0)..=self.at(i, n - i)];
            let next = &self.vertices[self.at(i + 1, 0)..=self.at(i + 1, n - i - 1)];
            // Up and down triangle of each step along the row, then the row's last up.
            for (r, x) in row.windows(2).zip(next.windows(2)) {
                indices.extend_from_slice(&[r[0], x[0], r[1], x[0], x[1], r[1]]);
            }
            indices.extend_from_slice(&[row[n - i - 1], next[n - i - 1], row[n - i]]);
        }
        let last_of_row_0 = start + 3 * (2 * n - 2);
        let corners = [
            (start, [self.at(0, 0), self.at(1, 0), self.at(0, 1)]),
            (
                last_of_row_0,
                [self.at(0, n - 1), self.at(1, n - 1), self.at(0, n)],
            ),
            (
                start + 3 * (n * n - 1),
                [self.at(n - 1, 0), self.at(n, 0), self.at(n - 1, 1)],
            ),
        ];
        for (at, points) in corners {
            sphere.pole_copies(at, points, self);
        }
    }
}

/// The new points of row `i` at step `h` (see [`FaceGrid::fill`]). On a row that is an
/// odd multiple of `h`, even steps halve the vertical edge from row `i − h` to `i + h`
/// and odd ones the diagonal; on the other rows odd steps halve the row's own edge.
/// Row `i` has `n − i + 1` points; `n − i` is then an odd multiple of `h`, so the
/// vertical edges all end inside row `i + h` (which has `h` fewer points).
fn fill_row(points: &mut [DVec3], n: usize, i: usize, h: usize) {
    let (row, len) = (n + 1, n - i + 1);
    let mid = |e0: DVec3, e1: DVec3| (e0 + e1).normalize();
    if (i / h).is_multiple_of(2) {
        let cur = &mut points[i * row..i * row + len];
        let mut j = h;
        while j < len {
            cur[j] = mid(cur[j - h], cur[j + h]);
            j += 2 * h;
        }
        return;
    }
    let (head, tail) = points.split_at_mut(i * row);
    let (cur, rest) = tail.split_at_mut(row);
    let prev = &head[(i - h) * row..(i - h) * row + len + h];
    let next = &rest[(h - 1) * row..(h - 1) * row + len - h];
    // `while` rather than `step_by`, which costs more than the sums here.
    let mut j = 0;
    while j < next.len() {
        cur[j] = mid(prev[j], next[j]);
        j += 2 * h;
    }
    j = h;
    while j < len {
        cur[j] = mid(next[j - h], prev[j + h]);
        j += 2 * h;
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
    /// False for [`icosphere_geometry`](super::icosphere_geometry): positions and
    /// indices only (the same ones).
    pub(super) attributes: bool,
    /// Per base edge off the seam, the vertex of its point one step from its
    /// lower-numbered end (the rest follow in order); `u32::MAX` until made.
    edge_first: Vec<u32>,
}

impl UvSphere {
    pub(super) fn with_capacity(
        numbers: &PointNumbers,
        vertices: usize,
        triangles: usize,
        attributes: bool,
    ) -> Self {
        let boundary = numbers.boundary();
        Self {
            mesh: MeshData {
                positions: Vec::with_capacity(vertices),
                normals: Vec::with_capacity(if attributes { vertices } else { 0 }),
                uvs: Vec::with_capacity(if attributes { vertices } else { 0 }),
                colors: None,
                tangents: Vec::with_capacity(if attributes { vertices } else { 0 }),
                indices: Vec::with_capacity(triangles * 3),
            },
            copies: vec![[u32::MAX; 3]; boundary],
            attributes,
            edge_first: vec![u32::MAX; numbers.edge_count],
        }
    }

    #[inline]
    fn push(&mut self, p: DVec3, u: f64, v: f64) -> u32 {
        let m = &mut self.mesh;
        m.positions.push((p * RADIUS).as_vec3().to_array());
        if self.attributes {
            m.normals.push(p.as_vec3().to_array());
            m.uvs.push([u as f32, v as f32]);
            m.tangents.push(sphere_tangent(p, u));
        }
        (m.positions.len() - 1) as u32
    }

    /// The vertex of base-edge point `number` (direction `p`, `u` in [0, 1] `raw`)
    /// with its `u` on the branch nearest `reference_u`. `raw` must come from `p`
    /// itself, not from a class face: every face computes a base-edge point to the same
    /// bits, so the faces beside a seam point then agree on which side of `u = 0` it is.
    fn on_branch(&mut self, number: u32, p: DVec3, raw: f64, reference_u: f64) -> u32 {
        let number = number as usize;
        let shift = branch_shift(reference_u, raw);
        let slot = (shift + 1.0) as usize;
        let mut index = self.copies[number][slot];
        if index == u32::MAX {
            let v = if self.attributes {
                angle::atan2((p.x * p.x + p.z * p.z).sqrt(), p.y) / PI
            } else {
                0.0
            };
            index = self.push(p, raw + shift, v);
            self.copies[number][slot] = index;
        }
        index
    }

    /// Gives a pole among the grid points `corners` of the triangle whose indices start
    /// at `at` a copy of its own, with `u` the mean of the other two.
    fn pole_copies(&mut self, at: usize, corners: [usize; 3], grid: &FaceGrid) {
        for k in 0..3 {
            // At level 0 the three corner triangles are one: patch each pole once.
            if self.mesh.indices.get(at + k) != Some(&u32::MAX) {
                continue;
            }
            let [o1, o2] = [corners[(k + 1) % 3], corners[(k + 2) % 3]];
            let u = if self.attributes {
                0.5 * (grid.branch_u(o1) + grid.branch_u(o2))
            } else {
                0.0
            };
            let p = grid.points[corners[k]];
            let v = if p.y > 0.0 { 0.0 } else { 1.0 };
            let index = self.push(p, u, v);
            if let Some(slot) = self.mesh.indices.get_mut(at + k) {
                *slot = index;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::icosahedron;
    use super::*;
    use crate::mesh::sphere::icosphere;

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
