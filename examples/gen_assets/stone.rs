//! Cobblestones: rounded, irregular stones (a domain-warped Voronoi pattern, 6×6 cells per
//! texture) set in sandy mortar, each stone with its own colour, height and polish, rough
//! and pitted on top and worn shiny where feet would polish it.
//!
//! The Voronoi lattice and every noise layer repeat exactly once across the texture, so
//! it tiles seamlessly.

use crate::maps::Texel;
use crate::noise::{fbm, gradient, rand2, voronoi};
use crate::tiles::{mix, smoothstep};

/// Voronoi cells (about one stone each) across and down the texture.
const STONES_ACROSS: i32 = 6;
/// How far each feature point may stray from its cell centre, as a fraction of the cell.
const JITTER: f32 = 0.85;
/// Peak displacement of the domain warp, in cells; bends the straight Voronoi borders.
const WARP: f32 = 0.18;
/// Half the mortar joint, in cells (≈ 4 texels at 512² across 6 cells).
const MORTAR_HALF: f32 = 0.05;
/// Distance from the joint over which a stone rounds up to its top, in cells.
const ROUNDING: f32 = 0.25;
/// Soft-minimum width that rounds each stone's ridge line, in cells (see
/// [`crate::noise::Cell::rounded_edge`]).
const RIDGE_ROUNDING: f32 = 0.04;
/// Pits per texture across: one candidate pit per cell of a fine Voronoi lattice.
const PIT_CELLS: i32 = 64;
/// Height of a stone where it meets the mortar.
const FOOT_HEIGHT: f32 = 0.12;
/// Bump strength for the normal map and AO: height 0→1 is this many texels of relief.
/// Stones ~15 cm across (85 texels) standing ~2 cm proud of the mortar give ≈ 11 texels.
pub const DEPTH_PX: f32 = 10.0;
/// Relief assumed for the AO map, in texels: 2× `DEPTH_PX`, so the joints read as
/// dark crevices (the same exaggeration reasoning as for the tiles).
pub const AO_DEPTH_PX: f32 = 20.0;
/// Seed for everything on this material.
const SEED: u32 = 0x5700_4e11;

/// Stone colours to pick from (sRGB): greys, a warm sandstone, a bluish granite, a dark basalt.
const PALETTE: [[f32; 3]; 5] = [
    [0.54, 0.53, 0.51],
    [0.60, 0.56, 0.50],
    [0.48, 0.49, 0.51],
    [0.40, 0.39, 0.38],
    [0.57, 0.52, 0.47],
];
/// Mortar colour (sRGB): sandy grey.
const MORTAR: [f32; 3] = [0.50, 0.47, 0.42];

/// Everything decided once per stone, from the hash of its cell index.
struct Stone {
    colour: [f32; 3],
    /// Height of the stone's top in `[0, 1]`: stones are set unevenly.
    top: f32,
    /// How worn smooth the top is, `[0, 1]`; scales the top's specular.
    polish: f32,
}

impl Stone {
    fn new(id: (i32, i32)) -> Self {
        let r = |k: u32| rand2(id.0, id.1, SEED.wrapping_add(k));
        let base = PALETTE[((r(1) * PALETTE.len() as f32) as usize).min(PALETTE.len() - 1)];
        let shade = 0.88 + 0.24 * r(2);
        Stone {
            colour: base.map(|c| c * shade),
            top: 0.72 + 0.28 * r(3),
            polish: r(4),
        }
    }
}

/// Remaps fbm's roughly `[-0.7, 0.7]` to roughly `[0, 1]`.
fn unit_fbm(u: f32, v: f32, period: i32, octaves: u32, seed: u32) -> f32 {
    (fbm(u, v, period, octaves, seed) / 0.7 * 0.5 + 0.5).clamp(0.0, 1.0)
}

/// Small round cavities, 1 at a pit's centre and 0 away from pits: about a third of the
/// cells of a fine Voronoi lattice hold one, of random radius.
fn pit(u: f32, v: f32) -> f32 {
    let p = PIT_CELLS as f32;
    let cell = voronoi(u * p, v * p, PIT_CELLS, 0.9, 0.05, SEED ^ 0x5);
    let r = |k: u32| rand2(cell.id.0, cell.id.1, SEED ^ 0x9e00 ^ k);
    if r(0) > 0.35 {
        return 0.0;
    }
    let radius = 0.1 + 0.15 * r(1);
    1.0 - smoothstep(radius * 0.5, radius, cell.centre)
}

/// The cobblestone material at texture coordinates `(u, v)` in `[0, 1)`.
pub fn texel(u: f32, v: f32) -> Texel {
    let n = STONES_ACROSS as f32;
    let wx = WARP * fbm(u, v, 3, 3, SEED ^ 0x1);
    let wy = WARP * fbm(u, v, 3, 3, SEED ^ 0x2);
    let cell = voronoi(
        u * n + wx,
        v * n + wy,
        STONES_ACROSS,
        JITTER,
        RIDGE_ROUNDING,
        SEED,
    );
    let stone = Stone::new(cell.id);

    let rise = ((cell.rounded_edge - MORTAR_HALF) / ROUNDING).clamp(0.0, 1.0);
    let profile = 1.0 - (1.0 - rise).powi(3);
    let rough = fbm(u, v, 24, 4, SEED ^ 0x4);
    let pits = pit(u, v);
    let stone_height = if cell.rounded_edge > MORTAR_HALF {
        FOOT_HEIGHT + (stone.top - FOOT_HEIGHT) * profile + (0.08 * rough - 0.1 * pits) * profile
    } else {
        // Inside the joint there is no stone; the mortar fills it.
        0.0
    };
    let sand = unit_fbm(u, v, 128, 3, SEED ^ 0x6);
    let mortar_height = 0.03 + 0.12 * sand;
    let height = stone_height.max(mortar_height).clamp(0.0, 1.0);
    let on_stone = smoothstep(-0.01, 0.01, stone_height - mortar_height);

    let mottle = 1.0 + 0.22 * fbm(u, v, 8, 5, SEED ^ 0x7);
    let grain = 0.08 * gradient(u * 192.0, v * 192.0, 192, SEED ^ 0x8);
    // Dirt collects toward the joints, so the stone darkens toward its foot.
    let dirt = 0.72 + 0.28 * profile.sqrt();
    let stone_colour = stone
        .colour
        .map(|c| (c * mottle + grain) * dirt * (1.0 - 0.35 * pits));
    let mortar_colour = MORTAR.map(|c| c * (0.8 + 0.4 * sand));
    let colour = mix(mortar_colour, stone_colour, on_stone);

    let stone_spec = (0.12 + 0.25 * stone.polish * profile * profile) * (1.0 - 0.7 * pits);
    let specular = 0.03 + (stone_spec - 0.03) * on_stone;
    Texel {
        height,
        colour,
        specular,
    }
}
