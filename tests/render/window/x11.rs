//! The X side of the window tests: an Xvfb server, X clients run to completion,
//! vidda started in a window with its state file, and screenshots of that window
//! as the X server holds it. Every wait has a deadline; every process started here is
//! stopped when the test ends, however it ends.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use vidda::app::PlayState;

/// What xdotool cannot do (send WM_DELETE_WINDOW, read a window's pixels), in Python.
const X11_HELPER: &str = include_str!("x11.py");

/// A child process that is stopped when dropped, however the test ends: asked to
/// terminate first (Xvfb then removes its socket and lock file), killed after 5 s.
pub struct Killed(pub std::process::Child);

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

/// A Python 3 that has python3-xlib (the system's, where a user's own python3 comes
/// first on the PATH without it).
fn python_with_xlib() -> Option<&'static str> {
    ["/usr/bin/python3", "python3"].into_iter().find(|python| {
        Command::new(python)
            .args(["-c", "import Xlib"])
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    })
}

/// The tools the window tests need, or why the test is skipped (printed); with
/// `VIDDA_REQUIRE_WINDOW=1` a missing tool fails the test instead.
pub fn tools() -> Option<&'static str> {
    let mut missing: Vec<&str> = ["Xvfb", "xdotool", "xprop", "timeout"]
        .into_iter()
        .filter(|tool| !have(tool))
        .collect();
    let python = python_with_xlib();
    if python.is_none() {
        missing.push("python3-xlib");
    }
    if !missing.is_empty() {
        let why = format!(
            "the window test needs {} (apt-get install xvfb xdotool x11-utils python3-xlib)",
            missing.join(", ")
        );
        // CI sets it: a broken install must fail the run, not turn it green.
        if std::env::var("VIDDA_REQUIRE_WINDOW").is_ok_and(|v| v == "1") {
            panic!("{why}; VIDDA_REQUIRE_WINDOW=1 makes that a failure");
        }
        eprintln!("skipped: {why}");
    }
    python.filter(|_| missing.is_empty())
}

/// One window test at a time: the minimised window's CPU check must not count another
/// test's game.
static ONE_SERVER_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// An Xvfb server on a free display (it picks one and writes its number).
pub struct Xvfb {
    _server: Killed,
    /// Its `DISPLAY` value.
    pub display: String,
    python: &'static str,
    // Declared last so the server has stopped before the next test may start one.
    _turn: std::sync::MutexGuard<'static, ()>,
}

impl Xvfb {
    /// Starts the server; `python` runs the helper script. A server that exits or
    /// does not answer is started again (three tries), and the last failure is shown.
    pub fn start(python: &'static str) -> Self {
        // A test that failed while holding the turn does not stop the others.
        let turn = ONE_SERVER_AT_A_TIME
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let mut why = String::new();
        for _ in 0..3 {
            match Self::try_start() {
                Ok((server, display)) => {
                    return Self {
                        _server: server,
                        display,
                        python,
                        _turn: turn,
                    };
                }
                Err(e) => why = e,
            }
        }
        panic!("no Xvfb server in three tries; the last: {why}")
    }

    /// One Xvfb, once it has written its display number and a client can connect.
    fn try_start() -> Result<(Killed, String), String> {
        let log = tempfile::NamedTempFile::new().map_err(|e| format!("log file: {e}"))?;
        let child = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1280x800x24",
                "-nolisten",
                "tcp",
                // By default Xvfb resets when its last client disconnects, and a client
                // connecting during the reset fails: the game, when its start met the
                // end of an `xdotool search` ("Failed to open connection to X server",
                // two CI runs; two client loops side by side fail 15 times in 300).
                "-noreset",
            ])
            .stdout(Stdio::piped())
            .stderr(log.reopen().map_err(|e| format!("log file: {e}"))?)
            .spawn()
            .map_err(|e| format!("start Xvfb: {e}"))?;
        let mut server = Killed(child);
        let log_text = || std::fs::read_to_string(log.path()).unwrap_or_default();
        let stdout = server.0.stdout.take().ok_or("no stdout from Xvfb")?;
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = std::io::BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        // An Xvfb that exits before choosing a display closes its stdout: an empty line.
        let line = rx
            .recv_timeout(Duration::from_secs(20))
            .map_err(|_| format!("no display number within 20 s; log:\n{}", log_text()))?;
        let number: u32 = line.trim().parse().map_err(|_| {
            let status = server.0.try_wait();
            format!(
                "display number {line:?} (Xvfb: {status:?}); log:\n{}",
                log_text()
            )
        })?;
        let display = format!(":{number}");
        let answers = || {
            Command::new("timeout")
                .args(["5", "xdotool", "getdisplaygeometry"])
                .env("DISPLAY", &display)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success())
        };
        if wait_until(Duration::from_secs(20), || answers().then_some(())).is_none() {
            return Err(format!("{display} does not answer; log:\n{}", log_text()));
        }
        Ok((server, display))
    }

    /// Runs an X client to completion (each has 10 s) and returns its stdout.
    pub fn run(&self, program: &str, args: &[&str]) -> String {
        let out = Command::new("timeout")
            .arg("10")
            .arg(program)
            .args(args)
            .env("DISPLAY", &self.display)
            .output()
            .unwrap_or_else(|e| panic!("run {program}: {e}"));
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// xdotool with `args`.
    pub fn xdotool(&self, args: &[&str]) -> String {
        self.run("xdotool", args)
    }

    /// Runs the Python helper with `args`; panics with its stderr when it fails.
    pub fn helper(&self, args: &[&str]) {
        let out = Command::new("timeout")
            .args(["10", self.python, "-c", X11_HELPER])
            .args(args)
            .env("DISPLAY", &self.display)
            .output()
            .expect("run the X11 helper");
        assert!(
            out.status.success(),
            "x11.py {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// Waits up to `limit` for `poll` to give something, looking every 50 ms.
pub fn wait_until<T>(limit: Duration, mut poll: impl FnMut() -> Option<T>) -> Option<T> {
    let start = Instant::now();
    loop {
        if let Some(value) = poll() {
            return Some(value);
        }
        if start.elapsed() >= limit {
            return None;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// vidda playing in a window of an [`Xvfb`], writing its state file.
pub struct Game<'x> {
    x: &'x Xvfb,
    process: Killed,
    /// The window's id, as xdotool prints it.
    pub window: String,
    state_path: PathBuf,
    stderr_path: PathBuf,
    shots: PathBuf,
}

impl<'x> Game<'x> {
    /// Starts vidda with `args` in a window on `x`; its settings, cache and state
    /// stay in `scratch`. Returns once the window is there and frames are drawn.
    pub fn launch(x: &'x Xvfb, scratch: &Path, args: &[&str], env: &[(&str, &Path)]) -> Self {
        let state_path = scratch.join("state.json");
        let stderr_path = scratch.join("stderr.txt");
        let mut command = Command::new(env!("CARGO_BIN_EXE_vidda"));
        command
            .args(args)
            .arg("--state-file")
            .arg(&state_path)
            .env("DISPLAY", &x.display)
            .env_remove("WAYLAND_DISPLAY")
            .env_remove("XDG_RUNTIME_DIR")
            // The game's own debug lines say how far a close got if it hangs.
            .env("RUST_LOG", "warn,vidda=debug")
            .env("VIDDA_CONFIG", scratch.join("settings.conf"))
            .env("VIDDA_CACHE", scratch.join("cache"))
            // One rasterizer thread: the tests check, they need not be fast.
            .env("LP_NUM_THREADS", "1")
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&stderr_path).expect("stderr file"));
        for (key, value) in env {
            command.env(key, value);
        }
        let process = Killed(command.spawn().expect("start vidda"));
        let shots = scratch.join("shots");
        std::fs::create_dir_all(&shots).expect("shots folder");
        let mut game = Self {
            x,
            process,
            window: String::new(),
            state_path,
            stderr_path,
            shots,
        };
        let window = wait_until(Duration::from_secs(60), || {
            // A game that ended before its window is reported now, not after 60 s.
            if !matches!(game.process.0.try_wait(), Ok(None)) {
                return Some(None);
            }
            let found = x.xdotool(&["search", "--name", "^vidda"]);
            found.lines().next().map(|id| Some(id.to_string()))
        });
        game.window = match window {
            Some(Some(window)) => window,
            Some(None) => game.fail("the game ended before its window was seen"),
            None => game.fail("no vidda window within 60 s"),
        };
        // Frames run once the renderer and the cloud noise are built.
        game.wait("the first frames", Duration::from_secs(120), |s| {
            s.frame >= 3
        });
        game
    }

    /// The process id.
    pub fn pid(&self) -> u32 {
        self.process.0.id()
    }

    /// What the game wrote to stderr so far.
    pub fn stderr(&self) -> String {
        std::fs::read_to_string(&self.stderr_path).unwrap_or_default()
    }

    /// Panics with `why`, the process's state and its stderr.
    pub fn fail(&mut self, why: &str) -> ! {
        let status = self.process.0.try_wait();
        panic!("{why} (process: {status:?}); stderr:\n{}", self.stderr())
    }

    /// The latest state, if the file is there and whole (it is written atomically).
    pub fn state(&self) -> Option<PlayState> {
        let text = std::fs::read(&self.state_path).ok()?;
        serde_json::from_slice(&text).ok()
    }

    /// Waits up to `limit` for a state that `ok` accepts; panics naming `what`.
    pub fn wait(
        &mut self,
        what: &str,
        limit: Duration,
        ok: impl Fn(&PlayState) -> bool,
    ) -> PlayState {
        match wait_until(limit, || self.state().filter(|s| ok(s))) {
            Some(state) => state,
            None => {
                let last = self.state();
                self.fail(&format!(
                    "{what}: not within {limit:?}; last state {last:?}"
                ))
            }
        }
    }

    /// Waits until two more frames were drawn (a change seen in the state is then on
    /// screen too) and returns the state.
    pub fn settle(&mut self) -> PlayState {
        let now = self.state().map_or(0, |s| s.frame);
        self.wait("two more frames", Duration::from_secs(20), |s| {
            s.frame >= now + 2
        })
    }

    /// The window's pixels as the X server holds them, saved as `name`.png among the
    /// test's screenshots.
    pub fn shot(&self, name: &str) -> image::RgbImage {
        let ppm = self.shots.join(format!("{name}.ppm"));
        let ppm_arg = ppm.to_string_lossy().into_owned();
        self.x.helper(&["shot", &self.window, &ppm_arg]);
        let image = read_ppm(&ppm);
        let _ = std::fs::remove_file(&ppm);
        image
            .save(self.shots.join(format!("{name}.png")))
            .expect("save the screenshot");
        image
    }

    /// Waits up to `limit` for the process to exit and returns its status.
    pub fn wait_exit(&mut self, limit: Duration) -> std::process::ExitStatus {
        let before = self.state().map(|s| s.frame);
        match wait_until(limit, || self.process.0.try_wait().ok().flatten()) {
            Some(status) => status,
            None => {
                // Frames still counting say the close never reached the game; frames
                // stopped say it hangs in the close (its debug lines say where).
                let after = self.state().map(|s| s.frame);
                self.fail(&format!(
                    "still running {limit:?} after the close, frame {before:?} then {after:?}"
                ))
            }
        }
    }

    /// Where the screenshots are.
    pub fn shots(&self) -> &Path {
        &self.shots
    }
}

/// Reads a binary PPM (P6, 8 bits) as the helper writes it.
fn read_ppm(path: &Path) -> image::RgbImage {
    let bytes = std::fs::read(path).expect("the screenshot was written");
    // Header: "P6\n<w> <h>\n255\n", then the pixels.
    let mut fields = Vec::new();
    let mut at = 0;
    while fields.len() < 4 {
        let start = at;
        while at < bytes.len() && !bytes[at].is_ascii_whitespace() {
            at += 1;
        }
        fields.push(String::from_utf8_lossy(&bytes[start..at]).into_owned());
        at += 1;
    }
    let number = |i: usize| fields[i].parse::<u32>().expect("a PPM size");
    assert_eq!(fields[0], "P6", "a binary PPM");
    image::RgbImage::from_raw(number(1), number(2), bytes[at..].to_vec())
        .expect("as many pixels as the header says")
}

/// Copies the screenshots to `target/tmp/failures/window/` if the test is failing
/// when this is dropped, for a person to look at.
pub struct KeepOnFailure(pub PathBuf);

impl Drop for KeepOnFailure {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            return;
        }
        let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("failures/window");
        let _ = std::fs::create_dir_all(&out);
        for entry in std::fs::read_dir(&self.0).into_iter().flatten().flatten() {
            let _ = std::fs::copy(entry.path(), out.join(entry.file_name()));
        }
        eprintln!("screenshots of the failed window test: {}", out.display());
    }
}

/// Mean absolute difference of two images in 0..1 (1 when their sizes differ).
pub fn difference(a: &image::RgbImage, b: &image::RgbImage) -> f64 {
    if a.dimensions() != b.dimensions() {
        return 1.0;
    }
    let sum: f64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| f64::from(x.abs_diff(*y)))
        .sum();
    sum / (a.as_raw().len().max(1) as f64 * 255.0)
}

/// Mean brightness in 0..1 of the part of `image` left of `x_end`.
pub fn brightness(image: &image::RgbImage, x_end: u32) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for (x, _, p) in image.enumerate_pixels() {
        if x < x_end {
            sum += p.0.iter().map(|c| f64::from(*c)).sum::<f64>() / 3.0;
            n += 1;
        }
    }
    sum / (n.max(1) as f64 * 255.0)
}

/// `image` cut to the rectangle `[x0, y0, x1, y1)`, clamped to the image.
pub fn crop(image: &image::RgbImage, [x0, y0, x1, y1]: [u32; 4]) -> image::RgbImage {
    let (w, h) = image.dimensions();
    let (x0, y0) = (x0.min(w), y0.min(h));
    let (x1, y1) = (x1.clamp(x0, w), y1.clamp(y0, h));
    image::imageops::crop_imm(image, x0, y0, x1 - x0, y1 - y0).to_image()
}

/// CPU seconds (user + system) the process has used so far.
pub fn cpu_seconds(pid: u32) -> f64 {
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
pub fn cores_busy(pid: u32, span: Duration) -> f64 {
    let before = cpu_seconds(pid);
    std::thread::sleep(span);
    (cpu_seconds(pid) - before) / span.as_secs_f64()
}
