//! Frustum culling: which instances a view can see, as Bevy culls each view.
//!
//! Each instance's world box is the mesh's model-space box carried through its model
//! matrix (centre transformed, half extents through the absolute 3×3: Arvo's bound,
//! never smaller than the instance). A view keeps the instances whose box meets every
//! plane of its frustum, and draws them as runs of consecutive instances, so nothing
//! is re-uploaded: the instance buffer stays as extracted. [`screen_rect`] bounds boxes
//! on screen, for passes that draw only around a few instances (the selection).

use std::ops::Range;

use glam::{Mat4, Vec2, Vec3, Vec4};

use crate::mesh::Shape;
use crate::render::extract::{Batch, InstanceRaw};

/// An instance's world-space box, as centre and half extents.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WorldBox {
    /// Centre, world space.
    pub center: Vec3,
    /// Half extents along the world axes.
    pub half: Vec3,
}

impl WorldBox {
    /// The box of `shape`'s model-space bounds under `instance`'s model matrix.
    pub fn of(shape: Shape, instance: &InstanceRaw) -> Self {
        let (lo, hi) = shape.local_bounds();
        let model = Mat4::from_cols_array_2d(&instance.model);
        let (center, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
        let abs = |c: Vec4| c.truncate().abs();
        Self {
            center: model.transform_point3(center),
            half: abs(model.x_axis) * half.x
                + abs(model.y_axis) * half.y
                + abs(model.z_axis) * half.z,
        }
    }

    /// Every instance's box, batch by batch (the order of `instances`).
    pub fn all(batches: &[Batch], instances: &[InstanceRaw]) -> Vec<Self> {
        let mut boxes = vec![Self::default(); instances.len()];
        for batch in batches {
            let range =
                batch.first_instance as usize..(batch.first_instance + batch.count) as usize;
            for i in range.filter(|&i| i < instances.len()) {
                boxes[i] = Self::of(batch.shape, &instances[i]);
            }
        }
        boxes
    }
}

/// The planes of a view's clip volume, each `n·p + d ≥ 0` inside.
#[derive(Clone, Debug, PartialEq)]
pub struct Frustum {
    planes: Vec<Vec4>,
}

impl Frustum {
    /// The frustum of `clip`, a world → clip matrix with wgpu's depth range (0..w);
    /// perspective, orthographic, reversed or infinite. A plane that bounds nothing
    /// (an infinite far plane) is left out.
    pub fn from_clip(clip: Mat4) -> Self {
        let row = |i| clip.row(i);
        let candidates = [
            row(3) + row(0),
            row(3) - row(0),
            row(3) + row(1),
            row(3) - row(1),
            row(2),
            row(3) - row(2),
        ];
        let planes = candidates
            .into_iter()
            .filter_map(|p| {
                let length = p.truncate().length();
                // Zero normal: all space is on one side (inside, for a real matrix).
                (length > 1e-12 && length.is_finite()).then(|| p / length)
            })
            .collect();
        Self { planes }
    }

    /// All of space: no plane bounds it (cut it with [`Frustum::and`]).
    pub fn everything() -> Self {
        Self { planes: Vec::new() }
    }

    /// This frustum cut further by `more` planes (`n·p + d ≥ 0` inside, any length).
    pub fn and(mut self, more: impl IntoIterator<Item = Vec4>) -> Self {
        self.planes.extend(more.into_iter().filter_map(|p| {
            let length = p.truncate().length();
            (length > 1e-12 && length.is_finite()).then(|| p / length)
        }));
        self
    }

    /// The planes, each `n·p + d ≥ 0` inside with a unit `n`.
    pub fn planes(&self) -> &[Vec4] {
        &self.planes
    }

    /// Whether any of `b` may be inside (conservative: a box near a corner may pass).
    pub fn meets(&self, b: &WorldBox) -> bool {
        self.planes.iter().all(|p| {
            let n = p.truncate();
            n.dot(b.center) + p.w >= -n.abs().dot(b.half)
        })
    }
}

/// How many instances and triangles a view drew and how many it culled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct CullStats {
    /// Draw calls issued.
    pub draws: u64,
    /// Instances drawn.
    pub instances: u64,
    /// Instances left out.
    pub instances_culled: u64,
    /// Triangles drawn.
    pub triangles: u64,
    /// Triangles left out.
    pub triangles_culled: u64,
}

impl std::ops::AddAssign for CullStats {
    fn add_assign(&mut self, other: Self) {
        self.draws += other.draws;
        self.instances += other.instances;
        self.instances_culled += other.instances_culled;
        self.triangles += other.triangles;
        self.triangles_culled += other.triangles_culled;
    }
}

/// The runs of consecutive instances of `range` whose boxes meet `frustum` (all of
/// `range`, as one run, without a frustum), appended to `runs`; returns how many
/// instances they hold.
pub fn visible_runs(
    boxes: &[WorldBox],
    range: Range<u32>,
    frustum: Option<&Frustum>,
    runs: &mut Vec<Range<u32>>,
) -> u32 {
    let Some(frustum) = frustum else {
        let count = range.len() as u32;
        if count > 0 {
            runs.push(range);
        }
        return count;
    };
    let mut visible = 0;
    let mut open: Option<u32> = None;
    for i in range.clone() {
        // An instance without a box (none was computed yet) is kept: never cull blind.
        let seen = boxes.get(i as usize).is_none_or(|b| frustum.meets(b));
        match (seen, open) {
            (true, None) => open = Some(i),
            (false, Some(start)) => {
                runs.push(start..i);
                open = None;
            }
            _ => {}
        }
        visible += u32::from(seen);
    }
    if let Some(start) = open {
        runs.push(start..range.end);
    }
    visible
}

/// The pixel rectangle `[x, y, width, height]` that holds every box of `boxes` as
/// `view_proj` projects it onto a `size` target, widened by `pad` pixels and clipped
/// to the target; the whole target when a corner is behind the eye, `None` when
/// nothing of it is on screen.
pub fn screen_rect(
    view_proj: Mat4,
    boxes: impl IntoIterator<Item = WorldBox>,
    size: (u32, u32),
    pad: f32,
) -> Option<[u32; 4]> {
    let extent = Vec2::new(size.0 as f32, size.1 as f32);
    let (mut lo, mut hi) = (Vec2::INFINITY, Vec2::NEG_INFINITY);
    for b in boxes {
        for corner in 0..8 {
            let sign = Vec3::new(
                if corner & 1 == 0 { -1.0 } else { 1.0 },
                if corner & 2 == 0 { -1.0 } else { 1.0 },
                if corner & 4 == 0 { -1.0 } else { 1.0 },
            );
            let clip = view_proj * (b.center + b.half * sign).extend(1.0);
            // A corner at or behind the eye (or not a number) projects nowhere useful:
            // take it all.
            if clip.w.is_nan() || clip.w <= 1e-6 {
                return Some([0, 0, size.0, size.1]);
            }
            let ndc = clip.truncate().truncate() / clip.w;
            let pixel = Vec2::new(0.5 + 0.5 * ndc.x, 0.5 - 0.5 * ndc.y) * extent;
            (lo, hi) = (lo.min(pixel), hi.max(pixel));
        }
    }
    let lo = (lo - pad).max(Vec2::ZERO).floor();
    let hi = (hi + pad).min(extent).ceil();
    (hi.x > lo.x && hi.y > lo.y).then(|| {
        let (w, h) = (hi - lo).into();
        [lo.x as u32, lo.y as u32, w as u32, h as u32]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    fn instance(scale: Vec3, rotation: Quat, translation: Vec3) -> InstanceRaw {
        let model = Mat4::from_scale_rotation_translation(scale, rotation, translation);
        InstanceRaw {
            model: model.to_cols_array_2d(),
            inv_scale_sq: (Vec3::ONE / (scale * scale)).extend(0.0).to_array(),
        }
    }

    fn camera() -> Mat4 {
        let view = Mat4::look_to_rh(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y);
        Mat4::perspective_infinite_reverse_rh(90f32.to_radians(), 1.0, 0.1) * view
    }

    fn cube_at(p: Vec3, scale: f32) -> WorldBox {
        WorldBox::of(
            Shape::Cube,
            &instance(Vec3::splat(scale), Quat::IDENTITY, p),
        )
    }

    #[test]
    fn a_perspective_view_keeps_what_it_sees_and_straddles() {
        let f = Frustum::from_clip(camera());
        assert_eq!(f.planes.len(), 5, "the infinite far plane bounds nothing");
        assert!(f.meets(&cube_at(Vec3::new(0.0, 0.0, -10.0), 1.0)), "ahead");
        assert!(
            f.meets(&cube_at(Vec3::new(0.0, 0.0, -1e6), 1.0)),
            "far ahead"
        );
        assert!(!f.meets(&cube_at(Vec3::new(0.0, 0.0, 10.0), 1.0)), "behind");
        assert!(
            !f.meets(&cube_at(Vec3::new(20.0, 0.0, -10.0), 1.0)),
            "far right"
        );
        // 90° wide: the right plane is x = -z. A cube centred just outside it, whose
        // corner reaches in, straddles the edge and is kept.
        assert!(f.meets(&cube_at(Vec3::new(10.6, 0.0, -10.0), 1.0)));
        assert!(!f.meets(&cube_at(Vec3::new(11.5, 0.0, -10.0), 1.0)));
        // Behind, but big enough to reach in front of the near plane.
        assert!(f.meets(&cube_at(Vec3::new(0.0, 0.0, 2.0), 5.0)));
    }

    #[test]
    fn an_orthographic_view_bounds_all_six_sides() {
        let view = Mat4::look_to_rh(Vec3::new(0.0, 50.0, 0.0), Vec3::NEG_Y, Vec3::Z);
        let f = Frustum::from_clip(Mat4::orthographic_rh(-5.0, 5.0, -5.0, 5.0, 1.0, 100.0) * view);
        assert_eq!(f.planes.len(), 6);
        assert!(f.meets(&cube_at(Vec3::ZERO, 1.0)));
        assert!(
            !f.meets(&cube_at(Vec3::new(0.0, -60.0, 0.0), 1.0)),
            "beyond far"
        );
        assert!(
            !f.meets(&cube_at(Vec3::new(0.0, 60.0, 0.0), 1.0)),
            "behind near"
        );
        assert!(!f.meets(&cube_at(Vec3::new(7.0, 0.0, 0.0), 1.0)), "beside");
    }

    #[test]
    fn a_rotated_instance_s_box_holds_every_corner() {
        let rotation = Quat::from_euler(glam::EulerRot::YXZ, 0.7, 0.3, -0.4);
        let instance = instance(Vec3::new(2.0, 0.5, 3.0), rotation, Vec3::new(1.0, 2.0, 3.0));
        let b = WorldBox::of(Shape::Cube, &instance);
        let model = Mat4::from_cols_array_2d(&instance.model);
        for i in 0..8 {
            let corner = Vec3::new(
                if i & 1 == 0 { -0.5 } else { 0.5 },
                if i & 2 == 0 { -0.5 } else { 0.5 },
                if i & 4 == 0 { -0.5 } else { 0.5 },
            );
            let d = (model.transform_point3(corner) - b.center).abs();
            assert!(
                d.cmple(b.half + 1e-5).all(),
                "corner {i}: {d} outside {}",
                b.half
            );
        }
    }

    #[test]
    fn runs_are_the_consecutive_visible_instances() {
        let f = Frustum::from_clip(camera());
        let (ahead, behind) = (Vec3::new(0.0, 0.0, -10.0), Vec3::new(0.0, 0.0, 10.0));
        let boxes: Vec<WorldBox> = [ahead, ahead, behind, ahead, behind, behind, ahead]
            .into_iter()
            .map(|p| cube_at(p, 1.0))
            .collect();
        let mut runs = Vec::new();
        assert_eq!(visible_runs(&boxes, 0..7, Some(&f), &mut runs), 4);
        assert_eq!(runs, [0..2, 3..4, 6..7]);
        runs.clear();
        assert_eq!(visible_runs(&boxes, 2..3, Some(&f), &mut runs), 0);
        assert!(runs.is_empty());
        assert_eq!(visible_runs(&boxes, 1..6, None, &mut runs), 5, "off: all");
        assert_eq!(runs, vec![1..6]);
        runs.clear();
        assert_eq!(
            visible_runs(&[], 0..3, Some(&f), &mut runs),
            3,
            "no boxes: kept"
        );
    }

    fn view() -> Mat4 {
        crate::render::extract::view_projection(
            &crate::render::extract::CameraView::default(),
            16.0 / 9.0,
        )
    }

    #[test]
    fn a_box_ahead_gets_a_padded_rectangle_around_its_projection() {
        // The default camera is at (0, 1.7, 5) looking down −Z: a box on the axis
        // projects onto the middle of the target.
        let b = WorldBox {
            center: Vec3::new(0.0, 1.7, 0.0),
            half: Vec3::splat(0.5),
        };
        let [x, y, w, h] = screen_rect(view(), [b], (320, 180), 3.0).expect("on screen");
        let (cx, cy) = (x as f32 + w as f32 / 2.0, y as f32 + h as f32 / 2.0);
        assert!(
            (cx - 160.0).abs() <= 1.0 && (cy - 90.0).abs() <= 1.0,
            "{x},{y} {w}x{h}"
        );
        // The near face, 1 m tall at 4.5 m under a 70° field of view on 180 lines, is
        // 180 / (2 tan 35°) / 4.5 ≈ 28.6 px; the 3 px pads make it about 35.
        assert!((33..=37).contains(&h), "{h} px tall");
    }

    #[test]
    fn a_box_behind_the_eye_takes_the_whole_target_and_one_beside_it_none() {
        let around = WorldBox {
            center: Vec3::new(0.0, 1.7, 5.0),
            half: Vec3::splat(1.0),
        };
        assert_eq!(
            screen_rect(view(), [around], (320, 180), 3.0),
            Some([0, 0, 320, 180]),
            "the eye is inside the box"
        );
        let aside = WorldBox {
            center: Vec3::new(100.0, 1.7, 0.0),
            half: Vec3::splat(0.5),
        };
        assert_eq!(screen_rect(view(), [aside], (320, 180), 3.0), None);
        assert_eq!(screen_rect(view(), [], (320, 180), 3.0), None, "no boxes");
    }
}
