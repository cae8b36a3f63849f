//! World → [`RenderScene`]: the one seam between the game and the renderer.
//!
//! Extraction keeps its previous result and rebuilds a part (instances, lights,
//! materials) only when change detection says it changed, so a static scene of
//! 10,000 cubes costs one tick comparison per entity per frame.

use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemState;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

pub mod selection;
mod settings;

use super::lights::RenderLight;
use super::passes::tonemap::ToneCurve;
pub use super::shadows::ShadowSettings;
use crate::clouds::model::CloudParams;
use crate::game::{
    Camera, LightSwitch, Look, Material, MaterialDesc, MaterialId, Materials, Mesh,
    NotShadowCaster, Player, Settings, ShadowlessLight, Shape, Transform,
};

/// Per-instance data: the model matrix and the normal correction for its scale.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct InstanceRaw {
    /// Model matrix columns.
    pub model: [[f32; 4]; 4],
    /// `1 / scale²` per axis: for a TRS matrix M, `M · (n / s²)` is parallel to the
    /// inverse-transpose normal, without a per-instance matrix inverse.
    pub inv_scale_sq: [f32; 4],
}

impl InstanceRaw {
    /// Instance data for a transform; zero scale is clamped so normals stay finite.
    pub fn from_transform(t: &Transform) -> Self {
        let s = t.scale.abs().max(Vec3::splat(1e-12)) * t.scale.signum();
        Self {
            model: t.matrix().to_cols_array_2d(),
            inv_scale_sq: (Vec3::ONE / (s * s)).extend(0.0).to_array(),
        }
    }
}

/// What a material needs from a mesh: selects the pipeline and the vertex streams.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BatchKind {
    /// Positions and normals.
    Plain,
    /// Plus vertex colours.
    Colored,
    /// Plus UVs and tangents, for texture maps.
    Textured,
}

impl BatchKind {
    /// The kind a material asks for.
    pub fn of(material: Option<&MaterialDesc>) -> Self {
        match material {
            Some(m) if m.maps.any() => Self::Textured,
            Some(m) if m.vertex_colors => Self::Colored,
            _ => Self::Plain,
        }
    }
}

/// Instances of one mesh with one material: one draw call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Batch {
    /// The mesh.
    pub shape: Shape,
    /// The material.
    pub material: MaterialId,
    /// Which pipeline draws it, and so which vertex streams are uploaded.
    pub kind: BatchKind,
    /// First instance in [`RenderScene::instances`].
    pub first_instance: u32,
    /// Number of instances.
    pub count: u32,
    /// Whether its instances are drawn into shadow maps.
    pub casts_shadow: bool,
}

/// Where the scene is seen from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraView {
    /// Eye position, world space.
    pub position: Vec3,
    /// Unit view direction.
    pub forward: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Near plane, metres (the far plane is at infinity).
    pub near: f32,
}

impl Default for CameraView {
    fn default() -> Self {
        Self {
            position: Vec3::new(0.0, 1.7, 5.0),
            forward: Vec3::NEG_Z,
            fov_y: 70f32.to_radians(),
            near: 0.05,
        }
    }
}

/// What the bloom pass does this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BloomParams {
    /// Whether bloom runs at all (off: the HDR image is untouched).
    pub enabled: bool,
    /// Brightest-channel level where bloom starts.
    pub threshold: f32,
    /// Soft knee width as a fraction of the threshold.
    pub knee: f32,
    /// Weight of the blurred light added to the image.
    pub intensity: f32,
}

/// What the cloud pass does this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CloudFrame {
    /// Whether clouds are drawn.
    pub enabled: bool,
    /// Primary march steps.
    pub steps: u32,
    /// Steps towards the sun.
    pub light_steps: u32,
    /// Pixels per ray along each axis (1, 2 or 4).
    pub divisor: u32,
    /// Temporal accumulation: one ray per block per frame, the rest reprojected.
    pub temporal: bool,
    /// The layer, its light and the wind.
    pub params: CloudParams,
}

impl CloudFrame {
    /// Whether there are clouds to draw (and so to cast shadows): switched on, and a
    /// layer with a thickness, a range, coverage and density, all finite. The cloud
    /// pass and the cloud-shadow pass both ask, so one is never on without the other.
    pub fn has_clouds(&self) -> bool {
        let p = &self.params;
        let finite = [p.bottom, p.top, p.range, p.extinction, p.coverage]
            .iter()
            .all(|v| v.is_finite());
        self.enabled
            && finite
            && p.range > 0.0
            && p.top > p.bottom
            && p.coverage > 0.0
            && p.extinction > 0.0
    }
}

/// Everything the renderer needs for a frame, as plain data.
#[derive(Clone, Debug, Default)]
pub struct RenderScene {
    /// The view.
    pub camera: CameraView,
    /// Tone-mapping exposure.
    pub exposure: f32,
    /// The tone curve.
    pub tone_curve: ToneCurve,
    /// Dither before the 8-bit write.
    pub dither: bool,
    /// Depth is drawn before the lit pass, which then shades only visible surfaces.
    pub depth_prepass: bool,
    /// Each view draws only the instances whose box it meets.
    pub frustum_culling: bool,
    /// Bloom settings.
    pub bloom: BloomParams,
    /// Cloud settings.
    pub clouds: CloudFrame,
    /// Clouds darken the sun's light on the scene.
    pub cloud_shadows: bool,
    /// Index in `lights` of the sun (the first directional light), if any.
    pub sun_index: Option<u32>,
    /// Map toggles for the shader (bits: 1 normal, 2 specular, 4 parallax, 8 AO maps).
    pub toggles: u32,
    /// Whether the skybox is drawn.
    pub skybox: bool,
    /// Most parallax layers per pixel.
    pub parallax_steps: u32,
    /// Every light.
    pub lights: Vec<RenderLight>,
    /// Whether `lights` differ from the previous extract.
    pub lights_changed: bool,
    /// Pixels loop over their cluster's lights only (off: over every light).
    pub clustered: bool,
    /// Pixels show how many lights they loop over instead of their colour.
    pub light_debug: bool,
    /// Shadow maps: on or off, their size, reach, cascades and filter.
    pub shadows: ShadowSettings,
    /// Draw batches, sorted by (shape, material).
    pub batches: Vec<Batch>,
    /// Instance data, contiguous per batch.
    pub instances: Vec<InstanceRaw>,
    /// Whether `batches`/`instances` differ from the previous extract.
    pub instances_changed: bool,
    /// Materials by id.
    pub materials: Vec<MaterialDesc>,
    /// Whether `materials` differ from the previous extract.
    pub materials_changed: bool,
    /// The level editor's selection and light markers.
    pub selection: selection::SelectionFrame,
}

type DrawQuery<'w, 's> = Query<
    'w,
    's,
    (
        Ref<'static, Transform>,
        Ref<'static, Mesh>,
        Ref<'static, Material>,
        Option<Ref<'static, NotShadowCaster>>,
    ),
>;
/// Drawn entities whose transform, mesh, material or shadow marker changed: a filter
/// over change ticks, cheaper per entity than reading each component's `Ref`.
type ChangedDraws<'w, 's> = Query<
    'w,
    's,
    (),
    (
        With<Mesh>,
        With<Material>,
        Or<(
            Changed<Transform>,
            Changed<Mesh>,
            Changed<Material>,
            Changed<NotShadowCaster>,
        )>,
    ),
>;
type LightQuery<'w, 's> = Query<
    'w,
    's,
    (
        Ref<'static, crate::game::Light>,
        Ref<'static, Transform>,
        Option<Ref<'static, LightSwitch>>,
        Option<Ref<'static, ShadowlessLight>>,
    ),
>;
type CameraQuery<'w, 's> = Query<
    'w,
    's,
    (
        &'static Transform,
        &'static Look,
        &'static Player,
        &'static Camera,
    ),
>;
type ExtractParams = (
    DrawQuery<'static, 'static>,
    ChangedDraws<'static, 'static>,
    LightQuery<'static, 'static>,
    CameraQuery<'static, 'static>,
    RemovedComponents<'static, 'static, Mesh>,
    RemovedComponents<'static, 'static, Material>,
    RemovedComponents<'static, 'static, crate::game::Light>,
    RemovedComponents<'static, 'static, NotShadowCaster>,
    RemovedComponents<'static, 'static, ShadowlessLight>,
    Res<'static, Settings>,
    Res<'static, Materials>,
    Option<Res<'static, crate::game::Time>>,
);

/// Keeps change-detection state between frames and the last [`RenderScene`].
pub struct Extractor {
    state: SystemState<ExtractParams>,
    scene: RenderScene,
    draw_count: usize,
    light_count: usize,
    first: bool,
    keyed: Vec<(DrawKey, InstanceRaw)>,
    /// Direction to the sun and its colour, from the first directional light.
    sun: Option<(Vec3, Vec3)>,
    selection: selection::SelectionExtractor,
}

impl Extractor {
    /// Creates the extractor for `world`.
    pub fn new(world: &mut World) -> Self {
        Self {
            state: SystemState::new(world),
            scene: RenderScene::default(),
            draw_count: 0,
            light_count: 0,
            first: true,
            keyed: Vec::new(),
            sun: None,
            selection: selection::SelectionExtractor::new(world),
        }
    }

    /// The scene the last [`Extractor::extract`] made.
    pub fn scene(&self) -> &RenderScene {
        &self.scene
    }

    /// Reads the world into the scene; unchanged parts are reused, not rebuilt.
    pub fn extract(&mut self, world: &World) -> &RenderScene {
        let Ok((
            draws,
            changed_draws,
            lights,
            cameras,
            mut rm_mesh,
            mut rm_mat,
            mut rm_light,
            mut rm_caster,
            mut rm_shadowless,
            settings,
            materials,
            time,
        )) = self.state.get(world)
        else {
            // Missing resources: keep the last frame rather than draw a wrong one.
            return &self.scene;
        };
        let scene = &mut self.scene;
        apply_settings(scene, &settings);
        if let Some((t, look, player, camera)) = cameras.iter().next() {
            scene.camera = CameraView {
                position: t.translation + Vec3::Y * player.eye_height,
                forward: look.forward(),
                fov_y: settings.fov_degrees.to_radians(),
                near: camera.near,
            };
        }

        scene.materials_changed = self.first || materials.is_changed();
        if scene.materials_changed {
            scene.materials = materials.iter().map(|(_, m)| m.clone()).collect();
        }

        let removed_draws =
            rm_mesh.read().count() + rm_mat.read().count() + rm_caster.read().count() > 0;
        let draw_count = draws.iter().len();
        scene.instances_changed = self.first
            || removed_draws
            || draw_count != self.draw_count
            || !changed_draws.is_empty();
        if scene.instances_changed {
            self.draw_count = draw_count;
            self.keyed.clear();
            self.keyed.extend(draws.iter().map(|(t, m, mat, no)| {
                let key = (canonical(m.0), mat.0, no.is_none());
                (key, InstanceRaw::from_transform(&t))
            }));
            rebuild_batches(&mut self.keyed, &materials, scene);
        }

        let removed_lights = rm_light.read().count() + rm_shadowless.read().count() > 0;
        let light_count = lights.iter().len();
        scene.lights_changed = self.first
            || removed_lights
            || light_count != self.light_count
            || lights.iter().any(|(l, t, s, no)| {
                l.is_changed()
                    || t.is_changed()
                    || s.is_some_and(|s| s.is_changed())
                    || no.is_some_and(|n| n.is_changed())
            });
        if scene.lights_changed {
            self.light_count = light_count;
            scene.lights.clear();
            scene.lights.extend(lights.iter().map(|(l, t, s, no)| {
                let gain = s.map_or(1.0, |s| s.gain());
                let mut light = render_light(&l.scaled(gain), t.translation);
                light.shadows = no.is_none();
                light
            }));
            // The first directional light is the sun the clouds are lit by.
            scene.sun_index = lights
                .iter()
                .position(|(l, ..)| matches!(l.kind, crate::game::LightKind::Directional { .. }))
                .map(|i| i as u32);
            self.sun = lights.iter().find_map(|(l, _, s, _)| match l.kind {
                crate::game::LightKind::Directional { direction } => {
                    let gain = s.map_or(1.0, |s| s.gain());
                    Some((-direction, l.colors.diffuse * gain))
                }
                _ => None,
            });
        }
        let elapsed = time.map_or(0.0, |t| t.elapsed);
        scene.cloud_shadows = settings.cloud_shadows;
        scene.clouds = CloudFrame {
            enabled: settings.clouds,
            steps: settings.cloud_steps.clamp(1.0, 256.0) as u32,
            light_steps: settings.cloud_light_steps.clamp(0.0, 16.0) as u32,
            divisor: settings.cloud_resolution.divisor(),
            temporal: settings.cloud_resolution == crate::game::settings::CloudResolution::Temporal,
            params: crate::clouds::cloud_params(&settings, self.sun, elapsed),
        };
        self.selection.extract(world, &mut scene.selection);
        self.first = false;
        &self.scene
    }
}

use settings::apply_settings;
pub use settings::{render_light, shadow_settings, tone_curve};

/// What instances must share to be drawn together: mesh, material, and whether they
/// cast shadows.
type DrawKey = (Shape, MaterialId, bool);

fn rebuild_batches(
    keyed: &mut [(DrawKey, InstanceRaw)],
    materials: &Materials,
    scene: &mut RenderScene,
) {
    // Sort by a packed integer key so equal (mesh, material) pairs are contiguous;
    // pdqsort is deterministic, so frames stay reproducible.
    keyed.sort_unstable_by_key(|(key, _)| sort_key(*key));
    scene.batches.clear();
    scene.instances.clear();
    for (i, ((shape, material, casts), instance)) in keyed.iter().enumerate() {
        scene.instances.push(*instance);
        match scene.batches.last_mut() {
            Some(b) if (b.shape, b.material, b.casts_shadow) == (*shape, *material, *casts) => {
                b.count += 1
            }
            _ => scene.batches.push(Batch {
                shape: *shape,
                material: *material,
                kind: BatchKind::of(materials.get(*material)),
                first_instance: i as u32,
                count: 1,
                casts_shadow: *casts,
            }),
        }
    }
}

/// Sphere levels above the maximum build the same mesh: give them one cache key.
fn canonical(shape: Shape) -> Shape {
    match shape {
        Shape::Sphere { subdivisions } => Shape::Sphere {
            subdivisions: subdivisions.min(crate::mesh::MAX_SPHERE_SUBDIVISIONS),
        },
        other => other,
    }
}

fn sort_key((shape, material, casts): DrawKey) -> u64 {
    let (kind, level) = match shape {
        Shape::Triangle => (0u64, 0u64),
        Shape::Rectangle => (1, 0),
        Shape::Cube => (2, 0),
        Shape::Diamond => (3, 0),
        Shape::Sphere { subdivisions } => (4, subdivisions as u64),
    };
    (kind << 56) | (level << 32) | (u64::from(casts) << 31) | u64::from(material.0 & 0x7fff_ffff)
}

/// The view-projection matrix for `camera` at `aspect` (width / height): reversed-Z
/// with an infinite far plane, so depth precision is best far away.
pub fn view_projection(camera: &CameraView, aspect: f32) -> glam::Mat4 {
    let (forward, _, up) = view_basis(camera);
    let view = glam::Mat4::look_to_rh(camera.position, forward, up);
    let aspect = sane_aspect(aspect);
    let proj = glam::Mat4::perspective_infinite_reverse_rh(camera.fov_y, aspect, camera.near);
    proj * view
}

/// `aspect` if it is a positive number, else 1.
pub fn sane_aspect(aspect: f32) -> f32 {
    if aspect.is_finite() && aspect > 0.0 {
        aspect
    } else {
        1.0
    }
}

/// The camera's unit forward, right and up vectors, as [`view_projection`] uses them.
pub fn view_basis(camera: &CameraView) -> (Vec3, Vec3, Vec3) {
    let forward = camera.forward.normalize_or(Vec3::NEG_Z);
    // Looking straight up/down would make `look_to` degenerate; pick another up.
    let up = if forward.y.abs() > 0.9999 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    let right = forward.cross(up).normalize();
    (forward, right, right.cross(forward))
}

#[cfg(test)]
mod tests;
