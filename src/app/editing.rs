//! The level editor in the window: what the overlay asks of it (F2, Delete, Ctrl+Z,
//! the inspector's buttons) and clicks in the view, which select what is under the
//! cursor.

use bevy_ecs::prelude::*;
use glam::{Vec2, Vec3};

use crate::editor::{EntityParts, Picker, Ray, edit};
use crate::game::EditMode;
use crate::render::extract::{CameraView, view_projection};
use crate::scene::SceneOrder;
use crate::ui::{Request, SceneStatus};

/// The editor's state in the window.
#[derive(Default)]
pub(super) struct Editing {
    picker: Picker,
    /// Edit mode is on (the world's [`EditMode`] as of the last frame).
    pub(super) on: bool,
    /// Where the cursor is, physical pixels from the window's top left.
    pub(super) cursor: Option<Vec2>,
    /// What the mouse did in the view since the last frame.
    pub(super) pointer: Vec<Pointer>,
    /// The left button went down in the view and is still down.
    pub(super) pressed: bool,
    /// The selection being dragged, if it is.
    drag: Option<Drag>,
}

/// The mouse in the view, in physical pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Pointer {
    /// The left button went down here.
    Press(Vec2),
    /// It moved here with the button down; Shift: vertically, Ctrl: snapping.
    Move(Vec2, Modifiers),
    /// The button came up.
    Release,
}

/// Shift and Ctrl, as a drag reads them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Modifiers {
    /// Move vertically instead of on the ground plane.
    pub shift: bool,
    /// Snap to [`SNAP`].
    pub control: bool,
}

/// The grid a Ctrl-drag snaps to, metres.
pub(super) const SNAP: f32 = 0.1;

/// A drag of one entity: the point grabbed, where it was relative to the entity.
#[derive(Clone, Copy, Debug)]
struct Drag {
    order: SceneOrder,
    grabbed: Vec3,
    offset: Vec3,
}

impl Editing {
    /// Carries out an editor `request` on `world`.
    pub(super) fn request(&mut self, world: &mut World, request: Request) {
        match request {
            Request::ToggleEdit => self.toggle(world),
            Request::Deselect => edit::select(world, None),
            Request::Delete => {
                edit::delete_selected(world);
            }
            Request::Duplicate => {
                edit::duplicate_selected(world);
            }
            Request::Undo => {
                edit::undo(world);
            }
            Request::Redo => {
                edit::redo(world);
            }
            Request::Add(what) => {
                let at = edit::in_front_of_player(world, what);
                edit::add(world, what, at);
            }
            Request::SaveScene => {}
        }
    }

    /// Turns edit mode on or off; the selection goes with it.
    fn toggle(&mut self, world: &mut World) {
        self.on = !self.on;
        world.insert_resource(EditMode(self.on));
        world.get_resource_or_init::<SceneStatus>().editing = self.on;
        if !self.on {
            edit::select(world, None);
            (self.pointer, self.drag) = (Vec::new(), None);
        }
        log::info!("edit mode {}", if self.on { "on" } else { "off" });
    }

    /// Follows the mouse in the view since the last frame, seen by `camera` in a view
    /// of `size` physical pixels: a press selects what is under it (nothing on empty
    /// sky) and grabs it; moves drag it on the level plane through the point grabbed
    /// (Shift: vertically), one undoable step per drag.
    pub(super) fn follow_pointer(
        &mut self,
        world: &mut World,
        camera: &CameraView,
        size: (u32, u32),
    ) {
        let size = Vec2::new(size.0 as f32, size.1 as f32);
        let view_proj = view_projection(camera, size.x / size.y);
        let ray = |at: Vec2| Ray::through_pixel(at, size, view_proj, camera.position);
        for event in std::mem::take(&mut self.pointer) {
            match event {
                Pointer::Press(at) => self.press(world, ray(at)),
                Pointer::Move(at, modifiers) => {
                    if let (Some(drag), Some(ray)) = (self.drag, ray(at)) {
                        drag_to(world, drag, ray, camera.forward, modifiers);
                    }
                }
                Pointer::Release => {
                    if self.drag.take().is_some() {
                        edit::seal(world);
                    }
                }
            }
        }
    }

    fn press(&mut self, world: &mut World, ray: Option<Ray>) {
        let Some(ray) = ray else {
            return;
        };
        let hit = self.picker.pick(world, ray);
        edit::select(world, hit.map(|h| h.0));
        self.drag = hit.and_then(|(order, t)| {
            let at = EntityParts::read(world, order)?.transform.translation;
            let grabbed = ray.origin + ray.direction * t;
            Some(Drag {
                order,
                grabbed,
                offset: grabbed - at,
            })
        });
    }
}

/// Moves the dragged entity to where `ray` meets its plane: the level one through the
/// point grabbed, or with Shift the upright one facing the camera (height only).
fn drag_to(world: &mut World, drag: Drag, ray: Ray, forward: Vec3, modifiers: Modifiers) {
    let normal = match modifiers.shift {
        true => Vec3::new(forward.x, 0.0, forward.z).normalize_or(Vec3::Z),
        false => Vec3::Y,
    };
    let along = ray.direction.dot(normal);
    let t = (drag.grabbed - ray.origin).dot(normal) / along;
    // Parallel to the plane, or the plane behind the eye: the entity stays.
    if along.abs() < 1e-6 || !(t > 0.0 && t.is_finite()) {
        return;
    }
    let point = ray.origin + ray.direction * t - drag.offset;
    let start = drag.grabbed - drag.offset;
    let mut to = match modifiers.shift {
        true => Vec3::new(start.x, point.y, start.z),
        false => Vec3::new(point.x, start.y, point.z),
    };
    if modifiers.control {
        to = (to / SNAP).round() * SNAP;
    }
    // One key per entity and drag kind: a drag is one undoable step.
    let merge = edit::Merge::Drag(drag.order).key();
    edit::change(world, drag.order, merge, |p| p.transform.translation = to);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::editor::History;
    use crate::game::{Game, Settings, Transform};
    use crate::scene::{SceneDesc, SceneEntity, spawn_scene};

    const SIZE: (u32, u32) = (320, 180);

    /// A 2 m cube standing 6 m ahead of a camera at eye height.
    fn playing() -> (Game, CameraView) {
        let mut desc = SceneDesc {
            materials: vec![crate::game::MaterialDesc::flat("grey", Vec3::splat(0.5))],
            entities: Vec::new(),
            spawn: Vec3::ZERO,
            spawn_yaw: 0.0,
            spawn_pitch: 0.0,
        };
        desc.entities.push(crate::scene::EntityDesc::mesh(
            crate::game::Shape::Cube,
            0,
            Vec3::new(0.0, 1.0, -6.0),
            Vec3::splat(2.0),
        ));
        let mut game = Game::new(Settings::default());
        spawn_scene(&mut game.world, &desc).expect("spawned");
        let camera = CameraView {
            position: Vec3::new(0.0, 1.7, 0.0),
            ..CameraView::default()
        };
        (game, camera)
    }

    /// Where `point` is seen, physical pixels.
    fn pixel(camera: &CameraView, point: Vec3) -> Vec2 {
        let aspect = SIZE.0 as f32 / SIZE.1 as f32;
        let ndc = view_projection(camera, aspect).project_point3(point);
        Vec2::new(
            (ndc.x + 1.0) / 2.0 * SIZE.0 as f32,
            (1.0 - ndc.y) / 2.0 * SIZE.1 as f32,
        )
    }

    fn cube_at(game: &mut Game) -> Vec3 {
        let mut q = game.world.query_filtered::<&Transform, With<SceneEntity>>();
        q.iter(&game.world).next().expect("the cube").translation
    }

    fn drag(game: &mut Game, camera: &CameraView, from: Vec3, to: Vec3, modifiers: Modifiers) {
        let mut editing = Editing::default();
        let (a, b) = (pixel(camera, from), pixel(camera, to));
        editing.pointer = vec![
            Pointer::Press(a),
            Pointer::Move(a.lerp(b, 0.5), modifiers),
            Pointer::Move(b, modifiers),
            Pointer::Release,
        ];
        editing.follow_pointer(&mut game.world, camera, SIZE);
    }

    #[test]
    fn a_drag_moves_the_box_on_its_level_as_one_step() {
        let (mut game, camera) = playing();
        // The front face's centre, dragged 1.5 m right and 2 m away on its level: the
        // point grabbed stays under the cursor.
        let front = Vec3::new(0.0, 1.0, -5.0);
        let moved = Vec3::new(1.5, 0.0, -2.0);
        drag(
            &mut game,
            &camera,
            front,
            front + moved,
            Modifiers::default(),
        );
        let at = cube_at(&mut game);
        assert!((at - Vec3::new(1.5, 1.0, -8.0)).length() < 1e-3, "{at}");
        assert_eq!(game.world.resource::<History>().depth(), (1, 0), "one step");
        assert_eq!(
            edit::selected(&game.world),
            Some(SceneOrder(0)),
            "and selected"
        );
    }

    #[test]
    fn shift_drags_up_and_ctrl_snaps_to_the_grid() {
        let (mut game, camera) = playing();
        let front = Vec3::new(0.0, 1.0, -5.0);
        let vertical = Modifiers {
            shift: true,
            control: true,
        };
        drag(
            &mut game,
            &camera,
            front,
            front + Vec3::new(0.3, 0.83, 0.0),
            vertical,
        );
        let at = cube_at(&mut game);
        assert_eq!((at.x, at.z), (0.0, -6.0), "only the height moves");
        let tenths = at.y / SNAP;
        assert!(
            (tenths - tenths.round()).abs() < 1e-4 && (at.y - 1.8).abs() < 0.051,
            "{at}"
        );
    }

    #[test]
    fn a_press_on_the_sky_clears_the_selection_and_drags_nothing() {
        let (mut game, camera) = playing();
        edit::select(&mut game.world, Some(SceneOrder(0)));
        let sky = Vec3::new(0.0, 30.0, -6.0);
        drag(&mut game, &camera, sky, sky + Vec3::X, Modifiers::default());
        assert_eq!(edit::selected(&game.world), None);
        assert_eq!(cube_at(&mut game), Vec3::new(0.0, 1.0, -6.0));
    }
}
