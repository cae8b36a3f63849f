//! What each shadow map layer draws this frame: its casters culled to the layer's own
//! frustum (per cascade, per spot light), and whether a spot light's map from an
//! earlier frame still holds, so it is not drawn again.

use std::hash::{Hash, Hasher};
use std::ops::Range;

use glam::Mat4;

use crate::mesh::Shape;
use crate::render::culling::{CullStats, Frustum, WorldBox, visible_runs};
use crate::render::extract::InstanceRaw;

/// Which instances of which mesh one caster draw covers (what culling needs of it).
#[derive(Clone, Debug, PartialEq)]
pub struct CasterSpan {
    /// The mesh.
    pub shape: Shape,
    /// Triangles per instance.
    pub triangles: u32,
    /// Instances in the scene pass's instance buffer.
    pub instances: Range<u32>,
}

/// What a spot light's layer was last drawn from: if a frame asks for the same, the
/// map it holds is still right.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerKey {
    /// The layer's world → clip matrix (the light and its cone).
    clip: Mat4,
    /// Caster draws that had their meshes (a mesh that finishes loading casts too).
    draws: usize,
    /// Which instances it drew, and their matrices.
    casters: u64,
}

/// One layer's draws: for each caster draw, its runs of visible instances.
pub struct LayerDraws {
    /// Runs, flat, and where each caster draw's start (one more than draws).
    pub runs: Vec<Range<u32>>,
    /// Offsets into `runs` per caster draw.
    pub starts: Vec<usize>,
    /// Instances and triangles drawn and culled.
    pub stats: CullStats,
}

impl LayerDraws {
    /// Culls `draws` to `frustum` (none: every instance).
    pub fn cull(draws: &[CasterSpan], boxes: &[WorldBox], frustum: Option<&Frustum>) -> Self {
        let mut layer = Self {
            runs: Vec::new(),
            starts: Vec::with_capacity(draws.len() + 1),
            stats: CullStats::default(),
        };
        for draw in draws {
            layer.starts.push(layer.runs.len());
            let before = layer.runs.len();
            let seen = visible_runs(boxes, draw.instances.clone(), frustum, &mut layer.runs);
            let triangles = u64::from(draw.triangles);
            let culled = u64::from(draw.instances.len() as u32 - seen);
            layer.stats.draws += (layer.runs.len() - before) as u64;
            layer.stats.instances += u64::from(seen);
            layer.stats.triangles += u64::from(seen) * triangles;
            layer.stats.instances_culled += culled;
            layer.stats.triangles_culled += culled * triangles;
        }
        layer.starts.push(layer.runs.len());
        layer
    }

    /// The runs of caster draw `index`.
    pub fn runs_of(&self, index: usize) -> &[Range<u32>] {
        match (self.starts.get(index), self.starts.get(index + 1)) {
            (Some(&a), Some(&b)) => &self.runs[a..b],
            _ => &[],
        }
    }

    /// What this layer draws, as a key to compare with what it drew before.
    pub fn key(&self, clip: Mat4, draws: &[CasterSpan], instances: &[InstanceRaw]) -> LayerKey {
        let mut hasher = std::hash::DefaultHasher::new();
        for (index, draw) in draws.iter().enumerate() {
            draw.shape.hash(&mut hasher);
            for run in self.runs_of(index) {
                run.hash(&mut hasher);
                for i in run.clone() {
                    if let Some(instance) = instances.get(i as usize) {
                        bytemuck::bytes_of(instance).hash(&mut hasher);
                    }
                }
            }
        }
        LayerKey {
            clip,
            draws: draws.len(),
            casters: hasher.finish(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn draw(instances: Range<u32>) -> CasterSpan {
        CasterSpan {
            shape: Shape::Cube,
            triangles: 12,
            instances,
        }
    }

    fn at(x: f32) -> (WorldBox, InstanceRaw) {
        let model = Mat4::from_translation(Vec3::new(x, 0.0, -10.0));
        let instance = InstanceRaw {
            model: model.to_cols_array_2d(),
            inv_scale_sq: [1.0; 4],
        };
        (WorldBox::of(Shape::Cube, &instance), instance)
    }

    #[test]
    fn a_layer_draws_its_cone_and_knows_when_what_it_drew_changed() {
        let view = Mat4::look_to_rh(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y);
        let clip = Mat4::perspective_rh(60f32.to_radians(), 1.0, 0.1, 100.0) * view;
        let frustum = Frustum::from_clip(clip);
        let (boxes, mut instances): (Vec<_>, Vec<_>) = [0.0, 50.0, 1.0].map(at).into_iter().unzip();
        let draws = [draw(0..3)];
        let layer = LayerDraws::cull(&draws, &boxes, Some(&frustum));
        assert_eq!(
            layer.runs_of(0),
            [0..1, 2..3],
            "the one at x = 50 is outside"
        );
        assert_eq!(
            (layer.stats.instances, layer.stats.instances_culled),
            (2, 1)
        );
        assert_eq!(layer.stats.triangles_culled, 12, "a cube's 12 triangles");
        let key = layer.key(clip, &draws, &instances);
        // A caster outside the cone moves: the map still holds.
        instances[1] = at(60.0).1;
        assert_eq!(layer.key(clip, &draws, &instances), key);
        // One inside moves: it must be drawn again.
        instances[2] = at(1.5).1;
        assert_ne!(layer.key(clip, &draws, &instances), key);
        // So must a light that moved.
        let moved = Mat4::from_translation(Vec3::X) * clip;
        assert_ne!(
            layer.key(moved, &draws, &[at(0.0).1, at(50.0).1, at(1.0).1]),
            key
        );
    }
}
