//! The flat-faced shapes: triangle, rectangle, cube and diamond (octahedron).
//!
//! Generators leave `tangents` empty; [`super::Shape::build`] fills them in.

use glam::Vec3;

use super::MeshData;

/// Linear RGBA corner colours of the triangle: red, green, blue.
const TRIANGLE_COLORS: [[f32; 4]; 3] = [
    [1.0, 0.0, 0.0, 1.0],
    [0.0, 1.0, 0.0, 1.0],
    [0.0, 0.0, 1.0, 1.0],
];

/// UVs of a triangle's corners listed counter-clockwise from bottom-left: the apex is at
/// the top centre of the texture.
const TRIANGLE_UVS: [[f32; 2]; 3] = [[0.0, 1.0], [1.0, 1.0], [0.5, 0.0]];

/// Mesh under construction; tangents are added later.
#[derive(Default)]
struct Builder {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    indices: Vec<u32>,
}

impl Builder {
    fn push(&mut self, position: Vec3, normal: Vec3, uv: [f32; 2]) -> u32 {
        let index = self.positions.len() as u32;
        self.positions.push(position.to_array());
        self.normals.push(normal.to_array());
        self.uvs.push(uv);
        index
    }

    /// Adds a quad facing `right × up`, spanning ±0.5 along both axes around `centre`, as two
    /// counter-clockwise triangles; the texture's top edge is along `up`.
    fn quad(&mut self, centre: Vec3, right: Vec3, up: Vec3) {
        let normal = right.cross(up);
        let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        let [a, b, c, d] = corners.map(|(sx, sy): (f32, f32)| {
            let p = centre + right * (0.5 * sx) + up * (0.5 * sy);
            self.push(p, normal, [0.5 * (sx + 1.0), 0.5 * (1.0 - sy)])
        });
        self.indices.extend([a, b, c, a, c, d]);
    }

    fn finish(self, colors: Option<Vec<[f32; 4]>>) -> MeshData {
        MeshData {
            positions: self.positions,
            normals: self.normals,
            uvs: self.uvs,
            colors,
            tangents: Vec::new(),
            indices: self.indices,
        }
    }
}

/// Triangle in the XY plane facing +Z, filling [-0.5, 0.5]^2 with its apex at the top.
pub(super) fn triangle() -> MeshData {
    let mut b = Builder::default();
    let corners = [
        Vec3::new(-0.5, -0.5, 0.0),
        Vec3::new(0.5, -0.5, 0.0),
        Vec3::new(0.0, 0.5, 0.0),
    ];
    for (p, uv) in corners.into_iter().zip(TRIANGLE_UVS) {
        b.push(p, Vec3::Z, uv);
    }
    b.indices.extend([0, 1, 2]);
    b.finish(Some(TRIANGLE_COLORS.to_vec()))
}

/// Unit quad in the XY plane facing +Z.
pub(super) fn rectangle() -> MeshData {
    let mut b = Builder::default();
    b.quad(Vec3::ZERO, Vec3::X, Vec3::Y);
    b.finish(None)
}

/// Cube spanning [-0.5, 0.5]^3: 4 vertices per face so each face has its own flat normal
/// and a full 0..1 UV square.
pub(super) fn cube() -> MeshData {
    // (right, up) per face; the outward normal is right × up. Side faces keep +Y up;
    // the top's texture top edge points to -Z and the bottom's to +Z, as seen from outside.
    let faces = [
        (Vec3::X, Vec3::Y),     // +Z
        (Vec3::NEG_X, Vec3::Y), // -Z
        (Vec3::NEG_Z, Vec3::Y), // +X
        (Vec3::Z, Vec3::Y),     // -X
        (Vec3::X, Vec3::NEG_Z), // +Y
        (Vec3::X, Vec3::Z),     // -Y
    ];
    let mut b = Builder::default();
    for (right, up) in faces {
        b.quad(0.5 * right.cross(up), right, up);
    }
    b.finish(None)
}

/// The 8 faces of the octahedron with unit vertices on the axes, each counter-clockwise
/// seen from outside and starting with its ±Y vertex.
pub(crate) fn octahedron_faces() -> [[Vec3; 3]; 8] {
    let mut faces = [[Vec3::ZERO; 3]; 8];
    for (i, face) in faces.iter_mut().enumerate() {
        let sign = |bit: usize| if i & bit == 0 { 1.0 } else { -1.0 };
        let (x, y, z) = (Vec3::X * sign(1), Vec3::Y * sign(2), Vec3::Z * sign(4));
        // Swap the two equatorial vertices where needed so the winding faces outward.
        let outward = (x - y).cross(z - y).dot(x + y + z) > 0.0;
        *face = if outward { [y, x, z] } else { [y, z, x] };
    }
    faces
}

/// The UVs of each diamond face's corners, in [`octahedron_faces`]' order: listed apex
/// first, so the triangle's counter-clockwise-from-bottom-left UVs rotated to match.
pub(crate) const DIAMOND_UVS: [[f32; 2]; 3] = [TRIANGLE_UVS[2], TRIANGLE_UVS[0], TRIANGLE_UVS[1]];

/// Flat-shaded octahedron with vertices at ±0.5 on each axis: 3 vertices per face, each
/// face textured like [`triangle`] with its apex at the ±Y vertex.
pub(super) fn diamond() -> MeshData {
    let mut b = Builder::default();
    for face in octahedron_faces() {
        let normal = (face[0] + face[1] + face[2]).normalize();
        for (p, uv) in face.into_iter().zip(DIAMOND_UVS) {
            let index = b.push(0.5 * p, normal, uv);
            b.indices.push(index);
        }
    }
    b.finish(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octahedron_faces_wind_outward_and_cover_every_octant() {
        let faces = octahedron_faces();
        let mut octants: Vec<[bool; 3]> = Vec::new();
        for [a, b, c] in faces {
            let centroid = a + b + c;
            assert!(
                (b - a).cross(c - a).dot(centroid) > 0.0,
                "{a} {b} {c} winds inward"
            );
            assert_eq!(a.x, 0.0, "the ±Y vertex comes first");
            octants.push(centroid.to_array().map(|v| v > 0.0));
        }
        octants.sort();
        octants.dedup();
        assert_eq!(octants.len(), 8, "one face per octant");
    }

    #[test]
    fn cube_faces_are_unit_squares_with_full_uv_range() {
        let m = cube();
        for face in 0..6 {
            let quad = &m.positions[4 * face..4 * face + 4];
            let n = Vec3::from(m.normals[4 * face]);
            for p in quad {
                assert!(
                    (Vec3::from(*p).dot(n) - 0.5).abs() < 1e-6,
                    "face {face} at 0.5"
                );
            }
            let uvs = &m.uvs[4 * face..4 * face + 4];
            let mut sorted: Vec<[u8; 2]> = uvs.iter().map(|uv| uv.map(|c| c as u8)).collect();
            sorted.sort();
            assert_eq!(sorted, [[0, 0], [0, 1], [1, 0], [1, 1]], "face {face} UVs");
        }
    }

    #[test]
    fn triangle_corners_are_red_green_blue_with_uvs_over_the_face() {
        let m = triangle();
        assert_eq!(m.colors.as_deref(), Some(&TRIANGLE_COLORS[..]));
        for (p, uv) in m.positions.iter().zip(&m.uvs) {
            // u follows x, v follows -y, across the face's [-0.5, 0.5]^2 box.
            assert_eq!(uv[0], p[0] + 0.5, "u of {p:?}");
            assert_eq!(uv[1], 0.5 - p[1], "v of {p:?}");
        }
    }

    #[test]
    fn rectangle_uv_follows_position() {
        let m = rectangle();
        for (p, uv) in m.positions.iter().zip(&m.uvs) {
            assert_eq!(*uv, [p[0] + 0.5, 0.5 - p[1]], "uv of {p:?}");
        }
    }

    #[test]
    fn diamond_faces_are_flat() {
        let m = diamond();
        for face in m.normals.chunks_exact(3) {
            assert!(face.iter().all(|n| n == &face[0]), "one normal per face");
            let n = Vec3::from(face[0]);
            assert!(
                n.abs().abs_diff_eq(Vec3::splat(1.0 / 3f32.sqrt()), 1e-6),
                "{n}"
            );
        }
    }
}
