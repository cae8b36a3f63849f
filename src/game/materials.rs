//! The scene's materials, which entities refer to by [`MaterialId`] (the descriptions
//! themselves are plain data in [`crate::material`]).

use bevy_ecs::prelude::*;

pub use crate::material::{MapSlot, MaterialDesc, MaterialId, MaterialMaps};

/// All materials of the loaded scene, indexed by [`MaterialId`].
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct Materials {
    list: Vec<MaterialDesc>,
}

impl Materials {
    /// Adds a material and returns its id.
    pub fn add(&mut self, desc: MaterialDesc) -> MaterialId {
        self.list.push(desc);
        MaterialId(self.list.len() as u32 - 1)
    }

    /// The material with `id`, if it exists.
    pub fn get(&self, id: MaterialId) -> Option<&MaterialDesc> {
        self.list.get(id.0 as usize)
    }

    /// The material with `id` to edit (the renderer uploads the resource again when it
    /// changes).
    pub fn get_mut(&mut self, id: MaterialId) -> Option<&mut MaterialDesc> {
        self.list.get_mut(id.0 as usize)
    }

    /// Every material with its id.
    pub fn iter(&self) -> impl Iterator<Item = (MaterialId, &MaterialDesc)> {
        self.list
            .iter()
            .enumerate()
            .map(|(i, m)| (MaterialId(i as u32), m))
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.list.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }
}
