//! The level editor in the window: what the overlay asks of it (F2, Delete, Ctrl+Z,
//! the inspector's buttons) and clicks in the view, which select what is under the
//! cursor.

use bevy_ecs::prelude::*;
use glam::Vec2;

use crate::editor::{Picker, Ray, edit};
use crate::game::EditMode;
use crate::render::extract::{CameraView, view_projection};
use crate::ui::{Request, SceneStatus};

/// The editor's state in the window.
#[derive(Default)]
pub(super) struct Editing {
    picker: Picker,
    /// Edit mode is on (the world's [`EditMode`] as of the last frame).
    pub(super) on: bool,
    /// Where the cursor is, physical pixels from the window's top left.
    pub(super) cursor: Option<Vec2>,
    /// Clicks in the view since the last frame, where they were.
    pub(super) clicks: Vec<Vec2>,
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
            self.clicks.clear();
        }
        log::info!("edit mode {}", if self.on { "on" } else { "off" });
    }

    /// Selects what is under each click since the last frame (nothing for a click on
    /// empty sky), seen by `camera` in a view of `size` physical pixels.
    pub(super) fn pick_clicks(&mut self, world: &mut World, camera: &CameraView, size: (u32, u32)) {
        let size = Vec2::new(size.0 as f32, size.1 as f32);
        let view_proj = view_projection(camera, size.x / size.y);
        for click in std::mem::take(&mut self.clicks) {
            let Some(ray) = Ray::through_pixel(click, size, view_proj, camera.position) else {
                continue;
            };
            let hit = self.picker.pick(world, ray).map(|(order, _)| order);
            edit::select(world, hit);
        }
    }
}
