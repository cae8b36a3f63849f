//! Materials: shared surface descriptions that entities refer to by [`MaterialId`].

use bevy_ecs::prelude::*;
use glam::{Vec3, Vec4};
use serde::{Deserialize, Serialize};

use super::components::MaterialId;

/// How a surface responds to light (Blinn-Phong); colours are linear RGB.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    /// Name the scene refers to it by.
    pub name: String,
    /// Diffuse albedo, linear RGBA.
    pub base_color: Vec4,
    /// Multiply the albedo by the mesh's vertex colours (if it has them).
    #[serde(default, skip_serializing_if = "is_false")]
    pub vertex_colors: bool,
    /// Specular reflectance, linear RGB.
    pub specular: Vec3,
    /// Blinn-Phong exponent, > 0.
    pub shininess: f32,
    /// Light the surface emits itself, linear HDR RGB (unaffected by lights).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub emissive: Vec3,
    /// Texture maps, each optional.
    #[serde(default, skip_serializing_if = "is_unmapped")]
    pub maps: MaterialMaps,
    /// Metres per texture repeat: UVs scale with each object's size so tiles keep
    /// their size on a long wall; `None` stretches the texture over each face.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tile_size: Option<f32>,
    /// Parallax depth of the height map, in texture repeats (0.02–0.08 looks right).
    #[serde(default, skip_serializing_if = "is_zero_f32")]
    pub parallax_depth: f32,
}

fn is_false(b: &bool) -> bool {
    !*b
}

fn is_zero(v: &Vec3) -> bool {
    *v == Vec3::ZERO
}

fn is_zero_f32(v: &f32) -> bool {
    *v == 0.0
}

fn is_unmapped(m: &MaterialMaps) -> bool {
    !m.any()
}

/// Texture files (relative to the assets folder) of a material; any may be missing.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialMaps {
    /// Colour (sRGB), multiplies `base_color`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffuse: Option<String>,
    /// Specular mask (linear grey), multiplies the specular term.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub specular: Option<String>,
    /// Tangent-space normal map (linear, +Y up in the image).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<String>,
    /// Height (linear grey, 1 = top) for parallax-occlusion mapping.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<String>,
    /// Ambient occlusion (linear grey), multiplies the ambient term.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ao: Option<String>,
}

impl MaterialMaps {
    /// The five maps of a generated set: `{dir}/diffuse.png`, `specular.png`, … .
    pub fn set(dir: &str) -> Self {
        let file = |name: &str| Some(format!("{dir}/{name}.png"));
        Self {
            diffuse: file("diffuse"),
            specular: file("specular"),
            normal: file("normal"),
            height: file("height"),
            ao: file("ao"),
        }
    }

    /// Whether any map is set.
    pub fn any(&self) -> bool {
        self.diffuse.is_some()
            || self.specular.is_some()
            || self.normal.is_some()
            || self.height.is_some()
            || self.ao.is_some()
    }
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
            maps: MaterialMaps::default(),
            tile_size: None,
            parallax_depth: 0.0,
        }
    }

    /// Returns `self` textured with the map set in `dir`, one repeat per `tile_size`
    /// metres (`None`: stretched), with the given parallax depth.
    pub fn with_maps(mut self, dir: &str, tile_size: Option<f32>, parallax_depth: f32) -> Self {
        self.maps = MaterialMaps::set(dir);
        self.tile_size = tile_size;
        self.parallax_depth = parallax_depth;
        self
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
