//! The character controller: a Quake-style slide move of a box through static boxes.
//!
//! Everything runs in a frame centred on the player (`origin`, f64), so the f32 sweep
//! math keeps millimetre precision anywhere in a 100 km world.

use glam::{DVec3, Vec3};

use super::aabb::Aabb;
use super::colliders::{Collider, Colliders, to_world};
use super::narrow::{SweepHit, sweep};

/// Gap kept between the player and solid surfaces, metres.
pub const SKIN: f32 = 0.01;
/// A contact whose overlap with the skin-grown box, on an axis across the contact, is
/// less than this — and that the motion does not deepen on that axis — only grazes the
/// box's lip: the seam between two floor tiles or two blocks of a wall, or the edge of a
/// box the player slides past. It is ignored so the player never snags on internal
/// edges. Being below [`SKIN`], such an overlap never reaches the real box, so ignoring
/// it cannot let the player into a solid.
pub const EDGE_TOLERANCE: f32 = 0.5 * SKIN;
/// Slide iterations per move: floor, wall and a second wall (a corner).
pub const MAX_SLIDES: usize = 4;
/// Overlap with a solid deeper than this, metres, is "inside" it and repaired by
/// [`push_out`]; shallower overlap is rounding at a contact, which the sweeps handle.
pub const INSIDE_DEPTH: f32 = 1e-4;
/// Gathers one step may make while the push out of a solid keeps leaving the region
/// gathered so far (each one widens it to where the push goes).
const MAX_GATHERS: usize = 4;
/// Shortest per-axis exits combined pairwise by [`push_out`]'s two-axis search.
const PAIR_EXITS: usize = 12;

/// What a move did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MoveResult {
    /// Displacement actually made (relative to the origin).
    pub offset: Vec3,
    /// Fraction of the requested motion's length that was travelled before the first
    /// hit (1 if nothing was hit): the time of impact within the step.
    pub first_toi: f32,
    /// Normals of the surfaces hit, in order (up to [`MAX_SLIDES`]).
    pub normals: [Vec3; MAX_SLIDES],
    /// How many of `normals` are set.
    pub hits: usize,
}

/// The solid boxes near a move, in the player's local frame, grown by the skin.
pub struct Obstacles {
    boxes: Vec<Aabb>,
    /// Local region whose every solid is in `boxes` (unbounded for explicit lists).
    reach: Aabb,
}

impl Obstacles {
    /// The region a box `body` (local frame) can touch in one step: moving by `motion`,
    /// stepping up or snapping down by `step_height`, plus a margin for the skin and
    /// the ground probe.
    pub fn reach(body: &Aabb, motion: Vec3, step_height: f32) -> Aabb {
        let climb = Vec3::Y * step_height.clamp(0.0, 10.0);
        body.swept(motion)
            .swept(climb)
            .swept(-climb)
            .expanded(Vec3::splat(4.0 * SKIN))
    }

    /// Gathers the solids that a box `body` (local to `origin`) can reach in one step
    /// (see [`Obstacles::reach`]).
    pub fn gather(
        colliders: &mut Colliders,
        origin: DVec3,
        body: &Aabb,
        motion: Vec3,
        step_height: f32,
    ) -> Self {
        Self::gather_region(colliders, origin, &Self::reach(body, motion, step_height))
    }

    /// Gathers every solid touching `reach`, a region local to `origin`.
    pub fn gather_region(colliders: &mut Colliders, origin: DVec3, reach: &Aabb) -> Self {
        let world = to_world(reach, origin).expanded(Vec3::splat(1e-3));
        let mut boxes = Vec::new();
        colliders.for_each_near(origin, &world, |_, c: Collider| {
            if c.solid {
                boxes.push(c.aabb.expanded(Vec3::splat(SKIN)));
            }
        });
        Self {
            boxes,
            reach: *reach,
        }
    }

    /// Obstacles from explicit local boxes (tests and benchmarks): the whole world.
    pub fn from_boxes(boxes: impl IntoIterator<Item = Aabb>) -> Self {
        Self {
            boxes: boxes
                .into_iter()
                .map(|b| b.expanded(Vec3::splat(SKIN)))
                .collect(),
            reach: Aabb::new(Vec3::NEG_INFINITY, Vec3::INFINITY),
        }
    }

    /// Whether every solid touching `region` (local frame) is among these obstacles.
    pub fn covers(&self, region: &Aabb) -> bool {
        self.reach.contains(region)
    }

    /// The earliest hit of `body` moving by `motion`, ignoring edge-only side contacts.
    pub fn first_hit(&self, body: &Aabb, motion: Vec3) -> Option<SweepHit> {
        let mut best: Option<SweepHit> = None;
        for target in &self.boxes {
            let Some(hit) = sweep(body, motion, target) else {
                continue;
            };
            if is_lip(body, motion * hit.toi, motion, target, &hit) {
                continue;
            }
            if best.is_none_or(|b| hit.toi < b.toi) {
                best = Some(hit);
            }
        }
        best
    }

    /// Whether a short downward probe from `body` lands on a walkable top face.
    pub fn ground_below(&self, body: &Aabb) -> bool {
        self.first_hit(body, Vec3::new(0.0, -2.0 * SKIN, 0.0))
            .is_some_and(|hit| hit.normal.y > 0.7)
    }
}

/// How far `body` must drop to stand on a walkable top face at most `max_drop` below
/// its skin (walking down a stair or kerb); `None` when there is none that close.
///
/// Without it a player walking off a 0.3 m step is airborne for a few steps: no
/// coyote-free jump, a "falling" state and a bump the camera shows.
pub fn ground_snap(obstacles: &Obstacles, body: &Aabb, max_drop: f32) -> Option<f32> {
    if !max_drop.is_finite() || max_drop <= 0.0 {
        return None;
    }
    // The body rests SKIN above a top face; the probe reaches SKIN past that.
    let probe = -(max_drop + 2.0 * SKIN);
    let hit = obstacles.first_hit(body, Vec3::new(0.0, probe, 0.0))?;
    (hit.normal.y > 0.7).then(|| -probe * hit.toi)
}

/// Whether the contact of `body` (moved by `at`) with `target` only grazes its lip:
/// on some axis across the contact the overlap is under [`EDGE_TOLERANCE`] and `motion`
/// does not deepen it.
fn is_lip(body: &Aabb, at: Vec3, motion: Vec3, target: &Aabb, hit: &SweepHit) -> bool {
    (0..3).filter(|&axis| hit.normal[axis] == 0.0).any(|axis| {
        let (lo, hi) = (body.min[axis] + at[axis], body.max[axis] + at[axis]);
        let overlap = hi.min(target.max[axis]) - lo.max(target.min[axis]);
        let toward = if target.center()[axis] < (lo + hi) * 0.5 {
            -1.0
        } else {
            1.0
        };
        overlap < EDGE_TOLERANCE && motion[axis] * toward <= 1e-7
    })
}

/// Moves `body` (local frame) by `motion`, sliding along what it hits; removes the
/// velocity component into each surface hit.
pub fn slide_move(
    obstacles: &Obstacles,
    body: &Aabb,
    motion: Vec3,
    velocity: &mut Vec3,
) -> MoveResult {
    let mut result = MoveResult {
        first_toi: 1.0,
        ..Default::default()
    };
    if !motion.is_finite() {
        return result;
    }
    let mut remaining = motion;
    for _ in 0..MAX_SLIDES {
        if remaining.length_squared() < 1e-14 {
            break;
        }
        let moved = body.translated(result.offset);
        let Some(hit) = obstacles.first_hit(&moved, remaining) else {
            result.offset += remaining;
            break;
        };
        if result.hits == 0 {
            result.first_toi = hit.toi;
        }
        result.offset += remaining * hit.toi;
        remaining *= 1.0 - hit.toi;
        let n = hit.normal;
        result.normals[result.hits] = n;
        result.hits += 1;
        remaining = clip(remaining, &result.normals[..result.hits]);
        *velocity = clip(*velocity, &result.normals[..result.hits]);
    }
    result
}

/// A slide move that may climb a ledge up to `step_height` (a stair, a kerb): when the
/// plain move is stopped by a wall while on the ground, it also tries up, across and
/// back down, and keeps that if it gets further and ends standing on a top face —
/// the ledge's, or, when one step carries the body over all of a low obstacle, the
/// ground beyond it, at the height it started.
pub fn step_move(
    obstacles: &Obstacles,
    body: &Aabb,
    motion: Vec3,
    velocity: &mut Vec3,
    step_height: f32,
) -> MoveResult {
    let mut plain_velocity = *velocity;
    let plain = slide_move(obstacles, body, motion, &mut plain_velocity);
    let blocked = plain.normals[..plain.hits].iter().any(|n| n.y == 0.0);
    if !blocked || step_height <= 0.0 || !step_height.is_finite() {
        *velocity = plain_velocity;
        return plain;
    }
    let mut scratch = Vec3::ZERO;
    let up = slide_move(obstacles, body, Vec3::Y * step_height, &mut scratch).offset;
    let raised = body.translated(up);
    let mut across_velocity = *velocity;
    let across = slide_move(
        obstacles,
        &raised,
        Vec3::new(motion.x, 0.0, motion.z),
        &mut across_velocity,
    );
    let over = raised.translated(across.offset);
    let down = slide_move(
        obstacles,
        &over,
        Vec3::new(0.0, -up.y - 2.0 * SKIN, 0.0),
        &mut scratch,
    );
    let landed = over.translated(down.offset);
    let flat = |o: Vec3| Vec3::new(o.x, 0.0, o.z).length();
    let stepped = up + across.offset + down.offset;
    let further = flat(stepped) > flat(plain.offset) + 1e-4;
    if further && obstacles.ground_below(&landed) {
        *velocity = Vec3::new(across_velocity.x, 0.0, across_velocity.z);
        return MoveResult {
            offset: stepped,
            first_toi: plain.first_toi,
            normals: plain.normals,
            hits: plain.hits,
        };
    }
    *velocity = plain_velocity;
    plain
}

/// Removes the parts of `v` going into any of `planes`; with two planes the motion
/// follows their crease, with three or more (a corner) it stops.
fn clip(v: Vec3, planes: &[Vec3]) -> Vec3 {
    let into = |v: Vec3, n: Vec3| {
        let d = v.dot(n);
        if d < 0.0 { v - n * d } else { v }
    };
    let mut out = v;
    for &n in planes {
        out = into(out, n);
    }
    // Clipping against a later plane can push back into an earlier one: follow the
    // crease of the last two, or stop in a corner.
    let violated = planes.iter().any(|n| out.dot(*n) < -1e-6);
    if !violated || planes.len() < 2 {
        return out;
    }
    let crease = planes[planes.len() - 2].cross(planes[planes.len() - 1]);
    if crease.length_squared() < 1e-12 {
        out
    } else if planes.len() >= 3 {
        Vec3::ZERO
    } else {
        let crease = crease.normalize();
        crease * crease.dot(v)
    }
}

/// The obstacles of one step and the push out of any solid `body` starts in (see
/// [`push_out`]): gathered again, wider, while the push or the step after it reaches
/// beyond what was gathered, so a long push cannot end in a box it never saw.
pub fn gather_and_push_out(
    colliders: &mut Colliders,
    origin: DVec3,
    body: &Aabb,
    motion: Vec3,
    step_height: f32,
) -> (Obstacles, Option<Vec3>) {
    let mut obstacles = Obstacles::gather(colliders, origin, body, motion, step_height);
    let mut push = push_out(&obstacles, body);
    for _ in 1..MAX_GATHERS {
        let Some(p) = push else {
            break;
        };
        let need = Obstacles::reach(&body.translated(p), motion, step_height)
            .union(&Obstacles::reach(body, p, 0.0));
        if obstacles.covers(&need) {
            break;
        }
        let wider = obstacles.reach.union(&need);
        obstacles = Obstacles::gather_region(colliders, origin, &wider);
        push = push_out(&obstacles, body);
    }
    (obstacles, push)
}

/// The shortest push that takes `body` out of every solid it overlaps by more than
/// [`INSIDE_DEPTH`], ending a skin clear of the faces it leaves by. It moves along one
/// axis, or along two where that is shorter (out of a floor and a wall at once), and
/// never passes through a solid `body` did not start in: a box moved onto the player
/// squeezes it out the free way, not through the wall behind it.
///
/// `None` when `body` is free, and also when every way out found crosses another solid
/// (crushed between solids): staying put is better than ending on the far side of one.
pub fn push_out(obstacles: &Obstacles, body: &Aabb) -> Option<Vec3> {
    let shrink = Vec3::splat(-SKIN);
    let inside = |b: &Aabb, solid: &Aabb| {
        b.penetration(solid)
            .is_some_and(|p| p.length() > INSIDE_DEPTH)
    };
    // The common case, free, allocates nothing.
    if !obstacles
        .boxes
        .iter()
        .any(|g| inside(body, &g.expanded(shrink)))
    {
        return None;
    }
    let solids: Vec<Aabb> = obstacles.boxes.iter().map(|g| g.expanded(shrink)).collect();
    let started_in: Vec<bool> = solids.iter().map(|s| inside(body, s)).collect();
    let valid = |push: Vec3| {
        let end = body.translated(push);
        // A contact earlier than half a skin before the end means the path crossed it.
        let crossed_before = 1.0 - 0.5 * SKIN / push.length().max(SKIN);
        solids.iter().zip(&started_in).all(|(solid, &was_in)| {
            !inside(&end, solid)
                && (was_in || sweep(body, push, solid).is_none_or(|h| h.toi >= crossed_before))
        })
    };
    // Every way out of every solid along each axis, shortest first.
    let mut exits: [Vec<f32>; 3] = Default::default();
    for solid in &solids {
        for (axis, list) in exits.iter_mut().enumerate() {
            let up = solid.max[axis] - body.min[axis] + SKIN;
            let down = solid.min[axis] - body.max[axis] - SKIN;
            list.extend([up].into_iter().filter(|&d| d > 0.0));
            list.extend([down].into_iter().filter(|&d| d < 0.0));
        }
    }
    for list in &mut exits {
        list.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
        list.dedup();
    }
    let along = |axis: usize, d: f32| {
        let mut v = Vec3::ZERO;
        v[axis] = d;
        v
    };
    let mut singles: Vec<Vec3> = (0..3)
        .flat_map(|axis| exits[axis].iter().map(move |&d| along(axis, d)))
        .collect();
    singles.sort_by(|a, b| a.length_squared().total_cmp(&b.length_squared()));
    let single = singles.into_iter().find(|&p| valid(p));
    let limit = single.map_or(f32::INFINITY, |p| p.length_squared());
    let mut pairs = Vec::new();
    for (a, b) in [(0, 1), (0, 2), (1, 2)] {
        for &da in exits[a].iter().take(PAIR_EXITS) {
            for &db in exits[b].iter().take(PAIR_EXITS) {
                let p = along(a, da) + along(b, db);
                if p.length_squared() < limit {
                    pairs.push(p);
                }
            }
        }
    }
    pairs.sort_by(|a, b| a.length_squared().total_cmp(&b.length_squared()));
    pairs.into_iter().find(|&p| valid(p)).or(single)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 0.6 × 1.8 × 0.6 player standing with feet at `feet` (local frame).
    fn player(feet: Vec3) -> Aabb {
        Aabb::new(
            feet - Vec3::new(0.3, 0.0, 0.3),
            feet + Vec3::new(0.3, 1.8, 0.3),
        )
    }

    fn floor_tile(x0: f32, x1: f32) -> Aabb {
        Aabb::new(Vec3::new(x0, -1.0, -5.0), Vec3::new(x1, 0.0, 5.0))
    }

    #[test]
    fn falling_onto_a_floor_rests_at_the_skin() {
        let obstacles = Obstacles::from_boxes([floor_tile(-5.0, 5.0)]);
        let mut v = Vec3::new(0.0, -20.0, 0.0);
        let r = slide_move(
            &obstacles,
            &player(Vec3::new(0.0, 1.0, 0.0)),
            Vec3::new(0.0, -3.0, 0.0),
            &mut v,
        );
        assert!(
            (r.offset.y + 1.0 - SKIN).abs() < 1e-5,
            "stops skin above: {}",
            r.offset.y
        );
        assert_eq!(v.y, 0.0, "landing removes the downward speed");
        assert!(obstacles.ground_below(&player(Vec3::Y).translated(r.offset)));
    }

    #[test]
    fn seam_between_floor_tiles_does_not_snag() {
        let obstacles = Obstacles::from_boxes([floor_tile(-5.0, 0.0), floor_tile(0.0, 5.0)]);
        let start = player(Vec3::new(-2.0, SKIN, 0.0));
        let mut v = Vec3::new(4.0, 0.0, 0.0);
        let r = slide_move(&obstacles, &start, Vec3::new(4.0, -0.001, 0.0), &mut v);
        assert!(
            (r.offset.x - 4.0).abs() < 1e-5,
            "walked across the seam: {}",
            r.offset.x
        );
        assert_eq!(v.x, 4.0, "no speed lost at the seam");
    }

    #[test]
    fn wall_at_45_degrees_slides_at_the_cosine() {
        let wall = Aabb::new(Vec3::new(1.0, 0.0, -10.0), Vec3::new(2.0, 3.0, 10.0));
        let obstacles = Obstacles::from_boxes([wall]);
        let dir = Vec3::new(1.0, 0.0, 1.0).normalize();
        let mut v = dir * 4.0;
        let r = slide_move(
            &obstacles,
            &player(Vec3::new(0.0, 0.0, 0.0)),
            dir * 4.0,
            &mut v,
        );
        assert!(
            (v.z - 4.0 * dir.z).abs() < 1e-5 && v.x == 0.0,
            "slides along z at 4·cos45°: {v}"
        );
        assert!(
            r.offset.x <= 1.0 - 0.3 - SKIN + 1e-5,
            "stays out of the wall"
        );
    }

    #[test]
    fn corner_stops_both_axes() {
        let a = Aabb::new(Vec3::new(1.0, 0.0, -10.0), Vec3::new(2.0, 3.0, 10.0));
        let b = Aabb::new(Vec3::new(-10.0, 0.0, 1.0), Vec3::new(10.0, 3.0, 2.0));
        let obstacles = Obstacles::from_boxes([a, b]);
        let mut v = Vec3::new(5.0, 0.0, 5.0);
        let r = slide_move(
            &obstacles,
            &player(Vec3::ZERO),
            Vec3::new(5.0, 0.0, 5.0),
            &mut v,
        );
        assert!(
            r.offset.x <= 0.7 - SKIN + 1e-5 && r.offset.z <= 0.7 - SKIN + 1e-5,
            "{:?}",
            r.offset
        );
        assert!(
            v.x.abs() < 1e-6 && v.z.abs() < 1e-6,
            "no speed into a corner: {v}"
        );
    }

    #[test]
    fn steps_up_a_kerb_but_not_a_wall() {
        let kerb = Aabb::new(Vec3::new(0.5, 0.0, -5.0), Vec3::new(5.0, 0.25, 5.0));
        let obstacles = Obstacles::from_boxes([floor_tile(-5.0, 5.0), kerb]);
        let start = player(Vec3::new(0.0, SKIN, 0.0));
        let mut v = Vec3::new(4.0, 0.0, 0.0);
        let r = step_move(&obstacles, &start, Vec3::new(0.5, -0.001, 0.0), &mut v, 0.3);
        assert!(
            (r.offset.y - 0.25).abs() < 1e-4,
            "up onto the kerb: {}",
            r.offset
        );
        assert!(r.offset.x > 0.4, "and across it: {}", r.offset);
        assert_eq!(v.x, 4.0, "keeps walking speed");
        let wall = Aabb::new(Vec3::new(0.5, 0.0, -5.0), Vec3::new(5.0, 0.5, 5.0));
        let obstacles = Obstacles::from_boxes([floor_tile(-5.0, 5.0), wall]);
        let mut v = Vec3::new(4.0, 0.0, 0.0);
        let r = step_move(&obstacles, &start, Vec3::new(0.5, -0.001, 0.0), &mut v, 0.3);
        assert!(
            r.offset.y.abs() < 1e-4 && r.offset.x < 0.2 + 1e-4,
            "0.5 m is a wall: {}",
            r.offset
        );
        assert_eq!(v.x, 0.0);
    }

    #[test]
    fn ground_snap_reaches_a_step_below_but_not_a_ledge() {
        let lower = Aabb::new(Vec3::new(-5.0, -2.0, -5.0), Vec3::new(5.0, -0.3, 5.0));
        let obstacles = Obstacles::from_boxes([lower]);
        let body = player(Vec3::new(0.0, SKIN, 0.0));
        let drop = ground_snap(&obstacles, &body, 0.3).expect("0.3 m step within reach");
        assert!(
            (drop - 0.3).abs() < 1e-5,
            "lands a skin above the top: {drop}"
        );
        assert_eq!(ground_snap(&obstacles, &body, 0.25), None, "too far down");
        assert_eq!(ground_snap(&obstacles, &body, 0.0), None, "snapping off");
        assert_eq!(ground_snap(&obstacles, &body, f32::NAN), None);
        let standing = player(Vec3::new(0.0, SKIN - 0.3, 0.0));
        let zero = ground_snap(&obstacles, &standing, 0.3).expect("already on it");
        assert!(zero.abs() < 1e-5, "{zero}");
    }

    #[test]
    fn push_out_never_passes_through_a_solid_it_did_not_start_in() {
        // Inside a 1 m pillar; +x (the tie-break side) is blocked by a wall beside it.
        let pillar = Aabb::new(Vec3::new(-0.5, 0.0, -5.0), Vec3::new(0.5, 3.0, 5.0));
        let wall = Aabb::new(Vec3::new(0.5, 0.0, -5.0), Vec3::new(0.6, 3.0, 5.0));
        let body = player(Vec3::new(0.0, 1.0, 0.0));
        let push = push_out(&Obstacles::from_boxes([pillar]), &body).expect("inside");
        assert!(
            (push.x.abs() - (0.8 + SKIN)).abs() < 1e-5,
            "sideways: {push}"
        );
        let push = push_out(&Obstacles::from_boxes([pillar, wall]), &body).expect("inside");
        assert!(
            (push - Vec3::new(-0.8 - SKIN, 0.0, 0.0)).length() < 1e-5,
            "out the free side, not across the wall: {push}"
        );
    }

    #[test]
    fn push_out_of_a_floor_and_a_wall_at_once_is_diagonal() {
        let wall = Aabb::new(Vec3::new(0.2, 0.0, -5.0), Vec3::new(1.2, 3.0, 5.0));
        let body = player(Vec3::new(0.0, -0.1, 0.0));
        let obstacles = Obstacles::from_boxes([floor_tile(-5.0, 5.0), wall]);
        let push = push_out(&obstacles, &body).expect("inside both");
        let want = Vec3::new(-0.1 - SKIN, 0.1 + SKIN, 0.0);
        assert!((push - want).length() < 1e-5, "{push}, want {want}");
    }

    #[test]
    fn crushed_with_every_way_out_blocked_stays_put() {
        // A box around the body, closed on all six sides by other solids.
        let core = Aabb::new(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.5, 1.0));
        let shell = [
            Aabb::new(Vec3::new(-2.0, -1.0, -2.0), Vec3::new(2.0, 0.0, 2.0)),
            Aabb::new(Vec3::new(-2.0, 2.5, -2.0), Vec3::new(2.0, 3.5, 2.0)),
            Aabb::new(Vec3::new(-2.0, 0.0, -2.0), Vec3::new(-1.0, 2.5, 2.0)),
            Aabb::new(Vec3::new(1.0, 0.0, -2.0), Vec3::new(2.0, 2.5, 2.0)),
            Aabb::new(Vec3::new(-1.0, 0.0, -2.0), Vec3::new(1.0, 2.5, -1.0)),
            Aabb::new(Vec3::new(-1.0, 0.0, 1.0), Vec3::new(1.0, 2.5, 2.0)),
        ];
        let obstacles = Obstacles::from_boxes(shell.into_iter().chain([core]));
        assert_eq!(
            push_out(&obstacles, &player(Vec3::new(0.0, 0.3, 0.0))),
            None
        );
    }

    #[test]
    fn push_out_takes_the_shortest_way() {
        let obstacles = Obstacles::from_boxes([floor_tile(-5.0, 5.0)]);
        let push = push_out(&obstacles, &player(Vec3::new(0.0, -0.2, 0.0))).expect("inside");
        assert!(
            (push - Vec3::new(0.0, 0.2 + SKIN, 0.0)).length() < 1e-5,
            "{push}"
        );
        assert_eq!(
            push_out(&obstacles, &player(Vec3::new(0.0, SKIN, 0.0))),
            None
        );
    }
}
