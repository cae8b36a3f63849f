//! The 2017 seed's sphere, kept for `vidda bench sphere`: its octahedron scheme as its
//! code builds it, and the same scheme written for speed.

use glam::{Vec2, Vec3};

use super::RADIUS;
use crate::mesh::MAX_SPHERE_SUBDIVISIONS;

/// The 2017 seed's sphere, as its code builds it (report, figures 14–16).
#[derive(Clone, Debug, Default)]
pub struct SeedSphere {
    /// 3 per triangle, un-indexed, on the sphere of radius 0.5.
    pub positions: Vec<[f32; 3]>,
    /// One per position, split along with them; empty when built without.
    pub uvs: Vec<[f32; 2]>,
}

/// The seed's sphere at `level` (clamped to [`MAX_SPHERE_SUBDIVISIONS`]): the diamond's
/// 24 positions and (with `uvs`) their UVs, each list split `level` times on its own,
/// every triangle into four at its flat edge midpoints `(a + b) / 2`, into a new list
/// grown push by push (a `std::vector` without `reserve`); then every position is
/// normalised and scaled, once, at the end. In f32, as the seed. With `reserve` each
/// new list is made at its final size and filled a triangle at a time instead: the
/// same scheme written for speed. Kept for `vidda bench sphere`, which times it with
/// and without the UVs.
pub fn octahedron_sphere_seed(level: u32, uvs: bool, reserve: bool) -> SeedSphere {
    // The diamond's vertex data, face by face, as `shapes::diamond` lists it.
    let faces = crate::mesh::shapes::octahedron_faces();
    let mut positions: Vec<Vec3> = faces.iter().flatten().copied().collect();
    let mut coords: Vec<Vec2> = if uvs {
        faces
            .iter()
            .flat_map(|_| crate::mesh::shapes::DIAMOND_UVS.map(Vec2::from))
            .collect()
    } else {
        Vec::new()
    };
    for _ in 0..level.min(MAX_SPHERE_SUBDIVISIONS) {
        positions = split(&positions, reserve);
        if uvs {
            coords = split(&coords, reserve);
        }
    }
    let radius = RADIUS as f32;
    SeedSphere {
        positions: positions
            .iter()
            .map(|p| (p.normalize() * radius).to_array())
            .collect(),
        uvs: coords.iter().map(|uv| uv.to_array()).collect(),
    }
}

/// The seed's `Vertex::subdivide`: each triangle of `data` (3 per triangle) as four,
/// at its edge midpoints, pushed one value at a time into a new list.
fn split_flat<T: Midpoint>(data: &[T]) -> Vec<T> {
    let mut split = Vec::new();
    for t in data.chunks_exact(3) {
        let (v1, v2, v3) = (t[0], t[1], t[2]);
        let (va, vb, vc) = ((v1 + v2) * 0.5, (v2 + v3) * 0.5, (v1 + v3) * 0.5);
        for v in [v1, va, vc, va, vb, vc, va, v2, vb, vc, vb, v3] {
            split.push(v);
        }
    }
    split
}

/// [`split_reserved`] or [`split_flat`].
fn split<T: Midpoint>(data: &[T], reserve: bool) -> Vec<T> {
    if reserve {
        split_reserved(data)
    } else {
        split_flat(data)
    }
}

/// [`split_flat`] into a list made at its final size, a triangle's 12 values at a time.
fn split_reserved<T: Midpoint>(data: &[T]) -> Vec<T> {
    let mut split = Vec::with_capacity(data.len() * 4);
    for t in data.chunks_exact(3) {
        let (v1, v2, v3) = (t[0], t[1], t[2]);
        let (va, vb, vc) = ((v1 + v2) * 0.5, (v2 + v3) * 0.5, (v1 + v3) * 0.5);
        split.extend_from_slice(&[v1, va, vc, va, vb, vc, va, v2, vb, vc, vb, v3]);
    }
    split
}

/// What [`split_flat`] needs of a vertex value: sums and halving.
trait Midpoint: Copy + std::ops::Add<Output = Self> + std::ops::Mul<f32, Output = Self> {}
impl<T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f32, Output = T>> Midpoint for T {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_scheme_is_an_octahedron_on_the_sphere() {
        for level in 0..=3 {
            let seed = octahedron_sphere_seed(level, true, false);
            assert_eq!(
                seed.positions.len(),
                3 * 8 * 4usize.pow(level),
                "level {level}"
            );
            for q in &seed.positions {
                let r = Vec3::from(*q).length();
                assert!((r - 0.5).abs() < 1e-6, "level {level}: radius {r}");
            }
            let alone = octahedron_sphere_seed(level, false, false);
            assert_eq!(alone.positions, seed.positions, "the UVs move no position");
            assert!(alone.uvs.is_empty());
            let reserved = octahedron_sphere_seed(level, true, true);
            assert_eq!(
                reserved.positions, seed.positions,
                "reserving moves no value"
            );
            assert_eq!(reserved.uvs, seed.uvs);
        }
    }

    #[test]
    fn seed_scheme_splits_flat_and_projects_once() {
        // The midpoint of an edge of the first face at level 1, projected once: not the
        // projection of a projected midpoint's midpoint (what splitting on the sphere
        // would give at level 2).
        let faces = crate::mesh::shapes::octahedron_faces();
        let seed = octahedron_sphere_seed(2, true, false);
        let [a, b, _] = faces[0];
        let quarter = (0.75 * a + 0.25 * b).normalize() * 0.5;
        let has = |p: Vec3| {
            seed.positions
                .iter()
                .any(|q| Vec3::from(*q).distance(p) < 1e-6)
        };
        assert!(has(quarter), "flat quarter point {quarter}");
        let on_sphere = ((a + (a + b).normalize()).normalize()) * 0.5;
        assert!(!has(on_sphere), "a point of splitting on the sphere");
        // UVs are split along: the face's apex UV and its corner UVs' midpoints.
        assert!(seed.uvs.contains(&[0.5, 0.0]) && seed.uvs.contains(&[0.25, 0.5]));
    }
}
