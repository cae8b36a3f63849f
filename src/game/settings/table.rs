//! The settings as a table, from the list: for `vidda settings` and the committed table
//! in `docs/settings.md`, which a test keeps equal to it.

use super::{SETTINGS, SettingInfo, SettingKind, Settings};

/// The marker line before the generated table in `docs/settings.md`.
pub const TABLE_BEGIN: &str = "<!-- settings:begin -->";
/// The marker line after it.
pub const TABLE_END: &str = "<!-- settings:end -->";

impl SettingInfo {
    /// The values it takes, as people read them: `0..=100`, `true/false`, `aces/agx`.
    pub fn range_text(&self) -> String {
        match self.kind {
            SettingKind::Number {
                min,
                max,
                powers_of_two: true,
                ..
            } => format!("powers of two, {min}..={max}"),
            SettingKind::Number { min, max, .. } => format!("{min}..={max}"),
            SettingKind::Toggle { .. } => "true/false".to_string(),
            SettingKind::Choice { names, .. } => names.join("/"),
        }
    }
}

/// Every setting as a Markdown table: name, group, default, values, what it does.
pub fn markdown_table() -> String {
    let defaults = Settings::default().to_map();
    let mut table = String::from(
        "| setting | group | default | values | what it does |\n| --- | --- | --- | --- | --- |\n",
    );
    for info in SETTINGS {
        let default = defaults.get(info.name).map(ToString::to_string);
        table += &format!(
            "| `{}` | {} | {} | {} | {} |\n",
            info.name,
            info.group,
            default.unwrap_or_default(),
            info.range_text(),
            info.doc.replace('|', "\\|"),
        );
    }
    table
}

/// The table between [`TABLE_BEGIN`] and [`TABLE_END`] in `page`, if both are there.
pub fn table_in(page: &str) -> Option<&str> {
    let start = page.find(TABLE_BEGIN)? + TABLE_BEGIN.len();
    let end = start + page[start..].find(TABLE_END)?;
    Some(page[start..end].trim_matches('\n'))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_committed_table_is_the_one_the_list_makes() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/settings.md");
        let page = std::fs::read_to_string(path).expect("docs/settings.md");
        let committed = table_in(&page).expect("the settings markers in docs/settings.md");
        assert!(
            committed == markdown_table().trim_end(),
            "docs/settings.md's table differs from the settings list; put the output of \
             `cargo run --release -- settings --markdown` between its markers"
        );
    }

    #[test]
    fn every_setting_has_a_row_with_its_default() {
        let table = markdown_table();
        assert_eq!(table.lines().count(), SETTINGS.len() + 2);
        assert!(
            table.contains("| `cloud_light_steps` | Clouds | 8 | 0..=16 |"),
            "{table}"
        );
        assert!(table.contains("| `shadow_resolution` | Shadows | 2048 | powers of two"));
        assert!(table.contains("| `tonemapper` | Image | exponential | exponential/aces/agx |"));
    }
}
