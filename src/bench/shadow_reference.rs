//! The ground truth for shadows: a ray from a surface point towards the light, tested in
//! f64 against the triangles of every shadow caster (the meshes the GPU draws, built by
//! `crate::mesh`). The shadow tests and `vidda bench shadows` measure the maps with it.

use glam::{DMat4, DVec3, DVec4};

use crate::render::extract::{CameraView, view_projection};
use crate::scene::SceneDesc;

mod classes;
pub use classes::{Classes, Tally, classify};

/// One caster: its world → local transform, local bounds and local triangles.
struct Occluder {
    to_local: DMat4,
    lo: DVec3,
    hi: DVec3,
    triangles: Vec<[DVec3; 3]>,
}

/// Every shadow caster of a scene, for ray tests.
pub struct Occluders {
    items: Vec<Occluder>,
}

impl Occluders {
    /// The drawn entities of `scene` that cast shadows.
    pub fn of(scene: &SceneDesc) -> Self {
        let items = scene
            .entities
            .iter()
            .filter(|e| e.casts_shadow && e.material.is_some())
            .filter_map(|e| {
                let mesh = e.shape?.build();
                let at = |i: u32| DVec3::from(mesh.positions[i as usize].map(f64::from));
                let triangles: Vec<[DVec3; 3]> = mesh
                    .indices
                    .chunks_exact(3)
                    .map(|t| [at(t[0]), at(t[1]), at(t[2])])
                    .collect();
                let (lo, hi) = mesh.bounds();
                let to_local = e.transform.matrix().as_dmat4().inverse();
                to_local.is_finite().then_some(Occluder {
                    to_local,
                    lo: lo.as_dvec3() - 1e-9,
                    hi: hi.as_dvec3() + 1e-9,
                    triangles,
                })
            })
            .collect();
        Self { items }
    }

    /// Whether the ray `origin + t · direction`, `0 < t < max_t`, hits a caster.
    pub fn blocked(&self, origin: DVec3, direction: DVec3, max_t: f64) -> bool {
        self.items.iter().any(|o| {
            // An affine map keeps the ray parameter: t is the same in local space.
            let p = o.to_local.transform_point3(origin);
            let d = o.to_local.transform_vector3(direction);
            ray_hits_box(p, d, (o.lo, o.hi), max_t)
                && o.triangles
                    .iter()
                    .any(|t| ray_hits_triangle(p, d, t, max_t))
        })
    }
}

/// Slab test: whether the ray meets the box for some `0 ≤ t ≤ max_t`.
fn ray_hits_box(p: DVec3, d: DVec3, (lo, hi): (DVec3, DVec3), max_t: f64) -> bool {
    let inv = d.recip();
    let (a, b) = ((lo - p) * inv, (hi - p) * inv);
    // A zero component gives ±inf, or NaN on the slab's plane: NaN compares false in
    // max/min below, which keeps the other axes' bounds.
    let near = a.min(b).max_element().max(0.0);
    let far = a.max(b).min_element().min(max_t);
    near <= far
}

/// Möller–Trumbore: whether the ray meets the triangle for some `1e-9 < t < max_t`
/// (both faces).
fn ray_hits_triangle(p: DVec3, d: DVec3, [a, b, c]: &[DVec3; 3], max_t: f64) -> bool {
    let (e1, e2) = (*b - *a, *c - *a);
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det.abs() < 1e-300 {
        return false;
    }
    let inv = 1.0 / det;
    let s = p - *a;
    let u = s.dot(h) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = e2.dot(q) * inv;
    t > 1e-9 && t < max_t
}

/// The world point each pixel's depth says it shows (`None`: sky, depth 0), from a
/// reversed-Z depth buffer of `size` rendered from `camera`; row-major.
pub fn surface_points(
    depth: &[f32],
    camera: &CameraView,
    (w, h): (u32, u32),
) -> Vec<Option<DVec3>> {
    let inverse = view_projection(camera, w as f32 / h as f32)
        .as_dmat4()
        .inverse();
    depth
        .iter()
        .enumerate()
        .map(|(i, &z)| {
            if z <= 0.0 {
                return None;
            }
            let (x, y) = ((i as u32 % w) as f64, (i as u32 / w) as f64);
            let ndc = DVec4::new(
                (x + 0.5) / f64::from(w) * 2.0 - 1.0,
                1.0 - (y + 0.5) / f64::from(h) * 2.0,
                f64::from(z),
                1.0,
            );
            let p = inverse * ndc;
            Some(p.truncate() / p.w)
        })
        .collect()
}

/// Wrongly shadowed pixels, near and far, as counts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadowMistakes {
    /// Pixels counted nearer than the split.
    pub near: usize,
    /// Of those, pixels whose map visibility is on the wrong side of ½.
    pub near_wrong: usize,
    /// Pixels counted at or beyond the split.
    pub far: usize,
    /// Of those, wrong.
    pub far_wrong: usize,
}

impl ShadowMistakes {
    /// Share of near pixels wrong, %.
    pub fn near_percent(&self) -> f64 {
        100.0 * self.near_wrong as f64 / self.near.max(1) as f64
    }

    /// Share of far pixels wrong, %.
    pub fn far_percent(&self) -> f64 {
        100.0 * self.far_wrong as f64 / self.far.max(1) as f64
    }

    /// Share of all pixels wrong, %.
    pub fn percent(&self) -> f64 {
        100.0 * (self.near_wrong + self.far_wrong) as f64 / (self.near + self.far).max(1) as f64
    }
}

/// What a frame of the shadow debug view (`shadow_debug`: red the sun's visibility,
/// blue the face's n·l) showed, with its depth buffer and camera.
pub struct DebugFrame<'a> {
    /// The HDR target, row-major.
    pub hdr: &'a [[f32; 3]],
    /// The depth buffer, row-major.
    pub depth: &'a [f32],
    /// The camera it was drawn from.
    pub camera: &'a CameraView,
    /// Its size.
    pub size: (u32, u32),
}

/// One sample pixel: the map's visibility of a light there (0..1) and whether the ray
/// test reaches that light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Column.
    pub x: u32,
    /// Row.
    pub y: u32,
    /// The map's visibility.
    pub visibility: f64,
    /// The ray from the surface reaches the light.
    pub lit: bool,
}

impl Sample {
    /// The map says the other side of ½ from the ray test.
    pub fn wrong(&self) -> bool {
        (self.visibility - f64::from(u8::from(self.lit))).abs() > 0.5
    }
}

/// The debug view's sun visibility against the ray test at the pixels `sample` picks:
/// every pixel showing a surface turned to the sun (n·l > `0.05`) within `reach`
/// metres of view depth, each with its view depth. `to_sun` is unit.
pub fn sun_samples(
    frame: &DebugFrame<'_>,
    occluders: &Occluders,
    to_sun: DVec3,
    reach: f64,
    sample: impl Fn(u32, u32) -> bool,
) -> Vec<(Sample, f64)> {
    let points = surface_points(frame.depth, frame.camera, frame.size);
    let eye = frame.camera.position.as_dvec3();
    let forward = frame.camera.forward.as_dvec3().normalize_or_zero();
    let mut out = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let (x, y) = (i as u32 % frame.size.0, i as u32 / frame.size.0);
        let (Some(p), [lit, _, facing]) = (p, frame.hdr[i]) else {
            continue;
        };
        let depth = (*p - eye).dot(forward);
        if facing <= 0.05 || depth >= reach || !sample(x, y) {
            continue;
        }
        // Off the surface by a hair (depth is interpolated in f32) towards the sun.
        let start = *p + to_sun * (1e-4 + 2e-6 * depth);
        let sample = Sample {
            x,
            y,
            visibility: f64::from(lit),
            lit: !occluders.blocked(start, to_sun, f64::INFINITY),
        };
        out.push((sample, depth));
    }
    out
}

/// Compares the map's visibility with the ray test at the pixels `sample` picks (see
/// [`sun_samples`]), split into near and far at `split` metres.
pub fn count_mistakes(
    frame: &DebugFrame<'_>,
    occluders: &Occluders,
    to_sun: DVec3,
    (split, reach): (f64, f64),
    sample: impl Fn(u32, u32) -> bool,
) -> ShadowMistakes {
    let mut out = ShadowMistakes::default();
    for (s, depth) in sun_samples(frame, occluders, to_sun, reach, sample) {
        let wrong = usize::from(s.wrong());
        if depth < split {
            out.near += 1;
            out.near_wrong += wrong;
        } else {
            out.far += 1;
            out.far_wrong += wrong;
        }
    }
    out
}

/// Three frames of one view with one spot light as the only light: `shadowed` with its
/// map, `open` with shadows off, `dark` without the light (what else the frame emits).
/// The spot has no ambient term, so where it shines the map's visibility is
/// (shadowed − dark) / (open − dark). HDR targets and depth buffer row-major.
pub struct SpotFrames<'a> {
    /// With the spot's map.
    pub shadowed: &'a [[f32; 3]],
    /// With shadows off.
    pub open: &'a [[f32; 3]],
    /// Without the spot light.
    pub dark: &'a [[f32; 3]],
    /// The depth buffer (the same in all three).
    pub depth: &'a [f32],
    /// The camera (the same in all three).
    pub camera: &'a CameraView,
    /// Their size.
    pub size: (u32, u32),
}

/// Light below this share of the brightest pixel's spot light is left out: at the cone's
/// and the range's fade the ratio of two half floats says nothing.
pub const SPOT_FLOOR: f64 = 0.02;

fn luminance(c: [f32; 3]) -> f64 {
    0.2126 * f64::from(c[0]) + 0.7152 * f64::from(c[1]) + 0.0722 * f64::from(c[2])
}

/// The spot map's visibility against the ray test towards the light at `light`, at the
/// pixels `sample` picks where the spot adds at least [`SPOT_FLOOR`] of its brightest.
pub fn spot_samples(
    frames: &SpotFrames<'_>,
    occluders: &Occluders,
    light: DVec3,
    sample: impl Fn(u32, u32) -> bool,
) -> Vec<Sample> {
    let points = surface_points(frames.depth, frames.camera, frames.size);
    let eye = frames.camera.position.as_dvec3();
    let added = |i: usize, of: &[[f32; 3]]| luminance(of[i]) - luminance(frames.dark[i]);
    let brightest = (0..points.len())
        .filter(|&i| points[i].is_some())
        .map(|i| added(i, frames.open))
        .fold(0.0, f64::max);
    let mut out = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let (x, y) = (i as u32 % frames.size.0, i as u32 / frames.size.0);
        let Some(p) = p else { continue };
        let open = added(i, frames.open);
        if open < SPOT_FLOOR * brightest || brightest <= 0.0 || !sample(x, y) {
            continue;
        }
        let (to_light, distance) = ((light - *p).normalize(), (light - *p).length());
        let lift = 1e-4 + 2e-6 * (*p - eye).length();
        let blocked = occluders.blocked(*p + to_light * lift, to_light, distance - lift);
        out.push(Sample {
            x,
            y,
            visibility: added(i, frames.shadowed) / open,
            lit: !blocked,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::Shape;
    use crate::scene::EntityDesc;
    use glam::Vec3;

    fn cube(at: Vec3, size: Vec3) -> EntityDesc {
        EntityDesc::mesh(Shape::Cube, 0, at, size)
    }

    #[test]
    fn rays_meet_the_casters_they_cross_and_no_others() {
        let mut scene = crate::scene::default_scene();
        scene.entities = vec![cube(Vec3::new(0.0, 1.0, 0.0), Vec3::new(2.0, 2.0, 2.0))];
        let mut hidden = cube(Vec3::new(10.0, 1.0, 0.0), Vec3::ONE);
        hidden.casts_shadow = false;
        scene.entities.push(hidden);
        let o = Occluders::of(&scene);
        let up = DVec3::Y;
        assert!(o.blocked(DVec3::new(0.5, -1.0, 0.5), up, f64::INFINITY));
        assert!(!o.blocked(DVec3::new(1.01, -1.0, 0.0), up, f64::INFINITY));
        assert!(
            !o.blocked(DVec3::new(0.0, -1.0, 0.0), up, 0.5),
            "stops at max_t"
        );
        assert!(
            !o.blocked(DVec3::new(10.0, -1.0, 0.0), up, f64::INFINITY),
            "no caster"
        );
        // Grazing the top face along an axis (zero direction components).
        assert!(!o.blocked(DVec3::new(-5.0, 2.001, 0.0), DVec3::X, f64::INFINITY));
        assert!(o.blocked(DVec3::new(-5.0, 1.999, 0.0), DVec3::X, f64::INFINITY));
        // Degenerate directions hit nothing and do not panic.
        assert!(!o.blocked(DVec3::new(5.0, 5.0, 5.0), DVec3::ZERO, f64::INFINITY));
        assert!(!o.blocked(DVec3::new(5.0, 5.0, 5.0), DVec3::NAN, f64::INFINITY));
    }

    #[test]
    fn a_spot_samples_where_it_shines_and_reads_the_ratio() {
        // Three pixels 10 m away, metres apart: the light 5 m above the first, a box
        // between the second and the light; the third gets none of the spot's light.
        let camera = CameraView::default();
        let size = (3, 1);
        // Reversed-Z: depth = near / distance.
        let depth = [camera.near / 10.0; 3];
        let p: Vec<DVec3> = surface_points(&depth, &camera, size)
            .into_iter()
            .map(|p| p.expect("a surface"))
            .collect();
        let light = p[0] + DVec3::Y * 5.0;
        let mut scene = crate::scene::default_scene();
        let mid = (p[1] + light) * 0.5;
        scene.entities = vec![cube(mid.as_vec3(), Vec3::splat(0.2))];
        let o = Occluders::of(&scene);
        let open = [[1.0; 3], [1.0; 3], [0.0; 3]];
        let shadowed = [[1.0; 3], [0.0; 3], [0.0; 3]];
        let dark = [[0.0; 3]; 3];
        let frames = SpotFrames {
            shadowed: &shadowed,
            open: &open,
            dark: &dark,
            depth: &depth,
            camera: &camera,
            size,
        };
        let s = spot_samples(&frames, &o, light, |_, _| true);
        assert_eq!(s.len(), 2, "the unlit pixel is left out: {s:?}");
        assert!(s[0].lit && s[0].visibility == 1.0 && !s[0].wrong(), "{s:?}");
        assert!(
            !s[1].lit && s[1].visibility == 0.0 && !s[1].wrong(),
            "{s:?}"
        );
    }
}
