//! Narrow phase: the time of impact of a moving box against a static one.
//!
//! The moving box is shrunk to a point and the target grown by its half extents
//! (Minkowski sum), so the sweep becomes a ray against a box: the slab test.

use glam::Vec3;

use super::aabb::Aabb;

/// Where a sweep first touches a box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepHit {
    /// Fraction of the motion travelled before contact, in `[0, 1]`.
    pub toi: f32,
    /// Unit normal of the face hit (axis-aligned, pointing out of the target).
    pub normal: Vec3,
    /// How far the boxes overlap across the contact, along the two other axes, at
    /// contact: the smaller of the two. Near zero means the contact is only an edge.
    pub contact_overlap: f32,
}

/// Sweeps `moving` by `motion` against `target`; `None` if it never touches, if it
/// moves away, or if it moves parallel along a face.
///
/// A box that already overlaps `target` is reported as a hit at `toi = 0` only when the
/// motion goes deeper along the axis of least overlap (so resting contact in a skin
/// zone stops further penetration but never blocks moving away).
pub fn sweep(moving: &Aabb, motion: Vec3, target: &Aabb) -> Option<SweepHit> {
    if !motion.is_finite() {
        return None;
    }
    let grown = target.expanded(moving.half_extents());
    let origin = moving.center();
    let (enter, exit, enter_axis) = slabs(origin, motion, &grown)?;
    if enter >= exit || exit <= 0.0 || enter > 1.0 {
        return None;
    }
    if enter < 0.0 {
        return start_inside(origin, motion, &grown, moving, target);
    }
    let mut normal = Vec3::ZERO;
    normal[enter_axis] = -motion[enter_axis].signum();
    let contact = moving.center() + motion * enter;
    Some(SweepHit {
        toi: enter,
        normal,
        contact_overlap: overlap_across(contact, moving.half_extents(), target, enter_axis),
    })
}

/// When the point `origin` moving by `motion` is inside `grown` (the slab test, in
/// fractions of the motion, unbounded): `(enter, exit, the axis it enters last by)`;
/// `None` if, moving parallel to an axis, it is outside that slab for good (touching
/// counts as outside).
pub fn slabs(origin: Vec3, motion: Vec3, grown: &Aabb) -> Option<(f32, f32, usize)> {
    let mut enter = f32::NEG_INFINITY;
    let mut exit = f32::INFINITY;
    let mut enter_axis = 0;
    for axis in 0..3 {
        let (o, d) = (origin[axis], motion[axis]);
        let (lo, hi) = (grown.min[axis], grown.max[axis]);
        if d == 0.0 {
            if o <= lo || o >= hi {
                return None;
            }
            continue;
        }
        let (mut t0, mut t1) = ((lo - o) / d, (hi - o) / d);
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        if t0 > enter {
            enter = t0;
            enter_axis = axis;
        }
        exit = exit.min(t1);
    }
    Some((enter, exit, enter_axis))
}

/// Whether `moving`, swept by `motion`, overlaps `target` (open boxes: touching is not
/// overlapping, as for [`Aabb::overlaps`]) at some time in `[0, 1]`: what a trigger
/// crossed within one step sees, where the boxes at both ends miss it.
pub fn overlaps_on_the_way(moving: &Aabb, motion: Vec3, target: &Aabb) -> bool {
    if !motion.is_finite() {
        return false;
    }
    let grown = target.expanded(moving.half_extents());
    slabs(moving.center(), motion, &grown)
        .is_some_and(|(enter, exit, _)| enter.max(0.0) < exit.min(1.0))
}

/// The box starts inside `grown`: hit at 0 if the motion goes deeper along the axis
/// of least overlap, otherwise let it move.
fn start_inside(
    origin: Vec3,
    motion: Vec3,
    grown: &Aabb,
    moving: &Aabb,
    target: &Aabb,
) -> Option<SweepHit> {
    let to_min = origin - grown.min;
    let to_max = grown.max - origin;
    let mut best = (f32::INFINITY, 0, 0.0);
    for axis in 0..3 {
        if to_min[axis] < best.0 {
            best = (to_min[axis], axis, -1.0);
        }
        if to_max[axis] < best.0 {
            best = (to_max[axis], axis, 1.0);
        }
    }
    let (_, axis, sign) = best;
    if motion[axis] * sign >= 0.0 {
        return None;
    }
    let mut normal = Vec3::ZERO;
    normal[axis] = sign;
    Some(SweepHit {
        toi: 0.0,
        normal,
        contact_overlap: overlap_across(origin, moving.half_extents(), target, axis),
    })
}

/// Smallest overlap of the two boxes on the axes other than `axis`.
fn overlap_across(center: Vec3, half: Vec3, target: &Aabb, axis: usize) -> f32 {
    let mut smallest = f32::INFINITY;
    for other in (0..3).filter(|&a| a != axis) {
        let lo = (center[other] - half[other]).max(target.min[other]);
        let hi = (center[other] + half[other]).min(target.max[other]);
        smallest = smallest.min(hi - lo);
    }
    smallest
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_at(center: Vec3) -> Aabb {
        Aabb::from_center_half_extents(center, Vec3::splat(0.5))
    }

    #[test]
    fn overlap_on_the_way_sees_a_box_passed_through_but_not_one_beside_or_beyond() {
        let thin = Aabb::new(Vec3::new(2.0, -0.5, -0.5), Vec3::new(2.1, 0.5, 0.5));
        let me = unit_at(Vec3::ZERO);
        assert!(
            overlaps_on_the_way(&me, Vec3::new(4.0, 0.0, 0.0), &thin),
            "through"
        );
        assert!(
            !overlaps_on_the_way(&me, Vec3::new(1.0, 0.0, 0.0), &thin),
            "short of it"
        );
        assert!(
            !overlaps_on_the_way(&me, Vec3::new(1.5, 0.0, 0.0), &thin),
            "touching only"
        );
        assert!(
            !overlaps_on_the_way(&me, Vec3::new(4.0, 4.0, 0.0), &thin),
            "over it"
        );
        assert!(
            !overlaps_on_the_way(&me, Vec3::new(-4.0, 0.0, 0.0), &thin),
            "away"
        );
        assert!(!overlaps_on_the_way(
            &me,
            Vec3::new(f32::NAN, 0.0, 0.0),
            &thin
        ));
        // Standing still inside, or starting inside: overlapping at time 0.
        let around = unit_at(Vec3::splat(0.2));
        assert!(overlaps_on_the_way(&me, Vec3::ZERO, &around));
        assert!(overlaps_on_the_way(&me, Vec3::new(-9.0, 0.0, 0.0), &around));
    }

    #[test]
    fn head_on_hit_time_and_normal() {
        let wall = unit_at(Vec3::new(3.0, 0.0, 0.0));
        let hit = sweep(&unit_at(Vec3::ZERO), Vec3::new(4.0, 0.0, 0.0), &wall).expect("hits");
        assert!(
            (hit.toi - 0.5).abs() < 1e-6,
            "gap of 2 m over 4 m of motion: {}",
            hit.toi
        );
        assert_eq!(hit.normal, Vec3::NEG_X);
        assert!(
            (hit.contact_overlap - 1.0).abs() < 1e-6,
            "full face contact"
        );
    }

    #[test]
    fn misses_short_motion_parallel_motion_and_moving_away() {
        let wall = unit_at(Vec3::new(3.0, 0.0, 0.0));
        let me = unit_at(Vec3::ZERO);
        assert_eq!(
            sweep(&me, Vec3::new(1.9, 0.0, 0.0), &wall),
            None,
            "stops short"
        );
        assert_eq!(sweep(&me, Vec3::new(-5.0, 0.0, 0.0), &wall), None, "away");
        assert_eq!(
            sweep(&me, Vec3::new(0.0, 5.0, 0.0), &wall),
            None,
            "parallel, beside"
        );
        assert_eq!(sweep(&me, Vec3::ZERO, &wall), None, "no motion");
    }

    #[test]
    fn exact_touch_moving_in_hits_at_zero_and_sliding_along_does_not() {
        let floor = Aabb::new(Vec3::new(-5.0, -1.0, -5.0), Vec3::new(5.0, 0.0, 5.0));
        let me = Aabb::new(Vec3::new(-0.3, 0.0, -0.3), Vec3::new(0.3, 1.8, 0.3));
        let hit = sweep(&me, Vec3::new(0.0, -0.1, 0.0), &floor).expect("pressing down");
        assert_eq!((hit.toi, hit.normal), (0.0, Vec3::Y));
        assert_eq!(
            sweep(&me, Vec3::new(1.0, 0.0, 0.0), &floor),
            None,
            "walking on top"
        );
        assert_eq!(
            sweep(&me, Vec3::new(0.0, 0.5, 0.0), &floor),
            None,
            "jumping off"
        );
    }

    #[test]
    fn thin_wall_at_bullet_speed() {
        let wall = Aabb::new(Vec3::new(10.0, -1.0, -1.0), Vec3::new(10.05, 1.0, 1.0));
        let me = unit_at(Vec3::ZERO);
        let hit = sweep(&me, Vec3::new(1000.0, 0.0, 0.0), &wall).expect("no tunnelling");
        let stop = me.center().x + 1000.0 * hit.toi;
        assert!(
            (stop - 9.5).abs() < 1e-3,
            "stops at the wall's face: {stop}"
        );
    }

    #[test]
    fn inside_start_blocks_only_deeper_motion() {
        let floor = Aabb::new(Vec3::new(-5.0, -1.0, -5.0), Vec3::new(5.0, 0.0, 5.0));
        let sunk = Aabb::new(Vec3::new(-0.3, -0.01, -0.3), Vec3::new(0.3, 1.79, 0.3));
        let hit = sweep(&sunk, Vec3::new(0.0, -1.0, 0.0), &floor).expect("deeper is blocked");
        assert_eq!((hit.toi, hit.normal), (0.0, Vec3::Y));
        assert_eq!(
            sweep(&sunk, Vec3::new(0.0, 1.0, 0.0), &floor),
            None,
            "out is free"
        );
    }

    #[test]
    fn edge_contact_reports_small_overlap() {
        // Feet level with the top of a box ahead: the side face is met only at its edge.
        let step = Aabb::new(Vec3::new(1.0, -1.0, -1.0), Vec3::new(2.0, 0.001, 1.0));
        let me = Aabb::new(Vec3::new(-0.3, 0.0, -0.3), Vec3::new(0.3, 1.8, 0.3));
        let hit = sweep(&me, Vec3::new(2.0, 0.0, 0.0), &step).expect("hits the lip");
        assert_eq!(hit.normal, Vec3::NEG_X);
        assert!(hit.contact_overlap < 0.002, "{}", hit.contact_overlap);
    }

    #[test]
    fn non_finite_motion_never_hits_or_panics() {
        let wall = unit_at(Vec3::new(3.0, 0.0, 0.0));
        let me = unit_at(Vec3::ZERO);
        for m in [Vec3::NAN, Vec3::INFINITY, Vec3::new(f32::NAN, 0.0, 0.0)] {
            assert_eq!(sweep(&me, m, &wall), None, "{m}");
        }
    }
}
