//! How the icosphere's grid points shared between base faces are numbered, and which
//! base edges lie on the UV seam.

use std::f64::consts::TAU;

use glam::DVec3;

use super::angle;

/// Numbers the grid points shared between base faces once: the 12 base vertices, then
/// `n − 1` points per base edge; and knows which base edges lie on the UV seam. All but
/// `n` is the same at every level: [`PointNumbers::base`] makes it once per process.
#[derive(Clone, Copy, Debug)]
pub(super) struct PointNumbers {
    /// `edges[a][b]`: index of the base edge between vertices `a` and `b`.
    edges: [[u32; 12]; 12],
    n: usize,
    /// Base edges (30).
    pub(super) edge_count: usize,
    /// Per base face, the `u` of its centroid: the branch its vertices' `u` is kept on.
    pub(super) reference_u: [f64; 20],
    /// Per base vertex, its `u` in [0, 1].
    pub(super) corner_u: [f64; 12],
    /// Per base edge: its two faces keep `u` on different branches, so its points need
    /// a copy per branch.
    pub(super) seam: [bool; 30],
}

/// `u` in [0, 1] of a direction (the generator's own `atan2`).
pub(super) fn raw_u(p: DVec3) -> f64 {
    angle::atan2(p.x, p.z) / TAU + 0.5
}

impl PointNumbers {
    /// The numbering of the icosahedron `corners`, `faces` (12 and 20) at one step.
    pub(super) fn base(corners: &[DVec3], faces: &[[u32; 3]]) -> Self {
        let mut edges = [[u32::MAX; 12]; 12];
        let mut sides = [usize::MAX; 30];
        let (mut seam, mut count) = ([false; 30], 0);
        let (mut reference_u, mut corner_u) = ([0.0; 20], [0.0; 12]);
        for (u, f) in reference_u.iter_mut().zip(faces) {
            *u = raw_u(f.iter().map(|&i| corners[i as usize]).sum());
        }
        for (u, &p) in corner_u.iter_mut().zip(corners) {
            *u = raw_u(p);
        }
        for (face, f) in faces.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (f[k] as usize, f[(k + 1) % 3] as usize);
                match edges[a][b] as usize {
                    e if e < count => {
                        seam[e] = (reference_u[sides[e]] - reference_u[face]).abs() > 0.5;
                    }
                    _ => {
                        (edges[a][b], edges[b][a]) = (count as u32, count as u32);
                        sides[count] = face;
                        count += 1;
                    }
                }
            }
        }
        Self {
            edges,
            n: 1,
            edge_count: count,
            reference_u,
            corner_u,
            seam,
        }
    }

    /// The same numbering with `n` steps per base edge.
    pub(super) fn with_steps(self, n: usize) -> Self {
        Self { n, ..self }
    }

    /// Index of the base edge between `a` and `b`.
    pub(super) fn edge(&self, a: u32, b: u32) -> usize {
        self.edges[a as usize][b as usize] as usize
    }

    /// Steps from the lower-numbered end of edge `a`–`b` of the point `t` steps from `a`.
    pub(super) fn along(&self, a: u32, b: u32, t: usize) -> usize {
        if a < b { t } else { self.n - t }
    }

    /// Number of the point `t` steps (0 < t < n) from base vertex `a` towards `b`.
    pub(super) fn on_edge(&self, a: u32, b: u32, t: usize) -> u32 {
        (12 + self.edge(a, b) * (self.n - 1) + self.along(a, b, t) - 1) as u32
    }

    /// Points on base edges and corners: numbers below this.
    pub(super) fn boundary(&self) -> usize {
        12 + self.edge_count * (self.n - 1)
    }
}
