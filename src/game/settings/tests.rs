use super::*;

#[test]
fn set_by_name() {
    let mut s = Settings::default();
    s.apply_assignment("exposure=2.5").expect("valid");
    assert_eq!(s.exposure, 2.5);
    s.apply_assignment(" fov = 90 ").expect("spaces are fine");
    assert_eq!(s.fov_degrees, 90.0);
}

#[test]
fn bad_input_is_named_and_lists_keys() {
    let mut s = Settings::default();
    let err = s.apply_assignment("exposur=2").unwrap_err();
    assert_eq!(err, SettingError::UnknownKey("exposur".into()));
    let text = err.to_string();
    assert!(
        text.contains("exposur") && text.contains("walk_speed"),
        "{text}"
    );
    for bad in [
        "exposure=NaN",
        "exposure=-1",
        "exposure=abc",
        "exposure=inf",
    ] {
        let err = s.apply_assignment(bad).unwrap_err();
        assert!(matches!(err, SettingError::BadValue { .. }), "{bad}: {err}");
    }
    assert!(matches!(
        s.apply_assignment("exposure"),
        Err(SettingError::Malformed(_))
    ));
    assert_eq!(s, Settings::default(), "rejected values change nothing");
}

#[test]
fn toggles_take_words_and_digits() {
    let mut s = Settings::default();
    s.apply_assignment("skybox=false").expect("valid");
    s.apply_assignment("parallax=off").expect("valid");
    s.apply_assignment("ao_maps=0").expect("valid");
    assert!(!s.skybox && !s.parallax && !s.ao_maps);
    let err = s.apply_assignment("normal_maps=maybe").unwrap_err();
    assert!(err.to_string().contains("true or false"), "{err}");
}

#[test]
fn map_lists_every_setting() {
    let map = Settings::default().to_map();
    assert_eq!(map.len(), SETTINGS.len());
    assert_eq!(map["exposure"], SettingValue::Number(1.0));
    assert_eq!(map["skybox"], SettingValue::Toggle(true));
    assert_eq!(map["tonemapper"], SettingValue::Choice("exponential"));
}

#[test]
fn choices_take_their_names_only() {
    let mut s = Settings::default();
    s.apply_assignment("tonemapper=agx").expect("valid");
    assert_eq!(s.tonemapper, Tonemapper::Agx);
    let err = s.apply_assignment("tonemapper=filmic").unwrap_err();
    assert!(err.to_string().contains("exponential, aces, agx"), "{err}");
    assert_eq!(s.tonemapper, Tonemapper::Agx, "a bad name changes nothing");
    let info = SETTINGS.iter().find(|i| i.name == "tonemapper");
    let Some(SettingKind::Choice { names, .. }) = info.map(|i| i.kind) else {
        panic!("tonemapper is a choice");
    };
    for (name, tm) in names.iter().zip(Tonemapper::ALL) {
        assert_eq!(*name, tm.name(), "menu order matches the enum");
    }
}

#[test]
fn the_cloud_layer_is_never_left_empty_by_a_slider() {
    let mut s = Settings::default();
    assert!(s.check_cloud_layer().is_ok());
    s.cloud_bottom = 5000.0;
    let err = s.check_cloud_layer().unwrap_err();
    assert!(
        err.contains("cloud_bottom 5000") && err.contains("cloud_top 2000"),
        "{err}"
    );
    // The bottom dragged past the top pushes the top up; the top dragged under the
    // bottom pushes the bottom down (not below the ground).
    s.keep_cloud_layer("cloud_bottom");
    assert_eq!(
        (s.cloud_bottom, s.cloud_top),
        (5000.0, 5000.0 + MIN_CLOUD_THICKNESS)
    );
    s.cloud_top = 300.0;
    s.keep_cloud_layer("cloud_top");
    assert_eq!(
        (s.cloud_bottom, s.cloud_top),
        (300.0 - MIN_CLOUD_THICKNESS, 300.0)
    );
    s.cloud_top = 1.0;
    s.keep_cloud_layer("cloud_top");
    assert_eq!((s.cloud_bottom, s.cloud_top), (0.0, 1.0));
    // A layer with a thickness, or another setting, is left alone.
    let before = s.clone();
    s.keep_cloud_layer("exposure");
    s.keep_cloud_layer("cloud_bottom");
    assert_eq!(s, before);
}

#[test]
fn shadow_resolution_rounds_to_the_nearer_power_of_two() {
    let mut s = Settings::default();
    for (given, kept) in [
        ("256", 256.0),
        ("1400", 1024.0),
        ("1500", 2048.0),
        ("4096", 4096.0),
    ] {
        s.set("shadow_resolution", given).unwrap();
        assert_eq!(s.shadow_resolution, kept, "{given}");
    }
    assert!(
        s.set("shadow_resolution", "8192").is_err(),
        "still range-checked"
    );
    assert_eq!(super::nearest_power_of_two(f32::NAN), 1.0);
    assert_eq!(super::nearest_power_of_two(0.0), 1.0);
}

#[test]
fn an_unknown_key_on_the_command_line_gets_the_closest_name() {
    let err = Settings::default()
        .apply_assignment("exposur=3")
        .unwrap_err();
    assert!(
        err.to_string().contains("did you mean 'exposure'?"),
        "{err}"
    );
}
