//! MikkTSpace tangents for [`MeshData`], with a safe fallback where MikkTSpace has no answer.

use bevy_mikktspace::{Geometry, TangentSpace};
use glam::Vec3;

use super::MeshData;

/// Squared length below which a projected tangent is treated as having no direction.
const MIN_TANGENT_LENGTH_SQUARED: f32 = 1e-12;

/// Fills `mesh.tangents` (one per vertex) with MikkTSpace tangents.
///
/// MikkTSpace is fed `(u, 1 - v)`, so with our top-left UV origin the bitangent
/// `w * cross(normal, tangent.xyz)` points towards decreasing `v` (glTF / OpenGL normal
/// maps). Every result is re-orthogonalised against the vertex normal; where it is not
/// finite or has no direction (degenerate UVs or triangles, unused vertices) the tangent is
/// any unit vector perpendicular to the normal with `w = +1`. Triangles with an index out
/// of range are skipped and missing attributes read as zero, so this never panics.
pub fn compute_tangents(mesh: &mut MeshData) {
    let mut geometry = MikkInput::new(mesh);
    // The error type has no variants today; if one appears, the fallbacks below still hold.
    let _ = bevy_mikktspace::generate_tangents(&mut geometry);
    let sums = geometry.sums;
    mesh.tangents = sums
        .iter()
        .enumerate()
        .map(|(i, sum)| {
            let normal = mesh.normals.get(i).copied().unwrap_or_default();
            finish_tangent(Vec3::from(normal), sum)
        })
        .collect();
}

/// What MikkTSpace reported for one vertex, summed over the faces that use it.
#[derive(Clone, Copy, Default)]
struct TangentSum {
    tangent: Vec3,
    sign: f32,
}

/// Read-only view of a mesh for MikkTSpace plus the per-vertex results it writes back.
struct MikkInput<'a> {
    mesh: &'a MeshData,
    /// Triangles whose three indices are all in range.
    faces: Vec<[usize; 3]>,
    sums: Vec<TangentSum>,
}

impl<'a> MikkInput<'a> {
    fn new(mesh: &'a MeshData) -> Self {
        let n = mesh.positions.len();
        let faces = mesh
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]].map(|i| i as usize))
            .filter(|t| t.iter().all(|&i| i < n))
            .collect();
        Self {
            mesh,
            faces,
            sums: vec![TangentSum::default(); n],
        }
    }

    fn vertex(&self, face: usize, vert: usize) -> usize {
        self.faces[face][vert]
    }
}

impl Geometry for MikkInput<'_> {
    fn num_faces(&self) -> usize {
        self.faces.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.positions[self.vertex(face, vert)]
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh
            .normals
            .get(self.vertex(face, vert))
            .copied()
            .unwrap_or_default()
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let [u, v] = self
            .mesh
            .uvs
            .get(self.vertex(face, vert))
            .copied()
            .unwrap_or_default();
        [u, 1.0 - v]
    }

    fn set_tangent(&mut self, tangent_space: Option<TangentSpace>, face: usize, vert: usize) {
        let Some(space) = tangent_space else { return };
        let [x, y, z, w] = space.tangent_encoded();
        let sum = &mut self.sums[self.faces[face][vert]];
        // A shared vertex is reported once per face; summing averages any disagreement.
        sum.tangent += Vec3::new(x, y, z);
        sum.sign += w;
    }
}

/// Orthonormalises a summed tangent against `normal`, falling back when it has no direction.
fn finish_tangent(normal: Vec3, sum: &TangentSum) -> [f32; 4] {
    let normal = normal.try_normalize().unwrap_or(Vec3::Z);
    let projected = sum.tangent - normal * normal.dot(sum.tangent);
    let length_squared = projected.length_squared();
    if projected.is_finite() && length_squared > MIN_TANGENT_LENGTH_SQUARED {
        let t = projected / length_squared.sqrt();
        let w = if sum.sign < 0.0 { -1.0 } else { 1.0 };
        [t.x, t.y, t.z, w]
    } else {
        let t = normal.any_orthonormal_vector();
        [t.x, t.y, t.z, 1.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(positions: Vec<[f32; 3]>, uvs: Vec<[f32; 2]>, indices: Vec<u32>) -> MeshData {
        let normals = vec![[0.0, 0.0, 1.0]; positions.len()];
        MeshData {
            positions,
            normals,
            uvs,
            colors: None,
            tangents: vec![],
            indices,
        }
    }

    fn assert_valid(m: &MeshData) {
        assert_eq!(m.tangents.len(), m.vertex_count());
        for (t, n) in m.tangents.iter().zip(&m.normals) {
            let xyz = Vec3::new(t[0], t[1], t[2]);
            assert!(xyz.is_finite(), "{t:?}");
            assert!((xyz.length() - 1.0).abs() < 1e-5, "{t:?}");
            assert!(xyz.dot(Vec3::from(*n)).abs() < 1e-4, "{t:?}");
            assert!(t[3] == 1.0 || t[3] == -1.0, "{t:?}");
        }
    }

    #[test]
    fn quad_tangent_follows_u_and_bitangent_points_up_the_texture() {
        let positions = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let uvs = vec![[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
        let mut m = mesh(positions, uvs, vec![0, 1, 2, 0, 2, 3]);
        compute_tangents(&mut m);
        for t in &m.tangents {
            assert_eq!(
                *t,
                [1.0, 0.0, 0.0, 1.0],
                "w * cross(+Z, +X) = +Y = decreasing v"
            );
        }
    }

    #[test]
    fn mirrored_uvs_give_negative_sign() {
        let positions = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let uvs = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let mut m = mesh(positions, uvs, vec![0, 1, 2]);
        compute_tangents(&mut m);
        assert!(m.tangents.iter().all(|t| t[3] == -1.0), "{:?}", m.tangents);
    }

    #[test]
    fn degenerate_uvs_fall_back_to_a_perpendicular_unit_vector() {
        let positions = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let mut m = mesh(positions, vec![[0.5, 0.5]; 3], vec![0, 1, 2]);
        compute_tangents(&mut m);
        assert_valid(&m);
    }

    #[test]
    fn degenerate_triangles_and_unused_vertices_stay_finite() {
        let positions = vec![[0.0; 3], [0.0; 3], [0.0; 3], [5.0, 5.0, 5.0]];
        let uvs = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]];
        let mut m = mesh(positions, uvs, vec![0, 1, 2]);
        compute_tangents(&mut m);
        assert_valid(&m);
    }

    #[test]
    fn bad_indices_and_missing_attributes_do_not_panic() {
        let positions = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let mut m = mesh(positions, vec![], vec![0, 1, 2, 0, 1, 99, 7]);
        m.normals.truncate(1);
        compute_tangents(&mut m);
        assert_eq!(m.tangents.len(), 3);
        assert!(
            m.tangents.iter().all(|t| t.iter().all(|c| c.is_finite())),
            "{:?}",
            m.tangents
        );
    }

    #[test]
    fn zero_and_nan_normals_still_give_unit_tangents() {
        let sum = TangentSum {
            tangent: Vec3::X,
            sign: 1.0,
        };
        for normal in [Vec3::ZERO, Vec3::NAN, Vec3::X] {
            let t = finish_tangent(normal, &sum);
            let xyz = Vec3::new(t[0], t[1], t[2]);
            assert!(
                xyz.is_finite() && (xyz.length() - 1.0).abs() < 1e-6,
                "{normal}: {t:?}"
            );
        }
    }
}
