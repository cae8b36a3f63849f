//! Line and point plots as PNG for the benchmark report (plotters on a pixel buffer,
//! written with `image`, labelled in the font egui ships).

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

/// One named curve: points in order, drawn as a line with markers.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
}

/// A plot: title, axis labels, which axes are logarithmic, and its curves.
#[derive(Clone, Debug)]
pub struct Plot {
    /// Title above the plot.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The curves.
    pub series: Vec<Series>,
}

const SIZE: (u32, u32) = (800, 500);
const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn register_font() {
    static FONT: Once = Once::new();
    FONT.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// The smallest and largest finite (and, for a log axis, positive) value, padded.
fn span(values: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    Some(if log {
        (lo / 1.5, hi * 1.5)
    } else {
        let pad = ((hi - lo) * 0.08).max(hi.abs() * 0.05).max(1e-9);
        ((lo - pad).min(0.0_f64.max(lo - pad)), hi + pad)
    })
}

macro_rules! draw_chart {
    ($root:expr, $plot:expr, $x:expr, $y:expr) => {{
        let mut chart = ChartBuilder::on($root)
            .caption(&$plot.title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d($x, $y)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(&$plot.x_label)
            .y_desc(&$plot.y_label)
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, series) in $plot.series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let points: Vec<(f64, f64)> = series
                .points
                .iter()
                .copied()
                .filter(|(x, y)| {
                    x.is_finite()
                        && y.is_finite()
                        && (!$plot.log_x || *x > 0.0)
                        && (!$plot.log_y || *y > 0.0)
                })
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(series.name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart
                .draw_series(
                    points
                        .into_iter()
                        .map(|p| Circle::new(p, 4, color.filled())),
                )
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()
            .map_err(|e| e.to_string())?;
    }};
}

fn draw_into(root: &DrawingArea<BitMapBackend<'_>, Shift>, plot: &Plot) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let xs = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0));
    let ys = plot
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1));
    let (Some((x0, x1)), Some((y0, y1))) = (span(xs, plot.log_x), span(ys, plot.log_y)) else {
        return Err(format!("plot '{}' has no points to draw", plot.title));
    };
    match (plot.log_x, plot.log_y) {
        (false, false) => draw_chart!(root, plot, x0..x1, y0..y1),
        (true, false) => draw_chart!(root, plot, (x0..x1).log_scale(), y0..y1),
        (false, true) => draw_chart!(root, plot, x0..x1, (y0..y1).log_scale()),
        (true, true) => draw_chart!(root, plot, (x0..x1).log_scale(), (y0..y1).log_scale()),
    }
    root.present().map_err(|e| e.to_string())
}

/// Draws `plot` and writes it to `path` as PNG (800 × 500).
pub fn save(plot: &Plot, path: &Path) -> Result<(), String> {
    register_font();
    let mut pixels = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, SIZE).into_drawing_area();
        draw_into(&root, plot)?;
    }
    let image = image::RgbImage::from_raw(SIZE.0, SIZE.1, pixels)
        .ok_or_else(|| "plot buffer has the wrong size".to_string())?;
    let mut png = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| format!("encode {}: {e}", path.display()))?;
    crate::fs::write_atomically(path, &png)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plot_draws_its_curves_and_refuses_an_empty_one() {
        let dir = tempfile::tempdir().expect("temporary folder");
        let path = dir.path().join("plot.png");
        let plot = Plot {
            title: "error against steps".into(),
            x_label: "steps".into(),
            y_label: "RMSE, %".into(),
            log_x: true,
            log_y: false,
            series: vec![Series {
                name: "full".into(),
                points: vec![(16.0, 5.0), (32.0, 2.5), (64.0, 1.2), (f64::NAN, 1.0)],
            }],
        };
        save(&plot, &path).expect("drawn");
        let image = image::open(&path).expect("a PNG").to_rgb8();
        assert_eq!(image.dimensions(), SIZE);
        let blue = image.pixels().filter(|p| p.0 == [31, 119, 180]).count();
        assert!(blue > 200, "the curve is drawn: {blue} pixels");
        let empty = Plot {
            series: vec![],
            ..plot
        };
        assert!(save(&empty, &dir.path().join("empty.png")).is_err());
    }
}
