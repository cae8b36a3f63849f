//! What each section of the report says about its run: when, at which commit, on
//! which machine and adapter, how long, and how busy the cores were around it.

use std::process::Command;

/// One suite's run, as its section states it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Stamp {
    /// Start, seconds since the Unix epoch.
    pub started: u64,
    /// The checked-out commit (see [`commit`]).
    pub commit: String,
    /// CPU, cores and memory.
    pub machine: String,
    /// The adapter the suite reported (empty: it named none).
    pub adapter: String,
    /// Wall time of the suite, seconds.
    pub seconds: f64,
    /// The 1-minute load average before and after, where /proc has it.
    pub loads: Option<(f64, f64)>,
}

impl Stamp {
    /// The section's command line with the stamp: what ran, when, at which commit, on
    /// which machine and adapter (a partial re-run can land elsewhere than the rest of
    /// the report), how long it took and how busy the cores were.
    pub fn line(&self, command: &str) -> String {
        let adapter = if self.adapter.is_empty() {
            String::new()
        } else {
            format!(", adapter {}", self.adapter)
        };
        let loads = self.loads.map_or(String::new(), |(a, b)| {
            format!(", load average {a:.1} before, {b:.1} after")
        });
        format!(
            "Command: `{command}` (run {} at commit {} on {}{adapter}; {:.0} s{loads})",
            utc_stamp(self.started),
            self.commit,
            self.machine,
            self.seconds
        )
    }
}

/// The checked-out commit, short, with "+ local changes" when tracked files differ
/// from it; "unknown commit" without git or outside a checkout.
pub(super) fn commit() -> String {
    let git = |args: &[&str]| {
        Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "--short=10", "HEAD"]) {
        Some(hash) if !hash.is_empty() => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{hash} + local changes")
            } else {
                hash
            }
        }
        _ => "unknown commit".into(),
    }
}

/// Seconds since the Unix epoch now (0 on a clock set before it).
pub(super) fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// `YYYY-MM-DD HH:MM UTC` of a time in seconds since the Unix epoch.
pub(super) fn utc_stamp(unix_seconds: u64) -> String {
    let (y, m, d) = crate::utc::civil_date(unix_seconds);
    let (h, min) = (unix_seconds % 86_400 / 3_600, unix_seconds % 3_600 / 60);
    format!("{y}-{m:02}-{d:02} {h:02}:{min:02} UTC")
}

/// CPU model, core count and memory, from /proc (empty where it is missing).
pub(super) fn machine() -> String {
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
pub(super) fn load() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_section_says_when_where_and_at_which_commit_it_ran() {
        // 2026-12-15 00:00 UTC plus 6 h 43 min 59 s: minutes are not rounded up.
        let started = 1_797_292_800 + 6 * 3_600 + 43 * 60 + 59;
        assert_eq!(utc_stamp(started), "2026-12-15 06:43 UTC");
        let mut stamp = Stamp {
            started,
            commit: "ae23818abc".into(),
            machine: "AMD EPYC, 2 cores".into(),
            adapter: String::new(),
            seconds: 109.4,
            loads: None,
        };
        assert_eq!(
            stamp.line("vidda bench clouds"),
            "Command: `vidda bench clouds` (run 2026-12-15 06:43 UTC at commit ae23818abc on \
             AMD EPYC, 2 cores; 109 s)"
        );
        stamp.adapter = "llvmpipe (Vulkan)".into();
        stamp.loads = Some((1.04, 2.0));
        assert!(
            stamp.line("x").ends_with(
                ", adapter llvmpipe (Vulkan); 109 s, load average 1.0 before, 2.0 after)"
            ),
            "{}",
            stamp.line("x")
        );
    }
}
