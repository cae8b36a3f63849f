//! Axis-aligned boxes: the shape of every static solid and of the player's body.
//!
//! Two overlap tests exist on purpose: [`Aabb::overlaps`] is strict (boxes that only
//! touch do not overlap, so a player resting on a floor is not "inside" it), and
//! [`Aabb::intersects_or_touches`] uses closed intervals (what a broad phase must
//! report, so a box at distance 0 is still a candidate for the sweep).

use glam::{Mat3, Quat, Vec3, Vec4};

/// Axis-aligned box, min ≤ max per axis.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Aabb {
    /// Corner with the smallest coordinate on every axis.
    pub min: Vec3,
    /// Corner with the largest coordinate on every axis.
    pub max: Vec3,
}

impl Aabb {
    /// The box spanned by two corners, sorted per axis so that `min ≤ max`. A NaN
    /// coordinate is kept (not dropped as `f32::min` would), so the box stays non-finite.
    pub fn new(a: Vec3, b: Vec3) -> Self {
        Self {
            min: nan_min(a, b),
            max: nan_max(a, b),
        }
    }

    /// The box around `center` reaching `|half|` along each axis.
    pub fn from_center_half_extents(center: Vec3, half: Vec3) -> Self {
        let half = half.abs();
        Self {
            min: center - half,
            max: center + half,
        }
    }

    /// Midpoint of the box.
    #[inline]
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Half the size along each axis.
    #[inline]
    pub fn half_extents(&self) -> Vec3 {
        (self.max - self.min) * 0.5
    }

    /// Edge lengths along each axis.
    #[inline]
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// Strict overlap: the interiors share volume; boxes that only touch do not overlap.
    #[inline]
    pub fn overlaps(&self, other: &Aabb) -> bool {
        self.min.cmplt(other.max).all() && other.min.cmplt(self.max).all()
    }

    /// Closed-interval test: true when the boxes share at least one point (touching counts).
    #[inline]
    pub fn intersects_or_touches(&self, other: &Aabb) -> bool {
        self.min.cmple(other.max).all() && other.min.cmple(self.max).all()
    }

    /// True when `other` lies wholly inside this box (closed intervals: a shared face
    /// counts as inside).
    #[inline]
    pub fn contains(&self, other: &Aabb) -> bool {
        self.min.cmple(other.min).all() && other.max.cmple(self.max).all()
    }

    /// The box grown by `margin` on every side (a Minkowski sum with a box of half size
    /// `margin`). A negative margin shrinks it; an axis shrunk past zero size collapses
    /// to its centre rather than turning inside out.
    #[inline]
    pub fn expanded(&self, margin: Vec3) -> Self {
        let min = self.min - margin;
        let max = self.max + margin;
        let center = self.center();
        let inverted = min.cmpgt(max);
        Self {
            min: Vec3::select(inverted, center, min),
            max: Vec3::select(inverted, center, max),
        }
    }

    /// The box moved by `offset` (same size; non-finite when `offset` is).
    #[inline]
    pub fn translated(&self, offset: Vec3) -> Self {
        Self {
            min: self.min + offset,
            max: self.max + offset,
        }
    }

    /// The smallest box containing both boxes (non-finite when either is).
    #[inline]
    pub fn union(&self, other: &Aabb) -> Self {
        Self {
            min: nan_min(self.min, other.min),
            max: nan_max(self.max, other.max),
        }
    }

    /// The region the box covers while moving by `motion`: the union of the box at its
    /// start and at its end (exact for a box translating along a straight line).
    #[inline]
    pub fn swept(&self, motion: Vec3) -> Self {
        self.union(&self.translated(motion))
    }

    /// True when every coordinate is finite (no NaN, no ±∞).
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }

    /// The smallest translation of `self` that separates the boxes: along the single axis
    /// of least overlap, signed (it points from `other` towards where `self` is pushed).
    /// After applying it the boxes touch, which [`Aabb::overlaps`] does not count.
    /// `None` when they do not overlap strictly. Ties between axes prefer x, then y, then z.
    pub fn penetration(&self, other: &Aabb) -> Option<Vec3> {
        if !self.overlaps(other) {
            return None;
        }
        // Push towards +axis by `up`, or towards −axis by `down`; both are > 0 here.
        let up = other.max - self.min;
        let down = self.max - other.min;
        let mut best = Vec3::ZERO;
        let mut best_len = f32::INFINITY;
        for axis in 0..3 {
            let (u, d) = (up[axis], down[axis]);
            // On a tie, push the way the centres already point.
            let prefer_up = u < d || (u == d && self.center()[axis] >= other.center()[axis]);
            let (len, signed) = if prefer_up { (u, u) } else { (d, -d) };
            if len < best_len {
                best_len = len;
                best = Vec3::ZERO;
                best[axis] = signed;
            }
        }
        Some(best)
    }

    /// World AABB of a mesh's local bounds under a TRS transform: rotation gives the enclosing box.
    ///
    /// The corners are sorted first, the scale's sign is irrelevant (a mirrored box covers
    /// the same region) and a zero scale flattens that axis. The rotation is normalized;
    /// one that cannot be (zero length, NaN) gives a non-finite box, which the broad
    /// phase rejects, rather than a guessed orientation.
    pub fn from_local_bounds(
        local_min: Vec3,
        local_max: Vec3,
        translation: Vec3,
        rotation: Quat,
        scale: Vec3,
    ) -> Self {
        let local = Self::new(local_min, local_max);
        let rotation = Quat::from_vec4(Vec4::from(rotation).normalize_or(Vec4::NAN));
        let linear = Mat3::from_quat(rotation) * Mat3::from_diagonal(scale);
        // Arvo's method: each world half extent is the |M|-weighted sum of local ones.
        let abs = Mat3::from_cols(
            linear.x_axis.abs(),
            linear.y_axis.abs(),
            linear.z_axis.abs(),
        );
        let center = translation + linear * local.center();
        Self::from_center_half_extents(center, abs * local.half_extents())
    }

    /// Scale a box per axis about its centre (hitbox scale: >1 makes interaction zones).
    /// The sign of `factor` is ignored; 0 collapses that axis to the centre.
    pub fn scaled_about_center(&self, factor: Vec3) -> Self {
        Self::from_center_half_extents(self.center(), self.half_extents() * factor.abs())
    }
}

/// Per-axis minimum that propagates NaN, unlike `Vec3::min`.
fn nan_min(a: Vec3, b: Vec3) -> Vec3 {
    Vec3::select(a.is_nan_mask() | a.cmple(b), a, b)
}

/// Per-axis maximum that propagates NaN, unlike `Vec3::max`.
fn nan_max(a: Vec3, b: Vec3) -> Vec3 {
    Vec3::select(a.is_nan_mask() | a.cmpge(b), a, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::FRAC_PI_2;
    use std::f32::consts::FRAC_PI_4;

    fn unit() -> Aabb {
        Aabb::new(Vec3::ZERO, Vec3::ONE)
    }

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).abs().max_element() <= tol
    }

    #[test]
    fn new_sorts_corners_and_accessors_agree() {
        let b = Aabb::new(Vec3::new(2.0, -1.0, 5.0), Vec3::new(-2.0, 3.0, 1.0));
        assert_eq!(b.min, Vec3::new(-2.0, -1.0, 1.0));
        assert_eq!(b.max, Vec3::new(2.0, 3.0, 5.0));
        assert_eq!(b.center(), Vec3::new(0.0, 1.0, 3.0));
        assert_eq!(b.size(), Vec3::new(4.0, 4.0, 4.0));
        assert_eq!(b.half_extents(), Vec3::splat(2.0));
        let c = Aabb::from_center_half_extents(Vec3::ONE, Vec3::new(-1.0, 2.0, 0.0));
        assert_eq!(
            c,
            Aabb::new(Vec3::new(0.0, -1.0, 1.0), Vec3::new(2.0, 3.0, 1.0))
        );
    }

    #[test]
    fn touching_faces_touch_but_do_not_overlap() {
        let a = unit();
        let b = Aabb::new(Vec3::new(1.0, 0.0, 0.0), Vec3::new(2.0, 1.0, 1.0));
        assert!(!a.overlaps(&b), "distance 0 is not overlap");
        assert!(a.intersects_or_touches(&b) && b.intersects_or_touches(&a));
        assert_eq!(a.penetration(&b), None);
        // Touching at a single corner point still counts as touching.
        let corner = Aabb::new(Vec3::ONE, Vec3::splat(2.0));
        assert!(a.intersects_or_touches(&corner) && !a.overlaps(&corner));
        let apart = Aabb::new(Vec3::new(1.0001, 0.0, 0.0), Vec3::new(2.0, 1.0, 1.0));
        assert!(!a.intersects_or_touches(&apart));
    }

    #[test]
    fn zero_size_boxes_inside_overlap_on_a_face_only_touch() {
        let inside = Aabb::new(Vec3::splat(0.5), Vec3::splat(0.5));
        assert!(inside.intersects_or_touches(&unit()) && inside.overlaps(&unit()));
        assert!(
            inside.penetration(&unit()).is_some(),
            "a point inside must be pushed out"
        );
        let on_face = Aabb::new(Vec3::new(1.0, 0.5, 0.5), Vec3::new(1.0, 0.5, 0.5));
        assert!(on_face.intersects_or_touches(&unit()) && !on_face.overlaps(&unit()));
        assert!(inside.intersects_or_touches(&inside) && !inside.overlaps(&inside));
    }

    #[test]
    fn penetration_is_the_least_overlap_axis_and_separates() {
        let floor = Aabb::new(Vec3::new(-10.0, -1.0, -10.0), Vec3::new(10.0, 0.0, 10.0));
        let player = Aabb::new(Vec3::new(0.0, -0.1, 0.0), Vec3::new(0.6, 1.7, 0.6));
        let push = player
            .penetration(&floor)
            .expect("sunk 0.1 m into the floor");
        assert!(close(push, Vec3::new(0.0, 0.1, 0.0), 1e-6), "{push}");
        let moved = player.translated(push);
        assert!(!moved.overlaps(&floor) && moved.intersects_or_touches(&floor));
        // From the other side the push is negative.
        let wall = Aabb::new(Vec3::new(1.0, -5.0, -5.0), Vec3::new(2.0, 5.0, 5.0));
        let body = Aabb::new(Vec3::new(0.5, 0.0, 0.0), Vec3::new(1.2, 1.0, 1.0));
        assert!(close(
            body.penetration(&wall).unwrap(),
            Vec3::new(-0.2, 0.0, 0.0),
            1e-6
        ));
    }

    #[test]
    fn expanded_swept_union_and_scaled() {
        let grown = unit().expanded(Vec3::new(0.5, 0.0, 1.0));
        assert_eq!(
            grown,
            Aabb::new(Vec3::new(-0.5, 0.0, -1.0), Vec3::new(1.5, 1.0, 2.0))
        );
        let collapsed = unit().expanded(Vec3::splat(-2.0));
        assert_eq!(collapsed, Aabb::new(Vec3::splat(0.5), Vec3::splat(0.5)));
        let swept = unit().swept(Vec3::new(-2.0, 0.0, 3.0));
        assert_eq!(
            swept,
            Aabb::new(Vec3::new(-2.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 4.0))
        );
        assert_eq!(unit().swept(Vec3::ZERO), unit());
        let far = Aabb::new(Vec3::splat(5.0), Vec3::splat(6.0));
        assert_eq!(unit().union(&far), Aabb::new(Vec3::ZERO, Vec3::splat(6.0)));
        let zone = unit().scaled_about_center(Vec3::new(2.0, -1.0, 0.0));
        assert_eq!(
            zone,
            Aabb::new(Vec3::new(-0.5, 0.0, 0.5), Vec3::new(1.5, 1.0, 0.5))
        );
    }

    #[test]
    fn contains_is_closed_and_needs_every_axis() {
        let big = Aabb::new(Vec3::splat(-1.0), Vec3::splat(2.0));
        assert!(big.contains(&unit()) && big.contains(&big));
        assert!(!unit().contains(&big));
        let poking = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 2.5, 1.0));
        assert!(!big.contains(&poking), "out on y only");
        let everything = Aabb::new(Vec3::NEG_INFINITY, Vec3::INFINITY);
        assert!(everything.contains(&big) && !big.contains(&everything));
        let nan = Aabb::new(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::ONE);
        assert!(!everything.contains(&nan), "NaN is inside nothing");
    }

    #[test]
    fn translated_moves_both_corners_and_keeps_the_size() {
        let by = Vec3::new(-2.0, 0.5, 1e5);
        let moved = unit().translated(by);
        assert_eq!(moved, Aabb::new(by, Vec3::ONE + by));
        assert_eq!(unit().translated(Vec3::ZERO), unit());
        assert!((moved.size() - unit().size()).abs().max_element() < 0.01);
        assert_eq!(moved.translated(-by).min, Vec3::ZERO);
        assert!(!unit().translated(Vec3::new(0.0, f32::NAN, 0.0)).is_finite());
    }

    #[test]
    fn nan_and_infinity_are_not_finite() {
        assert!(unit().is_finite());
        let nan = Aabb::new(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::ONE);
        assert!(!nan.is_finite());
        let inf = Aabb::new(Vec3::ZERO, Vec3::new(0.0, f32::INFINITY, 0.0));
        assert!(!inf.is_finite());
        assert!(!unit().expanded(Vec3::splat(f32::NAN)).is_finite());
        assert!(!Aabb::new(Vec3::ONE, Vec3::splat(f32::NAN)).is_finite());
        assert!(!unit().union(&nan).is_finite() && !nan.union(&unit()).is_finite());
        assert!(!unit().swept(Vec3::new(0.0, f32::NAN, 0.0)).is_finite());
    }

    #[test]
    fn rotations_of_90_and_45_degrees() {
        let (lo, hi) = (Vec3::new(-1.0, -0.5, -0.5), Vec3::new(1.0, 0.5, 0.5));
        let quarter = Quat::from_rotation_y(FRAC_PI_2);
        let b = Aabb::from_local_bounds(lo, hi, Vec3::new(10.0, 0.0, 0.0), quarter, Vec3::ONE);
        // The 2 m long x edge now lies along z.
        assert!(close(b.size(), Vec3::new(1.0, 1.0, 2.0), 1e-6), "{:?}", b);
        assert!(close(b.center(), Vec3::new(10.0, 0.0, 0.0), 1e-6));
        let eighth = Quat::from_rotation_y(FRAC_PI_4);
        let cube = Vec3::splat(0.5);
        let d = Aabb::from_local_bounds(-cube, cube, Vec3::ZERO, eighth, Vec3::ONE);
        let root2 = 2f32.sqrt();
        assert!(
            close(d.size(), Vec3::new(root2, 1.0, root2), 1e-6),
            "{:?}",
            d
        );
        // Off-centre local bounds: the centre is rotated too, (1, 0, 0) → (0, 0, −1).
        let off = Aabb::from_local_bounds(
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(1.5, 1.0, 1.0),
            Vec3::ZERO,
            quarter,
            Vec3::ONE,
        );
        assert!(
            close(off.center(), Vec3::new(0.5, 0.5, -1.0), 1e-6),
            "{:?}",
            off
        );
    }

    #[test]
    fn negative_and_zero_scale() {
        let (lo, hi) = (Vec3::ZERO, Vec3::ONE);
        let mirrored = Aabb::from_local_bounds(
            lo,
            hi,
            Vec3::ZERO,
            Quat::IDENTITY,
            Vec3::new(-2.0, 1.0, 1.0),
        );
        // x ∈ [0, 1] scaled by −2 covers [−2, 0].
        assert_eq!(
            mirrored,
            Aabb::new(Vec3::new(-2.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 1.0))
        );
        let flat =
            Aabb::from_local_bounds(lo, hi, Vec3::Y, Quat::IDENTITY, Vec3::new(1.0, 0.0, 1.0));
        assert_eq!(flat.size(), Vec3::new(1.0, 0.0, 1.0));
        assert_eq!(flat.min.y, 1.0);
        // Unsorted local corners and an unnormalized rotation still give the true box.
        let long_quat = Quat::from_xyzw(0.0, 0.0, 0.0, 3.0);
        let sorted = Aabb::from_local_bounds(hi, lo, Vec3::ZERO, long_quat, Vec3::ONE);
        assert!(close(sorted.min, lo, 1e-6) && close(sorted.max, hi, 1e-6));
        let zero_quat = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        let bad = Aabb::from_local_bounds(lo, hi, Vec3::ZERO, zero_quat, Vec3::ONE);
        assert!(!bad.is_finite(), "no orientation to guess");
    }

    #[test]
    fn small_boxes_at_one_hundred_kilometres() {
        let base = Vec3::new(1e5, 0.0, -1e5);
        let small = Aabb::new(base, base + Vec3::splat(0.05));
        assert!(small.size().min_element() > 0.04, "f32 keeps 5 cm at 1e5 m");
        let player = Aabb::from_center_half_extents(base + Vec3::splat(0.3), Vec3::splat(0.3));
        assert!(small.overlaps(&player) && small.intersects_or_touches(&player));
        let push = small.penetration(&player).expect("overlap");
        let moved = small.translated(push);
        assert!(!moved.overlaps(&player));
        let rotated = Aabb::from_local_bounds(
            Vec3::splat(-0.5),
            Vec3::splat(0.5),
            base,
            Quat::from_rotation_y(FRAC_PI_4),
            Vec3::ONE,
        );
        assert!(close(rotated.center(), base, 0.01));
        assert!((rotated.size().x - 2f32.sqrt()).abs() < 0.02);
    }
}
