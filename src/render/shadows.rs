//! Where the shadow maps look from: the sun's cascades fitted to the view and
//! texel-snapped, the spot lights' perspective frusta, and the uniform the scene pass
//! samples them with. Plain math on render data, tested without a GPU; the pass that
//! renders the maps is `passes::shadows`.
//!
//! A cascade covers a slice of the view frustum with the slice's bounding sphere, so its
//! size does not change when the camera turns, and its centre moves in whole texels of
//! the light's view, so a texel covers the same patch of the world from frame to frame
//! and shadow edges do not swim when the camera moves.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};

use super::culling::Frustum;
use super::extract::{CameraView, view_basis, view_projection};
use super::lights::{RenderLight, RenderLightKind, ShaderOrder};

/// Most cascades of the sun's shadow.
pub const MAX_CASCADES: usize = 4;
/// Most spot lights with a shadow map at once (the nearest to the camera).
pub const MAX_SPOT_SHADOWS: usize = 4;
/// How far beyond a cascade's sphere, towards the sun, casters are still drawn, metres:
/// a tall object outside the view still shadows what is in it.
pub const CASTER_MARGIN: f32 = 100.0;
/// Share of the cascade distance between the logarithmic split (even texel density per
/// depth) and the uniform one (Zhang et al., "parallel-split shadow maps").
const SPLIT_LAMBDA: f32 = 0.6;
/// Where the first cascade starts, metres: splits from the camera's 5 cm near plane
/// would spend the first cascade on the player's nose.
const SPLIT_NEAR: f32 = 0.5;
/// The sun's shadow fades out over this last share of the shadow distance.
const FADE_SHARE: f32 = 0.1;

/// The shadow settings one frame uses, clamped to what the renderer supports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowSettings {
    /// Shadows are rendered and sampled.
    pub enabled: bool,
    /// Texels along each side of every map.
    pub resolution: u32,
    /// How far from the camera the sun's cascades reach, metres.
    pub distance: f32,
    /// Cascades of the sun's shadow, 1..=4.
    pub cascades: u32,
    /// Lookups along each side of the filter grid (1..=4): `grid²` comparison taps.
    pub pcf_grid: u32,
    /// The scene pass shows visibility, cascade and facing instead of colour.
    pub debug: bool,
}

/// One cascade: the light's view-projection over a slice of the camera's frustum.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cascade {
    /// World → clip (x, y in −1..1, depth 0..1) of the sun's orthographic view.
    pub view_proj: Mat4,
    /// View depth where the slice ends, metres.
    pub far: f32,
    /// World size of one texel, metres.
    pub texel: f32,
    /// Radius of the slice's bounding sphere, metres.
    pub radius: f32,
}

/// The view depths where cascades end: a blend of the logarithmic and the uniform
/// split between [`SPLIT_NEAR`] and `distance`.
pub fn cascade_splits(distance: f32, count: u32) -> Vec<f32> {
    let count = count.clamp(1, MAX_CASCADES as u32);
    let near = SPLIT_NEAR.min(distance * 0.5);
    (1..=count)
        .map(|i| {
            let t = i as f32 / count as f32;
            let log = near * (distance / near).powf(t);
            let uniform = near + (distance - near) * t;
            SPLIT_LAMBDA * log + (1.0 - SPLIT_LAMBDA) * uniform
        })
        .collect()
}

/// The smallest sphere around the frustum slice between view depths `a` and `b`, as
/// (distance of its centre along the view direction, radius). `k` is the slope of the
/// frustum's corner rays: half-diagonal of the slice at depth d is `k · d`.
fn slice_sphere(a: f32, b: f32, k: f32) -> (f32, f32) {
    let k2 = k * k;
    // Equidistant from the near and the far corners…
    let centre = 0.5 * (a + b) * (1.0 + k2);
    if centre >= b {
        // …unless that lies beyond the far plane: then the far corners' circle is enough.
        return (b, k * b);
    }
    let radius = ((b - centre).powi(2) + k2 * b * b).sqrt();
    (centre, radius)
}

/// A view matrix looking along `direction` (unit) from the origin, with an up vector
/// that never lines up with it.
fn light_view(direction: Vec3) -> Mat4 {
    let up = if direction.y.abs() > 0.99 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    Mat4::look_to_rh(Vec3::ZERO, direction, up)
}

/// The sun's cascades for `camera` at `aspect`: each slice's bounding sphere, seen along
/// `sun_travel` (the direction sunlight travels), centred on a whole texel.
pub fn fit_cascades(
    camera: &CameraView,
    aspect: f32,
    sun_travel: Vec3,
    settings: &ShadowSettings,
) -> Vec<Cascade> {
    let direction = sun_travel.normalize_or(Vec3::NEG_Y);
    let view = light_view(direction);
    let forward = camera.forward.normalize_or(Vec3::NEG_Z);
    let aspect = super::extract::sane_aspect(aspect);
    let tan = (camera.fov_y.clamp(0.01, 3.1) * 0.5).tan();
    let k = tan * (1.0 + aspect * aspect).sqrt();
    let res = settings.resolution.max(1) as f32;
    let mut start = 0.0;
    cascade_splits(settings.distance, settings.cascades)
        .into_iter()
        .map(|far| {
            let (along, radius) = slice_sphere(start, far, k);
            start = far;
            let texel = 2.0 * radius / res;
            let centre = view.transform_point3(camera.position + forward * along);
            // Whole texels: the world → texel mapping only ever shifts by integers.
            let snapped = (centre / texel).round() * texel;
            let (x, y, depth) = (snapped.x, snapped.y, -centre.z);
            let near = depth - radius - CASTER_MARGIN;
            let proj = Mat4::orthographic_rh(
                x - radius,
                x + radius,
                y - radius,
                y + radius,
                near,
                depth + radius,
            );
            Cascade {
                view_proj: proj * view,
                far,
                texel,
                radius,
            }
        })
        .collect()
}

/// A spot light's shadow frustum: a square perspective view along its cone, a little
/// wider than the outer angle, out to its range. `None` for other lights and
/// unbounded ones.
pub fn spot_view_proj(light: &RenderLight) -> Option<(Mat4, f32)> {
    let RenderLightKind::Spot { cos_outer, .. } = light.kind else {
        return None;
    };
    if !has_spot_frustum(light) {
        return None;
    }
    let half = cos_outer.clamp(-1.0, 1.0).acos() * 1.05 + 0.01;
    let fov = (2.0 * half).clamp(0.02, 170f32.to_radians());
    // Close enough for a lamp on a table, far enough to keep depth precision.
    let near = (light.range * 0.002).clamp(0.02, 0.2);
    let direction = light.direction.normalize_or(Vec3::NEG_Y);
    let view = light_view(direction) * Mat4::from_translation(-light.position);
    let proj = Mat4::perspective_rh(fov, 1.0, near, light.range);
    Some((proj * view, (fov * 0.5).tan()))
}

/// Whether [`spot_view_proj`] gives `light` a frustum (a spot light with a finite,
/// positive range), without building it.
fn has_spot_frustum(light: &RenderLight) -> bool {
    matches!(light.kind, RenderLightKind::Spot { .. })
        && light.range.is_finite()
        && light.range > 0.0
}

/// Whether `light` may get a spot map: shadows on and a frustum.
fn wants_spot_map(light: &RenderLight) -> bool {
    light.shadows && has_spot_frustum(light)
}

/// Whether a frame with `settings` and `lights` has any spot map: then
/// [`ShadowFrame::plan`] maps at least one (the nearest of these lights). Called every
/// frame, so it builds no frustum.
pub fn any_spot_maps(settings: &ShadowSettings, lights: &[RenderLight]) -> bool {
    settings.enabled && lights.iter().any(wants_spot_map)
}

/// Up to [`MAX_SPOT_SHADOWS`] spot lights that get a map this frame, by index in
/// `lights`: those with shadows on whose reach is nearest the camera (ties by index).
pub fn choose_spots(lights: &[RenderLight], camera: Vec3) -> Vec<u32> {
    let mut spots: Vec<(f32, u32)> = lights
        .iter()
        .enumerate()
        .filter(|(_, l)| wants_spot_map(l))
        .map(|(i, l)| {
            (
                ((l.position - camera).length() - l.range).max(0.0),
                i as u32,
            )
        })
        .collect();
    spots.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    spots.truncate(MAX_SPOT_SHADOWS);
    spots.into_iter().map(|(_, i)| i).collect()
}

/// What the scene pass reads to sample the maps (std140, 608 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct ShadowUniform {
    /// World → clip per cascade.
    pub cascades: [[[f32; 4]; 4]; MAX_CASCADES],
    /// World → clip per spot map.
    pub spots: [[[f32; 4]; 4]; MAX_SPOT_SHADOWS],
    /// View depth where each cascade ends.
    pub splits: [f32; 4],
    /// World size of a texel per cascade.
    pub texels: [f32; 4],
    /// Per spot map: tan of half its field of view (texel size at 1 m is
    /// `2 · tan / resolution`).
    pub spot_tans: [f32; 4],
    /// Per spot map: the light's slot in the shader's light array (`u32::MAX`: none).
    pub spot_slots: [u32; 4],
    /// x: 1 / resolution, y: filter grid side, z: depth where the sun's shadow starts
    /// to fade, w: depth where it is gone.
    pub params: [f32; 4],
    /// x: cascades (0: no sun shadow), y: the sun's slot, z: spot maps (the debug
    /// view is a pipeline constant, see `MeshVariant`).
    pub counts: [u32; 4],
}

impl ShadowUniform {
    /// No shadows: every light reaches everything.
    pub fn none() -> Self {
        let mut u = Self::zeroed();
        u.spot_slots = [u32::MAX; 4];
        u.counts[1] = u32::MAX;
        u
    }
}

/// Everything one frame's shadows need: the views to render (cascades, then spots) and
/// the uniform to sample them with.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowFrame {
    /// World → clip of each map layer, cascades first.
    pub layers: Vec<Mat4>,
    /// How many of `layers` are the sun's cascades.
    pub cascades: usize,
    /// Per layer, what a caster's box must meet to be drawn into it: a spot map's
    /// frustum; a cascade's, cut by [`receiver_planes`].
    pub volumes: Vec<Frustum>,
    /// The scene pass's uniform.
    pub uniform: ShadowUniform,
}

impl ShadowFrame {
    /// Plans the frame: the sun (the first directional light with shadows on, index
    /// `sun`) gets cascades, the nearest shadowed spot lights a map each. `order` maps
    /// light indices to the shader's slots.
    pub fn plan(
        settings: &ShadowSettings,
        camera: &CameraView,
        aspect: f32,
        (lights, sun, order): (&[RenderLight], Option<u32>, &ShaderOrder),
    ) -> Self {
        let mut frame = Self {
            layers: Vec::new(),
            cascades: 0,
            volumes: Vec::new(),
            uniform: ShadowUniform::none(),
        };
        if !settings.enabled {
            return frame;
        }
        let u = &mut frame.uniform;
        u.params = [
            1.0 / settings.resolution.max(1) as f32,
            settings.pcf_grid as f32,
            settings.distance * (1.0 - FADE_SHARE),
            settings.distance,
        ];
        let sun = sun
            .and_then(|i| lights.get(i as usize).map(|l| (i, l)))
            .filter(|(_, l)| l.shadows && l.kind == RenderLightKind::Directional);
        if let Some((slot, light)) = sun.and_then(|(i, l)| order.slot_of(i).map(|s| (s, l))) {
            let cascades = fit_cascades(camera, aspect, light.direction, settings);
            let eye = Frustum::from_clip(view_projection(camera, aspect));
            let mut start = 0.0;
            for (c, cascade) in cascades.iter().enumerate() {
                u.cascades[c] = cascade.view_proj.to_cols_array_2d();
                u.splits[c] = cascade.far;
                u.texels[c] = cascade.texel;
                frame.layers.push(cascade.view_proj);
                let read = Slice {
                    depths: (start, cascade.far),
                    margin: read_margin(cascade.texel, settings.pcf_grid),
                };
                let receivers = receiver_planes(&eye, camera, read, light.direction);
                frame
                    .volumes
                    .push(Frustum::from_clip(cascade.view_proj).and(receivers));
                start = cascade.far;
            }
            frame.cascades = cascades.len();
            u.counts[0] = cascades.len() as u32;
            u.counts[1] = slot;
        }
        for index in choose_spots(lights, camera.position) {
            let (Some(slot), Some((view_proj, tan))) = (
                order.slot_of(index),
                spot_view_proj(&lights[index as usize]),
            ) else {
                continue;
            };
            let n = frame.layers.len() - frame.cascades;
            u.spots[n] = view_proj.to_cols_array_2d();
            u.spot_tans[n] = tan;
            u.spot_slots[n] = slot;
            frame.layers.push(view_proj);
            // A spot map is kept while its light and casters hold, wherever the camera
            // looks: its casters are culled to its own frustum alone.
            frame.volumes.push(Frustum::from_clip(view_proj));
            u.counts[2] = (n + 1) as u32;
        }
        frame
    }
}

/// The part of the view that reads one cascade: view depths and how far beyond them,
/// metres, a pixel's lookups reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slice {
    /// View depths from and to.
    pub depths: (f32, f32),
    /// Widening on every side, metres.
    pub margin: f32,
}

/// How far from a pixel, metres, its lookups into a cascade of `texel` reach: the
/// normal offset (`grid/2 + 1` texels), the filter grid (`(grid − 1)/2`) and the
/// sampler's bilinear footprint (1), doubled to cover a diagonal and rounding.
pub fn read_margin(texel: f32, pcf_grid: u32) -> f32 {
    2.0 * (pcf_grid as f32 + 2.0) * texel
}

/// The planes a caster must meet to shadow any pixel that reads a cascade: the eye's
/// frustum (`eye`, from `camera`) between the slice's view depths, widened by its
/// margin, keeping only the planes sunlight travelling along `travel` does not cross
/// from outside in. A box outside one of those stays outside all along its shadow;
/// outside another one, its shadow may still fall into the view (a tower behind the
/// camera in a low sun), so those cull nothing.
pub fn receiver_planes(
    eye: &Frustum,
    camera: &CameraView,
    slice: Slice,
    travel: Vec3,
) -> Vec<Vec4> {
    let (forward, ..) = view_basis(camera);
    let (a, b) = slice.depths;
    let at = forward.dot(camera.position);
    // depth = forward · (p − eye) ≥ a − margin, and ≤ b + margin (`forward` is unit,
    // as the eye's planes are, so the margin is metres on every plane).
    let depths = [forward.extend(-at - a), (-forward).extend(at + b)];
    eye.planes()
        .iter()
        .copied()
        .chain(depths)
        .filter(|p| p.truncate().dot(travel) <= 0.0)
        .map(|p| p + Vec4::W * slice.margin)
        .collect()
}

/// Where `p` lands in the map of `view_proj`, in texels (x right, y down) and depth.
pub fn texel_of(view_proj: &Mat4, p: Vec3, resolution: u32) -> Vec3 {
    let clip = *view_proj * p.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let res = resolution as f32;
    Vec3::new((ndc.x * 0.5 + 0.5) * res, (0.5 - ndc.y * 0.5) * res, ndc.z)
}

#[cfg(test)]
mod tests;
