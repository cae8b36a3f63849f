//! Speed-against-error plots drawn from the suites' JSON.

use serde_json::Value;

use crate::bench::plot::{Plot, Series};

/// The number at `path` inside `v`, if it is one.
fn field(v: &Value, path: &[&str]) -> Option<f64> {
    let mut v = v;
    for key in path {
        v = v.get(key)?;
    }
    v.as_f64()
}

/// A JSON value as text (strings unquoted); empty when missing.
pub(super) fn text(v: &Value, key: &str) -> String {
    match v.get(key) {
        Some(Value::String(s)) => s.clone(),
        Some(other) => other.to_string(),
        None => String::new(),
    }
}

/// Groups `rows` into one series per `key`, points from `x` and `y`, sorted by x.
fn grouped(
    rows: &[Value],
    key: impl Fn(&Value) -> String,
    x: impl Fn(&Value) -> Option<f64>,
    y: impl Fn(&Value) -> Option<f64>,
) -> Vec<Series> {
    let mut series: Vec<Series> = Vec::new();
    for row in rows {
        let (Some(px), Some(py)) = (x(row), y(row)) else {
            continue;
        };
        let name = key(row);
        match series.iter_mut().find(|s| s.name == name) {
            Some(s) => s.points.push((px, py)),
            None => series.push(Series {
                name,
                points: vec![(px, py)],
            }),
        }
    }
    for s in &mut series {
        s.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    series
}

/// The array at `key` of `v` (`v` itself without a key); empty when missing.
fn rows<'a>(v: &'a Value, key: Option<&str>) -> &'a [Value] {
    let v = key.map_or(Some(v), |k| v.get(k));
    v.and_then(Value::as_array).map_or(&[], Vec::as_slice)
}

/// The plots a suite's JSON gives, if any.
pub(super) fn plots_for(name: &str, v: &Value) -> Vec<Plot> {
    let plot = |title: &str, x: &str, y: &str, (log_x, log_y), series| Plot {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        log_x,
        log_y,
        series,
    };
    match name {
        "clouds" => vec![plot(
            "Clouds: error against cost",
            "cloud pass GPU ms",
            "RMSE, % of mean cloud luminance",
            // 8 steps are ~80 % off: on a linear axis the rest would lie flat.
            (true, true),
            grouped(
                rows(v, Some("rows")),
                |r| text(r, "resolution"),
                |r| field(r, &["gpu_ms"]),
                |r| field(r, &["rmse_percent"]),
            ),
        )],
        "parallax" => {
            let data: Vec<Value> = rows(v, Some("rows"))
                .iter()
                .filter(|r| field(r, &["steps"]).is_some_and(|s| s > 0.0))
                .cloned()
                .collect();
            let pick = |label: &'static str, key: &'static str| Series {
                name: label.into(),
                points: data
                    .iter()
                    .filter_map(|r| Some((field(r, &["steps"])?, field(r, &[key])?)))
                    .collect(),
            };
            vec![plot(
                "Parallax: error against steps",
                "most steps per pixel",
                "distance from the exact hit, texels",
                (true, true),
                vec![
                    pick("mean", "mean_texels"),
                    pick("95th percentile", "p95_texels"),
                ],
            )]
        }
        "lights" => vec![plot(
            "Lights: frame time against light count",
            "point lights",
            "frame ms",
            (true, true),
            grouped(
                rows(v, Some("rows")),
                |r| text(r, "method"),
                |r| field(r, &["lights"]),
                |r| field(r, &["frame_ms", "median"]),
            ),
        )],
        "physics" => vec![plot(
            "Broad phase: one query against world size",
            "static boxes",
            "ns per query",
            (true, true),
            grouped(
                rows(v, Some("broad_phase")),
                |r| text(r, "structure"),
                |r| field(r, &["boxes"]),
                |r| field(r, &["query_ns"]),
            ),
        )],
        "shadows" => vec![plot(
            "Shadows: the sun's shadow edges against map size",
            "texels along a map's side",
            "edge pixels wrong against the ray test, %",
            (true, false),
            grouped(
                rows(v, Some("rows")),
                |r| format!("{} taps", text(r, "pcf")),
                |r| field(r, &["resolution"]),
                |r| field(r, &["mistakes", "sun", "edge_wrong_percent"]),
            ),
        )],
        "frame" => vec![plot(
            "Frame: CPU time against object count",
            "cubes",
            "CPU ms per frame",
            (true, true),
            grouped(
                rows(v, Some("rows")),
                |r| {
                    if r.get("moving").and_then(Value::as_bool) == Some(true) {
                        "all moving".into()
                    } else {
                        "static".into()
                    }
                },
                |r| field(r, &["cubes"]),
                |r| field(r, &["cpu_ms", "median"]),
            ),
        )],
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suite_json_becomes_grouped_sorted_series() {
        let v: Value = serde_json::json!({ "rows": [
            { "lights": 256, "method": "clustered", "frame_ms": { "median": 120.0 } },
            { "lights": 1, "method": "clustered", "frame_ms": { "median": 80.0 } },
            { "lights": 1, "method": "brute force", "frame_ms": { "median": 82.0 } },
            { "lights": 16, "method": "brute force", "frame_ms": { "median": null } },
        ]});
        let plots = plots_for("lights", &v);
        assert_eq!(plots.len(), 1);
        let s = &plots[0].series;
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].points, vec![(1.0, 80.0), (256.0, 120.0)]);
        assert_eq!(
            s[1].points,
            vec![(1.0, 82.0)],
            "a missing value is left out"
        );
        assert!(plots_for("sphere", &v).is_empty());
    }
}
