//! Material descriptions: plain data that scene files name, the game stores in its
//! [`Materials`](crate::game::Materials) resource and the renderer binds. Neither side
//! owns them, like [`crate::mesh`]'s shapes.

use glam::{Vec3, Vec4};
use serde::{Deserialize, Serialize};

/// Index of a material in the [`Materials`](crate::game::Materials) resource.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct MaterialId(pub u32);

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

/// The kinds of map a material may have, in the order the renderer binds them: slot `i`
/// is binding `i` of the maps group and bit `1 << i` of the "maps present" mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MapSlot {
    /// [`MaterialMaps::diffuse`].
    Diffuse,
    /// [`MaterialMaps::specular`].
    Specular,
    /// [`MaterialMaps::normal`].
    Normal,
    /// [`MaterialMaps::height`].
    Height,
    /// [`MaterialMaps::ao`].
    Ao,
}

impl MapSlot {
    /// Every slot in binding order: the one list that scene checks, texture loading,
    /// bind groups and the "maps present" bits all follow.
    pub const ALL: [MapSlot; 5] = [
        MapSlot::Diffuse,
        MapSlot::Specular,
        MapSlot::Normal,
        MapSlot::Height,
        MapSlot::Ao,
    ];

    /// The field's name: the file stem in a generated set and the shader's `{name}_map`.
    pub fn name(self) -> &'static str {
        match self {
            MapSlot::Diffuse => "diffuse",
            MapSlot::Specular => "specular",
            MapSlot::Normal => "normal",
            MapSlot::Height => "height",
            MapSlot::Ao => "ao",
        }
    }
}

impl MaterialMaps {
    /// The five maps of a generated set: `{dir}/diffuse.png`, `specular.png`, … .
    pub fn set(dir: &str) -> Self {
        let mut maps = Self::default();
        for slot in MapSlot::ALL {
            *maps.get_mut(slot) = Some(format!("{dir}/{}.png", slot.name()));
        }
        maps
    }

    /// The file of `slot`, if set.
    pub fn get(&self, slot: MapSlot) -> Option<&String> {
        match slot {
            MapSlot::Diffuse => self.diffuse.as_ref(),
            MapSlot::Specular => self.specular.as_ref(),
            MapSlot::Normal => self.normal.as_ref(),
            MapSlot::Height => self.height.as_ref(),
            MapSlot::Ao => self.ao.as_ref(),
        }
    }

    /// The field of `slot`, to set it.
    pub fn get_mut(&mut self, slot: MapSlot) -> &mut Option<String> {
        match slot {
            MapSlot::Diffuse => &mut self.diffuse,
            MapSlot::Specular => &mut self.specular,
            MapSlot::Normal => &mut self.normal,
            MapSlot::Height => &mut self.height,
            MapSlot::Ao => &mut self.ao,
        }
    }

    /// Every slot with its file, if set, in binding order.
    pub fn slots(&self) -> impl Iterator<Item = (MapSlot, Option<&String>)> {
        MapSlot::ALL.into_iter().map(|slot| (slot, self.get(slot)))
    }

    /// Whether any map is set.
    pub fn any(&self) -> bool {
        self.slots().any(|(_, file)| file.is_some())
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_slot_reads_and_writes_its_own_field() {
        let maps = MaterialMaps::set("t");
        assert_eq!(maps.diffuse.as_deref(), Some("t/diffuse.png"));
        assert_eq!(maps.ao.as_deref(), Some("t/ao.png"));
        for slot in MapSlot::ALL {
            let mut one = MaterialMaps::default();
            *one.get_mut(slot) = Some(slot.name().to_string());
            let set: Vec<_> = one
                .slots()
                .filter_map(|(s, f)| f.map(|f| (s, f.clone())))
                .collect();
            assert_eq!(set, [(slot, slot.name().to_string())], "{slot:?} alone");
            assert!(one.any());
        }
        assert!(!MaterialMaps::default().any());
    }
}
