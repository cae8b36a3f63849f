//! The components entities carry: plain data, no behaviour beyond small helpers.

use bevy_ecs::prelude::*;
use glam::{DVec3, Mat4, Quat, Vec3};
use serde::{Deserialize, Serialize};

pub use crate::mesh::Shape;

/// Position, orientation and size of an entity in world space (no hierarchy).
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// World position in metres.
    pub translation: Vec3,
    /// World orientation.
    pub rotation: Quat,
    /// Size per axis; meshes are unit-sized, so this is the object's size in metres.
    pub scale: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Transform {
    /// No translation, rotation or scaling.
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    /// A transform at `translation` with unit scale.
    pub fn from_translation(translation: Vec3) -> Self {
        Self {
            translation,
            ..Self::IDENTITY
        }
    }

    /// Returns `self` with the given scale.
    pub fn with_scale(mut self, scale: Vec3) -> Self {
        self.scale = scale;
        self
    }

    /// Returns `self` with the given rotation.
    pub fn with_rotation(mut self, rotation: Quat) -> Self {
        self.rotation = rotation;
        self
    }

    /// The model matrix: translate · rotate · scale, the order the seed used.
    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// Which mesh an entity is drawn with; entities with equal shapes share GPU buffers.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Mesh(pub Shape);

pub use crate::material::MaterialId;

/// Which material an entity is drawn with; entities sharing mesh and material are
/// drawn instanced in one call.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Material(pub MaterialId);

/// The ambient, diffuse and specular colours of a light (linear RGB, HDR allowed).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightColors {
    /// Added regardless of the surface's orientation (the seed's constant fill light).
    pub ambient: Vec3,
    /// Scaled by the cosine between surface normal and light direction.
    pub diffuse: Vec3,
    /// Scaled by the Blinn-Phong highlight.
    pub specular: Vec3,
}

/// Distance fall-off `1 / (constant + linear·d + quadratic·d²)`, as in the seed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Attenuation {
    /// Constant term; with the others ≥ 0 it must be > 0 so the light is finite at d = 0.
    pub constant: f32,
    /// Linear term, ≥ 0.
    pub linear: f32,
    /// Quadratic term, ≥ 0.
    pub quadratic: f32,
}

impl Attenuation {
    /// The factor at distance `d`; never divides by zero or goes negative.
    pub fn factor(&self, d: f32) -> f32 {
        let denom = self.constant + self.linear * d + self.quadratic * d * d;
        if denom > f32::MIN_POSITIVE && denom.is_finite() {
            1.0 / denom
        } else {
            0.0
        }
    }
}

/// Widest outer angle of a spot light that casts shadows, radians (80°): its one
/// perspective shadow map reaches at most 85° off its axis, and a cone wider than the
/// map would be lit without shadow where it is not.
pub const MAX_SHADOWED_SPOT_ANGLE: f32 = 80.0 * std::f32::consts::PI / 180.0;

/// What kind of light an entity emits; position comes from its [`Transform`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum LightKind {
    /// A light infinitely far away (the sun); `direction` is where the light travels.
    Directional {
        /// Direction the light travels (need not be normalized).
        direction: Vec3,
    },
    /// A light radiating in all directions from the entity's position.
    Point {
        /// Distance fall-off.
        attenuation: Attenuation,
        /// Distance where the light is windowed to zero, metres (finite, > 0); `None`
        /// derives it from the attenuation and colours (see `render::lights`).
        #[serde(default)]
        range: Option<f32>,
    },
    /// A cone of light from the entity's position; full inside `inner_angle`, smoothly
    /// fading to zero at `outer_angle` (half-angles in radians).
    Spot {
        /// Direction the cone points (need not be normalized).
        direction: Vec3,
        /// Distance fall-off.
        attenuation: Attenuation,
        /// Half-angle of the fully lit core, radians.
        inner_angle: f32,
        /// Half-angle where the light reaches zero, radians, ≥ `inner_angle`.
        outer_angle: f32,
        /// Distance where the light is windowed to zero, metres (finite, > 0); `None`
        /// derives it from the attenuation and colours (see `render::lights`).
        #[serde(default)]
        range: Option<f32>,
    },
}

/// A light source.
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Light {
    /// Directional, point or spot.
    pub kind: LightKind,
    /// Its colours.
    pub colors: LightColors,
}

impl Light {
    /// This light with every colour multiplied by `gain`.
    pub fn scaled(&self, gain: f32) -> Self {
        let c = &self.colors;
        Self {
            kind: self.kind,
            colors: LightColors {
                ambient: c.ambient * gain,
                diffuse: c.diffuse * gain,
                specular: c.specular * gain,
            },
        }
    }
}

/// A light's switch and dimmer, as the settings panel sets them (absent: on, ×1).
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct LightSwitch {
    /// Whether the light shines.
    pub on: bool,
    /// Multiplies every colour of the light; ≥ 0.
    pub intensity: f32,
}

impl Default for LightSwitch {
    fn default() -> Self {
        Self {
            on: true,
            intensity: 1.0,
        }
    }
}

impl LightSwitch {
    /// The factor on the light's colours: 0 when off; NaN or negative dims to 0.
    pub fn gain(&self) -> f32 {
        if self.on && self.intensity.is_finite() {
            self.intensity.max(0.0)
        } else {
            0.0
        }
    }
}

/// Marks the entity the level editor has selected: drawn tinted, named in the panel.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Selected;

/// Whether the level editor is on (F2): the cursor is free, and lights without a mesh
/// are drawn as small markers of [`LIGHT_MARKER_RADIUS`] that a click can select.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EditMode(pub bool);

/// The radius of the marker a light without a mesh is drawn and picked by, metres.
pub const LIGHT_MARKER_RADIUS: f32 = 0.15;

/// Marks a drawn entity that blocks no light: it casts no shadow (a floor with
/// nothing below it, a window pane), and the shadow maps skip it.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NotShadowCaster;

/// Marks a light whose light passes through everything: no shadow map is rendered
/// for it (fill lights, lights inside a lamp's own mesh).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShadowlessLight;

/// An axis-aligned box around an entity for collision; `scale` is relative to the
/// object's size, so values above 1 make "interaction" zones larger than the object.
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hitbox {
    /// Size of the box relative to the object's bounds, per axis.
    pub scale: Vec3,
    /// Solid boxes block the player; others are triggers.
    pub solid: bool,
}

/// The entity the user controls; its transform is at the feet.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Player {
    /// Where the player (re)spawns.
    pub spawn: Vec3,
    /// Height of the eyes above the feet, metres.
    pub eye_height: f32,
}

/// First-person view angles, radians. Yaw 0 looks down −Z; positive pitch looks up.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Look {
    /// Rotation about +Y.
    pub yaw: f32,
    /// Rotation about the camera's right axis, kept inside ±[`Look::MAX_PITCH`].
    pub pitch: f32,
}

impl Look {
    /// Pitch limit: short of ±90° so the view never flips over the pole.
    pub const MAX_PITCH: f32 = 89.0 * std::f32::consts::PI / 180.0;

    /// Unit vector the camera looks along.
    pub fn forward(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        Vec3::new(-sy * cp, sp, -cy * cp)
    }

    /// Horizontal forward and right unit vectors for walking (pitch ignored).
    pub fn walk_axes(&self) -> (Vec3, Vec3) {
        let (sy, cy) = self.yaw.sin_cos();
        (Vec3::new(-sy, 0.0, -cy), Vec3::new(cy, 0.0, -sy))
    }
}

/// Perspective camera parameters of the entity the scene is viewed from.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Near plane distance, metres; the far plane is at infinity (reversed-Z).
    pub near: f32,
}

/// Linear velocity, metres per second (f64: a 2 s fall at 240 Hz is 480 additions,
/// too many for f32 to stay within 1e-5 m of the closed form).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Velocity(pub DVec3);

/// Physics state of a moving box (the player). Positions are f64 so that motion stays
/// exact 100 km from the origin; `Transform` is only its interpolated, drawable copy.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// Centre of the bottom face (the feet), after the last fixed step.
    pub position: DVec3,
    /// `position` before the last fixed step, for interpolating between steps.
    pub previous: DVec3,
    /// Half the box size, metres.
    pub half_extents: Vec3,
    /// Seconds since the body last stood on the ground (for coyote time).
    pub since_grounded: f32,
    /// Seconds a buffered jump press may still wait for the ground, if one is pending.
    pub jump_pending: Option<f32>,
    /// Whether "started inside a solid" was already logged (it is logged once).
    pub warned_inside: bool,
}

impl Body {
    /// Half extents of a 0.6 × 1.8 × 0.6 m player.
    pub const PLAYER_HALF_EXTENTS: Vec3 = Vec3::new(0.3, 0.9, 0.3);

    /// A player-sized body with its feet at `feet`, at rest.
    pub fn new(feet: DVec3) -> Self {
        Self {
            position: feet,
            previous: feet,
            half_extents: Self::PLAYER_HALF_EXTENTS,
            // Not yet on the ground: a (re)spawn in the air gets no coyote-time jump.
            since_grounded: f32::INFINITY,
            jump_pending: None,
            warned_inside: false,
        }
    }

    /// The box relative to the feet: the frame the controller works in.
    pub fn local_box(&self) -> crate::game::physics::aabb::Aabb {
        let h = self.half_extents;
        crate::game::physics::aabb::Aabb::new(
            Vec3::new(-h.x, 0.0, -h.z),
            Vec3::new(h.x, 2.0 * h.y, h.z),
        )
    }
}

/// Whether the entity stands on something this fixed step.
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct Grounded(pub bool);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_forward_is_unit_and_matches_axes() {
        for &(yaw, pitch) in &[
            (0.0, 0.0),
            (1.0, 0.5),
            (-3.0, -1.5),
            (10.0, Look::MAX_PITCH),
        ] {
            let look = Look { yaw, pitch };
            let f = look.forward();
            assert!((f.length() - 1.0).abs() < 1e-6, "forward must be unit");
            let (wf, wr) = look.walk_axes();
            assert!(wf.dot(wr).abs() < 1e-6, "walk axes must be perpendicular");
            assert!(
                wf.cross(wr).dot(Vec3::Y) < 0.0,
                "right must be to the right of forward in a right-handed, +Y-up world"
            );
            let horizontal = Vec3::new(f.x, 0.0, f.z).normalize_or_zero();
            assert!(horizontal.dot(wf) > 0.999, "walking follows yaw");
        }
        assert_eq!(Look::default().forward(), Vec3::new(0.0, 0.0, -1.0));
    }

    #[test]
    fn attenuation_is_finite_on_degenerate_terms() {
        let zero = Attenuation {
            constant: 0.0,
            linear: 0.0,
            quadratic: 0.0,
        };
        assert_eq!(
            zero.factor(0.0),
            0.0,
            "all-zero terms give no light, not inf"
        );
        let seed = Attenuation {
            constant: 1.0,
            linear: 0.09,
            quadratic: 0.032,
        };
        assert_eq!(seed.factor(0.0), 1.0);
        assert!((seed.factor(10.0) - 1.0 / (1.0 + 0.9 + 3.2)).abs() < 1e-6);
        assert_eq!(seed.factor(f32::INFINITY), 0.0);
    }

    #[test]
    fn matrix_is_translate_rotate_scale() {
        let t = Transform::from_translation(Vec3::new(1.0, 2.0, 3.0))
            .with_rotation(Quat::from_rotation_y(std::f32::consts::FRAC_PI_2))
            .with_scale(Vec3::new(2.0, 1.0, 1.0));
        let p = t.matrix().transform_point3(Vec3::X);
        assert!((p - Vec3::new(1.0, 2.0, 1.0)).length() < 1e-5, "got {p}");
    }
}
