//! The icosphere as five turns of one wedge: the four base faces N U0 U1, U0 L0 U1,
//! L4 L0 U0 and S L0 L4 reach from pole to pole, and turning them by a fifth of a turn
//! about +Y four times covers the sphere. Only the wedge is subdivided and given UVs
//! and tangents; the other four are its vertices turned, and its triangles with the
//! vertex numbers shifted.
//!
//! The wedge's west edge N→U0→L4→S is the UV seam; its east edge N→U1→L0→S is the next
//! wedge's west edge, so the wedge owns the west edge and not the east one, whose points
//! it names by the next wedge's numbers. The vertex list is then a row of five per
//! wedge vertex (copy k is wedge k's, turned by k fifths, `u` + k/5: one pass makes all
//! five), and a last block: the west edge again with `u` + 1, the seam's second copy
//! that wedge 4's east side names.

use glam::DVec3;

use super::rows::{Rows, push_seam, turned, uv_copies, wedge_uv};
use super::{NORTH, RADIUS, SOUTH, grid, inverse_radius_xz, longitude_tangent};
use crate::mesh::MeshData;

/// Icosahedron vertex numbers of the wedge's corners (see `icosahedron`).
const U0: u32 = 2;
const U1: u32 = 3;
const L0: u32 = 7;
const L4: u32 = 11;

/// Indices into `icosahedron()`'s faces of the wedge: N U0 U1, U0 L0 U1 (turn 0, faces
/// 0 and 1) and L4 L0 U0, S L0 L4 (faces 18 and 19, of turn 4).
pub(super) const WEDGE_FACES: [usize; 4] = [0, 1, 18, 19];

/// Where the points of one of the wedge's nine edges are numbered.
#[derive(Clone, Copy)]
enum Edge {
    /// On the west path, starting `k` base edges from N: its points are
    /// `k·n .. k·n + n − 1` (the path's points in order, from N).
    West(usize),
    /// On the east path: the west path's numbers in the next wedge.
    East(usize),
    /// Inside the wedge: a block made by the first face that reaches it.
    Inside(usize),
}

/// The wedge's edges: ends (the first the one its points are counted from) and kind.
const EDGES: [(u32, u32, Edge); 9] = [
    (NORTH, U0, Edge::West(0)),
    (U0, L4, Edge::West(1)),
    (L4, SOUTH, Edge::West(2)),
    (NORTH, U1, Edge::East(0)),
    (U1, L0, Edge::East(1)),
    (L0, SOUTH, Edge::East(2)),
    (U0, U1, Edge::Inside(0)),
    (U0, L0, Edge::Inside(1)),
    (L0, L4, Edge::Inside(2)),
];

/// Index into [`EDGES`] by the two corners' icosahedron numbers, either way round
/// (`u8::MAX`: not an edge of the wedge): a face's edge is found by one lookup.
const EDGE_AT: [[u8; 12]; 12] = {
    let mut at = [[u8::MAX; 12]; 12];
    let mut i = 0;
    while i < EDGES.len() {
        let (a, b, _) = EDGES[i];
        at[a as usize][b as usize] = i as u8;
        at[b as usize][a as usize] = i as u8;
        i += 1;
    }
    at
};

/// Vertices of one wedge at `n` steps per base edge: `2n²` points (a fifth of the
/// `10n² + 2` points of the subdivided icosahedron, less the poles) and one copy of
/// each pole.
pub(super) fn wedge_vertices(n: usize) -> usize {
    2 * n * n + 2
}

/// [`Wedge::corners`] at `n` steps per base edge and `size` vertices per wedge: the pole
/// copies are the wedge's last two vertices, U0 and L4 end the west path's first two
/// base edges, U1 and L0 the east path's (the next wedge's numbers).
fn corner_numbers(n: u32, size: u32) -> [u32; 12] {
    let mut numbers = [u32::MAX; 12];
    for (corner, number) in [
        (NORTH, size - 2),
        (SOUTH, size - 1),
        (U0, n - 1),
        (L4, 2 * n - 1),
        (U1, size + n - 1),
        (L0, size + 2 * n - 1),
    ] {
        numbers[corner as usize] = number;
    }
    numbers
}

/// One wedge being numbered: its points' directions by vertex number, its triangles.
pub(super) struct Wedge {
    n: usize,
    /// Vertices per wedge (`W`).
    size: u32,
    /// Unit direction of each of the wedge's own vertices (the pole copies' two
    /// unread), then the `(n + 1)²` grid points of the face being numbered (one
    /// allocation for both); empty when the wedge is not subdivided.
    dirs: Vec<DVec3>,
    /// Unsubdivided (n = 1), the directions of its two own vertices U0 and L4, the
    /// only points not at a pole: on the stack, so that `dirs` allocates nothing.
    unsplit: [DVec3; 2],
    /// Unsubdivided, the `(u, v)` of those two (see [`wedge_uv`]): made with them, so
    /// that the unsubdivided wedge, made once per process, holds its UVs too.
    unsplit_uvs: [(f64, f64); 2],
    /// Wedge 0's triangles as [`Wedge::mesh`] lays the vertices out (see
    /// [`laid_out`]); empty when the wedge is not subdivided.
    indices: Vec<u32>,
    /// Unsubdivided, wedge 0's four triangles, as `indices` would hold them.
    unsplit_triangles: [u32; 12],
    /// Per [`Edge::Inside`] edge, its first point's number (`u32::MAX`: not yet made).
    inside: [u32; 3],
    /// The next free number for points inside the wedge.
    next: u32,
    /// The vertex numbers of the face's grid points.
    numbers: Vec<u32>,
    /// Vertex number of each of the wedge's six base corners, by icosahedron number
    /// (`u32::MAX` for the six corners outside the wedge).
    corners: [u32; 12],
}

impl Wedge {
    /// The wedge at `n` steps per base edge, from the icosahedron's `corners` and faces.
    // Inlined, the wedge is made in place rather than copied out (4% of a level-0
    // build in wall time, when level 0 still made its wedge on every build).
    #[inline]
    pub(super) fn new(n: usize, corners: &[DVec3], faces: &[[u32; 3]]) -> Self {
        let size = wedge_vertices(n) as u32;
        // Unsubdivided (n = 1), every point is a corner: no grid to fill or number.
        let grid = if n == 1 { 0 } else { (n + 1) * (n + 1) };
        let mut wedge = Self {
            n,
            size,
            dirs: if n == 1 {
                Vec::new()
            } else {
                vec![DVec3::ZERO; size as usize + grid]
            },
            unsplit: [DVec3::ZERO; 2],
            unsplit_uvs: [(0.0, 0.0); 2],
            indices: Vec::with_capacity(if n == 1 {
                0
            } else {
                WEDGE_FACES.len() * 3 * n * n
            }),
            unsplit_triangles: [0; 12],
            inside: [u32::MAX; 3],
            // The west path's `3n − 1` points come first.
            next: 3 * n as u32 - 1,
            numbers: vec![0; grid],
            corners: corner_numbers(n as u32, size),
        };
        for (k, f) in WEDGE_FACES.into_iter().enumerate() {
            let face = faces[f];
            if n == 1 {
                wedge.base_face(k, face, corners);
            } else {
                let [a, b, c] = face.map(|i| i as usize);
                wedge.face(face, [corners[a], corners[b], corners[c]]);
            }
        }
        debug_assert_eq!(wedge.next, size - 2, "every point numbered once");
        if n == 1 {
            wedge.unsplit_uvs = wedge.unsplit.map(wedge_uv);
        }
        wedge
    }

    /// Unit directions of the wedge's own vertices but the pole copies (its last two),
    /// by vertex number.
    fn own(&self) -> &[DVec3] {
        match self.n {
            1 => &self.unsplit,
            _ => &self.dirs[..self.size as usize - 2],
        }
    }

    fn at(&self, i: usize, j: usize) -> usize {
        i * (self.n + 1) + j
    }

    /// Number of base corner `corner` (one of the wedge's six).
    fn corner(&self, corner: u32) -> u32 {
        let number = self.corners[corner as usize];
        debug_assert_ne!(number, u32::MAX, "{corner} is not a corner of the wedge");
        number
    }

    /// Where the points of the edge from corner `from` to `to` are numbered: the point
    /// `t` steps from `from` (0 < t < n) is `first + t − 1` if `forward`, else
    /// `first + n − t − 1`, as `(first, forward)`. An inside edge's block is made by
    /// the first face that asks.
    fn edge(&mut self, from: u32, to: u32) -> (u32, bool) {
        let at = EDGE_AT
            .get(from as usize)
            .and_then(|row| row.get(to as usize));
        let Some(&(start, _, kind)) = at.and_then(|&i| EDGES.get(usize::from(i))) else {
            unreachable!("{from}-{to} is not an edge of the wedge");
        };
        let n = self.n as u32;
        let first = match kind {
            Edge::West(k) => k as u32 * n,
            Edge::East(k) => self.size + k as u32 * n,
            Edge::Inside(e) => {
                if self.inside[e] == u32::MAX {
                    self.inside[e] = self.next;
                    self.next += n - 1;
                }
                self.inside[e]
            }
        };
        (first, from == start)
    }

    /// Subdivides base face `face` (corners at unit directions `dirs`): numbers its grid
    /// points, notes the directions of those the wedge owns, emits its triangles.
    fn face(&mut self, face: [u32; 3], dirs: [DVec3; 3]) {
        let n = self.n;
        let size = self.size as usize;
        grid::fill(&mut self.dirs[size..], n, dirs);
        let [a, b, c] = face;
        let corners = [(self.at(0, 0), a), (self.at(n, 0), b), (self.at(0, n), c)];
        for (k, corner) in corners {
            self.numbers[k] = self.corner(corner);
        }
        let edges = [self.edge(a, b), self.edge(a, c), self.edge(b, c)];
        let [ab, ac, bc] = edges.map(|(first, forward)| {
            move |t: usize| {
                let steps = if forward { t } else { n - t };
                first + steps as u32 - 1
            }
        });
        for t in 1..n {
            let k = self.at(t, 0);
            self.numbers[k] = ab(t);
            let k = self.at(0, t);
            self.numbers[k] = ac(t);
            let k = self.at(n - t, t);
            self.numbers[k] = bc(t);
        }
        for i in 1..n.saturating_sub(1) {
            for j in 1..n - i {
                let k = self.at(i, j);
                self.numbers[k] = self.next;
                self.next += 1;
            }
        }
        let (own, points) = self.dirs.split_at_mut(size);
        for i in 0..=n {
            let row = i * (n + 1)..=i * (n + 1) + n - i;
            for (&number, &point) in self.numbers[row.clone()].iter().zip(&points[row]) {
                if let Some(dir) = own.get_mut(number as usize) {
                    *dir = point;
                }
            }
        }
        let size = self.size;
        for number in &mut self.numbers {
            *number = laid_out(*number, size);
        }
        self.triangles();
    }

    /// [`Self::face`] when the face is not subdivided (n = 1): its corners are its only
    /// points and it is its own one triangle, the wedge's `k`th.
    fn base_face(&mut self, k: usize, face: [u32; 3], corners: &[DVec3]) {
        let [a, b, c] = face;
        let numbers = [self.corner(a), self.corner(b), self.corner(c)];
        for (&number, corner) in numbers.iter().zip(face) {
            if let Some(own) = self.unsplit.get_mut(number as usize) {
                *own = corners[corner as usize];
            }
        }
        let size = self.size;
        if let Some(triangle) = self.unsplit_triangles.get_mut(3 * k..3 * k + 3) {
            triangle.copy_from_slice(&numbers.map(|number| laid_out(number, size)));
        }
    }

    /// The face's triangles, counter-clockwise like the base face, row by row.
    fn triangles(&mut self) {
        let n = self.n;
        for i in 0..n {
            let row = &self.numbers[self.at(i, 0)..=self.at(i, n - i)];
            let next = &self.numbers[self.at(i + 1, 0)..=self.at(i + 1, n - i - 1)];
            // Up and down triangle of each step along the row, then the row's last up.
            for (r, x) in row.windows(2).zip(next.windows(2)) {
                self.indices
                    .extend_from_slice(&[r[0], x[0], r[1], x[0], x[1], r[1]]);
            }
            self.indices
                .extend_from_slice(&[row[n - i - 1], next[n - i - 1], row[n - i]]);
        }
    }

    /// The sphere: each wedge vertex's five turned copies in a row, then the seam's
    /// second copy. With `attributes` false, positions and indices only (the same ones).
    pub(super) fn mesh(
        &self,
        turns: &[(f64, f64); 5],
        half_turn: (f64, f64),
        attributes: bool,
    ) -> MeshData {
        if attributes {
            self.with_attributes(turns, half_turn)
        } else {
            self.geometry(turns)
        }
    }

    /// Lists of five copies are flattened when done: room for the seam's copies too.
    fn rows(&self) -> usize {
        self.size as usize + (3 * self.n - 1).div_ceil(5)
    }

    /// [`Self::mesh`]'s positions and indices alone.
    fn geometry(&self, turns: &[(f64, f64); 5]) -> MeshData {
        let mut positions = Vec::with_capacity(self.rows());
        // The turned copies taken apart and put back together before rounding:
        // so the compiler inlines both maps (measured: 54k instructions at level
        // 3 when the copies stay one array, 45k so).
        positions.extend(self.own().iter().map(|&d| {
            let [n0, n1, n2, n3, n4] = turns.map(|turn| turned(d, turn));
            [n0, n1, n2, n3, n4].map(|n| (n * RADIUS).as_vec3().to_array())
        }));
        // What `turned` makes of ±Y in every turn, as `Rows::push_pole` has it.
        for y in [RADIUS, -RADIUS] {
            positions.push([[0.0, y as f32, 0.0]; 5]);
        }
        let mut positions = positions.into_flattened();
        push_seam(&mut positions, 3 * self.n - 1, |p| p);
        MeshData {
            positions,
            normals: Vec::new(),
            uvs: Vec::new(),
            colors: None,
            tangents: Vec::new(),
            indices: self.five_wedges(),
        }
    }

    /// [`Self::mesh`] with normals, UVs and tangents.
    fn with_attributes(&self, turns: &[(f64, f64); 5], half_turn: (f64, f64)) -> MeshData {
        let seam = 3 * self.n - 1;
        let mut rows = Rows::with_capacity(self.rows());
        // The UVs in a pass of their own: each vertex's are two chains of `atan2`,
        // independent of the next vertex's, so the chains can overlap. Multiplying by
        // 1/2π and 1/π rather than dividing keeps two divisions out of them, for at
        // most an ulp of f64 in values stored in f32.
        match self.n {
            1 => rows
                .uvs
                .extend(self.unsplit_uvs.iter().map(|&(u, v)| uv_copies(u, v))),
            _ => rows.uvs.extend(self.own().iter().map(|&p| {
                let (u, v) = wedge_uv(p);
                uv_copies(u, v)
            })),
        }
        // Each pole copy's one triangle has, beside the pole, the point of the west
        // path next to it (the first for N, the last for S) and the same point of the
        // next wedge. The copy's `u` is the mean of theirs, their `u` plus a tenth, so
        // its meridian (`(cos φ, 0, −sin φ)` at `φ = 2π(u − ½)`) is the point's
        // tangent turned half a fifth. Work that does not wait for the UVs' `atan2`
        // comes first, that which does (the poles' `u`) last. Per pole (N, S): the
        // point of the west path beside it, and the pole's `v`.
        let poles = [(0, 0.0), (seam - 1, 1.0)];
        let pole_tangents = poles.map(|(i, _)| {
            let p = self.own()[i];
            turned(longitude_tangent(p, inverse_radius_xz(p)), half_turn)
        });
        for &p in self.own() {
            rows.push_point(p, turns);
        }
        for ((_, v), tangent) in poles.into_iter().zip(pole_tangents) {
            rows.push_pole(1.0 - 2.0 * v as f32, tangent, turns);
        }
        let indices = self.five_wedges();
        for (i, v) in poles {
            let u = f64::from(rows.uvs[i][0][0]) + 0.1;
            rows.uvs.push(uv_copies(u, v));
        }
        let (mut normals, mut uvs, mut tangents) = (
            rows.normals.into_flattened(),
            rows.uvs.into_flattened(),
            rows.tangents.into_flattened(),
        );
        push_seam(&mut normals, seam, |n| n);
        push_seam(&mut uvs, seam, |[u, v]| [(f64::from(u) + 1.0) as f32, v]);
        push_seam(&mut tangents, seam, |t| t);
        // Halving is exact in binary floating point, before rounding to f32 or after.
        let positions = normals
            .iter()
            .map(|n| n.map(|c| c * RADIUS as f32))
            .collect();
        MeshData {
            positions,
            normals,
            uvs,
            colors: None,
            tangents,
            indices,
        }
    }

    /// The five wedges' triangles from wedge 0's (see [`laid_out`]): wedge `k`'s are
    /// wedge 0's plus `k`, but wedge 4's next wedge is the seam's second copy, after
    /// all the copies (`5W + i`).
    fn five_wedges(&self) -> Vec<u32> {
        let size = self.size;
        let first = match self.n {
            1 => &self.unsplit_triangles[..],
            _ => &self.indices[..],
        };
        let mut indices = Vec::with_capacity(5 * first.len());
        indices.extend_from_slice(first);
        for k in 1..4 {
            indices.extend(first.iter().map(|&t| t + k));
        }
        // Wedge 0's own vertices are `5i`, its next wedge's `5i + 1`.
        indices.extend(
            first
                .iter()
                .map(|&t| if t % 5 == 0 { t + 4 } else { 5 * size + t / 5 }),
        );
        indices
    }
}

/// Where [`Wedge::mesh`] puts wedge 0's vertex `number` (`size` per wedge): copy `k`
/// of wedge vertex `i` (its turn by `k` fifths) is `5i + k`, so the next wedge's
/// vertex `i` (`number` = `size + i`) is `5i + 1`.
#[inline]
fn laid_out(number: u32, size: u32) -> u32 {
    match number.checked_sub(size) {
        Some(next) => 5 * next + 1,
        None => 5 * number,
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::TAU;

    use super::super::{TURN_FACES, icosahedron, icosphere};
    use super::*;

    /// Level-by-level splitting with an edge map, as the generator did before the grid:
    /// the points (radius 0.5, f32) and the triangles.
    fn split_level_by_level(level: u32) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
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
        let points = points.iter().map(|&p| (p * RADIUS).as_vec3().to_array());
        (points.collect(), faces)
    }

    /// Triangles rotated to start at their smallest corner (winding kept), sorted.
    fn sorted(triangles: impl Iterator<Item = [u32; 3]>) -> Vec<[u32; 3]> {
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
        // The wedge relies on it: face f's corners are face f % 4's turned by (f / 4)
        // fifths of a turn, corner by corner, so the wedge's faces 0, 1 (turn 0) and
        // 18, 19 (turn 4) turned k more fifths are faces 4k, 4k + 1, 4k − 2, 4k − 1.
        let (points, faces) = icosahedron();
        for (f, face) in faces.iter().enumerate() {
            let turn = glam::DQuat::from_rotation_y(TAU / 5.0 * (f / TURN_FACES) as f64);
            for (&i, &j) in face.iter().zip(&faces[f % TURN_FACES]) {
                let (p, q) = (points[i as usize], turn * points[j as usize]);
                assert!((p - q).length() < 1e-12, "{f}: {p} vs {q}");
                let ours = turned(points[j as usize], (TAU / 5.0 * (f / 4) as f64).sin_cos());
                assert!((p - ours).length() < 1e-12, "turned() turns as DQuat does");
            }
        }
        // The wedge's faces, as corner sets (the winding is icosahedron()'s).
        let sorted = |mut f: [u32; 3]| {
            f.sort_unstable();
            f
        };
        let want = [[NORTH, U0, U1], [U0, L0, U1], [L4, L0, U0], [SOUTH, L0, L4]];
        for (f, want) in WEDGE_FACES.iter().zip(want) {
            assert_eq!(sorted(faces[*f]), sorted(want), "face {f}");
        }
    }

    #[test]
    fn the_wedges_make_the_same_triangles_as_splitting_level_by_level() {
        // The wedge's own points are the split's, bit for bit (the same midpoints);
        // the turned wedges' points agree to f64 rounding of the turn, and a zero that
        // the split leaves as ±1e-17 (a corner's own sine) comes out 0: within 1e-7.
        for level in 0..=5 {
            let (points, faces) = split_level_by_level(level);
            let by_bits: std::collections::HashMap<_, _> = (0u32..)
                .zip(&points)
                .map(|(i, p)| (p.map(f32::to_bits), i))
                .collect();
            let m = icosphere(level);
            let (mut inexact, wedge) = (0, (2 * 4usize.pow(level) + 2) as u32);
            let split_number: Vec<u32> = (0u32..)
                .zip(&m.positions)
                .map(|(v, p)| match by_bits.get(&p.map(f32::to_bits)) {
                    Some(&i) => i,
                    None => {
                        // Copy 0 of each wedge vertex, and the seam's copy of it, is exact.
                        let turned = v < 5 * wedge && v % 5 != 0;
                        assert!(turned, "level {level}: wedge 0's vertex {v} is inexact");
                        inexact += 1;
                        let d =
                            |q: &[f32; 3]| (glam::Vec3::from(*q) - glam::Vec3::from(*p)).length();
                        let (i, q) = (0u32..)
                            .zip(&points)
                            .min_by(|a, b| d(a.1).total_cmp(&d(b.1)))
                            .expect("points");
                        assert!(
                            d(q) < 1e-7,
                            "level {level}: {p:?} is {} from the split",
                            d(q)
                        );
                        i
                    }
                })
                .collect();
            let ours = m
                .indices
                .chunks_exact(3)
                .map(|t| [0, 1, 2].map(|k| split_number[t[k] as usize]));
            assert_eq!(sorted(ours), sorted(faces.into_iter()), "level {level}");
            // Measured: 2, 7, 15, 31, 63, 127 at levels 0–5, the points that lie in a
            // plane through the axis (x or z zero, where the split keeps ±1e-17).
            assert!(
                inexact < 1 << (level + 2),
                "level {level}: {inexact} of {} inexact",
                m.vertex_count()
            );
        }
    }

    #[test]
    fn the_sphere_is_closed() {
        // Every edge, by its corners' position bits, is used once each way: no crack
        // where the turned wedges meet or along the seam's two copies.
        for level in 0..=4 {
            let m = icosphere(level);
            let key = |i: u32| m.positions[i as usize].map(f32::to_bits);
            let mut edges = std::collections::HashMap::new();
            for t in m.indices.chunks_exact(3) {
                for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                    *edges.entry((key(a), key(b))).or_insert(0) += 1;
                }
            }
            for (&(a, b), &count) in &edges {
                assert_eq!(
                    count, 1,
                    "level {level}: edge {a:?}-{b:?} used {count} times"
                );
                assert_eq!(
                    edges.get(&(b, a)),
                    Some(&1),
                    "level {level}: {a:?}-{b:?} open"
                );
            }
        }
    }

    #[test]
    fn every_vertex_is_used() {
        for level in 0..=4 {
            let m = icosphere(level);
            let mut used = vec![false; m.vertex_count()];
            for &i in &m.indices {
                used[i as usize] = true;
            }
            assert!(used.iter().all(|&u| u), "level {level}: an unused vertex");
        }
    }
}
