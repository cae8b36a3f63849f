//! The level editor's selection as render data: the selected drawn entities (mesh and
//! world transform) and, in edit mode, a marker for every light without a mesh.
//!
//! Read every frame, not by change detection: the queries match only entities that
//! carry [`Selected`] (the editor selects one or a few) and, in edit mode, the lights
//! without a mesh, so with nothing selected and edit mode off this costs two empty
//! archetype walks and a resource read.

use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemState;
use glam::Vec3;

use super::InstanceRaw;
use crate::game::{EditMode, Light, LightKind, Material, Mesh, Selected, Shape, Transform};

/// One selected entity the scene pass draws: its mesh and its instance data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SelectedDraw {
    /// The mesh (sphere levels clamped as the batches clamp them).
    pub shape: Shape,
    /// Its world transform, as the scene pass's instances hold it.
    pub instance: InstanceRaw,
}

/// A light without a mesh, shown in edit mode as a disc of
/// [`crate::game::LIGHT_MARKER_RADIUS`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightMarker {
    /// The light's position, world space.
    pub position: Vec3,
    /// Its diffuse colour scaled so the brightest channel is 1 (a dim light's marker
    /// still shows its hue); grey for a black light.
    pub color: Vec3,
    /// Whether the editor has selected this light.
    pub selected: bool,
}

/// The radius of a light's marker, metres (the editor picks lights by the same).
pub const MARKER_RADIUS: f32 = crate::game::LIGHT_MARKER_RADIUS;

/// What the selection pass draws this frame; empty when nothing is selected and edit
/// mode is off.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SelectionFrame {
    /// The selected drawn entities.
    pub draws: Vec<SelectedDraw>,
    /// Light markers (edit mode only).
    pub markers: Vec<LightMarker>,
}

impl SelectionFrame {
    /// Whether there is nothing to draw (the pass then does not run).
    pub fn is_empty(&self) -> bool {
        self.draws.is_empty() && self.markers.is_empty()
    }
}

/// Drawn entities the editor selected (drawn: a mesh and a material, as the batches).
type SelectedQuery<'w, 's> =
    Query<'w, 's, (&'static Transform, &'static Mesh), (With<Selected>, With<Material>)>;
/// Lights without a mesh, with whether each is selected.
type MarkerQuery<'w, 's> =
    Query<'w, 's, (&'static Light, &'static Transform, Has<Selected>), Without<Mesh>>;
type SelectionParams = (
    SelectedQuery<'static, 'static>,
    MarkerQuery<'static, 'static>,
    Option<Res<'static, EditMode>>,
);

/// Reads the selection and the light markers out of the world each frame.
pub struct SelectionExtractor {
    state: SystemState<SelectionParams>,
}

impl SelectionExtractor {
    /// The queries for `world`.
    pub fn new(world: &mut World) -> Self {
        Self {
            state: SystemState::new(world),
        }
    }

    /// Fills `out` from `world`: the selected draws, and the light markers when the
    /// world has `EditMode(true)` (no resource: off).
    pub fn extract(&mut self, world: &World, out: &mut SelectionFrame) {
        out.draws.clear();
        out.markers.clear();
        let Ok((selected, lights, edit)) = self.state.get(world) else {
            return;
        };
        out.draws.extend(selected.iter().map(|(t, m)| SelectedDraw {
            shape: super::canonical(m.0),
            instance: InstanceRaw::from_transform(t),
        }));
        if !edit.is_some_and(|e| e.0) {
            return;
        }
        out.markers.extend(
            lights
                .iter()
                .filter(|(l, ..)| !matches!(l.kind, LightKind::Directional { .. }))
                .map(|(l, t, selected)| LightMarker {
                    position: t.translation,
                    color: marker_color(l.colors.diffuse),
                    selected,
                }),
        );
    }
}

/// `diffuse` scaled so its brightest channel is 1; grey when it has no positive one.
fn marker_color(diffuse: Vec3) -> Vec3 {
    let peak = diffuse.max_element();
    if peak.is_finite() && peak > 1e-6 {
        (diffuse / peak).max(Vec3::ZERO)
    } else {
        Vec3::splat(0.5)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::{LightColors, MaterialId};

    fn light(kind: LightKind, diffuse: Vec3) -> Light {
        Light {
            kind,
            colors: LightColors {
                ambient: Vec3::ZERO,
                diffuse,
                specular: Vec3::ZERO,
            },
        }
    }

    fn point() -> LightKind {
        LightKind::Point {
            attenuation: crate::game::Attenuation {
                constant: 1.0,
                linear: 0.0,
                quadratic: 1.0,
            },
            range: None,
        }
    }

    fn extract(world: &mut World) -> SelectionFrame {
        let mut extractor = SelectionExtractor::new(world);
        let mut out = SelectionFrame::default();
        extractor.extract(world, &mut out);
        out
    }

    /// A world with a drawn box, a point light without a mesh, a sun, and a bulb (a
    /// light with a mesh).
    fn world() -> (World, Entity, Entity) {
        let mut world = World::default();
        let at = Transform::from_translation(Vec3::new(1.0, 2.0, 3.0));
        let cube = world
            .spawn((at, Mesh(Shape::Cube), Material(MaterialId(0))))
            .id();
        let lamp = world
            .spawn((
                light(point(), Vec3::new(2.0, 1.0, 0.5)),
                Transform::from_translation(Vec3::new(0.0, 3.0, 0.0)),
            ))
            .id();
        let sun = LightKind::Directional {
            direction: Vec3::NEG_Y,
        };
        world.spawn((light(sun, Vec3::ONE), Transform::default()));
        world.spawn((
            light(point(), Vec3::ONE),
            Transform::default(),
            Mesh(Shape::Sphere { subdivisions: 2 }),
            Material(MaterialId(0)),
        ));
        (world, cube, lamp)
    }

    #[test]
    fn nothing_selected_and_edit_mode_off_or_absent_is_empty() {
        let (mut world, ..) = world();
        assert!(extract(&mut world).is_empty(), "no EditMode resource: off");
        world.insert_resource(EditMode(false));
        assert!(extract(&mut world).is_empty(), "EditMode(false): off");
    }

    #[test]
    fn a_selected_box_carries_its_mesh_and_transform() {
        let (mut world, cube, _) = world();
        world.entity_mut(cube).insert(Selected);
        let out = extract(&mut world);
        let t = *world.get::<Transform>(cube).unwrap();
        assert_eq!(
            out.draws,
            vec![SelectedDraw {
                shape: Shape::Cube,
                instance: InstanceRaw::from_transform(&t),
            }],
            "the selected box, as its instance is drawn"
        );
        assert!(out.markers.is_empty(), "no markers outside edit mode");
    }

    #[test]
    fn a_selected_entity_without_a_material_is_not_drawn_so_not_highlighted() {
        let mut world = World::default();
        world.spawn((Transform::default(), Mesh(Shape::Cube), Selected));
        assert!(extract(&mut world).draws.is_empty());
    }

    #[test]
    fn edit_mode_marks_lights_without_a_mesh_that_are_not_the_sun() {
        let (mut world, _, lamp) = world();
        world.insert_resource(EditMode(true));
        let out = extract(&mut world);
        let marker = LightMarker {
            position: Vec3::new(0.0, 3.0, 0.0),
            color: Vec3::new(1.0, 0.5, 0.25),
            selected: false,
        };
        assert_eq!(
            out.markers,
            vec![marker],
            "the lamp only; its colour peaks at 1"
        );
        world.entity_mut(lamp).insert(Selected);
        let out = extract(&mut world);
        assert!(
            out.markers[0].selected,
            "the selected lamp's marker says so"
        );
        assert!(out.draws.is_empty(), "a light without a mesh has no draw");
    }

    #[test]
    fn a_black_light_shows_a_grey_marker() {
        assert_eq!(marker_color(Vec3::ZERO), Vec3::splat(0.5));
        assert_eq!(marker_color(Vec3::splat(f32::NAN)), Vec3::splat(0.5));
        assert_eq!(marker_color(Vec3::new(0.0, 0.0, 4.0)), Vec3::Z);
    }
}
