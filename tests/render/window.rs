//! The window under Xvfb, scripted from outside: a minimized window stops drawing
//! (and simulating), and a window destroyed from outside ends the game cleanly.
//!
//! Skipped, with a message, where Xvfb, xdotool or xprop is missing. Every wait has a
//! deadline and every process started here is killed when the test ends.

use std::io::BufRead;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A child process that is stopped when dropped, however the test ends: asked to
/// terminate first (Xvfb then removes its socket and lock file), killed after 5 s.
struct Killed(std::process::Child);

impl Drop for Killed {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = Command::new("kill").arg(self.0.id().to_string()).status();
            let start = Instant::now();
            while matches!(self.0.try_wait(), Ok(None)) && start.elapsed() < Duration::from_secs(5)
            {
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn have(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Starts Xvfb on a free display (it picks one and writes its number) and returns
/// it with its `DISPLAY` value.
fn xvfb() -> (Killed, String) {
    let mut child = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1280x800x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start Xvfb");
    let stdout = child.stdout.take().expect("Xvfb's stdout");
    let child = Killed(child);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = std::io::BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let number = rx
        .recv_timeout(Duration::from_secs(20))
        .expect("Xvfb reports its display within 20 s");
    (child, format!(":{}", number.trim()))
}

/// Runs an X client to completion (each has 10 s) and returns its stdout.
fn x(display: &str, program: &str, args: &[&str]) -> String {
    let out = Command::new("timeout")
        .arg("10")
        .arg(program)
        .args(args)
        .env("DISPLAY", display)
        .output()
        .unwrap_or_else(|e| panic!("run {program}: {e}"));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// CPU seconds (user + system) the process has used so far.
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).expect("the game runs");
    // Fields after the command name (which may hold spaces, inside parentheses).
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|f| f.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name;
    // Linux counts them in 1/100 s (USER_HZ).
    (ticks(11) + ticks(12)) / 100.0
}

/// Average cores the process keeps busy over `span`.
fn cores_busy(pid: u32, span: Duration) -> f64 {
    let before = cpu_seconds(pid);
    std::thread::sleep(span);
    (cpu_seconds(pid) - before) / span.as_secs_f64()
}

fn wait_until<T>(limit: Duration, mut poll: impl FnMut() -> Option<T>) -> Option<T> {
    let start = Instant::now();
    while start.elapsed() < limit {
        if let Some(value) = poll() {
            return Some(value);
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    None
}

#[test]
fn minimizing_pauses_frames_and_closing_from_outside_ends_cleanly() {
    let missing: Vec<&str> = ["Xvfb", "xdotool", "xprop", "timeout"]
        .into_iter()
        .filter(|tool| !have(tool))
        .collect();
    if !missing.is_empty() {
        eprintln!(
            "skipped: the window test needs {} (apt-get install xvfb xdotool x11-utils)",
            missing.join(", ")
        );
        return;
    }
    let (_xvfb, display) = xvfb();
    let scratch = tempfile::tempdir().expect("temporary folder");
    let stderr_path = scratch.path().join("stderr.txt");
    let game = Command::new(env!("CARGO_BIN_EXE_vidda"))
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("RUST_LOG")
        // Its settings and cloud-noise cache stay in this test's folder.
        .env("VIDDA_CONFIG", scratch.path().join("settings.conf"))
        .env("VIDDA_CACHE", scratch.path().join("cache"))
        // One rasterizer thread: the test measures, it need not be fast.
        .env("LP_NUM_THREADS", "1")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&stderr_path).expect("stderr file"))
        .spawn()
        .expect("start vidda");
    let pid = game.id();
    let mut game = Killed(game);
    let stderr = || std::fs::read_to_string(&stderr_path).unwrap_or_default();

    let window = wait_until(Duration::from_secs(60), || {
        let found = x(&display, "xdotool", &["search", "--name", "^vidda"]);
        found.lines().next().map(str::to_string)
    })
    .unwrap_or_else(|| {
        let state = game.0.try_wait();
        panic!(
            "no vidda window on {display} within 60 s (process: {state:?}); stderr:\n{}",
            stderr()
        )
    });
    // The title shows the frame rate once frames run (after the renderer and the
    // cloud noise are built, which keep a core busy on their own).
    wait_until(Duration::from_secs(120), || {
        x(&display, "xdotool", &["getwindowname", &window])
            .contains("fps")
            .then_some(())
    })
    .unwrap_or_else(|| panic!("no frames within 120 s; stderr:\n{}", stderr()));

    // What a window manager does to minimize: the EWMH hidden state, then unmap.
    x(
        &display,
        "xprop",
        &[
            "-id",
            &window,
            "-f",
            "_NET_WM_STATE",
            "32a",
            "-set",
            "_NET_WM_STATE",
            "_NET_WM_STATE_HIDDEN",
        ],
    );
    x(&display, "xdotool", &["windowunmap", &window]);
    std::thread::sleep(Duration::from_secs(1));
    let hidden = cores_busy(pid, Duration::from_secs(2));
    eprintln!("minimized: {hidden:.3} cores busy");
    assert!(
        hidden < 0.1,
        "minimized, the game waits for events: {hidden:.2} cores busy (it drew on at \
         about one core per rasterizer thread before)"
    );

    x(
        &display,
        "xprop",
        &["-id", &window, "-remove", "_NET_WM_STATE"],
    );
    x(&display, "xdotool", &["windowmap", &window]);
    std::thread::sleep(Duration::from_secs(1));
    let shown = cores_busy(pid, Duration::from_secs(2));
    eprintln!("shown again: {shown:.3} cores busy");
    assert!(
        shown > 0.15,
        "shown again, frames resume: {shown:.2} cores busy"
    );

    // XDestroyWindow from outside: a clean exit, not a panic in Surface::configure.
    x(&display, "xdotool", &["windowclose", &window]);
    let status = wait_until(Duration::from_secs(20), || game.0.try_wait().ok().flatten())
        .unwrap_or_else(|| panic!("still running 20 s after its window was destroyed"));
    let log = stderr();
    assert!(status.success(), "exit {status}; stderr:\n{log}");
    assert!(!log.contains("panicked"), "{log}");
    assert!(
        !log.contains("XDG_RUNTIME_DIR"),
        "probed Wayland on X11:\n{log}"
    );
}
