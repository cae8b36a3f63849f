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
        // A 10 MB key is not compared character by character (it took seconds).
        let huge = format!("{} = 1\n", "x".repeat(10_000_000));
        let (_, huge) = parse(&huge);
        assert!(
            huge.len() == 1 && huge[0].len() < 1000 && !huge[0].contains("did you mean"),
            "{:.200}",
            huge[0]
        );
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
        let path = dir.path().join(FILE_NAME);
        std::fs::write(&path, "exposure = 2\n").unwrap();
        let file = load(&path).settings;
        assert_eq!(file.exposure, 2.0);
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
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "exposure = 2\n");
        let mut now = started.clone();
        now.bloom = false; // changed in the panel
        now.fov_degrees = 100.0; // overridden by --set, then changed in the panel
        assert!(persisted.save_if_changed(&now).unwrap());
        let Loaded {
            settings: saved,
            warnings,
            ..
        } = load(&path);
        assert!(warnings.is_empty(), "{warnings:?}");
        assert_eq!(saved.exposure, 2.0, "the --set value is not saved");
        assert_eq!(saved.fov_degrees, 100.0, "a user change is");
        assert!(!saved.bloom);
        assert!(!persisted.save_if_changed(&now).unwrap(), "saved once");
    }

    #[test]
    fn a_missing_file_is_silent_and_an_unreadable_one_warns_and_is_kept_out() {
        let dir = tempfile::tempdir().unwrap();
        let loaded = load(&dir.path().join("none.conf"));
        assert_eq!(
            loaded,
            Loaded {
                settings: Settings::default(),
                warnings: Vec::new(),
                keep_out: None
            }
        );
        let loaded = load(dir.path());
        assert_eq!(loaded.settings, Settings::default());
        assert_eq!(loaded.warnings.len(), 1, "a folder is not a settings file");
        assert!(loaded.keep_out.is_some());
    }

    /// A `Persisted` for the file at `path` as it is now, with no `--set`.
    fn persisted(path: &Path) -> (Persisted, Settings) {
        let loaded = load(path);
        assert_eq!(loaded.keep_out, None);
        let file = loaded.settings;
        (
            Persisted::new(path.into(), file.clone(), file.clone(), &[]),
            file,
        )
    }

    #[test]
    fn pressing_e_twice_changes_the_exposure_line_alone() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(FILE_NAME);
        let original = "# my own notes\n\nfov = 80\nexposure = 1.0 # was too dark\n\
                        shadow_filter_v2 = soft\n";
        std::fs::write(&path, original).unwrap();
        let (mut persisted, mut now) = persisted(&path);
        now.exposure += 0.2; // E twice
        assert!(persisted.save_if_changed(&now).unwrap());
        let saved = std::fs::read_to_string(&path).unwrap();
        let changed = format!("exposure = {} # was too dark", now.to_map()["exposure"]);
        assert_eq!(
            saved,
            original.replace("exposure = 1.0 # was too dark", &changed)
        );
        assert_eq!(load(&path).settings, now);
    }

    #[test]
    fn a_stray_byte_in_a_comment_loses_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(FILE_NAME);
        let original: &[u8] = b"# caf\xE9 settings\nexposure = 3.0\nfov = 90\n";
        std::fs::write(&path, original).unwrap();
        let loaded = load(&path);
        assert_eq!(
            (loaded.settings.exposure, loaded.settings.fov_degrees),
            (3.0, 90.0)
        );
        assert!(
            loaded.warnings.len() == 1 && loaded.warnings[0].contains("line 1"),
            "{:?}",
            loaded.warnings
        );
        let (mut persisted, mut now) = persisted(&path);
        now.bloom = !now.bloom;
        assert!(persisted.save_if_changed(&now).unwrap());
        let saved = std::fs::read(&path).unwrap();
        assert!(
            saved.starts_with(original),
            "every byte kept, one line added"
        );
        let (back, _) = parse_bytes(&saved);
        assert_eq!(
            (back.exposure, back.fov_degrees, back.bloom),
            (3.0, 90.0, now.bloom)
        );
    }

    #[test]
    fn a_binary_file_is_never_written() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(FILE_NAME);
        // UTF-16 text, as an editor's "Unicode" save writes it.
        let utf16: Vec<u8> = "exposure = 2\n"
            .encode_utf16()
            .flat_map(u16::to_le_bytes)
            .collect();
        std::fs::write(&path, &utf16).unwrap();
        let loaded = load(&path);
        assert!(loaded.keep_out.is_some(), "{loaded:?}");
        assert!(
            loaded.warnings[0].contains("not saved"),
            "{:?}",
            loaded.warnings
        );
        // A file that turns binary while the game runs is not written either.
        std::fs::write(&path, "exposure = 2\n").unwrap();
        let (mut persisted, mut now) = persisted(&path);
        std::fs::write(&path, &utf16).unwrap();
        now.exposure = 4.0;
        let err = persisted.save_if_changed(&now).unwrap_err();
        assert!(err.contains("not a settings file"), "{err}");
        assert_eq!(std::fs::read(&path).unwrap(), utf16, "kept byte for byte");
    }

    #[test]
    fn a_file_deleted_while_playing_is_made_again_with_the_header() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("gone").join(FILE_NAME);
        let (mut persisted, mut now) = persisted(&path);
        now.fov_degrees = 75.0;
        assert!(persisted.save_if_changed(&now).unwrap());
        let saved = std::fs::read_to_string(&path).unwrap();
        assert!(saved.starts_with(HEADER), "{saved}");
        assert!(saved.ends_with("fov = 75\n"), "{saved}");
    }

    #[test]
    fn two_games_saving_at_once_never_tear_the_file_or_stop_saving() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(FILE_NAME);
        std::fs::write(&path, "# shared by two games\nfov = 80\n").unwrap();
        let stop = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|scope| {
            let games: Vec<_> = [0.0f32, 1.0]
                .into_iter()
                .map(|which| {
                    let path = &path;
                    scope.spawn(move || {
                        let (mut persisted, mut now) = persisted(path);
                        for i in 0..100 {
                            // One game turns exposure, the other the field of view.
                            if which == 0.0 {
                                now.exposure = 1.0 + (i % 7) as f32 * 0.5;
                            } else {
                                now.fov_degrees = 60.0 + (i % 9) as f32;
                            }
                            persisted.save_if_changed(&now)?;
                        }
                        Ok::<(), String>(())
                    })
                })
                .collect();
            let reader = scope.spawn(|| {
                let mut reads = 0;
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    let bytes = std::fs::read(&path).unwrap();
                    let (_, warnings) = parse_bytes(&bytes);
                    assert!(bytes.starts_with(b"# shared by two games\n"), "a torn file");
                    assert!(warnings.is_empty(), "a torn file: {warnings:?}");
                    reads += 1;
                }
                reads
            });
            for game in games {
                game.join().unwrap().expect("neither game stops saving");
            }
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
            assert!(reader.join().unwrap() > 0);
        });
    }
}
