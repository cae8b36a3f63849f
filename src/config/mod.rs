//! The settings file: what the panel (and the keys) changed, kept for the next start.
//!
//! One `key = value` per line, the same keys and values as `--set`; `#` starts a
//! comment. A bad line is reported with its number and skipped — the other lines still
//! apply and the game always starts. `--set` overrides a key for one run without
//! saving it; a key the user changes while playing is saved even if `--set` set it.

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
    let mut settings = Settings::default();
    let mut warnings = Vec::new();
    for (index, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let number = index + 1;
        let Some((key, value)) = line.split_once('=') else {
            warnings.push(format!("line {number}: expected key = value, got '{line}'"));
            continue;
        };
        let key = key.trim();
        if !SETTINGS.iter().any(|i| i.name == key) {
            let hint =
                closest_key(key).map_or(String::new(), |k| format!(" (did you mean '{k}'?)"));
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

/// The valid setting name closest to `key` (edit distance ≤ 3), for typos.
fn closest_key(key: &str) -> Option<&'static str> {
    SETTINGS
        .iter()
        .map(|i| (edit_distance(key, i.name), i.name))
        .filter(|(d, _)| *d <= 3)
        .min()
        .map(|(_, name)| name)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let next = (row[j + 1] + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != *cb));
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// Every setting as `key = value` lines, with a header saying what the file is.
pub fn to_text(settings: &Settings) -> String {
    let mut text = String::from(
        "# vidda settings: written by the game when they change in the panel or by keys.\n\
         # One `key = value` per line, as `--set` takes them; delete a line for its default.\n",
    );
    for (key, value) in settings.to_map() {
        text.push_str(&format!("{key} = {value}\n"));
    }
    text
}

/// Reads the file at `path`: a missing file gives the defaults silently, an
/// unreadable one the defaults with a warning; bad lines warn and are skipped.
pub fn load(path: &Path) -> (Settings, Vec<String>) {
    match std::fs::read_to_string(path) {
        Ok(text) => {
            let (settings, warnings) = parse(&text);
            let named = warnings
                .into_iter()
                .map(|w| format!("{}: {w}", path.display()))
                .collect();
            (settings, named)
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => (Settings::default(), Vec::new()),
        Err(e) => (
            Settings::default(),
            vec![format!(
                "cannot read {}: {e}; using the defaults",
                path.display()
            )],
        ),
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
    /// What the file holds now.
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

    /// Writes the file (atomically) if `current` differs from what it holds.
    pub fn save_if_changed(&mut self, current: &Settings) -> Result<bool, String> {
        let saved = self.to_save(current);
        if saved == self.written {
            return Ok(false);
        }
        if let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        }
        crate::headless::write_atomically(&self.path, to_text(&saved).as_bytes())?;
        self.written = saved;
        Ok(true)
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::settings::Tonemapper;

    #[test]
    fn text_round_trips_every_setting() {
        let s = Settings {
            exposure: 2.5,
            cloud_range: 1234.5,
            bloom: false,
            tonemapper: Tonemapper::Agx,
            ..Settings::default()
        };
        let (back, warnings) = parse(&to_text(&s));
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(back, s);
    }

    #[test]
    fn a_corrupt_file_warns_by_line_and_keeps_the_good_lines() {
        let text = "exposure = 2\n\u{0}\u{1}garbage\nfov = 1000\nbloom = maybe\n# note\n\ncloud_range = 900 # far\n";
        let (s, warnings) = parse(text);
        assert_eq!(s.exposure, 2.0);
        assert_eq!(s.cloud_range, 900.0, "a trailing comment is fine");
        assert_eq!(
            s.fov_degrees,
            Settings::default().fov_degrees,
            "bad value: default"
        );
        assert!(s.bloom, "bad toggle: default");
        assert_eq!(warnings.len(), 3, "{warnings:?}");
        assert!(warnings[0].starts_with("line 2:"), "{}", warnings[0]);
        assert!(
            warnings[1].starts_with("line 3:") && warnings[1].contains("fov"),
            "{}",
            warnings[1]
        );
        assert!(
            warnings[2].starts_with("line 4:") && warnings[2].contains("bloom"),
            "{}",
            warnings[2]
        );
    }

    #[test]
    fn an_empty_cloud_layer_in_the_file_warns_and_takes_the_defaults() {
        let (s, warnings) = parse("cloud_bottom = 5000\ncloud_top = 1000\nexposure = 2\n");
        let default = Settings::default();
        assert_eq!(
            (s.cloud_bottom, s.cloud_top),
            (default.cloud_bottom, default.cloud_top)
        );
        assert_eq!(s.exposure, 2.0, "the other lines are kept");
        assert!(
            warnings.len() == 1 && warnings[0].contains("cloud_bottom 5000"),
            "{warnings:?}"
        );
    }

    #[test]
    fn an_unknown_key_is_named_with_the_closest_valid_one() {
        let (s, warnings) = parse("exposur = 3\nwalk_speed = 6\n");
        assert_eq!(s.walk_speed, 6.0);
        assert_eq!(s.exposure, 1.0);
        assert_eq!(warnings.len(), 1);
        assert!(
            warnings[0].contains("line 1")
                && warnings[0].contains("'exposur'")
                && warnings[0].contains("'exposure'"),
            "{}",
            warnings[0]
        );
        let (_, far) = parse("zzzzzzzzzz = 1\n");
        assert!(!far[0].contains("did you mean"), "{}", far[0]);
    }

    #[test]
    fn the_path_follows_vidda_config_then_the_platform() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |key: &str| {
                pairs
                    .iter()
                    .find(|(k, _)| *k == key)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert_eq!(
            settings_path(env(&[("VIDDA_CONFIG", "/x/my.conf"), ("HOME", "/home/u")])),
            Some(PathBuf::from("/x/my.conf"))
        );
        if cfg!(target_os = "linux") {
            assert_eq!(
                settings_path(env(&[("HOME", "/home/u")])),
                Some(PathBuf::from("/home/u/.config/vidda/settings.conf"))
            );
            assert_eq!(
                settings_path(env(&[("HOME", "/home/u"), ("XDG_CONFIG_HOME", "/cfg")])),
                Some(PathBuf::from("/cfg/vidda/settings.conf"))
            );
            assert_eq!(settings_path(env(&[])), None, "no home: no file");
        }
    }

    #[test]
    fn saving_keeps_set_overrides_out_unless_the_user_changed_them() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub").join(FILE_NAME);
        let file = Settings {
            exposure: 2.0,
            ..Settings::default()
        };
        let sets = ["exposure=5".to_string(), "fov=90".to_string()];
        let mut started = file.clone();
        for s in &sets {
            started.apply_assignment(s).unwrap();
        }
        let mut persisted = Persisted::new(path.clone(), file, started.clone(), &sets);
        assert!(
            !persisted.save_if_changed(&started).unwrap(),
            "nothing the user changed"
        );
        assert!(!path.exists());
        let mut now = started.clone();
        now.bloom = false; // changed in the panel
        now.fov_degrees = 100.0; // overridden by --set, then changed in the panel
        assert!(persisted.save_if_changed(&now).unwrap());
        let (saved, warnings) = load(&path);
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(saved.exposure, 2.0, "the --set value is not saved");
        assert_eq!(saved.fov_degrees, 100.0, "a user change is");
        assert!(!saved.bloom);
        assert!(!persisted.save_if_changed(&now).unwrap(), "saved once");
    }

    #[test]
    fn a_missing_file_is_silent_and_an_unreadable_one_warns() {
        let dir = tempfile::tempdir().unwrap();
        let (s, warnings) = load(&dir.path().join("none.conf"));
        assert_eq!((s, warnings.len()), (Settings::default(), 0));
        let (s, warnings) = load(dir.path());
        assert_eq!(s, Settings::default());
        assert_eq!(warnings.len(), 1, "a folder is not a settings file");
    }
}
