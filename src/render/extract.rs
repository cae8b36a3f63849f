//! World → [`RenderScene`]: the one seam between the game and the renderer.
//!
//! Extraction keeps its previous result and rebuilds a part (instances, lights,
//! materials) only when change detection says it changed, so a static scene of
//! 10,000 cubes costs one tick comparison per entity per frame.

use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemState;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::lights::{RenderLight, RenderLightKind, derived_range};
pub use super::shadows::ShadowSettings;
use crate::clouds::model::CloudParams;
use crate::game::settings::Tonemapper;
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
    /// Frames drawn so far (varies the march's jitter).
    pub frame: u32,
}

/// Everything the renderer needs for a frame, as plain data.
#[derive(Clone, Debug, Default)]
pub struct RenderScene {
    /// The view.
    pub camera: CameraView,
    /// Tone-mapping exposure.
    pub exposure: f32,
    /// The tone curve.
    pub tonemapper: Tonemapper,
    /// Dither before the 8-bit write.
    pub dither: bool,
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
        }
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
            frame: scene.clouds.frame.wrapping_add(1),
        };
        self.first = false;
        &self.scene
    }
}

/// Copies the render settings: exposure, tone curve, bloom, sky, map toggles and
/// parallax steps.
fn apply_settings(scene: &mut RenderScene, settings: &Settings) {
    scene.exposure = settings.exposure;
    scene.tonemapper = settings.tonemapper;
    scene.dither = settings.dither;
    scene.bloom = BloomParams {
        enabled: settings.bloom,
        threshold: settings.bloom_threshold,
        knee: settings.bloom_knee,
        intensity: settings.bloom_intensity,
    };
    scene.skybox = settings.skybox;
    scene.clustered = settings.light_culling == crate::game::settings::LightCulling::Clustered;
    scene.light_debug = settings.light_debug;
    scene.shadows = ShadowSettings::from_settings(settings);
    scene.parallax_steps = settings.parallax_steps.clamp(1.0, 256.0) as u32;
    let toggles = [
        settings.normal_maps,
        settings.specular_maps,
        settings.parallax,
        settings.ao_maps,
    ];
    scene.toggles = toggles
        .iter()
        .enumerate()
        .map(|(i, on)| (*on as u32) << i)
        .sum();
}

/// The render form of a game light at `position`: the renderer only ever sees this.
/// A zero direction falls back to straight down; a light without a range gets the
/// one its fall-off and colours give (`lights::derived_range`).
pub fn render_light(light: &crate::game::Light, position: Vec3) -> RenderLight {
    use crate::game::LightKind;
    let no_att = crate::game::Attenuation {
        constant: 1.0,
        linear: 0.0,
        quadratic: 0.0,
    };
    let (kind, direction, att, range) = match light.kind {
        LightKind::Directional { direction } => {
            (RenderLightKind::Directional, direction, no_att, None)
        }
        LightKind::Point { attenuation, range } => {
            (RenderLightKind::Point, Vec3::NEG_Y, attenuation, range)
        }
        LightKind::Spot {
            direction,
            attenuation,
            inner_angle,
            outer_angle,
            range,
        } => (
            RenderLightKind::Spot {
                cos_inner: inner_angle.cos(),
                cos_outer: outer_angle.cos(),
            },
            direction,
            attenuation,
            range,
        ),
    };
    let c = &light.colors;
    let mut out = RenderLight {
        kind,
        position,
        direction: direction.normalize_or(Vec3::NEG_Y),
        ambient: c.ambient,
        diffuse: c.diffuse,
        specular: c.specular,
        attenuation: Vec3::new(att.constant, att.linear, att.quadratic),
        range: f32::INFINITY,
        shadows: true,
    };
    if kind != RenderLightKind::Directional {
        out.range = range.unwrap_or_else(|| derived_range(out.attenuation, out.brightness()));
    }
    out
}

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
mod tests {
    use super::*;
    use crate::game::Game;
    use crate::scene::{default_scene, spawn_scene};

    fn game() -> Game {
        let mut game = Game::new(Settings::default());
        spawn_scene(&mut game.world, &default_scene()).expect("default scene");
        game.frame(1.0 / 60.0);
        game
    }

    #[test]
    fn shadow_markers_split_batches_and_switch_lights_both_ways() {
        use crate::game::{NotShadowCaster, ShadowlessLight};
        let mut game = game();
        let mut extractor = Extractor::new(&mut game.world);
        let scene = extractor.extract(&game.world);
        // The default floor and bulbs cast none; everything else does.
        let casters: u32 = scene
            .batches
            .iter()
            .filter(|b| b.casts_shadow)
            .map(|b| b.count)
            .sum();
        let all: u32 = scene.batches.iter().map(|b| b.count).sum();
        assert_eq!(all - casters, 3, "the floor and two bulbs");
        assert!(scene.lights.iter().all(|l| l.shadows));
        // Mark one crate and the sun; then take the marks off again.
        let crate_id = {
            let mut q = game.world.query::<(Entity, &Material)>();
            q.iter(&game.world)
                .find(|(_, m)| m.0 == MaterialId(1))
                .map(|(e, _)| e)
                .expect("a crate")
        };
        let sun = {
            let mut q = game.world.query::<(Entity, &crate::game::Light)>();
            q.iter(&game.world)
                .find(|(_, l)| matches!(l.kind, crate::game::LightKind::Directional { .. }))
                .map(|(e, _)| e)
                .expect("the sun")
        };
        game.world.entity_mut(crate_id).insert(NotShadowCaster);
        game.world.entity_mut(sun).insert(ShadowlessLight);
        game.frame(1.0 / 60.0);
        let scene = extractor.extract(&game.world);
        assert!(scene.instances_changed && scene.lights_changed);
        let crates: Vec<_> = scene
            .batches
            .iter()
            .filter(|b| b.material == MaterialId(1))
            .collect();
        assert_eq!(crates.len(), 2, "casting and non-casting crates draw apart");
        assert_eq!(
            crates
                .iter()
                .filter(|b| !b.casts_shadow)
                .map(|b| b.count)
                .sum::<u32>(),
            1
        );
        assert_eq!(scene.lights.iter().filter(|l| !l.shadows).count(), 1);
        game.world.entity_mut(crate_id).remove::<NotShadowCaster>();
        game.world.entity_mut(sun).remove::<ShadowlessLight>();
        game.frame(1.0 / 60.0);
        let scene = extractor.extract(&game.world);
        assert!(
            scene.instances_changed && scene.lights_changed,
            "removals are seen"
        );
        let casters_again: u32 = scene
            .batches
            .iter()
            .filter(|b| b.casts_shadow)
            .map(|b| b.count)
            .sum();
        assert_eq!(casters_again, casters);
        assert!(scene.lights.iter().all(|l| l.shadows));
    }

    #[test]
    fn lights_are_marked_changed_only_when_they_change() {
        let mut game = game();
        let mut extractor = Extractor::new(&mut game.world);
        let first = extractor.extract(&game.world);
        assert!(first.lights_changed, "the first extract uploads lights");
        let n = first.lights.len();
        assert_eq!(n, 4, "the sun, two bulbs and a spot");
        game.frame(1.0 / 60.0);
        assert!(
            !extractor.extract(&game.world).lights_changed,
            "nothing changed: no upload"
        );
        let mut q = game.world.query::<&mut crate::game::Light>();
        if let Some(mut light) = q.iter_mut(&mut game.world).next() {
            light.colors.diffuse = Vec3::ONE;
        }
        game.frame(1.0 / 60.0);
        assert!(
            extractor.extract(&game.world).lights_changed,
            "a changed light uploads"
        );
        game.frame(1.0 / 60.0);
        assert!(!extractor.extract(&game.world).lights_changed);
        let e = game
            .world
            .query_filtered::<Entity, With<crate::game::Light>>()
            .iter(&game.world)
            .next()
            .unwrap();
        game.world.entity_mut(e).remove::<crate::game::Light>();
        game.frame(1.0 / 60.0);
        let scene = extractor.extract(&game.world);
        assert!(scene.lights_changed, "a removed light uploads");
        assert_eq!(scene.lights.len(), n - 1);
    }

    #[test]
    fn instances_are_batched_by_mesh_and_material() {
        let mut game = game();
        let mut extractor = Extractor::new(&mut game.world);
        let scene = extractor.extract(&game.world).clone();
        let total: u32 = scene.batches.iter().map(|b| b.count).sum();
        assert_eq!(total as usize, scene.instances.len());
        let mut seen = std::collections::HashSet::new();
        for b in &scene.batches {
            assert!(
                seen.insert((b.shape, b.material)),
                "one batch per pair: {b:?}"
            );
        }
        let crates = scene
            .batches
            .iter()
            .find(|b| b.material == MaterialId(1))
            .unwrap();
        assert_eq!(crates.count, 3, "three crates share one draw");
        game.frame(1.0 / 60.0);
        assert!(!extractor.extract(&game.world).instances_changed);
    }

    #[test]
    fn light_packing_normalizes_and_handles_zero_direction() {
        use crate::game::{Attenuation, LightColors, LightKind};
        let light = crate::game::Light {
            kind: LightKind::Spot {
                direction: Vec3::ZERO,
                attenuation: Attenuation {
                    constant: 1.0,
                    linear: 0.1,
                    quadratic: 0.01,
                },
                inner_angle: 0.2,
                outer_angle: 0.3,
                range: None,
            },
            colors: LightColors {
                ambient: Vec3::ZERO,
                diffuse: Vec3::ONE,
                specular: Vec3::ONE,
            },
        };
        let g = render_light(&light, Vec3::ONE).pack();
        assert_eq!(g.position_kind, [1.0, 1.0, 1.0, 2.0]);
        assert_eq!(&g.direction_cos_inner[..3], &[0.0, -1.0, 0.0]);
        assert!(
            g.direction_cos_inner[3] > g.ambient_cos_outer[3],
            "cos inner > cos outer"
        );
        let derived = render_light(&light, Vec3::ONE).range;
        let want = derived_range(Vec3::new(1.0, 0.1, 0.01), 2.0);
        assert!(
            derived.is_finite() && derived == want,
            "{derived} vs {want}"
        );
        let mut given = light;
        if let crate::game::LightKind::Spot { range, .. } = &mut given.kind {
            *range = Some(4.0);
        }
        assert_eq!(
            render_light(&given, Vec3::ONE).range,
            4.0,
            "a given range is kept"
        );
        let dimmed = render_light(&light.scaled(0.25), Vec3::ONE).range;
        assert!(dimmed < derived, "a dimmed light reaches less far");
    }

    #[test]
    fn projection_is_reversed_z_and_survives_degenerate_views() {
        let cam = CameraView::default();
        let vp = view_projection(&cam, 16.0 / 9.0);
        let near = vp.project_point3(cam.position + cam.forward * cam.near);
        let far = vp.project_point3(cam.position + cam.forward * 1e7);
        assert!(
            (near.z - 1.0).abs() < 1e-4,
            "near plane maps to depth 1, got {}",
            near.z
        );
        assert!(
            far.z >= 0.0 && far.z < 1e-6,
            "far away tends to 0, got {}",
            far.z
        );
        let up = CameraView {
            forward: Vec3::Y,
            ..cam
        };
        assert!(
            view_projection(&up, 0.0).is_finite(),
            "straight up and zero aspect"
        );
    }
}
