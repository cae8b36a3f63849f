//! `vidda bench all`: every suite, one after another, into one report —
//! `docs/benchmarks.md` with each suite's own tables and stamp (commit, date, machine,
//! adapter, load), speed-against-error plots drawn from the suites' JSON — and the
//! README's performance table from the suites' headlines.

mod plots;
pub mod readme;
mod stamp;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde_json::Value;

use super::headline::Headline;
use super::plot;
use crate::fs::write_atomically;
use crate::headless::RunError;
use plots::{plots_for, text};
use stamp::{Stamp, commit, load, machine, unix_now};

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
    /// The README whose performance table (between its markers) the run rewrites.
    #[arg(long, default_value = "README.md")]
    pub readme: PathBuf,
}

/// The suites `vidda bench all` runs, in the report's order.
pub fn suite_names() -> Vec<&'static str> {
    let args = AllArgs {
        out: PathBuf::new(),
        soak_frames: 0,
        only: Vec::new(),
        readme: PathBuf::new(),
    };
    suites(&args).iter().map(|s| s.name).collect()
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
            "Integrators against the closed form, the broad phase against a linear scan and a BVH, tunnelling trials, a physics soak, and what one level-editor edit costs in a 10,000-cube level.",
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
            "The bloom mip chain against the seed's Gaussian and a linear-sampled Gaussian at the same glow radius: time, point-spread error, energy, frame share.",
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

/// The report's opening: what it is and how to read the stamps. It names no date, so a
/// partial run leaves it as it was.
fn header() -> String {
    "# Benchmarks\n\nGenerated by `vidda bench all`: every suite from one build, one after \
     another; `vidda bench all --only NAME,…` re-runs some suites and replaces their \
     sections alone. Each section is the suite's own output — its tables, the one \
     sentence on method under them and plots drawn from its JSON — under a stamp naming \
     the commit, date, machine and adapter it ran on, how long it took and the 1-minute \
     load average before and after (above the machine's core count, something else \
     competed and the times are high). The README's performance table is written by \
     the same runs from each suite's headline.\n"
        .to_string()
}

/// What one suite's run gave: its section and its headline (if its JSON had one).
fn run_one(
    suite: &Suite,
    (scratch, plots_dir): (&Path, &Path),
    build: &str,
) -> (String, Option<Headline>, bool) {
    eprintln!("== vidda bench {} ==", suite.name);
    let json_path = scratch.join(format!("{}.json", suite.name));
    let (started, load_before, started_at) = (std::time::Instant::now(), load(), unix_now());
    let result = run_suite(suite, &json_path);
    let json: Value = std::fs::read(&json_path)
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .unwrap_or(Value::Null);
    let stamp = Stamp {
        started: started_at,
        commit: build.to_string(),
        machine: machine(),
        adapter: text(&json, "adapter"),
        seconds: started.elapsed().as_secs_f64(),
        loads: load_before.zip(load()),
    };
    let command = stamp.line(&command_of(suite));
    let mut section = format!("## {}\n\n{}\n\n{command}\n\n", suite.name, suite.about);
    let ok = result.is_ok();
    match result {
        Ok(out) => section.push_str(&as_markdown(&out)),
        Err(e) => section.push_str(&format!("**Failed:** {}", as_markdown(&e))),
    }
    let folder = plots_dir
        .file_name()
        .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
    for (i, p) in plots_for(suite.name, &json).iter().enumerate() {
        let file = format!("{}-{i}.png", suite.name);
        match plot::save(p, &plots_dir.join(&file)) {
            Ok(()) => section.push_str(&format!("\n\n![{}]({folder}/{file})", p.title)),
            Err(e) => section.push_str(&format!("\n\n(plot '{}' not drawn: {e})", p.title)),
        }
    }
    let headline = if ok {
        json.get("headline")
            .and_then(|h| serde_json::from_value::<Headline>(h.clone()).ok())
    } else {
        Some(Headline {
            figure: "the suite failed: see its section".into(),
            verdict: "not measured".into(),
            ..Headline::default()
        })
    };
    (section, headline, ok)
}

/// Runs every suite (or `--only` some), writes the report and its plots, and the
/// README's performance table.
pub fn run(args: &AllArgs) -> Result<(), RunError> {
    let scratch = tempfile::tempdir().map_err(|e| RunError::Io(e.to_string()))?;
    let plots_dir = args.out.with_extension("");
    std::fs::create_dir_all(&plots_dir)
        .map_err(|e| RunError::Io(format!("{}: {e}", plots_dir.display())))?;
    let all = suites(args);
    if let Some(unknown) = args.only.iter().find(|o| all.iter().all(|s| s.name != *o)) {
        let names: Vec<&str> = all.iter().map(|s| s.name).collect();
        return Err(RunError::Usage(format!(
            "--only: no suite '{unknown}' (suites: {})",
            names.join(", ")
        )));
    }
    // Read once, before the first suite: the run rewrites tracked files (the plots),
    // which must not read as local changes of the build that ran.
    let build = commit();
    let (mut sections, mut headlines, mut failed) = (Vec::new(), Vec::new(), Vec::new());
    for suite in all
        .iter()
        .filter(|s| args.only.is_empty() || args.only.iter().any(|o| o == s.name))
    {
        let (section, headline, ok) = run_one(suite, (scratch.path(), &plots_dir), &build);
        sections.push(section);
        if !ok {
            failed.push(suite.name);
        }
        let headline = headline.unwrap_or_else(|| Headline {
            figure: "its JSON has no headline".into(),
            ..Headline::default()
        });
        headlines.push((suite.name.to_string(), headline));
    }
    if !args.only.is_empty() {
        let old = std::fs::read_to_string(&args.out).unwrap_or_default();
        sections = merged_sections(&old, sections);
    }
    let report = format!("{}\n{}\n", header(), sections.join("\n\n"));
    write_atomically(&args.out, report.as_bytes()).map_err(RunError::Io)?;
    println!("wrote {} ({} suites)", args.out.display(), sections.len());
    let order: Vec<&str> = all.iter().map(|s| s.name).collect();
    let link = relative_link(&args.readme, &args.out);
    readme::write_table(&args.readme, &headlines, &order, &link).map_err(RunError::Io)?;
    println!("wrote the performance table of {}", args.readme.display());
    if failed.is_empty() {
        Ok(())
    } else {
        Err(RunError::Io(format!(
            "suites failed: {}",
            failed.join(", ")
        )))
    }
}

/// `target` as a link from the folder holding `from` (both relative to the working
/// folder, as the defaults are); `target` as given otherwise.
fn relative_link(from: &Path, target: &Path) -> String {
    let base = from.parent().unwrap_or(Path::new(""));
    target
        .strip_prefix(base)
        .unwrap_or(target)
        .to_string_lossy()
        .replace('\\', "/")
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
    fn markdown_tables_stay_and_other_text_is_fenced() {
        assert!(as_markdown("| a |\n| --- |").starts_with("| a |"));
        assert!(as_markdown("plain text").starts_with("```text"));
    }

    #[test]
    fn the_readme_links_the_report_from_its_own_folder() {
        let link = relative_link(Path::new("README.md"), Path::new("docs/benchmarks.md"));
        assert_eq!(link, "docs/benchmarks.md");
        let nested = relative_link(Path::new("docs/x.md"), Path::new("docs/benchmarks.md"));
        assert_eq!(nested, "benchmarks.md");
    }
}
