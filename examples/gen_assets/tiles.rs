//! Glazed ceramic floor tiles: a 4×4 grid of square ivory tiles with rounded, bevelled
//! edges, grey sanded grout, slight per-tile colour variation, a wavy glaze and a few
//! chips (exposing the terracotta body) and hairline cracks.
//!
//! Lengths are in tile-local units of 1/128 tile, which are texels at 512² with 4 tiles
//! across. Tile borders sit on the texture borders, so half of each grout line is at the
//! left/top edge and half at the right/bottom edge and the texture repeats seamlessly.

use crate::maps::Texel;
use crate::noise::{fbm, gradient, rand2};

/// Tiles across (and down) one texture.
const TILES_ACROSS: i32 = 4;
/// Edge length of one tile, grout included, in local units.
const TILE: f32 = 128.0;
/// Half the grout-line width; each tile gives up this much on every side.
const GROUT_HALF: f32 = 3.0;
/// Radius of the tile face's rounded corners.
const CORNER_RADIUS: f32 = 5.0;
/// Width of the rounded bevel from the tile's rim up to its flat top.
const BEVEL: f32 = 6.0;
/// Height of the tile's rim where it meets the grout.
const RIM_HEIGHT: f32 = 0.12;
/// Bump strength for the normal map and AO: height 0→1 is this many texels of relief.
/// Real tiles stand ~3 mm proud of their grout (≈1.3 texels if a tile is 30 cm); 4 texels
/// exaggerates that so the bevel reads at a walking distance.
pub const DEPTH_PX: f32 = 4.0;
/// Relief assumed for the AO map, in texels: 3× `DEPTH_PX`. At the true depth the
/// 6-texel grout line would only be ~10% occluded, which does not read as a crevice.
pub const AO_DEPTH_PX: f32 = 12.0;
/// Seed for everything on this material.
const SEED: u32 = 0x7113_5eed;

/// Glaze colour (sRGB): warm ivory.
const GLAZE: [f32; 3] = [0.90, 0.87, 0.81];
/// Grout colour (sRGB): mid warm grey.
const GROUT: [f32; 3] = [0.56, 0.54, 0.50];
/// Colour of the fired clay body that a chip exposes (sRGB).
const BODY: [f32; 3] = [0.76, 0.60, 0.47];

/// Smooth Hermite step from 0 at `e0` to 1 at `e1` (either order).
pub fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Linear blend of two colours.
pub fn mix(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * t)
}

/// A chip knocked out of a tile's rim.
struct Chip {
    /// Centre, on the boundary of the tile face, in local units.
    centre: (f32, f32),
    /// Nominal radius before the ragged outline is applied.
    radius: f32,
}

/// A hairline crack across a tile, from one edge to the opposite one.
struct Crack {
    /// Start point, local units.
    a: (f32, f32),
    /// End point, local units.
    b: (f32, f32),
    /// Seed of the crack's wobble.
    seed: u32,
}

/// Everything decided once per tile.
struct Tile {
    /// Multiplies the glaze colour: slight per-tile shade and warmth differences, as
    /// tiles from different firings have.
    tint: [f32; 3],
    chip: Option<Chip>,
    crack: Option<Crack>,
}

impl Tile {
    /// The tile at grid position `(tx, ty)`, derived from the hash of its index only.
    fn new(tx: i32, ty: i32) -> Self {
        let r = |k: u32| rand2(tx, ty, SEED.wrapping_add(k));
        let shade = 0.95 + 0.08 * r(1);
        let warm = 0.03 * (r(2) - 0.5);
        let tint = [shade * (1.0 + warm), shade, shade * (1.0 - warm)];
        let face_lo = GROUT_HALF;
        let face_hi = TILE - GROUT_HALF;
        let chip = (r(3) < 0.4).then(|| {
            let along = TILE * (0.15 + 0.7 * r(4));
            let centre = match (r(5) * 4.0) as u32 {
                0 => (along, face_lo),
                1 => (along, face_hi),
                2 => (face_lo, along),
                _ => (face_hi, along),
            };
            Chip {
                centre,
                radius: 6.0 + 7.0 * r(6),
            }
        });
        let crack = (r(7) < 0.2).then(|| {
            let (p, q) = (TILE * (0.2 + 0.6 * r(8)), TILE * (0.2 + 0.6 * r(9)));
            let (a, b) = if r(10) < 0.5 {
                ((face_lo, p), (face_hi, q))
            } else {
                ((p, face_lo), (q, face_hi))
            };
            Crack {
                a,
                b,
                seed: SEED ^ (tx as u32 * 31 + ty as u32),
            }
        });
        Tile { tint, chip, crack }
    }
}

/// Signed distance *into* the tile face (negative in the grout): a rounded square inset
/// by `GROUT_HALF` from the tile cell.
fn inside_face(lx: f32, ly: f32) -> f32 {
    let half = TILE * 0.5 - GROUT_HALF - CORNER_RADIUS;
    let qx = (lx - TILE * 0.5).abs() - half;
    let qy = (ly - TILE * 0.5).abs() - half;
    let outside = (qx.max(0.0).powi(2) + qy.max(0.0).powi(2)).sqrt() + qx.max(qy).min(0.0);
    CORNER_RADIUS - outside
}

impl Chip {
    /// Signed distance to the chip's ragged outline (negative inside the chip).
    fn distance(&self, lx: f32, ly: f32, u: f32, v: f32) -> f32 {
        let d = ((lx - self.centre.0).powi(2) + (ly - self.centre.1).powi(2)).sqrt();
        d - self.radius * (1.0 + 0.6 * fbm(u, v, 64, 3, SEED ^ 0xc41b))
    }
}

impl Crack {
    /// How much of the crack is at this point: 1 on its centre line, falling off over
    /// about a texel, 0 away from it.
    fn amount(&self, lx: f32, ly: f32) -> f32 {
        let (dx, dy) = (self.b.0 - self.a.0, self.b.1 - self.a.1);
        let len2 = dx * dx + dy * dy;
        let (px, py) = (lx - self.a.0, ly - self.a.1);
        let t = (px * dx + py * dy) / len2;
        if !(0.0..=1.0).contains(&t) {
            return 0.0;
        }
        let across = (dx * py - dy * px) / len2.sqrt();
        // The wobble fades to 0 at both ends so the crack starts and stops on the rims.
        let envelope = (std::f32::consts::PI * t).sin();
        let wobble = 7.0 * gradient(t * 4.0, 0.37, 1 << 16, self.seed)
            + 2.0 * gradient(t * 19.0, 0.71, 1 << 16, self.seed ^ 1);
        let width = 0.45 + 0.5 * envelope;
        let off = (across - wobble * envelope) / width;
        (-off * off).exp()
    }
}

/// The tile material at texture coordinates `(u, v)` in `[0, 1)`.
pub fn texel(u: f32, v: f32) -> Texel {
    let (gx, gy) = (u * TILES_ACROSS as f32, v * TILES_ACROSS as f32);
    let (tx, ty) = (gx.floor() as i32, gy.floor() as i32);
    let (lx, ly) = ((gx - tx as f32) * TILE, (gy - ty as f32) * TILE);
    let tile = Tile::new(tx.rem_euclid(TILES_ACROSS), ty.rem_euclid(TILES_ACROSS));

    let sand = fbm(u, v, 128, 2, SEED ^ 0x5a4d) / 0.7 * 0.5 + 0.5;
    let grout_height = 0.02 + 0.08 * sand;
    let inside = inside_face(lx, ly);
    let bevel = (inside / BEVEL).clamp(0.0, 1.0);
    let profile = (bevel * std::f32::consts::FRAC_PI_2).sin();
    let wave = fbm(u, v, 16, 4, SEED ^ 0x3a3e) / 0.7 * 0.5 + 0.5;
    let top = 0.95 + 0.05 * wave;
    let mut tile_height = if inside > 0.0 {
        RIM_HEIGHT + (top - RIM_HEIGHT) * profile
    } else {
        0.0
    };

    let mut chipped = 0.0;
    if let Some(chip) = &tile.chip {
        let d = chip.distance(lx, ly, u, v);
        let floor = 0.45 + 0.15 * fbm(u, v, 128, 3, SEED ^ 0xf100);
        tile_height = tile_height.min(floor + (1.0 - floor) * smoothstep(-1.5, 1.5, d));
        chipped = 1.0 - smoothstep(-1.0, 1.0, d);
    }
    let cracked = tile.crack.as_ref().map_or(0.0, |c| c.amount(lx, ly));
    tile_height -= 0.3 * cracked;

    let height = tile_height.max(grout_height).clamp(0.0, 1.0);
    let on_tile = smoothstep(grout_height - 0.02, grout_height + 0.02, tile_height);
    let chipped = chipped * on_tile;

    let mottle = 1.0 + 0.05 * fbm(u, v, 8, 5, SEED ^ 0x0770);
    // Glaze runs thinner over the rim, so the rim is a touch darker.
    let rim = 0.93 + 0.07 * profile;
    let glaze = [0, 1, 2].map(|i| GLAZE[i] * tile.tint[i] * mottle * rim);
    let body = BODY.map(|c| c * (0.9 + 0.2 * sand));
    let grout = GROUT.map(|c| c * (0.85 + 0.3 * sand));
    let face = mix(mix(glaze, body, chipped), [0.25, 0.23, 0.21], 0.6 * cracked);
    let colour = mix(grout, face, on_tile);

    let glaze_spec = 0.8 + 0.04 * (wave - 0.5);
    let face_spec = mix([glaze_spec; 3], [0.2; 3], chipped)[0];
    let face_spec = face_spec + (0.1 - face_spec) * cracked;
    let specular = 0.05 + (face_spec - 0.05) * on_tile;
    Texel {
        height,
        colour,
        specular,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_borders_are_grout_and_tile_centres_are_glaze() {
        for k in 0..64 {
            let v = k as f32 / 64.0;
            let left = texel(0.001, v);
            let right = texel(0.999, v);
            assert!(
                left.height < 0.15 && right.height < 0.15,
                "grout on both borders"
            );
            assert!(left.specular < 0.1 && right.specular < 0.1);
        }
        let centre = texel(0.125, 0.125);
        assert!(centre.height > 0.9 && (centre.specular - 0.8).abs() < 0.05);
    }
}
