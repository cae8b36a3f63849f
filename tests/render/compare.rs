//! Image comparison against references in tests/reference/, with a tolerance.
//!
//! Set `VIDDA_UPDATE_REFERENCES=1` to (re)write references from the current output.
//! On failure the actual and difference images are written to target/tmp/failures/
//! (cargo's folder for integration-test files), for a person to look at.

use std::path::PathBuf;

/// Mean absolute error over RGB in 0..1 that still passes (CPU vs GPU rasterizers
/// differ in the last bit of interpolation; a visibly different frame is ≥ 0.02).
pub const MEAN_TOLERANCE: f64 = 0.01;
/// Fraction of pixels allowed to differ by more than 0.1 in some channel.
pub const OUTLIER_TOLERANCE: f64 = 0.01;

/// Difference statistics between two same-sized images.
pub struct Diff {
    pub mean: f64,
    pub outliers: f64,
    pub image: image::RgbaImage,
}

pub fn diff(a: &image::RgbaImage, b: &image::RgbaImage) -> Diff {
    assert_eq!(a.dimensions(), b.dimensions(), "image sizes differ");
    let mut sum = 0.0;
    let mut outliers = 0usize;
    let mut out = image::RgbaImage::new(a.width(), a.height());
    for ((pa, pb), po) in a.pixels().zip(b.pixels()).zip(out.pixels_mut()) {
        let d: Vec<f64> = (0..3)
            .map(|c| (pa[c] as f64 - pb[c] as f64).abs() / 255.0)
            .collect();
        sum += d.iter().sum::<f64>() / 3.0;
        let worst = d.iter().cloned().fold(0.0, f64::max);
        if worst > 0.1 {
            outliers += 1;
        }
        // Amplified so small differences are visible.
        let v = (worst * 4.0 * 255.0).min(255.0) as u8;
        *po = image::Rgba([v, v, v, 255]);
    }
    let n = (a.width() * a.height()).max(1) as f64;
    Diff {
        mean: sum / n,
        outliers: outliers as f64 / n,
        image: out,
    }
}

pub fn output_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("failures");
    std::fs::create_dir_all(&dir).expect("create target/tmp/failures");
    dir
}

/// Compares `actual` with `tests/reference/{name}.png`; panics with the numbers and
/// where the images were written when it differs beyond the tolerance.
pub fn assert_matches_reference(name: &str, actual: &image::RgbaImage) {
    let reference_path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference")
        .join(format!("{name}.png"));
    if std::env::var_os("VIDDA_UPDATE_REFERENCES").is_some() {
        actual.save(&reference_path).expect("write reference");
        return;
    }
    let reference = image::open(&reference_path)
        .unwrap_or_else(|e| {
            panic!(
                "missing reference {} ({e}); run with VIDDA_UPDATE_REFERENCES=1 to create it",
                reference_path.display()
            )
        })
        .to_rgba8();
    let d = diff(actual, &reference);
    if d.mean > MEAN_TOLERANCE || d.outliers > OUTLIER_TOLERANCE {
        let dir = output_dir();
        let actual_path = dir.join(format!("{name}.actual.png"));
        let diff_path = dir.join(format!("{name}.diff.png"));
        actual.save(&actual_path).expect("write actual");
        d.image.save(&diff_path).expect("write diff");
        panic!(
            "{name}: mean error {:.4} (max {MEAN_TOLERANCE}), outliers {:.2}% (max {:.2}%)\n  \
             actual: {}\n  diff: {}",
            d.mean,
            d.outliers * 100.0,
            OUTLIER_TOLERANCE * 100.0,
            actual_path.display(),
            diff_path.display()
        );
    }
}

#[test]
fn diff_detects_change_and_ignores_identity() {
    let a = image::RgbaImage::from_pixel(8, 8, image::Rgba([10, 20, 30, 255]));
    let mut b = a.clone();
    assert_eq!(diff(&a, &b).mean, 0.0);
    b.put_pixel(0, 0, image::Rgba([255, 20, 30, 255]));
    let d = diff(&a, &b);
    assert!(d.mean > 0.0 && (d.outliers - 1.0 / 64.0).abs() < 1e-12);
}
