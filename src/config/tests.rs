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
    let started = std::time::Instant::now();
    let (_, huge) = parse(&huge);
    let took = started.elapsed().as_secs_f64();
    assert!(took < 5.0, "a bound far above the usual cost: {took:.2} s");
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
    assert!(
        loaded.warnings[0].contains(&path.display().to_string()),
        "the warning names the file: {:?}",
        loaded.warnings
    );
    let why = loaded.keep_out.unwrap_or_default();
    assert!(
        why.contains(&path.display().to_string()),
        "the panel's line names it: {why}"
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
