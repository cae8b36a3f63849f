//! What is under the cursor: a ray against each scene entity's bounds (its mesh's
//! unit box, transformed), then against its triangles where the bounds are hit, and
//! against the marker sphere of each light that has no mesh. The nearest hit wins.

use std::collections::HashMap;

use bevy_ecs::prelude::*;
use glam::{Mat4, Vec3};

use crate::game::physics::aabb::Aabb;
use crate::game::physics::narrow::slabs;
use crate::game::{LIGHT_MARKER_RADIUS, Light, LightKind, Mesh, Player, Shape, Transform};
use crate::scene::{SceneEntity, SceneOrder};

/// A ray in world space: the points `origin + t · direction` for `t ≥ 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where it starts (the eye).
    pub origin: Vec3,
    /// Where it goes (need not be unit length; distances are in its units).
    pub direction: Vec3,
}

impl Ray {
    /// The ray through the pixel at `cursor` (pixels from the top left of a
    /// `size`-pixel view) seen with `view_proj` (reversed-Z: depth 1 is the near
    /// plane) from `eye`; `None` for a degenerate matrix or size.
    pub fn through_pixel(
        cursor: glam::Vec2,
        size: glam::Vec2,
        view_proj: Mat4,
        eye: Vec3,
    ) -> Option<Self> {
        let ndc = glam::Vec2::new(2.0 * cursor.x / size.x - 1.0, 1.0 - 2.0 * cursor.y / size.y);
        let inverse = view_proj.inverse();
        let near = inverse.project_point3(ndc.extend(1.0));
        let far = inverse.project_point3(ndc.extend(0.5));
        let direction = (far - near).normalize_or_zero();
        (direction != Vec3::ZERO && direction.is_finite() && eye.is_finite()).then_some(Self {
            origin: eye,
            direction,
        })
    }
}

/// Picks scene entities, keeping each shape's triangles between clicks.
#[derive(Default)]
pub struct Picker {
    triangles: HashMap<Shape, Vec<[Vec3; 3]>>,
}

/// The unit box every mesh fits in, grown a hair so flat shapes (a quad at z = 0) have
/// a slab to enter.
const UNIT_BOUNDS: Aabb = Aabb {
    min: Vec3::splat(-0.501),
    max: Vec3::splat(0.501),
};

impl Picker {
    /// The scene entity `ray` hits first (not the player), and how far along the ray.
    pub fn pick(&mut self, world: &mut World, ray: Ray) -> Option<(SceneOrder, f32)> {
        let mut query = world.query_filtered::<
            (&SceneOrder, &Transform, Option<&Mesh>, Option<&Light>),
            (With<SceneEntity>, Without<Player>),
        >();
        let mut best: Option<(SceneOrder, f32)> = None;
        for (order, transform, mesh, light) in query.iter(world) {
            let limit = best.map_or(f32::INFINITY, |b| b.1);
            let hit = match (mesh, light) {
                (Some(mesh), _) => self.mesh_hit(mesh.0, transform, ray, limit),
                (None, Some(light)) if !matches!(light.kind, LightKind::Directional { .. }) => {
                    sphere_hit(ray, transform.translation, LIGHT_MARKER_RADIUS)
                }
                _ => None,
            };
            if let Some(t) = hit.filter(|&t| t < limit) {
                best = Some((*order, t));
            }
        }
        best
    }

    /// Where `ray` first meets the triangles of `shape` placed by `transform`, if
    /// nearer than `limit`.
    fn mesh_hit(
        &mut self,
        shape: Shape,
        transform: &Transform,
        ray: Ray,
        limit: f32,
    ) -> Option<f32> {
        let inverse = transform.matrix().inverse();
        // In the mesh's own space the ray keeps its parameter: t is still world units.
        let origin = inverse.transform_point3(ray.origin);
        let direction = inverse.transform_vector3(ray.direction);
        if !(origin.is_finite() && direction.is_finite()) {
            return None;
        }
        let (enter, exit, _) = slabs(origin, direction, &UNIT_BOUNDS)?;
        if exit < enter.max(0.0) || enter >= limit {
            return None;
        }
        let triangles = self
            .triangles
            .entry(shape)
            .or_insert_with(|| triangles_of(shape));
        triangles
            .iter()
            .filter_map(|t| triangle_hit(origin, direction, t))
            .min_by(f32::total_cmp)
    }
}

/// The triangles of `shape`'s mesh, in its own space.
fn triangles_of(shape: Shape) -> Vec<[Vec3; 3]> {
    let mesh = shape.build();
    let at = |i: u32| Vec3::from_array(mesh.positions[i as usize]);
    mesh.indices
        .chunks_exact(3)
        .map(|t| [at(t[0]), at(t[1]), at(t[2])])
        .collect()
}

/// Möller–Trumbore: the `t ≥ 0` where `origin + t · direction` crosses the triangle,
/// from either side.
fn triangle_hit(origin: Vec3, direction: Vec3, [a, b, c]: &[Vec3; 3]) -> Option<f32> {
    let (ab, ac) = (*b - *a, *c - *a);
    let p = direction.cross(ac);
    let det = ab.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let s = origin - *a;
    let u = s.dot(p) / det;
    let q = s.cross(ab);
    let v = direction.dot(q) / det;
    let t = ac.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t >= 0.0).then_some(t)
}

/// The first `t ≥ 0` where the ray is within `radius` of `centre`.
fn sphere_hit(ray: Ray, centre: Vec3, radius: f32) -> Option<f32> {
    let d2 = ray.direction.length_squared();
    if d2 == 0.0 {
        return None;
    }
    let m = ray.origin - centre;
    let b = m.dot(ray.direction) / d2;
    let c = (m.length_squared() - radius * radius) / d2;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    [-b - root, -b + root].into_iter().find(|t| *t >= 0.0)
}

#[cfg(test)]
mod tests;
