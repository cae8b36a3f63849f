//! Saving the level: the world written back into the scene file it was loaded from,
//! as an edit of that file. Only values that changed are rewritten; comments, blank
//! lines, field order and the layout of everything else stay as the person wrote them
//! (see `docs/scene-format.md`). A file changed on disk since the game read it is
//! never overwritten.

pub mod patch;
pub mod tree;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use bevy_ecs::prelude::*;

use super::file::{EntityFile, SceneFile, SpawnFile, SunFile, entity_file};
use super::{EntityDesc, SceneDesc, SceneOrder, capture_scene_in_order};
use crate::game::{Light, LightKind, MaterialDesc};
use patch::{Doc, Edits, Layout, patch_list, patch_value};

/// A UTF-8 byte-order mark, which some editors put at a file's start.
const BOM: char = '\u{feff}';

/// The scene file as the game last read or wrote it, and which entity each of its
/// entries is: the sun (if it has one) first, then its entities in file order.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct SceneOnDisk {
    /// The file.
    pub path: PathBuf,
    /// Its bytes when read or written.
    pub bytes: Vec<u8>,
    /// The [`SceneOrder`] of each entry.
    pub orders: Vec<SceneOrder>,
}

impl SceneOnDisk {
    /// A file just loaded and spawned: entry `i` is `SceneOrder(i)`.
    pub fn loaded(path: &Path, bytes: Vec<u8>, entries: usize) -> Self {
        Self {
            path: path.to_path_buf(),
            bytes,
            orders: (0..entries as u32).map(SceneOrder).collect(),
        }
    }

    /// The file at `path` as it is now, if it still gives `desc` (the scene spawned
    /// from it); `Err` says why not (changed since, or unreadable).
    pub fn read(path: &Path, desc: &SceneDesc) -> Result<Self, String> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read {name}: {e}"))?;
        let text = std::str::from_utf8(&bytes).map_err(|e| format!("{name}: not UTF-8: {e}"))?;
        let body = text.strip_prefix(BOM).unwrap_or(text);
        let now = SceneFile::parse(body, &name)?.resolve()?;
        match now == *desc {
            true => Ok(Self::loaded(path, bytes, desc.entities.len())),
            false => Err(format!("{name} changed since the scene was loaded")),
        }
    }
}

/// What a save did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Saved {
    /// The file.
    pub path: PathBuf,
    /// Whether anything was written (nothing changed: nothing is).
    pub written: bool,
}

/// Writes the scene in `world` into the file of its [`SceneOnDisk`], changing only
/// what differs from the file. `Err` names what stopped it; nothing is written then.
pub fn save_scene(world: &mut World) -> Result<Saved, String> {
    let disk = world
        .get_resource::<SceneOnDisk>()
        .cloned()
        .ok_or("this scene was not loaded from a file, so there is no file to save it to")?;
    let path = disk.path.display().to_string();
    let bytes = std::fs::read(&disk.path).map_err(|e| format!("cannot read {path}: {e}"))?;
    if bytes != disk.bytes {
        return Err(format!(
            "{path} changed on disk since the game read it; nothing was saved (the change \
             is reloaded: save again after it)"
        ));
    }
    let text = std::str::from_utf8(&bytes).map_err(|e| format!("{path}: not UTF-8 text: {e}"))?;
    let (desc, orders) = capture_scene_in_order(world);
    let (saved, new_orders) = write_into(text, &desc, &orders, &disk.orders, &path)?;
    let written = saved != text;
    if written {
        crate::fs::write_atomically(&disk.path, saved.as_bytes())?;
    }
    let path = disk.path.clone();
    world.insert_resource(SceneOnDisk {
        bytes: saved.into_bytes(),
        orders: new_orders,
        ..disk
    });
    Ok(Saved { path, written })
}

/// `text` (a scene file) edited to hold `desc`, whose entity `k` has `orders[k]`;
/// `entries[i]` is the order of the file's entry `i`. Returns the text and the order
/// of each of its entries.
pub fn write_into(
    text: &str,
    desc: &SceneDesc,
    orders: &[SceneOrder],
    entries: &[SceneOrder],
    origin: &str,
) -> Result<(String, Vec<SceneOrder>), String> {
    let (bom, body) = match text.strip_prefix(BOM) {
        Some(body) => (BOM.to_string(), body),
        None => (String::new(), text),
    };
    let old = SceneFile::parse(body, origin)?;
    let old_desc = old.resolve().map_err(|e| format!("{origin}: {e}"))?;
    let plan = plan(&old, &old_desc, desc, orders, entries);
    let saved = patch_file(body, &old, &plan.file, &plan.matching)?;
    match SceneFile::parse(&saved, origin) {
        Ok(back) if back == plan.file => Ok((bom + &saved, plan.orders)),
        _ => Err(format!(
            "cannot write the changes into {origin} without rewriting the whole file; \
             nothing was saved"
        )),
    }
}

/// The file to write and how its entities line up with the file's.
struct Plan {
    file: SceneFile,
    /// For each of `file.entities`, the index of the file entity it was.
    matching: Vec<Option<usize>>,
    /// The order of each entry of `file` (sun first).
    orders: Vec<SceneOrder>,
}

fn plan(
    old: &SceneFile,
    old_desc: &SceneDesc,
    desc: &SceneDesc,
    orders: &[SceneOrder],
    entries: &[SceneOrder],
) -> Plan {
    let sun_entries = usize::from(old.sun.is_some());
    let entry_of: HashMap<SceneOrder, usize> =
        entries.iter().enumerate().map(|(i, o)| (*o, i)).collect();
    let mut sun = None;
    let mut kept = Vec::new();
    let mut added = Vec::new();
    for (e, order) in desc.entities.iter().zip(orders) {
        match entry_of.get(order) {
            Some(0) if sun_entries == 1 && sun_of(e).is_some() => {
                let was = &old_desc.entities[0];
                let same = was == e;
                sun = Some((if same { old.sun.clone() } else { sun_of(e) }, *order));
            }
            Some(&entry) if entry >= sun_entries && entry < old_desc.entities.len() => {
                let i = entry - sun_entries;
                let file = merge(&old.entities[i], &old_desc.entities[entry], e, desc);
                kept.push((i, file, *order));
            }
            _ => added.push((entity_file(e, &desc.materials), *order)),
        }
    }
    kept.sort_by_key(|k| k.0);
    let mut out_orders: Vec<SceneOrder> = sun.iter().map(|s| s.1).collect();
    out_orders.extend(kept.iter().map(|k| k.2).chain(added.iter().map(|a| a.1)));
    let matching = kept
        .iter()
        .map(|k| Some(k.0))
        .chain(added.iter().map(|_| None))
        .collect();
    let yaw = keep_degrees(old.spawn.yaw, desc.spawn_yaw);
    let pitch = keep_degrees(old.spawn.pitch, desc.spawn_pitch);
    Plan {
        file: SceneFile {
            materials: desc.materials.clone(),
            spawn: SpawnFile {
                position: desc.spawn,
                yaw,
                pitch,
            },
            sun: sun.and_then(|s| s.0),
            entities: kept
                .into_iter()
                .map(|k| k.1)
                .chain(added.into_iter().map(|a| a.0))
                .collect(),
        },
        matching,
        orders: out_orders,
    }
}

/// The file's angle in degrees when it still gives `radians`, else `radians` anew.
fn keep_degrees(degrees: f32, radians: f32) -> f32 {
    match degrees.to_radians() == radians {
        true => degrees,
        false => radians.to_degrees(),
    }
}

/// A mesh-less directional light as the file's sun.
fn sun_of(e: &EntityDesc) -> Option<SunFile> {
    match (&e.shape, &e.light) {
        (
            None,
            Some(Light {
                kind: LightKind::Directional { direction },
                colors,
            }),
        ) => Some(SunFile {
            direction: *direction,
            colors: *colors,
            shadows: e.light_shadows,
        }),
        _ => None,
    }
}

/// The file entity for `now`, keeping `file`'s own text of every part that still
/// gives what the world holds (its name, and angles it wrote as it liked).
fn merge(file: &EntityFile, was: &EntityDesc, now: &EntityDesc, desc: &SceneDesc) -> EntityFile {
    if was == now {
        return file.clone();
    }
    let mut out = entity_file(now, &desc.materials);
    out.name.clone_from(&file.name);
    let (a, b) = (&was.transform, &now.transform);
    if a.rotation == b.rotation {
        out.rotation = file.rotation;
    }
    if a.translation == b.translation {
        out.position = file.position;
    }
    if a.scale == b.scale {
        out.scale = file.scale;
    }
    if (was.light, was.light_shadows) == (now.light, now.light_shadows) {
        out.light.clone_from(&file.light);
    }
    if was.material == now.material && same_material_names(file, &desc.materials, now) {
        out.material.clone_from(&file.material);
    }
    out
}

/// Whether the material `file` names is still the one `now` uses.
fn same_material_names(file: &EntityFile, materials: &[MaterialDesc], now: &EntityDesc) -> bool {
    let name = now
        .material
        .and_then(|i| materials.get(i as usize))
        .map(|m| &m.name);
    file.material.as_ref() == name
}

/// `text` with `new` written into it where it differs from `old` (the file's value).
fn patch_file(
    text: &str,
    old: &SceneFile,
    new: &SceneFile,
    matching: &[Option<usize>],
) -> Result<String, String> {
    let old_text = old.to_ron()?;
    let new_text = new.to_ron()?;
    let file_root = tree::parse(text)?;
    let old_root = tree::parse(&old_text)?;
    let new_root = tree::parse(&new_text)?;
    let newline = if text.contains("\r\n") { "\r\n" } else { "\n" };
    let doc = |text, node| Doc { text, node };
    let mut edits = Edits::default();
    for name in ["materials", "entities"] {
        let (Some(f), Some(o), Some(n)) = (
            file_root.field(text, name),
            old_root.field(&old_text, name),
            new_root.field(&new_text, name),
        ) else {
            return Err(format!("the scene has no {name} list"));
        };
        let materials: Vec<_>;
        let matching = match name {
            "materials" => {
                let was = old.materials.len();
                materials = (0..new.materials.len())
                    .map(|i| (i < was).then_some(i))
                    .collect();
                &materials
            }
            _ => matching,
        };
        let (f, o, n) = (
            doc(text, &f.value),
            doc(&old_text, &o.value),
            doc(&new_text, &n.value),
        );
        patch_list(f, o, n, matching, newline, &mut edits)?;
    }
    // The rest (spawn, sun) field by field. The lists, done above, are cut from both
    // serialisations so that they compare equal there.
    let (old_rest, old_rest_root) = without_lists(&old_text)?;
    let (new_rest, new_rest_root) = without_lists(&new_text)?;
    let layout = Layout {
        newline,
        inline: false,
    };
    patch_value(
        doc(text, &file_root),
        doc(&old_rest, &old_rest_root),
        doc(&new_rest, &new_rest_root),
        layout,
        &mut edits,
    );
    edits.apply(text)
}

/// Serialised scene text with its two lists emptied, and its tree.
fn without_lists(text: &str) -> Result<(String, tree::Node), String> {
    let root = tree::parse(text)?;
    let mut cut = Edits::default();
    for name in ["materials", "entities"] {
        if let Some(f) = root.field(text, name) {
            cut.replace(f.value.span.clone(), "[]".into());
        }
    }
    let text = cut.apply(text)?;
    let root = tree::parse(&text)?;
    Ok((text, root))
}

#[cfg(test)]
mod tests;
