//! `atan2` for the sphere's texture coordinates, about 4× cheaper than the C library's
//! and within 1e-12 rad of it (tested): the UVs are stored in f32, whose spacing near 1
//! is 6e-8, so the difference only shows in the rare value that lies within 1e-13 of an
//! f32 rounding boundary.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// `tan(π/8)`: above it the argument is reduced with `atan t = π/4 + atan((t−1)/(t+1))`.
const TAN_PI_8: f64 = 0.414_213_562_373_095_1;

/// `atan(t)/t` as a polynomial in `t²` on `|t| ≤ tan(π/8)`, highest power first:
/// a Chebyshev fit (mpmath `chebyfit`, 8 terms) whose error in `atan t` is 3.1e-13.
const ATAN_OVER_T: [f64; 8] = [
    -0.037_655_106_012_914_02,
    0.069_741_976_865_952_65,
    -0.089_925_529_061_509_11,
    0.111_034_569_089_474_63,
    -0.142_853_865_537_521_4,
    0.199_999_930_535_558_14,
    -0.333_333_332_769_224_9,
    0.999_999_999_999_244_8,
];

/// [`ATAN_OVER_T`] at `s`, by Estrin's scheme: pairs of terms, then pairs of pairs, so
/// the chain of dependent multiplies is 4 long rather than Horner's 8 (the cost of the
/// sphere's UVs is this latency).
#[inline]
fn atan_over_t(s: f64) -> f64 {
    let c = ATAN_OVER_T;
    let s2 = s * s;
    let s4 = s2 * s2;
    let low = (c[7] + c[6] * s) + s2 * (c[5] + c[4] * s);
    let high = (c[3] + c[2] * s) + s2 * (c[1] + c[0] * s);
    low + s4 * high
}

/// The angle of `(x, y)` in `[−π, π]`, as [`f64::atan2`]`(y, x)`, including the sign
/// of zero `y` and the axes; `(0, 0)` and non-finite input go to the library.
#[inline]
pub(super) fn atan2(y: f64, x: f64) -> f64 {
    let (ay, ax) = (y.abs(), x.abs());
    let steep = ay > ax;
    let (num, den) = if steep { (ax, ay) } else { (ay, ax) };
    if den == 0.0 || !den.is_finite() {
        return y.atan2(x);
    }
    // Above tan(π/8), `atan(n/d) = π/4 + atan((n − d)/(n + d))`: one division either
    // way. Selects rather than branches from here on, so that the calls for several
    // vertices can overlap.
    let reduced = num > TAN_PI_8 * den;
    let (a, b) = if reduced {
        (num - den, num + den)
    } else {
        (num, den)
    };
    let r = a / b;
    let offset = if reduced { FRAC_PI_4 } else { 0.0 };
    let angle = r * atan_over_t(r * r) + offset;
    let angle = if steep { FRAC_PI_2 - angle } else { angle };
    let angle = if x < 0.0 { PI - angle } else { angle };
    angle.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn within_1e_12_of_the_library_everywhere() {
        let mut worst = 0.0f64;
        // Every direction at a fine angular step, at several radii, plus the axes.
        for k in 0..200_000 {
            let phi = TAU * k as f64 / 200_000.0 - PI;
            for r in [1e-300, 1e-3, 1.0, 7.5e5] {
                let (y, x) = (r * phi.sin(), r * phi.cos());
                worst = worst.max((atan2(y, x) - y.atan2(x)).abs());
            }
        }
        assert!(worst < 1e-12, "worst {worst:e} rad");
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1.0, -0.0),
            (0.0, 0.0),
            (-0.0, -0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
        ] {
            let (got, want) = (atan2(y, x), f64::atan2(y, x));
            assert!(
                got == want || (got - want).abs() < 1e-15,
                "atan2({y}, {x}) = {got}, library {want}"
            );
            assert_eq!(
                got.is_sign_negative(),
                want.is_sign_negative(),
                "({y}, {x})"
            );
        }
        assert!(atan2(f64::NAN, 1.0).is_nan());
    }
}
