//! The exact answer parallax-occlusion mapping approximates, in f64: where a view ray
//! first meets a bilinearly filtered height field. `vidda bench parallax` measures the
//! shader's march against it.
//!
//! The model is the shader's: below the surface a ray at depth `s` (0 at the top, 1 at
//! the deepest, `parallax_depth` texture repeats down) has moved `s · k` across the
//! texture, `k = parallax_depth · (x, −y) / z` for the tangent-space view vector
//! `(x, y, z)`, and it is inside the relief where `s ≥ 1 − h(uv0 − s·k)`. The shader
//! marches this in layers and clamps `z` to at least 0.15; the reference does neither:
//! along the ray the filtered height is a quadratic between texel-grid lines, so the
//! first crossing is a root of a quadratic on the first segment that has one.

use glam::DVec2;

/// A height map as the GPU filters it: `R / 255` per texel, bilinear between texel
/// centres, repeating.
pub struct HeightField {
    width: usize,
    height: usize,
    texels: Vec<f64>,
}

impl HeightField {
    /// From row-major 8-bit heights (the red channel of the uploaded level 0).
    pub fn new(width: usize, height: usize, red: impl IntoIterator<Item = u8>) -> Self {
        let texels: Vec<f64> = red.into_iter().map(|r| f64::from(r) / 255.0).collect();
        assert_eq!(texels.len(), width * height, "one height per texel");
        Self {
            width,
            height,
            texels,
        }
    }

    /// Texels across (the unit the bench reports errors in).
    pub fn width(&self) -> usize {
        self.width
    }

    fn texel(&self, x: i64, y: i64) -> f64 {
        let x = x.rem_euclid(self.width as i64) as usize;
        let y = y.rem_euclid(self.height as i64) as usize;
        self.texels[y * self.width + x]
    }

    /// The filtered height at `uv` (texture repeats), as the GPU's bilinear filter.
    pub fn sample(&self, uv: DVec2) -> f64 {
        let p = uv * DVec2::new(self.width as f64, self.height as f64) - 0.5;
        let (i, j) = (p.x.floor(), p.y.floor());
        let (fx, fy) = (p.x - i, p.y - j);
        let (i, j) = (i as i64, j as i64);
        let top = self.texel(i, j) * (1.0 - fx) + self.texel(i + 1, j) * fx;
        let bottom = self.texel(i, j + 1) * (1.0 - fx) + self.texel(i + 1, j + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// The first depth `s` in [0, 1] where the ray entering at `uv0` and moving `k` per
    /// unit depth is inside the relief (`s ≥ 1 − h`), and the texture position there.
    /// Exact up to f64 rounding: the path is cut where it crosses texel-grid lines, and
    /// on each piece `s − 1 + h` is a quadratic in `s`.
    pub fn intersect(&self, uv0: DVec2, k: DVec2) -> (f64, DVec2) {
        let size = DVec2::new(self.width as f64, self.height as f64);
        // Grid coordinates: texel centres at integers.
        let (p0, d) = (uv0 * size - 0.5, -k * size);
        let mut cuts = vec![0.0, 1.0];
        for axis in 0..2 {
            let (start, step) = (p0[axis], d[axis]);
            if step != 0.0 {
                let end = start + step;
                let (lo, hi) = (start.min(end).ceil(), start.max(end).floor());
                let mut line = lo;
                while line <= hi {
                    let s = (line - start) / step;
                    if s > 0.0 && s < 1.0 {
                        cuts.push(s);
                    }
                    line += 1.0;
                }
            }
        }
        cuts.sort_by(f64::total_cmp);
        for w in cuts.windows(2) {
            let (a, b) = (w[0], w[1]);
            if let Some(s) = self.first_root(p0, d, a, b) {
                return (s, uv0 - k * s);
            }
        }
        // Every height is ≥ 0, so depth 1 is always inside.
        (1.0, uv0 - k)
    }

    /// The smallest `s` in [a, b] with `s − 1 + h(p0 + s·d) ≥ 0`, the path staying in one
    /// grid cell on (a, b).
    fn first_root(&self, p0: DVec2, d: DVec2, a: f64, b: f64) -> Option<f64> {
        let mid = p0 + d * (0.5 * (a + b));
        let (i, j) = (mid.x.floor(), mid.y.floor());
        let [h00, h10, h01, h11] = [(0, 0), (1, 0), (0, 1), (1, 1)]
            .map(|(di, dj)| self.texel(i as i64 + di, j as i64 + dj));
        // fx = ax + bx·s, fy = ay + by·s inside the cell.
        let (ax, bx, ay, by) = (p0.x - i, d.x, p0.y - j, d.y);
        // h = h00 + (h10 − h00)·fx + (h01 − h00)·fy + (h00 − h10 − h01 + h11)·fx·fy
        let (ex, ey, exy) = (h10 - h00, h01 - h00, h00 - h10 - h01 + h11);
        let c0 = h00 + ex * ax + ey * ay + exy * ax * ay - 1.0;
        let c1 = 1.0 + ex * bx + ey * by + exy * (ax * by + bx * ay);
        let c2 = exy * bx * by;
        let f = |s: f64| c0 + s * (c1 + s * c2);
        if f(a) >= 0.0 {
            return Some(a);
        }
        // f(a) < 0, so the first point of (a, b] with f ≥ 0 is f's smallest root there
        // (a double root, where the ray grazes a bump, counts as meeting it).
        let roots = if c2 == 0.0 {
            [-c0 / c1, f64::NAN]
        } else {
            let disc = c1 * c1 - 4.0 * c2 * c0;
            if disc < 0.0 {
                return None;
            }
            // The numerically stable pair: no cancellation in either root.
            let q = -0.5 * (c1 + c1.signum() * disc.sqrt());
            [q / c2, c0 / q]
        };
        roots
            .into_iter()
            .filter(|s| s.is_finite() && *s > a && *s <= b)
            .min_by(f64::total_cmp)
    }
}

/// The tangent-space view vector's `k` (see the module docs) for a relief
/// `parallax_depth` texture repeats deep; `z_floor` is the shader's clamp (0 for none).
pub fn slope(view: glam::DVec3, parallax_depth: f64, z_floor: f64) -> DVec2 {
    DVec2::new(view.x, -view.y) / view.z.max(z_floor) * parallax_depth
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(w: usize, h: usize, f: impl Fn(usize, usize) -> u8) -> HeightField {
        HeightField::new(w, h, (0..w * h).map(|i| f(i % w, i / w)))
    }

    /// The crossing by brute force: the first of a million steps inside the relief.
    fn marched(f: &HeightField, uv0: DVec2, k: DVec2) -> f64 {
        let n = 1_000_000;
        (0..=n)
            .map(|i| i as f64 / n as f64)
            .find(|&s| s >= 1.0 - f.sample(uv0 - k * s))
            .unwrap_or(1.0)
    }

    #[test]
    fn a_flat_field_is_met_at_its_depth() {
        let f = field(4, 4, |_, _| 51); // height 0.2: depth 0.8
        let (s, uv) = f.intersect(DVec2::new(0.3, 0.6), DVec2::new(0.05, -0.02));
        assert!((s - 0.8).abs() < 1e-12, "{s}");
        assert!((uv - DVec2::new(0.3 - 0.04, 0.6 + 0.016)).length() < 1e-12);
    }

    #[test]
    fn a_ray_entering_at_full_height_stops_at_once() {
        let f = field(2, 2, |_, _| 255);
        assert_eq!(f.intersect(DVec2::splat(0.25), DVec2::new(1.0, 0.0)).0, 0.0);
    }

    #[test]
    fn a_grazing_ray_over_random_relief_matches_a_fine_march() {
        // A pseudo-random 16×16 field; rays crossing dozens of texels in both axes.
        let f = field(16, 16, |x, y| ((x * 73 + y * 151 + x * y * 17) % 256) as u8);
        for (i, k) in [
            DVec2::new(0.9, 0.4),
            DVec2::new(-2.3, 0.7),
            DVec2::new(0.01, -0.02),
            DVec2::new(0.0, 1.3),
        ]
        .into_iter()
        .enumerate()
        {
            let uv0 = DVec2::new(0.123 + 0.2 * i as f64, 0.77);
            let (s, _) = f.intersect(uv0, k);
            let brute = marched(&f, uv0, k);
            assert!(
                (s - brute).abs() <= 1.5e-6 && s <= brute + 1e-12,
                "k {k}: exact {s}, marched {brute}"
            );
            assert!(s >= 1.0 - f.sample(uv0 - k * s) - 1e-9, "inside at {s}");
        }
    }

    #[test]
    fn sampling_is_bilinear_between_texel_centres_and_repeats() {
        let f = field(2, 1, |x, _| if x == 0 { 0 } else { 255 });
        assert!(
            (f.sample(DVec2::new(0.25, 0.5)) - 0.0).abs() < 1e-12,
            "texel 0 centre"
        );
        assert!(
            (f.sample(DVec2::new(0.5, 0.5)) - 0.5).abs() < 1e-12,
            "half way"
        );
        assert!(
            (f.sample(DVec2::new(1.25, 0.5)) - 0.0).abs() < 1e-12,
            "repeats"
        );
    }

    #[test]
    fn the_clamp_is_the_shaders_and_optional() {
        let v = glam::DVec3::new(0.6, 0.0, 0.08);
        assert!((slope(v, 0.03, 0.0).x - 0.6 / 0.08 * 0.03).abs() < 1e-12);
        assert!((slope(v, 0.03, 0.15).x - 0.6 / 0.15 * 0.03).abs() < 1e-12);
    }
}
