//! `vidda bench all`: every suite, one after another, into one report —
//! `docs/benchmarks.md` with each suite's own tables, the machine, the adapter, the
//! date and the command, and speed-against-error plots drawn from the suites' JSON.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde_json::Value;

use super::plot::{self, Plot, Series};
use crate::fs::write_atomically;
use crate::headless::RunError;

/// Options of `vidda bench all`.
#[derive(clap::Args, Clone, Debug)]
pub struct AllArgs {
    /// Where the report goes; its plots go into a folder beside it of the same name.
    #[arg(long, default_value = "docs/benchmarks.md")]
    pub out: PathBuf,
    /// Frames of the soak (the 100,000-frame soak takes about an hour on a CPU
    /// rasterizer: run `vidda bench soak` for it).
    #[arg(long, default_value_t = 3_000)]
    pub soak_frames: u32,
    /// Only these suites, comma separated (default: every one); their sections replace
    /// the same sections of an existing report, the others are kept.
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
}

/// One suite: its name, the arguments after `bench <name>`, settings before `bench`,
/// and what it says it measures.
struct Suite {
    name: &'static str,
    args: Vec<String>,
    sets: &'static [&'static str],
    about: &'static str,
}

fn suites(args: &AllArgs) -> Vec<Suite> {
    let plain = |name, about| Suite {
        name,
        args: Vec::new(),
        sets: &[],
        about,
    };
    vec![
        plain(
            "physics",
            "Integrators against the closed form, the broad phase against a linear scan and a BVH, tunnelling trials, a physics soak.",
        ),
        plain(
            "sphere",
            "Icosphere tessellation: triangles, radial and area error, build time against the seed's scheme.",
        ),
        plain(
            "parallax",
            "Parallax-occlusion mapping: cost per floor pixel and error against an exact height-field intersection.",
        ),
        plain(
            "bloom",
            "The bloom mip chain against the seed's Gaussian: glow radius, energy, frame share.",
        ),
        plain(
            "clouds",
            "Volumetric clouds: pass time against error (f64 CPU reference) per step count and resolution; noise times.",
        ),
        plain(
            "lights",
            "Frame time against point-light count, clustered against brute force.",
        ),
        plain(
            "shadows",
            "Shadow maps: cost per frame and wrong pixels against an f64 ray test, per map size and filter.",
        ),
        plain(
            "scene",
            "The default scene and the stress grid through the same path as `vidda render`.",
        ),
        plain(
            "frame",
            "Frame cost against object count: CPU phases and GPU time, static and moving.",
        ),
        Suite {
            name: "soak",
            args: vec![
                "--frames".into(),
                args.soak_frames.to_string(),
                "--reload-every".into(),
                "1000".into(),
            ],
            sets: &[],
            about: "Random play, panel changes, reloads and dt spikes, default settings (clouds on): NaN check and memory after the warm-up.",
        },
    ]
}

/// Runs one suite as a child process of this binary, its JSON into `json`; returns its
/// printed report without the progress lines, or why it failed.
fn run_suite(suite: &Suite, json: &Path) -> Result<String, String> {
    let exe = std::env::current_exe().map_err(|e| format!("this binary: {e}"))?;
    let mut cmd = Command::new(exe);
    for set in suite.sets {
        cmd.args(["--set", set]);
    }
    cmd.args(["bench", suite.name]).args(&suite.args);
    cmd.arg("--json").arg(json);
    let out = cmd
        .stderr(Stdio::inherit())
        .output()
        .map_err(|e| format!("start: {e}"))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with("measured "))
        .collect();
    let kept = kept.join("\n");
    if out.status.success() {
        Ok(kept)
    } else {
        Err(format!("exit {}:\n{kept}", out.status))
    }
}

/// The command line a person types for `suite`.
fn command_of(suite: &Suite) -> String {
    let sets: String = suite.sets.iter().map(|s| format!("--set {s} ")).collect();
    let args = suite.args.join(" ");
    format!("vidda {sets}bench {} {args} --json FILE", suite.name).replace("  ", " ")
}

/// Text of a report: fenced unless it is already a Markdown table.
fn as_markdown(text: &str) -> String {
    if text.lines().any(|l| l.starts_with("| ")) {
        text.trim().to_string()
    } else {
        format!("```text\n{}\n```", text.trim())
    }
}

fn field(v: &Value, path: &[&str]) -> Option<f64> {
    let mut v = v;
    for key in path {
        v = v.get(key)?;
    }
    v.as_f64()
}

fn text(v: &Value, key: &str) -> String {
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

fn rows<'a>(v: &'a Value, key: Option<&str>) -> &'a [Value] {
    let v = key.map_or(Some(v), |k| v.get(k));
    v.and_then(Value::as_array).map_or(&[], Vec::as_slice)
}

/// The plots a suite's JSON gives, if any.
fn plots_for(name: &str, v: &Value) -> Vec<Plot> {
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
            let data: Vec<Value> = rows(v, None)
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

/// Year, month, day of a Unix time (UTC), by Hinnant's civil-from-days.
fn civil_date(unix_seconds: u64) -> (i64, u32, u32) {
    let z = (unix_seconds / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let month = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let year = yoe + era * 400 + i64::from(month <= 2);
    (year, month, day)
}

/// Seconds since the Unix epoch now (0 on a clock set before it).
fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// `YYYY-MM-DD HH:MM UTC` of a time in seconds since the Unix epoch.
fn utc_stamp(unix_seconds: u64) -> String {
    let (y, m, d) = civil_date(unix_seconds);
    let (h, min) = (unix_seconds % 86_400 / 3_600, unix_seconds % 3_600 / 60);
    format!("{y}-{m:02}-{d:02} {h:02}:{min:02} UTC")
}

/// A section's command line: what ran, when and on which machine (a partial re-run
/// can land on another machine than the rest of the report), how long it took and
/// how busy the cores were (`loads`).
fn command_line(command: &str, started: u64, machine: &str, seconds: f64, loads: &str) -> String {
    format!(
        "Command: `{command}` (run {} on {machine}; {seconds:.0} s{loads})",
        utc_stamp(started)
    )
}

/// CPU model, core count and memory, from /proc (empty where it is missing).
fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let model = cpu
        .lines()
        .find_map(|l| l.strip_prefix("model name"))
        .map(|l| l.trim_start_matches([' ', '\t', ':']).to_string())
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let mem = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
    let gib = mem
        .lines()
        .find_map(|l| l.strip_prefix("MemTotal:"))
        .and_then(|l| l.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(0.0, |kib| kib / (1024.0 * 1024.0));
    format!("{model}, {cores} cores, {gib:.0} GiB")
}

/// The 1-minute load average (what else kept the cores busy), if /proc has it.
fn load() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Runs every suite and writes the report and its plots.
pub fn run(args: &AllArgs) -> Result<(), RunError> {
    let scratch = tempfile::tempdir().map_err(|e| RunError::Io(e.to_string()))?;
    let plots_dir = args.out.with_extension("");
    std::fs::create_dir_all(&plots_dir)
        .map_err(|e| RunError::Io(format!("{}: {e}", plots_dir.display())))?;
    let now = unix_now();
    let (y, m, d) = civil_date(now);
    let mut adapter = String::new();
    let mut sections = Vec::new();
    let mut failed = Vec::new();
    let chosen = suites(args)
        .into_iter()
        .filter(|s| args.only.is_empty() || args.only.iter().any(|o| o == s.name));
    for suite in chosen {
        eprintln!("== vidda bench {} ==", suite.name);
        let json_path = scratch.path().join(format!("{}.json", suite.name));
        let (started, load_before) = (std::time::Instant::now(), load());
        let started_at = unix_now();
        let result = run_suite(&suite, &json_path);
        let loads = match (load_before, load()) {
            (Some(a), Some(b)) => format!(", load average {a:.1} before, {b:.1} after"),
            _ => String::new(),
        };
        let command = command_line(
            &command_of(&suite),
            started_at,
            &machine(),
            started.elapsed().as_secs_f64(),
            &loads,
        );
        let mut section = format!("## {}\n\n{}\n\n{command}\n\n", suite.name, suite.about);
        match result {
            Ok(out) => section.push_str(&as_markdown(&out)),
            Err(e) => {
                failed.push(suite.name);
                section.push_str(&format!("**Failed:** {}", as_markdown(&e)));
            }
        }
        let json: Value = std::fs::read(&json_path)
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok())
            .unwrap_or(Value::Null);
        if adapter.is_empty() {
            adapter = text(&json, "adapter");
        }
        for (i, p) in plots_for(suite.name, &json).iter().enumerate() {
            let file = format!("{}-{i}.png", suite.name);
            let folder = plots_dir
                .file_name()
                .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
            match plot::save(p, &plots_dir.join(&file)) {
                Ok(()) => section.push_str(&format!("\n\n![{}]({folder}/{file})", p.title)),
                Err(e) => section.push_str(&format!("\n\n(plot '{}' not drawn: {e})", p.title)),
            }
        }
        sections.push(section);
    }
    let header = format!(
        "# Benchmarks\n\nGenerated by `vidda bench all` on {y}-{m:02}-{d:02} (UTC), every suite \
         in one run, one after another. Machine: {}. GPU work ran on **{adapter}**. \
         Each section is the suite's own output: \
         its tables and the one sentence on method under them; the plots are drawn from \
         the suite's JSON. The load average next to each command says how busy the \
         {cores} cores were around it (above about 1, something else competed and the \
         times are high).\n",
        machine(),
        cores = std::thread::available_parallelism().map_or(0, |n| n.get()),
        adapter = if adapter.is_empty() {
            "an unnamed adapter".into()
        } else {
            adapter
        },
    );
    let mut header = header;
    if !args.only.is_empty() {
        let old = std::fs::read_to_string(&args.out).unwrap_or_default();
        if let Some((old_header, _)) = old.split_once("\n## ") {
            let list = args.only.join(",");
            header = format!(
                "{}\n\n_Re-run {} on {} with `vidda bench all --only {list}`: {}._\n",
                old_header.trim_end(),
                utc_stamp(now),
                machine(),
                args.only.join(", ")
            );
        }
        sections = merged_sections(&old, sections);
    }
    let report = format!("{header}\n{}\n", sections.join("\n\n"));
    write_atomically(&args.out, report.as_bytes()).map_err(RunError::Io)?;
    println!("wrote {} ({} suites)", args.out.display(), sections.len());
    if failed.is_empty() {
        Ok(())
    } else {
        Err(RunError::Io(format!(
            "suites failed: {}",
            failed.join(", ")
        )))
    }
}

/// The `## name` sections of `old` in their order, each replaced by the new section of
/// the same name; new sections it lacks go at the end.
fn merged_sections(old: &str, new: Vec<String>) -> Vec<String> {
    let name = |section: &str| section.lines().next().unwrap_or("").to_string();
    let mut new: Vec<Option<String>> = new.into_iter().map(Some).collect();
    let mut out: Vec<String> = old
        .split("\n## ")
        .skip(1)
        .map(|s| format!("## {}", s.trim_end()))
        .map(|section| {
            let fresh = new
                .iter_mut()
                .find(|n| n.as_deref().is_some_and(|n| name(n) == name(&section)));
            fresh.and_then(Option::take).unwrap_or(section)
        })
        .collect();
    out.extend(new.into_iter().flatten());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_partial_run_replaces_only_its_sections() {
        let old =
            "# Benchmarks\n\nheader\n\n## physics\n\nold physics\n\n## clouds\n\nold clouds\n";
        let new = vec![
            "## clouds\n\nnew clouds".to_string(),
            "## frame\n\nnew".to_string(),
        ];
        let merged = merged_sections(old, new);
        assert_eq!(
            merged,
            [
                "## physics\n\nold physics",
                "## clouds\n\nnew clouds",
                "## frame\n\nnew"
            ]
        );
        assert_eq!(merged_sections("", vec!["## a".into()]), ["## a"]);
    }

    #[test]
    fn civil_dates_match_known_days() {
        assert_eq!(civil_date(0), (1970, 1, 1));
        assert_eq!(civil_date(951_782_400), (2000, 2, 29));
        assert_eq!(civil_date(1_797_292_800), (2026, 12, 15));
    }

    #[test]
    fn each_section_says_when_and_on_which_machine_it_ran() {
        // 2026-12-15 00:00 UTC plus 6 h 43 min 59 s: minutes are not rounded up.
        let started = 1_797_292_800 + 6 * 3_600 + 43 * 60 + 59;
        assert_eq!(utc_stamp(started), "2026-12-15 06:43 UTC");
        let line = command_line(
            "vidda bench clouds",
            started,
            "AMD EPYC, 2 cores",
            109.4,
            "",
        );
        assert_eq!(
            line,
            "Command: `vidda bench clouds` (run 2026-12-15 06:43 UTC on AMD EPYC, 2 cores; 109 s)"
        );
    }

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
        assert!(as_markdown("| a |\n| --- |").starts_with("| a |"));
        assert!(as_markdown("plain text").starts_with("```text"));
    }
}
