//! The vertex attributes of the wedge's vertices, five turned copies to a row (see
//! `sphere/wedge.rs`, which lays them out), and the turn about +Y that makes them.

use std::f64::consts::{PI, TAU};

use glam::DVec3;

use super::{angle, inverse_radius_xz, longitude_tangent};

/// The vertex attributes being made, five copies (one per turn) to a row.
pub(super) struct Rows {
    /// Unit normals.
    pub(super) normals: Vec<[[f32; 3]; 5]>,
    /// Texture coordinates.
    pub(super) uvs: Vec<[[f32; 2]; 5]>,
    /// Tangents, `w` = +1.
    pub(super) tangents: Vec<[[f32; 4]; 5]>,
}

impl Rows {
    /// Empty lists with room for `rows` rows each.
    #[inline]
    pub(super) fn with_capacity(rows: usize) -> Self {
        Self {
            normals: Vec::with_capacity(rows),
            uvs: Vec::with_capacity(rows),
            tangents: Vec::with_capacity(rows),
        }
    }

    /// The normals and tangents of the five copies of the wedge vertex at unit
    /// direction `p` (off the Y axis): turn `k` turns the normal, whose tangent is
    /// then [`longitude_tangent`] of it.
    #[inline]
    pub(super) fn push_point(&mut self, p: DVec3, turns: &[(f64, f64); 5]) {
        let normals = turns.map(|turn| turned(p, turn));
        self.normals.push(normals.map(|n| n.as_vec3().to_array()));
        let inv = inverse_radius_xz(p);
        self.tangents
            .push(normals.map(|n| vertex_tangent(longitude_tangent(n, inv))));
    }

    /// The normals and tangents of the five copies of the pole at `y` (±1) whose unit
    /// `tangent` lies in the XZ plane (f64, so that it turns as its vertices do).
    #[inline]
    pub(super) fn push_pole(&mut self, y: f32, tangent: DVec3, turns: &[(f64, f64); 5]) {
        // What `turned` makes of ±Y in every turn.
        self.normals.push([[0.0, y, 0.0]; 5]);
        self.tangents
            .push(turns.map(|turn| vertex_tangent(turned(tangent, turn))));
    }
}

/// A tangent in the XZ plane as the mesh stores it, with the bitangent sign `w = +1`.
#[inline]
fn vertex_tangent(t: DVec3) -> [f32; 4] {
    [t.x as f32, 0.0, t.z as f32, 1.0]
}

/// `(u, v)` of the unit direction `p` of a wedge vertex: `u` on the wedge's branch,
/// −0.05 at L4 to 0.25 towards U1.
#[inline]
pub(super) fn wedge_uv(p: DVec3) -> (f64, f64) {
    let raw = angle::atan2(p.x, p.z) * (1.0 / TAU) + 0.5;
    let u = if raw > 0.5 { raw - 1.0 } else { raw };
    let v = angle::atan2((p.x * p.x + p.z * p.z).sqrt(), p.y) * (1.0 / PI);
    (u, v)
}

/// The UVs of a wedge vertex's five copies: turn `k` adds `k/5` to `u`.
#[inline]
pub(super) fn uv_copies(u: f64, v: f64) -> [[f32; 2]; 5] {
    std::array::from_fn(|k| [(u + k as f64 * 0.2) as f32, v as f32])
}

/// Appends the seam's second copy: `copy` of copy 0 (turn 0) of the west path's
/// `seam` vertices, which are the wedge's first.
#[inline]
pub(super) fn push_seam<T: Copy>(list: &mut Vec<T>, seam: usize, copy: impl Fn(T) -> T) {
    for i in 0..seam {
        let first = list[5 * i];
        list.push(copy(first));
    }
}

/// `d` turned about +Y by the angle whose `(sin, cos)` is `turn`. Adding 0 makes a
/// zero `x` or `z` (the poles) +0 in every turn, so the pole copies share their bits.
#[inline]
pub(super) fn turned(d: DVec3, (sin, cos): (f64, f64)) -> DVec3 {
    DVec3::new(
        d.x * cos + d.z * sin + 0.0,
        d.y,
        d.z * cos - d.x * sin + 0.0,
    )
}
