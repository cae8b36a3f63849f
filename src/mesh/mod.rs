//! CPU-side mesh generation: the unit shapes a scene can ask for, with their tangents.
//!
//! Conventions every generator keeps (the renderer and physics rely on them):
//! - unit-sized and centred at the origin, right-handed with +Y up;
//! - front faces are counter-clockwise seen from outside (or from +Z for the flat shapes);
//! - UV origin is the top-left of a texture (wgpu convention): `v` grows downwards;
//! - tangents are MikkTSpace (the sphere's are analytic and agree with MikkTSpace's, tested),
//!   with the bitangent `w * cross(normal, tangent.xyz)` pointing towards *decreasing* `v`
//!   (up in the image), the glTF / OpenGL normal-map convention. None of the shapes mirror
//!   their UVs, so `w` is `+1` everywhere.

pub mod accuracy;
mod shapes;
pub mod sphere;
pub mod tangents;

use glam::Vec3;

pub use sphere::octahedron_sphere_seed;
pub use tangents::compute_tangents;

/// Largest sphere subdivision level: scenes asking for more are rejected, and
/// [`Shape::build`] clamps larger requests to it.
///
/// Level 7 is 327 680 triangles and 164 233 vertices (48 bytes each, 7.9 MB) whose flat
/// faces sag at most 8.9e-6 inside the radius of 0.5: a sphere filling a 2160-pixel-high
/// screen is off by 0.02 px, so further levels cannot be seen. Each level costs 4× the
/// memory and time (`vidda bench sphere` measures it), and an
/// unclamped value from a scene file could exhaust memory or, from level 15, overflow the
/// `u32` indices.
pub const MAX_SPHERE_SUBDIVISIONS: u32 = 7;

/// CPU-side mesh: indexed triangles with shared vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshData {
    /// Vertex positions in model space.
    pub positions: Vec<[f32; 3]>,
    /// Vertex normals, unit length.
    pub normals: Vec<[f32; 3]>,
    /// Texture coordinates, origin at the top-left of the texture.
    pub uvs: Vec<[f32; 2]>,
    /// Linear RGBA vertex colours, only for shapes that have them.
    pub colors: Option<Vec<[f32; 4]>>,
    /// `xyz` unit tangent, `w` = bitangent sign (+1/-1), from MikkTSpace.
    pub tangents: Vec<[f32; 4]>,
    /// Triangle list, counter-clockwise front faces (right-handed, +Y up).
    pub indices: Vec<u32>,
}

impl MeshData {
    /// Number of vertices (length of every per-vertex attribute).
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles in the index list.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Axis-aligned `(min, max)` of the positions; both zero for an empty mesh.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        if self.positions.is_empty() {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        self.positions
            .iter()
            .map(|&p| Vec3::from(p))
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p), hi.max(p))
            })
    }
}

/// The mesh kinds a scene can ask for. Serializable (it appears in RON scene files,
/// which reject unknown fields).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Shape {
    /// Triangle in the XY plane facing +Z with red, green and blue corners.
    Triangle,
    /// Unit quad in the XY plane facing +Z.
    Rectangle,
    /// Cube spanning [-0.5, 0.5]^3, flat faces, 4 vertices per face.
    Cube,
    /// Flat-shaded octahedron with vertices at ±0.5 on each axis.
    Diamond,
    /// Sphere of radius 0.5. A scene with `subdivisions` above
    /// [`MAX_SPHERE_SUBDIVISIONS`] is rejected; [`Shape::build`] clamps them.
    Sphere {
        /// Times each base triangle is split into 4 (0 = the bare icosahedron).
        subdivisions: u32,
    },
}

impl Shape {
    /// Generates the mesh and its tangents: the sphere's are analytic (its generator
    /// makes them), the flat shapes' come from MikkTSpace.
    pub fn build(&self) -> MeshData {
        let mut mesh = match *self {
            Shape::Triangle => shapes::triangle(),
            Shape::Rectangle => shapes::rectangle(),
            Shape::Cube => shapes::cube(),
            Shape::Diamond => shapes::diamond(),
            Shape::Sphere { subdivisions } => return sphere::icosphere(subdivisions),
        };
        compute_tangents(&mut mesh);
        mesh
    }

    /// Analytic model-space `(min, max)` without generating anything.
    ///
    /// Exact for every shape but the sphere, where it is the box of the ideal sphere: the
    /// mesh lies inside it (its flat faces sag inwards), so it is safe for culling and physics.
    pub fn local_bounds(&self) -> (Vec3, Vec3) {
        match self {
            Shape::Triangle | Shape::Rectangle => {
                (Vec3::new(-0.5, -0.5, 0.0), Vec3::new(0.5, 0.5, 0.0))
            }
            Shape::Cube | Shape::Diamond | Shape::Sphere { .. } => {
                (Vec3::splat(-0.5), Vec3::splat(0.5))
            }
        }
    }

    /// Whether the surface encloses a volume (normals point away from the inside).
    pub fn is_closed(&self) -> bool {
        !matches!(self, Shape::Triangle | Shape::Rectangle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every shape the tests sweep, including the sphere at several levels.
    fn all_shapes() -> Vec<Shape> {
        let mut shapes = vec![
            Shape::Triangle,
            Shape::Rectangle,
            Shape::Cube,
            Shape::Diamond,
        ];
        shapes.extend((0..=4).map(|subdivisions| Shape::Sphere { subdivisions }));
        shapes
    }

    fn corners(mesh: &MeshData, t: usize) -> [usize; 3] {
        let i = &mesh.indices[3 * t..3 * t + 3];
        [i[0] as usize, i[1] as usize, i[2] as usize]
    }

    fn face_normal(mesh: &MeshData, t: usize) -> (Vec3, Vec3) {
        let [a, b, c] = corners(mesh, t).map(|i| Vec3::from(mesh.positions[i]));
        ((b - a).cross(c - a), (a + b + c) / 3.0)
    }

    #[test]
    fn attributes_have_one_entry_per_vertex_and_indices_are_in_range() {
        for shape in all_shapes() {
            let m = shape.build();
            let n = m.vertex_count();
            assert_eq!(m.normals.len(), n, "{shape:?} normals");
            assert_eq!(m.uvs.len(), n, "{shape:?} uvs");
            assert_eq!(m.tangents.len(), n, "{shape:?} tangents");
            if let Some(colors) = &m.colors {
                assert_eq!(colors.len(), n, "{shape:?} colors");
            }
            assert_eq!(m.indices.len() % 3, 0, "{shape:?} must be a triangle list");
            assert!(
                m.indices.iter().all(|&i| (i as usize) < n),
                "{shape:?} index out of range"
            );
        }
    }

    #[test]
    fn only_the_triangle_has_vertex_colours() {
        for shape in all_shapes() {
            let has = shape.build().colors.is_some();
            assert_eq!(has, shape == Shape::Triangle, "{shape:?}");
        }
    }

    #[test]
    fn normals_are_unit_and_outward() {
        for shape in all_shapes() {
            let m = shape.build();
            for &n in &m.normals {
                let n = Vec3::from(n);
                assert!((n.length() - 1.0).abs() < 1e-5, "{shape:?} normal {n}");
                if !shape.is_closed() {
                    assert!(n.abs_diff_eq(Vec3::Z, 1e-6), "{shape:?} must face +Z: {n}");
                }
            }
            for t in 0..m.triangle_count() {
                let (_, centroid) = face_normal(&m, t);
                for i in corners(&m, t) {
                    let n = Vec3::from(m.normals[i]);
                    if shape.is_closed() {
                        assert!(n.dot(centroid) > 0.0, "{shape:?} tri {t} normal inward");
                    }
                }
            }
        }
    }

    #[test]
    fn counter_clockwise_winding_agrees_with_normals() {
        for shape in all_shapes() {
            let m = shape.build();
            for t in 0..m.triangle_count() {
                let (geometric, _) = face_normal(&m, t);
                assert!(geometric.length() > 0.0, "{shape:?} tri {t} is degenerate");
                for i in corners(&m, t) {
                    let n = Vec3::from(m.normals[i]);
                    assert!(geometric.dot(n) > 0.0, "{shape:?} tri {t} winds clockwise");
                }
            }
        }
    }

    #[test]
    fn tangents_are_finite_unit_perpendicular_and_unmirrored() {
        for shape in all_shapes() {
            let m = shape.build();
            for (t, n) in m.tangents.iter().zip(&m.normals) {
                let xyz = Vec3::new(t[0], t[1], t[2]);
                assert!(
                    xyz.is_finite() && t[3].is_finite(),
                    "{shape:?} tangent {t:?}"
                );
                assert!((xyz.length() - 1.0).abs() < 1e-5, "{shape:?} tangent {t:?}");
                assert!(
                    xyz.dot(Vec3::from(*n)).abs() < 1e-4,
                    "{shape:?} tangent {t:?}"
                );
                // +1 everywhere: no shape mirrors its UVs (see the module docs).
                assert_eq!(t[3], 1.0, "{shape:?} bitangent sign {t:?}");
            }
        }
    }

    #[test]
    fn tangents_follow_increasing_u() {
        // On the +Z face of each flat shape and the cube, u grows along +X.
        for shape in [Shape::Triangle, Shape::Rectangle, Shape::Cube] {
            let m = shape.build();
            for (i, n) in m.normals.iter().enumerate() {
                if Vec3::from(*n).abs_diff_eq(Vec3::Z, 1e-6) {
                    let t = m.tangents[i];
                    assert!(
                        Vec3::new(t[0], t[1], t[2]).abs_diff_eq(Vec3::X, 1e-5),
                        "{t:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn bounds_match_local_bounds() {
        for shape in all_shapes() {
            let (lo, hi) = shape.build().bounds();
            let (want_lo, want_hi) = shape.local_bounds();
            if let Shape::Sphere { .. } = shape {
                // The mesh lies inside the ideal sphere's box; tightness is tested in sphere.rs.
                assert!(lo.cmpge(want_lo - 1e-6).all() && hi.cmple(want_hi + 1e-6).all());
                assert!(lo.y == -0.5 && hi.y == 0.5, "{shape:?}: poles are vertices");
            } else {
                assert_eq!((lo, hi), (want_lo, want_hi), "{shape:?}");
            }
        }
    }

    #[test]
    fn exact_counts_for_the_fixed_shapes() {
        let cases = [
            (Shape::Cube, 24, 12),
            (Shape::Diamond, 24, 8),
            (Shape::Rectangle, 4, 2),
            (Shape::Triangle, 3, 1),
        ];
        for (shape, vertices, triangles) in cases {
            let m = shape.build();
            assert_eq!(m.vertex_count(), vertices, "{shape:?} vertices");
            assert_eq!(m.triangle_count(), triangles, "{shape:?} triangles");
            assert_eq!(m.indices.len(), 3 * triangles, "{shape:?} indices");
        }
    }

    #[test]
    fn empty_mesh_has_zero_bounds() {
        let m = MeshData {
            positions: vec![],
            normals: vec![],
            uvs: vec![],
            colors: None,
            tangents: vec![],
            indices: vec![],
        };
        assert_eq!(m.bounds(), (Vec3::ZERO, Vec3::ZERO));
        assert_eq!((m.vertex_count(), m.triangle_count()), (0, 0));
    }

    #[test]
    fn shape_round_trips_through_serde() {
        for shape in all_shapes() {
            let text = serde_json::to_string(&shape).expect("serialize");
            let back: Shape = serde_json::from_str(&text).expect("deserialize");
            assert_eq!(back, shape, "{text}");
        }
    }
}
