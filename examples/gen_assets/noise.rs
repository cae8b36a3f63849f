//! Deterministic noise: an integer hash, gradient noise on a wrapped lattice, fractal sums
//! of it, and a wrapped Voronoi (cellular) pattern.
//!
//! Everything here is periodic by construction: lattice coordinates are reduced modulo a
//! period before hashing, so a texture that spans exactly one period tiles without a seam.
//! No random-number crate and no global state is used, so the same bytes come out on every
//! run. The hash is exact integer arithmetic; `sin`/`cos`/`exp`/`powf` come from the
//! platform's maths library, so another OS could differ by one step in a rare texel.

/// Mixes 32 bits so that neighbouring inputs give unrelated outputs ("lowbias32" by
/// Chris Wellons: two multiply–xorshift rounds, bias ≈ 0.17 against an ideal permutation).
pub fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

/// Hashes three integers; each is folded in through its own `hash` so that swapping
/// arguments (e.g. `x` and `y`) gives a different value.
pub fn hash3(a: u32, b: u32, c: u32) -> u32 {
    hash(a.wrapping_add(hash(b.wrapping_add(hash(c)))))
}

/// Maps a hash to `[0, 1)` using its top 24 bits, which is all an `f32` mantissa holds.
pub fn unit(h: u32) -> f32 {
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// A value in `[0, 1)` for the integer point `(x, y)` under `seed`.
pub fn rand2(x: i32, y: i32, seed: u32) -> f32 {
    unit(hash3(x as u32, y as u32, seed))
}

/// The quintic fade `6t⁵ − 15t⁴ + 10t³`: its first and second derivatives vanish at 0
/// and 1, so noise built on it has continuous normals (a cubic fade shows lattice creases
/// once a normal map is derived from it).
fn fade(t: f32) -> f32 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// Dot product of the lattice point's pseudo-random unit gradient with the offset `(dx, dy)`.
fn grad(ix: i32, iy: i32, period: i32, seed: u32, dx: f32, dy: f32) -> f32 {
    let h = hash3(
        ix.rem_euclid(period) as u32,
        iy.rem_euclid(period) as u32,
        seed,
    );
    let angle = unit(h) * std::f32::consts::TAU;
    let (s, c) = angle.sin_cos();
    c * dx + s * dy
}

/// Gradient (Perlin-style) noise at `(x, y)` in lattice units, repeating every `period`
/// units in both axes. Returns roughly `[-0.7, 0.7]`, zero at lattice points.
pub fn gradient(x: f32, y: f32, period: i32, seed: u32) -> f32 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (ix, iy) = (x0 as i32, y0 as i32);
    let n00 = grad(ix, iy, period, seed, fx, fy);
    let n10 = grad(ix + 1, iy, period, seed, fx - 1.0, fy);
    let n01 = grad(ix, iy + 1, period, seed, fx, fy - 1.0);
    let n11 = grad(ix + 1, iy + 1, period, seed, fx - 1.0, fy - 1.0);
    let (sx, sy) = (fade(fx), fade(fy));
    let top = n00 + (n10 - n00) * sx;
    let bottom = n01 + (n11 - n01) * sx;
    top + (bottom - top) * sy
}

/// Fractal sum of `octaves` gradient-noise layers over texture coordinates `(u, v)` in
/// `[0, 1)`: octave `o` has `base_period · 2^o` cells across the texture and weight `2^-o`.
/// Because every octave's period divides the texture, the sum tiles seamlessly.
/// Normalised by the total weight, so the result stays roughly in `[-0.7, 0.7]`.
pub fn fbm(u: f32, v: f32, base_period: i32, octaves: u32, seed: u32) -> f32 {
    let mut sum = 0.0;
    let mut weight_total = 0.0;
    let mut weight = 1.0;
    let mut period = base_period;
    for o in 0..octaves {
        let (x, y) = (u * period as f32, v * period as f32);
        sum += weight * gradient(x, y, period, seed.wrapping_add(o.wrapping_mul(0x9e37)));
        weight_total += weight;
        weight *= 0.5;
        period *= 2;
    }
    sum / weight_total
}

/// The cell of a Voronoi pattern that a point falls in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    /// Lattice index of the cell's feature point, reduced into `0..period` so it can seed
    /// per-cell properties that repeat with the texture.
    pub id: (i32, i32),
    /// Distance from the point to the nearest cell border (the perpendicular bisector to
    /// the next-nearest feature point), in lattice units; 0 on the border.
    pub edge: f32,
    /// `edge` with its ridge rounded: a soft minimum, `−k·ln Σ exp(−dᵢ/k)`, over the
    /// distances to all bisectors. The hard minimum has a gradient that jumps along the
    /// cell's medial axis, so a profile built on it shows a crease there; the soft one
    /// is smooth, and lies below the hard one by at most `k·ln 24`.
    pub rounded_edge: f32,
    /// Distance from the point to its own feature point, in lattice units.
    pub centre: f32,
}

/// The feature point of lattice cell `(ix, iy)`: the cell centre moved by up to
/// `±jitter / 2` in each axis. `jitter` in `[0, 1]` keeps the point inside its cell.
fn feature(ix: i32, iy: i32, period: i32, jitter: f32, seed: u32) -> (f32, f32) {
    let (wx, wy) = (ix.rem_euclid(period), iy.rem_euclid(period));
    let jx = rand2(wx, wy, seed) - 0.5;
    let jy = rand2(wx, wy, seed ^ 0x5bd1_e995) - 0.5;
    (ix as f32 + 0.5 + jitter * jx, iy as f32 + 0.5 + jitter * jy)
}

/// Voronoi pattern at `(x, y)` in lattice units with one jittered feature point per cell,
/// repeating every `period` cells. Uses the exact border distance (Quilez's two passes):
/// first the nearest feature point over the 3×3 neighbourhood, then the distance to each
/// bisector with points of the 5×5 neighbourhood around it. F2 − F1 would be cheaper but
/// is not a distance, so mortar joints drawn with it would vary in width.
/// `k > 0` sets the rounding of [`Cell::rounded_edge`].
pub fn voronoi(x: f32, y: f32, period: i32, jitter: f32, k: f32, seed: u32) -> Cell {
    let (cx, cy) = (x.floor() as i32, y.floor() as i32);
    let mut best = (f32::MAX, 0, 0, 0.0, 0.0);
    for j in -1..=1 {
        for i in -1..=1 {
            let (px, py) = feature(cx + i, cy + j, period, jitter, seed);
            let d2 = (px - x).powi(2) + (py - y).powi(2);
            if d2 < best.0 {
                best = (d2, cx + i, cy + j, px - x, py - y);
            }
        }
    }
    let (d2, bx, by, rx, ry) = best;
    let mut edge = f32::MAX;
    let mut soft_sum = 0.0;
    for j in -2..=2 {
        for i in -2..=2 {
            if i == 0 && j == 0 {
                continue;
            }
            let (px, py) = feature(bx + i, by + j, period, jitter, seed);
            let (ox, oy) = (px - x, py - y);
            let (dx, dy) = (ox - rx, oy - ry);
            let len = (dx * dx + dy * dy).sqrt();
            if len > 1e-6 {
                let d = (0.5 * (rx + ox) * dx + 0.5 * (ry + oy) * dy) / len;
                edge = edge.min(d);
                soft_sum += (-d / k).exp();
            }
        }
    }
    Cell {
        id: (bx.rem_euclid(period), by.rem_euclid(period)),
        edge: edge.max(0.0),
        rounded_edge: -k * soft_sum.ln(),
        centre: d2.sqrt(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_noise_repeats_with_its_period() {
        for k in 0..50 {
            let (x, y) = (k as f32 * 0.37, k as f32 * 0.71);
            let a = gradient(x, y, 8, 3);
            let b = gradient(x + 8.0, y - 16.0, 8, 3);
            assert!(
                (a - b).abs() < 1e-4,
                "a texture spanning one period must tile: {a} vs {b}"
            );
        }
    }

    #[test]
    fn fbm_matches_across_the_texture_border() {
        for k in 0..50 {
            let v = k as f32 / 50.0;
            let (a, b) = (fbm(0.0, v, 4, 5, 9), fbm(1.0, v, 4, 5, 9));
            assert!(
                (a - b).abs() < 1e-4,
                "u = 0 and u = 1 are the same texel column"
            );
        }
    }

    #[test]
    fn voronoi_edge_is_zero_on_a_border_and_cells_repeat() {
        let c = voronoi(2.3, 4.1, 6, 0.8, 0.05, 1);
        let d = voronoi(2.3 + 6.0, 4.1 - 6.0, 6, 0.8, 0.05, 1);
        assert_eq!(c.id, d.id, "cell ids are wrapped into 0..period");
        assert!((c.edge - d.edge).abs() < 1e-4);
        assert!(c.rounded_edge <= c.edge && c.rounded_edge > c.edge - 0.05 * 24f32.ln());
        // Walk from the feature point outwards: the edge distance must fall to ~0 at the
        // point where the cell id changes.
        let (fx, fy) = feature(2, 4, 6, 0.8, 1);
        let mut last = voronoi(fx, fy, 6, 0.8, 0.05, 1);
        for s in 1..400 {
            let here = voronoi(fx + s as f32 * 0.005, fy, 6, 0.8, 0.05, 1);
            if here.id != last.id {
                assert!(last.edge < 0.01 && here.edge < 0.01, "{last:?} → {here:?}");
                return;
            }
            last = here;
        }
        panic!("walked two cells without crossing a border");
    }
}
