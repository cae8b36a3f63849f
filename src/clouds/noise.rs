//! Tileable 3D noise for the clouds, generated in the program (the seed shipped a file
//! that took minutes to make): Perlin and Worley (cellular) noise with a period, summed
//! as fractal Brownian motion, on all cores, deterministic from a seed.
//!
//! - base, 128³ RGBA8: R Perlin-Worley (Perlin FBM eroded by Worley FBM: billowy
//!   blobs), G/B/A Worley FBM at 4, 8 and 16 cells per tile (the cloud shapes);
//! - detail, 32³ RGBA8: R/G/B Worley FBM at 2, 4 and 8 cells (the edges' wisps).

/// What a noise volume is made from; the cache is keyed by all of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct NoiseParams {
    /// Seed of every feature point and gradient.
    pub seed: u32,
    /// Edge of the base volume, voxels.
    pub base_size: u32,
    /// Edge of the detail volume, voxels.
    pub detail_size: u32,
}

impl Default for NoiseParams {
    fn default() -> Self {
        Self {
            seed: 0x5eed_c10d,
            base_size: 128,
            detail_size: 32,
        }
    }
}

/// An RGBA8 volume, x fastest, then y, then z.
#[derive(Clone, Debug, PartialEq)]
pub struct Volume {
    /// Edge length, voxels.
    pub size: u32,
    /// `size³ · 4` bytes.
    pub texels: Vec<u8>,
}

impl Volume {
    /// The 4 channels at integer voxel `(x, y, z)`, wrapping around (the volume tiles).
    pub fn texel(&self, x: i64, y: i64, z: i64) -> [u8; 4] {
        let n = i64::from(self.size);
        let (x, y, z) = (x.rem_euclid(n), y.rem_euclid(n), z.rem_euclid(n));
        let i = (((z * n + y) * n + x) * 4) as usize;
        [
            self.texels[i],
            self.texels[i + 1],
            self.texels[i + 2],
            self.texels[i + 3],
        ]
    }

    /// Trilinear sample at `p` in texture space (1 = one tile), channels in 0..1,
    /// with the GPU's convention that texel centres sit at (i + 0.5) / size.
    pub fn sample(&self, p: [f64; 3]) -> [f64; 4] {
        let n = f64::from(self.size);
        let q = p.map(|c| c * n - 0.5);
        let base = q.map(f64::floor);
        let f = [q[0] - base[0], q[1] - base[1], q[2] - base[2]];
        let (bx, by, bz) = (base[0] as i64, base[1] as i64, base[2] as i64);
        let mut out = [0.0; 4];
        for corner in 0..8 {
            let (dx, dy, dz) = (corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
            let w = [dx, dy, dz]
                .iter()
                .zip(f)
                .map(|(d, f)| if *d == 1 { f } else { 1.0 - f })
                .product::<f64>();
            let t = self.texel(bx + dx, by + dy, bz + dz);
            for c in 0..4 {
                out[c] += w * f64::from(t[c]) / 255.0;
            }
        }
        out
    }
}

/// Both cloud volumes.
#[derive(Clone, Debug, PartialEq)]
pub struct CloudNoise {
    /// What they were made from.
    pub params: NoiseParams,
    /// The shapes.
    pub base: Volume,
    /// The edges' detail.
    pub detail: Volume,
}

/// A 32-bit integer hash (lowbias32), the only source of randomness here.
fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

fn hash3(x: i32, y: i32, z: i32, seed: u32) -> u32 {
    hash((x as u32) ^ hash((y as u32) ^ hash((z as u32) ^ seed)))
}

fn unit(h: u32) -> f32 {
    (h >> 8) as f32 / (1u32 << 24) as f32
}

/// Feature points of a `cells³` grid, one per cell, in cell units.
struct Worley {
    cells: i32,
    /// Feature points of cells −1 ..= cells along each axis (the border cells are
    /// the wrapped copies, so a lookup needs no modulo), relative to the cell's corner.
    padded: Vec<[f32; 3]>,
}

impl Worley {
    fn new(cells: u32, seed: u32) -> Self {
        let n = cells as i32;
        let m = n + 2;
        let padded = (0..m * m * m)
            .map(|i| {
                let (x, y, z) = (i % m - 1, (i / m) % m - 1, i / (m * m) - 1);
                let h = hash3(x.rem_euclid(n), y.rem_euclid(n), z.rem_euclid(n), seed);
                [unit(h), unit(hash(h ^ 0x9e37)), unit(hash(h ^ 0x79b9))]
            })
            .collect();
        Self { cells: n, padded }
    }

    /// 1 − distance to the nearest feature point (in cells, wrapped), at `p` in 0..1.
    fn inverted(&self, p: [f32; 3]) -> f32 {
        let n = self.cells;
        let m = n + 2;
        let q = p.map(|c| c * n as f32);
        // q ≥ 0, so truncation is the floor (and cheaper: no libm call on baseline x86-64).
        let cell = q.map(|c| (c as i32).clamp(0, n - 1));
        let f = [0, 1, 2].map(|k| q[k] - cell[k] as f32);
        // Squared distance from p to the neighbour cell's nearest face, per axis and
        // offset −1, 0, 1: a cell farther than the best point so far cannot hold a
        // closer one. Starting from the own cell's point, whole planes and rows of
        // neighbours drop out at once.
        let gaps = [0, 1, 2].map(|k| [f[k] * f[k], 0.0, (1.0 - f[k]) * (1.0 - f[k])]);
        let at = |dx: i32, dy: i32, dz: i32| {
            let index = ((cell[2] + dz + 1) * m + cell[1] + dy + 1) * m + cell[0] + dx + 1;
            let fp = self.padded[index as usize];
            let d = [
                dx as f32 + fp[0] - f[0],
                dy as f32 + fp[1] - f[1],
                dz as f32 + fp[2] - f[2],
            ];
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
        };
        let mut best = at(0, 0, 0);
        for (dz, gz) in (-1..=1).zip(gaps[2]) {
            if gz >= best {
                continue;
            }
            for (dy, gy) in (-1..=1).zip(gaps[1]) {
                if gz + gy >= best {
                    continue;
                }
                for (dx, gx) in (-1..=1).zip(gaps[0]) {
                    if gz + gy + gx < best && (dx, dy, dz) != (0, 0, 0) {
                        best = best.min(at(dx, dy, dz));
                    }
                }
            }
        }
        (1.0 - best.sqrt()).clamp(0.0, 1.0)
    }
}

/// The most Worley octaves one [`WorleyOctaves`] holds.
const MAX_OCTAVES: usize = 5;

/// Worley noise at the frequencies `cells · 2^k`, each evaluated once per voxel and
/// shared by every FBM that uses it (the three shape FBMs need 5 frequencies, not 9).
struct WorleyOctaves {
    base_cells: u32,
    octaves: Vec<Worley>,
}

impl WorleyOctaves {
    fn new(base_cells: u32, count: u32, seed: u32) -> Self {
        let octaves = (0..count.min(MAX_OCTAVES as u32))
            .map(|k| Worley::new(base_cells << k, hash(seed ^ (base_cells << k))))
            .collect();
        Self {
            base_cells,
            octaves,
        }
    }

    /// Every octave at `p` (at most [`MAX_OCTAVES`]; on the stack, as this runs for
    /// every voxel).
    fn eval(&self, p: [f32; 3]) -> [f32; MAX_OCTAVES] {
        let mut out = [0.0; MAX_OCTAVES];
        for (value, octave) in out.iter_mut().zip(&self.octaves) {
            *value = octave.inverted(p);
        }
        out
    }

    /// FBM over three octaves from `cells` (weights 0.625 / 0.25 / 0.125), given the
    /// octave values from [`WorleyOctaves::eval`].
    fn fbm(&self, values: &[f32], cells: u32) -> f32 {
        let k = (cells / self.base_cells).trailing_zeros() as usize;
        0.625 * values[k] + 0.25 * values[k + 1] + 0.125 * values[k + 2]
    }
}

/// The 12 edge directions of a cube, as in improved Perlin noise.
const GRADIENTS: [[f32; 3]; 12] = [
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
    [1.0, -1.0, 0.0],
    [-1.0, -1.0, 0.0],
    [1.0, 0.0, 1.0],
    [-1.0, 0.0, 1.0],
    [1.0, 0.0, -1.0],
    [-1.0, 0.0, -1.0],
    [0.0, 1.0, 1.0],
    [0.0, -1.0, 1.0],
    [0.0, 1.0, -1.0],
    [0.0, -1.0, -1.0],
];

/// Perlin gradient noise with a period, its lattice gradients hashed once into a
/// padded table (lattice points 0 ..= period, the last the wrapped first).
struct Perlin {
    period: i32,
    gradients: Vec<[f32; 3]>,
}

impl Perlin {
    fn new(period: i32, seed: u32) -> Self {
        let m = period + 1;
        let gradients = (0..m * m * m)
            .map(|i| {
                let (x, y, z) = (i % m, (i / m) % m, i / (m * m));
                let h = hash3(x % period, y % period, z % period, seed);
                GRADIENTS[(h % 12) as usize]
            })
            .collect();
        Self { period, gradients }
    }

    /// About −1..1 at `p` in 0..1.
    fn at(&self, p: [f32; 3]) -> f32 {
        let (n, m) = (self.period, self.period + 1);
        let q = p.map(|c| c * n as f32);
        // q ≥ 0, so truncation is the floor (and cheaper: no libm call on baseline x86-64).
        let cell = q.map(|c| (c as i32).clamp(0, n - 1));
        let f = [0, 1, 2].map(|k| q[k] - cell[k] as f32);
        let base = (cell[2] * m + cell[1]) * m + cell[0];
        // The 8 corners' gradient · offset, x fastest, then lerped with the quintic fade.
        let mut corner = [0.0f32; 8];
        for (i, value) in corner.iter_mut().enumerate() {
            let d = [i & 1, (i >> 1) & 1, (i >> 2) & 1].map(|b| b as i32);
            let g = self.gradients[(base + (d[2] * m + d[1]) * m + d[0]) as usize];
            let v = [0, 1, 2].map(|k| f[k] - d[k] as f32);
            *value = g[0] * v[0] + g[1] * v[1] + g[2] * v[2];
        }
        let fade = f.map(|t| t * t * t * (t * (t * 6.0 - 15.0) + 10.0));
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let x = [0, 2, 4, 6].map(|i| lerp(corner[i], corner[i + 1], fade[0]));
        let y = [lerp(x[0], x[1], fade[1]), lerp(x[2], x[3], fade[1])];
        lerp(y[0], y[1], fade[2])
    }
}

/// Four octaves of Perlin noise from `period` cells, mapped to 0..1.
struct PerlinFbm([Perlin; 4]);

impl PerlinFbm {
    fn new(period: i32, seed: u32) -> Self {
        Self([0, 1, 2, 3].map(|k| Perlin::new(period << k, hash(seed ^ k as u32))))
    }

    fn at(&self, p: [f32; 3]) -> f32 {
        let (mut sum, mut amp, mut norm) = (0.0, 1.0, 0.0);
        for octave in &self.0 {
            sum += amp * octave.at(p);
            norm += amp;
            amp *= 0.5;
        }
        (sum / norm * 0.5 + 0.5).clamp(0.0, 1.0)
    }
}

fn to_byte(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Fills a `size³` volume by evaluating `voxel(p)` at every voxel centre, one z-slab
/// per thread in turn.
fn fill(size: u32, voxel: impl Fn([f32; 3]) -> [u8; 4] + Sync) -> Volume {
    let n = size as usize;
    let mut texels = vec![0u8; n * n * n * 4];
    let threads = std::thread::available_parallelism()
        .map_or(2, |t| t.get())
        .min(n.max(1));
    let slab = n * n * 4;
    let per_thread = n.div_ceil(threads);
    std::thread::scope(|scope| {
        for (t, chunk) in texels.chunks_mut(slab * per_thread).enumerate() {
            let voxel = &voxel;
            scope.spawn(move || {
                for (dz, plane) in chunk.chunks_mut(slab).enumerate() {
                    let z = t * per_thread + dz;
                    for (i, texel) in plane.chunks_mut(4).enumerate() {
                        let (x, y) = (i % n, i / n);
                        let p = [x, y, z].map(|c| (c as f32 + 0.5) / size as f32);
                        texel.copy_from_slice(&voxel(p));
                    }
                }
            });
        }
    });
    Volume { size, texels }
}

/// Remaps every channel of `volume` to a uniform histogram (by rank), so a density
/// threshold t keeps about 1 − t of the volume: "coverage 0.4" then means 40 % of the
/// sky at the layer's densest height, whatever the noise's own distribution.
fn equalise(volume: &mut Volume) {
    for c in 0..4 {
        let mut counts = [0u64; 256];
        for t in volume.texels.chunks(4) {
            counts[usize::from(t[c])] += 1;
        }
        let total: u64 = counts.iter().sum();
        let mut below = 0u64;
        let mut map = [0u8; 256];
        for (value, count) in counts.iter().enumerate() {
            // The middle of this value's rank range, scaled to 0..255.
            let mid = below as f64 + *count as f64 / 2.0;
            map[value] = (mid / total.max(1) as f64 * 255.0).round() as u8;
            below += count;
        }
        for t in volume.texels.chunks_mut(4) {
            t[c] = map[usize::from(t[c])];
        }
    }
}

/// Generates both volumes from `params`.
pub fn generate(params: NoiseParams) -> CloudNoise {
    let seed = params.seed;
    // Shapes: Worley FBM from 4, 8 and 16 cells (octaves 4 … 64 cells).
    let shapes = WorleyOctaves::new(4, 5, seed);
    let perlin_fbm = PerlinFbm::new(4, seed);
    let mut base = fill(params.base_size, |p| {
        let octaves = shapes.eval(p);
        let w = [4, 8, 16].map(|cells| shapes.fbm(&octaves, cells));
        let perlin = perlin_fbm.at(p);
        // Perlin-Worley (Schneider, Nubis): Perlin's soft field lifted by Worley's
        // cells, so the shapes billow like cumulus instead of smearing.
        let perlin_worley = w[0] + perlin * (1.0 - w[0]);
        [
            to_byte(perlin_worley),
            to_byte(w[0]),
            to_byte(w[1]),
            to_byte(w[2]),
        ]
    });
    // Wisps: Worley FBM from 2, 4 and 8 cells (octaves 2 … 32 cells).
    let wisps = WorleyOctaves::new(2, 5, hash(seed ^ 0xd00d));
    let mut detail = fill(params.detail_size, |p| {
        let octaves = wisps.eval(p);
        let w = [2, 4, 8].map(|cells| wisps.fbm(&octaves, cells));
        [to_byte(w[0]), to_byte(w[1]), to_byte(w[2]), 255]
    });
    equalise(&mut base);
    equalise(&mut detail);
    CloudNoise {
        params,
        base,
        detail,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> NoiseParams {
        NoiseParams {
            seed: 7,
            base_size: 32,
            detail_size: 16,
        }
    }

    #[test]
    fn generation_is_deterministic_and_seeded() {
        let a = generate(small());
        assert_eq!(a, generate(small()), "same seed, same bytes");
        let b = generate(NoiseParams { seed: 8, ..small() });
        assert_ne!(a.base.texels, b.base.texels, "another seed, other noise");
    }

    #[test]
    fn opposite_faces_continue_each_other_seamlessly() {
        // Tiling means the step across the wrap (last voxel → first) is no bigger than
        // a step inside the volume.
        let noise = generate(small());
        for volume in [&noise.base, &noise.detail] {
            let n = i64::from(volume.size);
            let step = |a: [u8; 4], b: [u8; 4]| {
                (0..4)
                    .map(|c| (i32::from(a[c]) - i32::from(b[c])).abs())
                    .max()
                    .unwrap_or(0)
            };
            let (mut inside, mut across) = (0i64, 0i64);
            for u in 0..n {
                for v in 0..n {
                    across += i64::from(step(volume.texel(n - 1, u, v), volume.texel(n, u, v)));
                    across += i64::from(step(volume.texel(u, n - 1, v), volume.texel(u, n, v)));
                    across += i64::from(step(volume.texel(u, v, n - 1), volume.texel(u, v, n)));
                    inside += i64::from(step(
                        volume.texel(n / 2, u, v),
                        volume.texel(n / 2 + 1, u, v),
                    ));
                    inside += i64::from(step(
                        volume.texel(u, n / 2, v),
                        volume.texel(u, n / 2 + 1, v),
                    ));
                    inside += i64::from(step(
                        volume.texel(u, v, n / 2),
                        volume.texel(u, v, n / 2 + 1),
                    ));
                }
            }
            assert!(
                (across as f64) < 1.3 * inside as f64,
                "size {n}: mean step across the wrap {across} vs inside {inside}"
            );
        }
    }

    #[test]
    fn channels_use_their_range_and_sampling_wraps() {
        let noise = generate(small());
        for c in 0..4 {
            let values: Vec<u8> = noise
                .base
                .texels
                .iter()
                .skip(c)
                .step_by(4)
                .copied()
                .collect();
            let lo = values.iter().min().copied().unwrap_or(0);
            let hi = values.iter().max().copied().unwrap_or(0);
            assert!(hi - lo > 100, "channel {c} spans {lo}..{hi}");
        }
        let a = noise.base.sample([0.25, 0.5, 0.75]);
        let b = noise.base.sample([1.25, -0.5, 2.75]);
        for c in 0..4 {
            assert!(
                (a[c] - b[c]).abs() < 1e-12,
                "a tile further is the same noise"
            );
        }
    }
}
