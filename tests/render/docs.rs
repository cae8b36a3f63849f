//! The README's generated parts are where the generators expect them: the performance
//! table between its markers, a table that parses, one row per suite.

use std::path::Path;

use vidda::bench::headline::parse_table;
use vidda::bench::report::readme::{BEGIN, END};
use vidda::bench::report::suite_names;

#[test]
fn the_readme_holds_one_performance_table_between_its_markers() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md");
    let readme = std::fs::read_to_string(path).expect("README.md");
    assert_eq!(readme.matches(BEGIN).count(), 1, "one begin marker");
    assert_eq!(readme.matches(END).count(), 1, "one end marker");
    let start = readme.find(BEGIN).unwrap_or(0) + BEGIN.len();
    let end = readme.find(END).unwrap_or(0);
    assert!(start < end, "begin before end");
    // The parser `vidda bench all` reads the old rows with: a table it cannot read
    // would lose every row a partial run does not redo.
    let rows = parse_table(&readme[start..end]).expect("the table between the markers parses");
    let suites: Vec<&str> = rows.iter().map(|(s, _)| s.as_str()).collect();
    assert_eq!(
        suites,
        suite_names(),
        "one row per suite, in the report's order"
    );
    for (suite, h) in &rows {
        assert!(!h.figure.is_empty() && h.figure != "—", "{suite}: a figure");
        assert!(!h.verdict.is_empty(), "{suite}: a verdict cell");
    }
    let lines = readme.lines().count();
    assert!(lines <= 260, "the README is a front door: {lines} lines");
}
