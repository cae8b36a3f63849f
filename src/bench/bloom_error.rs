//! What `vidda bench bloom` holds a bloom's output against, on the CPU in f64: the
//! light above the threshold (the soft-knee curve applied to the input), a 2D Gaussian
//! integrated over each pixel, the radius holding half a point's added light (r50),
//! and the L1 distance between two normalised images.

/// r50 of a 2D Gaussian over its σ: half its light lies within σ·√(2 ln 2).
pub const R50_PER_SIGMA: f64 = 1.177_410_022_515_474_7;

/// The chain's soft-knee bright pass (shaders/bloom.wgsl's `bright_pass`) in f64: 0
/// below t − k on the brightest channel, (b − t + k)² / 4k across the knee, b − t
/// above, the hue kept; k = knee · threshold.
pub fn bright_pass(c: [f64; 3], threshold: f64, knee: f64) -> [f64; 3] {
    let b = c[0].max(c[1]).max(c[2]);
    let k = (knee * threshold).max(1e-5);
    let soft = (b - threshold + k).clamp(0.0, 2.0 * k);
    let kept = (soft * soft / (4.0 * k)).max(b - threshold).max(0.0);
    let scale = kept / b.max(1e-5);
    c.map(|v| v * scale)
}

/// Σ over pixels and channels of the light above the threshold, each texel made safe
/// as the chain makes it first (NaN → 0, clamped to 0..65504, the largest half-float).
pub fn light_above_threshold(pixels: &[[f32; 3]], threshold: f64, knee: f64) -> f64 {
    let sane = |v: f32| {
        if v.is_nan() {
            0.0
        } else {
            f64::from(v).clamp(0.0, 65504.0)
        }
    };
    pixels
        .iter()
        .map(|p| {
            bright_pass(p.map(sane), threshold, knee)
                .iter()
                .sum::<f64>()
        })
        .sum()
}

/// Per pixel, the light a bloom added: Σ over channels of after − before.
pub fn added_light(after: &[[f32; 3]], before: &[[f32; 3]]) -> Vec<f64> {
    after
        .iter()
        .zip(before)
        .map(|(a, b)| (0..3).map(|c| f64::from(a[c]) - f64::from(b[c])).sum())
        .collect()
}

/// The radius, px, around `centre` (in pixel units, a pixel's centre at i + 0.5)
/// within which half of `image`'s light lies, negative values counting as 0. Pixels
/// are ranked by the distance of their centres; the first n of them cover n px², so
/// pixel i is taken as the ring between radii √(i/π) and √((i + 1)/π), its light
/// spread evenly over it, and half the light is interpolated inside the ring that
/// holds it. (The distance of the pixel centres themselves rises in steps and put
/// the r50 of a Gaussian of σ 3 px 2 % high; this is within 0.5 %, the pixels' own
/// σ² of 1/12.) NaN for an image without light.
pub fn r50(image: &[f64], width: u32, centre: (f64, f64)) -> f64 {
    let width = width.max(1) as usize;
    let mut rings: Vec<(f64, f64)> = image
        .iter()
        .enumerate()
        .map(|(i, &e)| {
            let x = (i % width) as f64 + 0.5 - centre.0;
            let y = (i / width) as f64 + 0.5 - centre.1;
            (x * x + y * y, e.max(0.0))
        })
        .collect();
    rings.sort_by(|a, b| a.0.total_cmp(&b.0));
    let half = 0.5 * rings.iter().map(|r| r.1).sum::<f64>();
    if half.is_nan() || half <= 0.0 {
        return f64::NAN;
    }
    let mut sum = 0.0;
    for (rank, (_, e)) in rings.into_iter().enumerate() {
        if sum + e >= half {
            let inside = (half - sum) / e.max(f64::MIN_POSITIVE);
            return ((rank as f64 + inside) / std::f64::consts::PI).sqrt();
        }
        sum += e;
    }
    f64::NAN
}

/// erfc(x) to a relative error under 1.2·10⁻⁷ everywhere (Numerical Recipes' erfcc,
/// a Chebyshev fit), so the far tails of a pixel integral keep their digits.
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 { r } else { 2.0 - r }
}

/// The share of a unit 1D Gaussian of σ `sigma` centred at `c` that falls in [a, b),
/// from the tail on the same side so a far pixel's share keeps its digits.
fn interval(a: f64, b: f64, c: f64, sigma: f64) -> f64 {
    let s = std::f64::consts::SQRT_2 * sigma;
    let (u, v) = ((a - c) / s, (b - c) / s);
    if u >= 0.0 {
        0.5 * (erfc(u) - erfc(v))
    } else if v <= 0.0 {
        0.5 * (erfc(-v) - erfc(-u))
    } else {
        1.0 - 0.5 * (erfc(-u) + erfc(v))
    }
}

/// A 2D Gaussian of σ `sigma` px centred at `centre`, integrated over each pixel of a
/// `size` image (row-major), normalised to sum 1 over the image.
pub fn gaussian_image(size: (u32, u32), centre: (f64, f64), sigma: f64) -> Vec<f64> {
    let axis = |n: u32, c: f64| -> Vec<f64> {
        (0..n)
            .map(|i| interval(f64::from(i), f64::from(i) + 1.0, c, sigma))
            .collect()
    };
    let (xs, ys) = (axis(size.0, centre.0), axis(size.1, centre.1));
    let total: f64 = xs.iter().sum::<f64>() * ys.iter().sum::<f64>();
    ys.iter()
        .flat_map(|y| xs.iter().map(move |x| x * y / total))
        .collect()
}

/// The L1 distance of `a` and `b` once each is normalised to sum 1, negative values
/// counting as 0: 0 for images of the same shape, 2 for disjoint ones; NaN if either
/// holds no light.
pub fn l1_distance(a: &[f64], b: &[f64]) -> f64 {
    let total = |v: &[f64]| v.iter().map(|x| x.max(0.0)).sum::<f64>();
    let (ta, tb) = (total(a), total(b));
    if ta.is_nan() || tb.is_nan() || ta <= 0.0 || tb <= 0.0 {
        return f64::NAN;
    }
    a.iter()
        .zip(b)
        .map(|(x, y)| (x.max(0.0) / ta - y.max(0.0) / tb).abs())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_matches_known_values() {
        for (x, want) in [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_1),
            (3.0, 2.209_049_699_858_544e-5),
            (6.0, 2.151_973_671_249_891e-17),
            (-1.0, 1.842_700_792_949_715),
        ] {
            let got = erfc(x);
            assert!(
                (got / want - 1.0).abs() < 2e-7,
                "erfc({x}) = {got}, not {want}"
            );
        }
    }

    #[test]
    fn a_pixelised_gaussian_has_the_r50_of_its_sigma() {
        for sigma in [3.0, 6.1, 10.0, 24.5] {
            let n = (14.0 * sigma) as u32;
            let centre = (f64::from(n / 2) + 0.5, f64::from(n / 2) + 0.5);
            let image = gaussian_image((n, n), centre, sigma);
            let sum: f64 = image.iter().sum();
            assert!((sum - 1.0).abs() < 1e-12, "normalised: {sum}");
            let got = r50(&image, n, centre);
            let want = sigma * R50_PER_SIGMA;
            assert!(
                // The pixels' own σ² of 1/12 puts it 0.46 % high at σ 3.
                (got / want - 1.0).abs() < 0.006,
                "σ {sigma}: r50 {got:.3} against σ·√(2 ln 2) = {want:.3}"
            );
        }
        assert!(
            (R50_PER_SIGMA - (2.0 * std::f64::consts::LN_2).sqrt()).abs() < 1e-15,
            "the constant is √(2 ln 2)"
        );
        assert!(
            r50(&[0.0; 4], 2, (1.0, 1.0)).is_nan(),
            "no light, no radius"
        );
    }

    #[test]
    fn l1_is_zero_for_one_shape_and_two_for_disjoint_ones() {
        let g = gaussian_image((32, 32), (16.5, 16.5), 3.0);
        let brighter: Vec<f64> = g.iter().map(|v| 7.0 * v).collect();
        assert!(l1_distance(&g, &brighter) < 1e-12, "scale does not count");
        let left = [1.0, 2.0, 0.0, 0.0];
        let right = [0.0, 0.0, 5.0, 1.0];
        assert!((l1_distance(&left, &right) - 2.0).abs() < 1e-12);
        assert!(l1_distance(&left, &[0.0; 4]).is_nan(), "nothing to compare");
        let shifted = gaussian_image((32, 32), (17.5, 16.5), 3.0);
        let d = l1_distance(&g, &shifted);
        assert!(d > 0.1 && d < 2.0, "a shifted Gaussian is between: {d}");
    }

    #[test]
    fn light_above_the_threshold_by_hand() {
        // Threshold 1, knee 0.5 (k = 0.5). [2, 1, 0.5]: b = 2, above the knee, kept
        // b − t = 1 of 2: [1, 0.5, 0.25], 1.75. [1, 1, 1]: in the knee, (0.5)² / 2 =
        // 0.125 each, 0.375. [0.4; 3]: below, 0. NaN: 0. −3: 0.
        let pixels = [
            [2.0, 1.0, 0.5],
            [1.0, 1.0, 1.0],
            [0.4; 3],
            [f32::NAN, 0.0, 0.0],
            [-3.0, 0.0, 0.0],
        ];
        let got = light_above_threshold(&pixels, 1.0, 0.5);
        assert!((got - 2.125).abs() < 1e-12, "{got}");
        // A point of 1000 at threshold 1.5, knee 0.5: 998.5 per channel.
        let point = light_above_threshold(&[[1000.0; 3]], 1.5, 0.5);
        assert!((point - 3.0 * 998.5).abs() < 1e-9, "{point}");
        let added = added_light(&[[2.0, 3.0, 4.0]], &[[1.0, 1.0, 1.0]]);
        assert_eq!(added, [6.0]);
    }
}
