//! The broad-phase bench's worlds and queries: random boxes on a floor slab, a level of
//! large floors and walls, and player steps through them, all from a fixed seed.

use glam::Vec3;

use crate::game::physics::aabb::Aabb;

/// Half extents of the player's body (0.6 × 1.8 × 0.6 m).
pub(super) const PLAYER_HALF: Vec3 = Vec3::new(0.3, 0.9, 0.3);
/// One fixed step at 64 Hz.
pub(super) const STEP_S: f32 = 1.0 / 64.0;
/// Fastest player speed swept in one step, m/s.
pub(super) const MAX_SPEED: f32 = 10.0;
/// Contact skin added around the swept box, metres.
pub(super) const SKIN: f32 = 0.02;
/// Smallest and largest box edge, metres.
pub(super) const BOX_EDGES: (f32, f32) = (0.3, 3.0);

/// SplitMix64: a tiny deterministic generator, enough for benchmark scenes.
#[derive(Clone, Debug)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `lo..hi`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        // 24 random bits: every value is an exact f32 in [0, 1).
        let unit = (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
        lo + (hi - lo) * unit
    }
}

/// A square world for `n` boxes, `area` m² of floor per box: one floor slab (id 0) and
/// `n − 1` boxes with edges 0.3..3 m on or above it. Returns the boxes and the side.
pub fn random_world(n: usize, area: f32, seed: u64) -> (Vec<(u32, Aabb)>, f32) {
    let side = (n.max(1) as f32 * area).sqrt();
    let mut rng = SplitMix(seed);
    let floor = Aabb::new(Vec3::new(0.0, -0.2, 0.0), Vec3::new(side, 0.0, side));
    let mut boxes = Vec::with_capacity(n);
    boxes.push((0, floor));
    for id in 1..n as u32 {
        let (lo, hi) = BOX_EDGES;
        let size = Vec3::new(rng.range(lo, hi), rng.range(lo, hi), rng.range(lo, hi));
        // Most boxes stand on the floor; some are stacked or floating.
        let y = if rng.range(0.0, 1.0) < 0.7 {
            0.0
        } else {
            rng.range(0.0, 3.0)
        };
        let min = Vec3::new(rng.range(0.0, side), y, rng.range(0.0, side));
        boxes.push((id, Aabb::new(min, min + size)));
    }
    (boxes, side)
}

/// The same world without its floor slab (id 0), the other boxes' ids one less so
/// that an id stays its box's position: what the grid's coarse levels are for is gone.
pub fn without_slab(boxes: &[(u32, Aabb)]) -> Vec<(u32, Aabb)> {
    boxes.iter().skip(1).map(|&(id, b)| (id - 1, b)).collect()
}

/// Floor heights of the large world, metres.
pub(super) const STOREYS: [f32; 3] = [0.0, 4.0, 8.0];

/// A level built of large pieces: `n` floors (20–80 m square, 0.3 m thick, on storeys
/// 4 m apart) and long walls (30–120 m × 3 m × 0.3 m), about one piece per 400 m² of
/// plan, most of them too big for the grid's finest cells.
pub fn large_world(n: usize, seed: u64) -> (Vec<(u32, Aabb)>, f32) {
    let side = (n.max(1) as f32 * 400.0).sqrt();
    let mut rng = SplitMix(seed ^ 0x1A26_E000);
    let boxes = (0..n as u32)
        .map(|id| {
            let storey = STOREYS[(rng.range(0.0, 3.0) as usize).min(2)];
            let at = Vec3::new(rng.range(0.0, side), storey, rng.range(0.0, side));
            let aabb = if id % 2 == 0 {
                let w = rng.range(20.0, 80.0);
                let d = rng.range(20.0, 80.0);
                Aabb::new(at - Vec3::Y * 0.3, at + Vec3::new(w, 0.0, d))
            } else if rng.range(0.0, 1.0) < 0.5 {
                Aabb::new(at, at + Vec3::new(rng.range(30.0, 120.0), 3.0, 0.3))
            } else {
                Aabb::new(at, at + Vec3::new(0.3, 3.0, rng.range(30.0, 120.0)))
            };
            (id, aabb)
        })
        .collect();
    (boxes, side)
}

/// `count` player steps in a world of side `side`: the body's box swept by one 64 Hz
/// step at a random velocity up to 10 m/s, grown by the skin. Most stand on one of
/// `storeys` (floor heights); the rest are mid-jump or on boxes, up to 2 m above the top.
pub fn player_regions(count: usize, side: f32, storeys: &[f32], seed: u64) -> Vec<Aabb> {
    let mut rng = SplitMix(seed ^ 0xA5A5_A5A5);
    let top = storeys.iter().copied().fold(0.0, f32::max) + 2.0;
    (0..count)
        .map(|_| {
            let y = if rng.range(0.0, 1.0) < 0.6 {
                let pick = rng.range(0.0, storeys.len() as f32) as usize;
                storeys[pick.min(storeys.len() - 1)]
            } else {
                rng.range(0.0, top)
            };
            let feet = Vec3::new(rng.range(0.0, side), y, rng.range(0.0, side));
            let dir = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            let velocity = dir.normalize_or_zero() * rng.range(0.0, MAX_SPEED);
            Aabb::from_center_half_extents(feet + Vec3::Y * PLAYER_HALF.y, PLAYER_HALF)
                .swept(velocity * STEP_S)
                .expanded(Vec3::splat(SKIN))
        })
        .collect()
}
