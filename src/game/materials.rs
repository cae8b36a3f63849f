//! Materials: shared surface descriptions that entities refer to by [`MaterialId`].

use bevy_ecs::prelude::*;
use glam::{Vec3, Vec4};
use serde::{Deserialize, Serialize};

use super::components::MaterialId;

/// How a surface responds to light (Blinn-Phong); colours are linear RGB.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaterialDesc {
    /// Name the scene refers to it by.
    pub name: String,
    /// Diffuse albedo, linear RGBA.
    pub base_color: Vec4,
    /// Multiply the albedo by the mesh's vertex colours (if it has them).
    pub vertex_colors: bool,
    /// Specular reflectance, linear RGB.
    pub specular: Vec3,
    /// Blinn-Phong exponent, > 0.
    pub shininess: f32,
    /// Light the surface emits itself, linear HDR RGB (unaffected by lights).
    pub emissive: Vec3,
}

impl MaterialDesc {
    /// A matte, non-emissive material of one colour.
    pub fn flat(name: &str, base_color: Vec3) -> Self {
        Self {
            name: name.to_string(),
            base_color: base_color.extend(1.0),
            vertex_colors: false,
            specular: Vec3::splat(0.2),
            shininess: 16.0,
            emissive: Vec3::ZERO,
        }
    }

    /// Returns `self` with the given specular colour and exponent.
    pub fn with_specular(mut self, specular: Vec3, shininess: f32) -> Self {
        self.specular = specular;
        self.shininess = shininess;
        self
    }

    /// Returns `self` emitting `emissive`.
    pub fn with_emissive(mut self, emissive: Vec3) -> Self {
        self.emissive = emissive;
        self
    }

    /// Returns `self` tinted by vertex colours.
    pub fn with_vertex_colors(mut self) -> Self {
        self.vertex_colors = true;
        self
    }
}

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
