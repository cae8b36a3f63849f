//! The settings file: what the panel (and the keys) changed, kept for the next start.
//!
//! One `key = value` per line, the same keys and values as `--set`; `#` starts a
//! comment. A bad line is reported with its number and skipped — the other lines still
//! apply and the game always starts. `--set` overrides a key for one run without
//! saving it; a key the user changes while playing is saved even if `--set` set it.

pub mod edit;

use std::path::{Path, PathBuf};

use crate::game::Settings;
use crate::game::settings::SETTINGS;

/// The file's name inside the platform's config folder.
pub const FILE_NAME: &str = "settings.conf";

/// Which of the platform's per-user folders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Folder {
    /// Settings: `$XDG_CONFIG_HOME` or `~/.config`, `~/Library/Application Support`,
    /// `%APPDATA%`.
    Config,
    /// Regenerable data: `$XDG_CACHE_HOME` or `~/.cache`, `~/Library/Caches`,
    /// `%LOCALAPPDATA%`.
    Cache,
}

/// vidda's folder of that kind on this platform, from the environment `env`; `None`
/// when the variables it needs are unset or empty.
pub fn platform_folder(folder: Folder, env: impl Fn(&str) -> Option<String>) -> Option<PathBuf> {
    let non_empty = |key: &str| env(key).filter(|v| !v.is_empty());
    let (windows, macos, xdg, home) = match folder {
        Folder::Config => (
            "APPDATA",
            "Library/Application Support",
            "XDG_CONFIG_HOME",
            ".config",
        ),
        Folder::Cache => ("LOCALAPPDATA", "Library/Caches", "XDG_CACHE_HOME", ".cache"),
    };
    let base = if cfg!(target_os = "windows") {
        PathBuf::from(non_empty(windows)?)
    } else if cfg!(target_os = "macos") {
        PathBuf::from(non_empty("HOME")?).join(macos)
    } else if let Some(dir) = non_empty(xdg) {
        PathBuf::from(dir)
    } else {
        PathBuf::from(non_empty("HOME")?).join(home)
    };
    Some(base.join("vidda"))
}

/// Where the settings file lives: `$VIDDA_CONFIG` if set, else [`FILE_NAME`] in the
/// platform's config folder ([`Folder::Config`]). `None` when none can be found (the
/// game then neither loads nor saves).
pub fn settings_path(env: impl Fn(&str) -> Option<String>) -> Option<PathBuf> {
    if let Some(path) = env("VIDDA_CONFIG").filter(|v| !v.is_empty()) {
        return Some(PathBuf::from(path));
    }
    Some(platform_folder(Folder::Config, env)?.join(FILE_NAME))
}

/// [`settings_path`] from the process environment.
pub fn default_settings_path() -> Option<PathBuf> {
    settings_path(|key| std::env::var(key).ok())
}

/// Settings read from text: defaults, then every valid line in order. Returns the
/// settings and one warning per bad line ("line N: …").
pub fn parse(text: &str) -> (Settings, Vec<String>) {
    parse_bytes(text.as_bytes())
}

/// [`parse`] for the file's bytes: a leading BOM is skipped, and a line that is not
/// UTF-8 is a bad line like any other (warned about, kept in the file as it is).
pub fn parse_bytes(bytes: &[u8]) -> (Settings, Vec<String>) {
    let mut settings = Settings::default();
    let mut warnings = Vec::new();
    for (index, raw) in edit::text_lines(bytes).into_iter().enumerate() {
        let number = index + 1;
        let Some(raw) = raw else {
            warnings.push(format!("line {number}: not UTF-8 text; ignored"));
            continue;
        };
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let Some((key, value)) = line.split_once('=') else {
            let line = crate::suggest::shown_name(line);
            warnings.push(format!("line {number}: expected key = value, got '{line}'"));
            continue;
        };
        let key = key.trim();
        if !SETTINGS.iter().any(|i| i.name == key) {
            let hint = crate::suggest::closest_name(key, SETTINGS.iter().map(|i| i.name))
                .map_or(String::new(), |k| format!(" (did you mean '{k}'?)"));
            let key = crate::suggest::shown_name(key);
            warnings.push(format!(
                "line {number}: unknown setting '{key}'{hint}; ignored"
            ));
            continue;
        }
        if let Err(e) = settings.set(key, value) {
            let first = e.to_string().lines().next().unwrap_or_default().to_string();
            warnings.push(format!("line {number}: {first}; using the default"));
        }
    }
    if let Err(e) = settings.check_cloud_layer() {
        let default = Settings::default();
        (settings.cloud_bottom, settings.cloud_top) = (default.cloud_bottom, default.cloud_top);
        warnings.push(format!("{e}; using the defaults for both"));
    }
    (settings, warnings)
}

/// Why `bytes` are not a settings file the game may edit: a NUL byte (a binary file,
/// or UTF-16 text), or most lines not UTF-8. `None` for text.
pub fn not_text(bytes: &[u8]) -> Option<&'static str> {
    if bytes.contains(&0) {
        return Some("it holds NUL bytes (a binary file, or text in UTF-16)");
    }
    let lines = edit::text_lines(bytes);
    let bad = lines.iter().filter(|l| l.is_none()).count();
    (bad * 2 > lines.len()).then_some("most of its lines are not UTF-8 text")
}

/// What starts a settings file the game creates.
pub const HEADER: &str = "# vidda settings: written by the game when they change in the panel or by keys.\n\
     # One `key = value` per line, as `--set` takes them; delete a line for its default.\n\
     # The game changes only the lines of the keys you change; your comments stay.\n";

/// Every setting as `key = value` lines, after [`HEADER`].
pub fn to_text(settings: &Settings) -> String {
    let mut text = String::from(HEADER);
    for (key, value) in settings.to_map() {
        text.push_str(&format!("{key} = {value}\n"));
    }
    text
}

/// The settings file as the game found it.
#[derive(Clone, Debug, PartialEq)]
pub struct Loaded {
    /// The defaults, then every good line of the file.
    pub settings: Settings,
    /// One per bad line, each naming the file and the line.
    pub warnings: Vec<String>,
    /// `Some(why)` when the file exists but is not one the game may edit (it cannot be
    /// read, or is not text): the game then never writes it, this run.
    pub keep_out: Option<String>,
}

/// What the file at `path` holds now: `Ok(None)` when there is none, `Err(why)` when
/// it cannot be read or is not text.
fn read_file(path: &Path) -> Result<Option<Vec<u8>>, String> {
    match std::fs::read(path) {
        Ok(bytes) => match not_text(&bytes) {
            Some(why) => Err(format!("{} is not a settings file: {why}", path.display())),
            None => Ok(Some(bytes)),
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("cannot read {}: {e}", path.display())),
    }
}

/// Reads the file at `path`: a missing file gives the defaults silently; bad lines warn
/// and are skipped; a file that cannot be read, or is not text, gives the defaults and
/// is kept out of saving ([`Loaded::keep_out`]).
pub fn load(path: &Path) -> Loaded {
    match read_file(path) {
        Ok(bytes) => {
            let (settings, warnings) = parse_bytes(bytes.as_deref().unwrap_or_default());
            let named = warnings
                .into_iter()
                .map(|w| format!("{}: {w}", path.display()))
                .collect();
            Loaded {
                settings,
                warnings: named,
                keep_out: None,
            }
        }
        Err(why) => Loaded {
            settings: Settings::default(),
            warnings: vec![format!(
                "{why}; using the defaults, and settings are not saved this run so the \
                 file stays as it is"
            )],
            keep_out: Some(why),
        },
    }
}

/// What the game saves, and when: the file's settings, the `--set` overrides of this
/// run, and what was last written.
#[derive(Clone, Debug)]
pub struct Persisted {
    path: PathBuf,
    /// The settings as loaded from the file (before `--set`).
    file: Settings,
    /// The settings this run started with (after `--set`).
    started: Settings,
    /// Keys `--set` overrode.
    overridden: Vec<String>,
    /// What the file holds now, as far as this run knows.
    written: Settings,
}

impl Persisted {
    /// Tracks `path`, loaded as `file`, for a run that started with `started`
    /// (`file` plus the `--set` assignments `sets`).
    pub fn new(path: PathBuf, file: Settings, started: Settings, sets: &[String]) -> Self {
        let overridden = sets
            .iter()
            .filter_map(|s| s.split_once('=').map(|(k, _)| k.trim().to_string()))
            .collect();
        Self {
            path,
            written: file.clone(),
            file,
            started,
            overridden,
        }
    }

    /// What to write for `current`: a key `--set` overrode keeps its file value
    /// unless the user changed it since the start.
    pub fn to_save(&self, current: &Settings) -> Settings {
        let (now, start, file) = (current.to_map(), self.started.to_map(), self.file.to_map());
        let mut saved = current.clone();
        for key in &self.overridden {
            if now.get(key.as_str()) == start.get(key.as_str())
                && let Some(value) = file.get(key.as_str())
            {
                // Values come from to_map, so they are valid for their key.
                let _ = saved.set(key, &value.to_string());
            }
        }
        saved
    }

    /// Writes the keys that differ from what the file holds, if any, by editing the
    /// file as it is on disk now (another game may have saved since): their lines get
    /// the new values, new keys are appended, every other byte is kept. A file that
    /// has become unreadable or binary is left alone (an error).
    pub fn save_if_changed(&mut self, current: &Settings) -> Result<bool, String> {
        let saved = self.to_save(current);
        if saved == self.written {
            return Ok(false);
        }
        let (new, old) = (saved.to_map(), self.written.to_map());
        let changes: Vec<(&str, String)> = new
            .iter()
            .filter(|(key, value)| old.get(*key) != Some(value))
            .map(|(key, value)| (*key, value.to_string()))
            .collect();
        let original = read_file(&self.path)?;
        if original.is_none()
            && let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty())
        {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
        let bytes = edit::edit(original.as_deref().unwrap_or_default(), &changes, HEADER);
        crate::fs::write_atomically(&self.path, &bytes)?;
        self.written = saved;
        Ok(true)
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests;
