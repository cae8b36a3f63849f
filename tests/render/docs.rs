//! The README's generated parts are where the generators expect them: the performance
//! table between its markers, a table that parses, one row per suite.

use std::path::Path;

const BEGIN: &str = "<!-- performance:begin -->";
const END: &str = "<!-- performance:end -->";

/// The cells of each row of the first Markdown table in `text`, header first.
fn table_rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(str::trim)
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .filter(|l| !l.replace(['|', '-', ' ', ':'], "").is_empty())
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

#[test]
fn the_readme_holds_one_performance_table_between_its_markers() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md");
    let readme = std::fs::read_to_string(path).expect("README.md");
    assert_eq!(readme.matches(BEGIN).count(), 1, "one begin marker");
    assert_eq!(readme.matches(END).count(), 1, "one end marker");
    let start = readme.find(BEGIN).unwrap_or(0) + BEGIN.len();
    let end = readme.find(END).unwrap_or(0);
    assert!(start < end, "begin before end");
    let rows = table_rows(&readme[start..end]);
    let header = rows.first().expect("a table between the markers");
    assert_eq!(
        header,
        &[
            "suite",
            "headline figure",
            "measured against",
            "spread",
            "verdict"
        ],
        "the columns the report writes"
    );
    assert!(rows.len() > 1, "at least one suite");
    for row in &rows[1..] {
        assert_eq!(row.len(), header.len(), "a whole row: {row:?}");
        assert!(!row[0].is_empty() && !row[1].is_empty(), "{row:?}");
    }
    let lines = readme.lines().count();
    assert!(lines <= 260, "the README is a front door: {lines} lines");
}
