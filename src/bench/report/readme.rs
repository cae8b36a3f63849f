//! The README's performance table, written by `vidda bench all` between its markers:
//! one row per suite, from the suites' headlines. A partial run replaces its own rows
//! and keeps the others; nothing outside the markers is touched.

use std::path::Path;

use crate::bench::headline::{Headline, parse_table, table};
use crate::fs::write_atomically;

/// The line before the table.
pub const BEGIN: &str = "<!-- performance:begin -->";
/// The line after it.
pub const END: &str = "<!-- performance:end -->";

/// The text between the markers: the table, in `order`'s suite order, `fresh` rows
/// replacing `old` ones of the same suite, then the sentence on where the rows come
/// from.
fn block(
    old: &[(String, Headline)],
    fresh: &[(String, Headline)],
    order: &[&str],
    report: &str,
) -> String {
    let pick = |suite: &str| {
        let find = |rows: &[(String, Headline)]| rows.iter().find(|(s, _)| s == suite).cloned();
        find(fresh).or_else(|| find(old))
    };
    let mut rows: Vec<(String, Headline)> = order.iter().filter_map(|s| pick(s)).collect();
    // Rows of suites no longer run stay at the end rather than vanish unseen.
    rows.extend(
        old.iter()
            .filter(|(s, _)| !order.contains(&s.as_str()))
            .cloned(),
    );
    format!(
        "{}\nEach row is written by `vidda bench all` into this table and into \
         [{report}]({report}), whose section for the suite names the commit, date, \
         machine and adapter it ran on, with its tables and method.\n",
        table(&rows)
    )
}

/// `readme` with the table between its markers rewritten from `fresh` (see [`block`]);
/// an error naming what is wrong if the markers are missing, repeated or out of order.
pub fn with_table(
    readme: &str,
    fresh: &[(String, Headline)],
    order: &[&str],
    report: &str,
) -> Result<String, String> {
    let (begins, ends) = (readme.matches(BEGIN).count(), readme.matches(END).count());
    if begins != 1 || ends != 1 {
        return Err(format!(
            "needs one '{BEGIN}' line and one '{END}' line around the performance table \
             (found {begins} and {ends})"
        ));
    }
    let (start, end) = match (readme.find(BEGIN), readme.find(END)) {
        (Some(b), Some(e)) if b < e => (b + BEGIN.len(), e),
        _ => return Err(format!("'{END}' comes before '{BEGIN}'")),
    };
    let old = parse_table(&readme[start..end]).unwrap_or_default();
    Ok(format!(
        "{}\n{}{}",
        &readme[..start],
        block(&old, fresh, order, report),
        &readme[end..]
    ))
}

/// Rewrites the table in the file at `path` (atomically; untouched on any error).
pub fn write_table(
    path: &Path,
    fresh: &[(String, Headline)],
    order: &[&str],
    report: &str,
) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let new =
        with_table(&text, fresh, order, report).map_err(|e| format!("{}: {e}", path.display()))?;
    write_atomically(path, new.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(suite: &str, figure: &str) -> (String, Headline) {
        let h = Headline::without_goal(figure.into(), "ref", "—".into());
        (suite.to_string(), h)
    }

    fn readme(rows: &[(String, Headline)]) -> String {
        format!(
            "# vidda\n\nintro\n\n{BEGIN}\n{}\nold note\n{END}\n\n## Limits\n",
            table(rows)
        )
    }

    #[test]
    fn a_partial_run_replaces_its_rows_and_keeps_the_rest_and_the_text_around() {
        let text = readme(&[row("physics", "old p"), row("clouds", "old c")]);
        let order = ["physics", "clouds", "soak"];
        let out =
            with_table(&text, &[row("clouds", "new c")], &order, "docs/b.md").expect("markers");
        assert!(out.starts_with("# vidda\n\nintro\n\n"), "{out}");
        assert!(out.ends_with(&format!("{END}\n\n## Limits\n")), "{out}");
        assert!(!out.contains("old note"), "the note is rewritten");
        let rows = parse_table(&out).expect("the table parses");
        let figures: Vec<(&str, &str)> = rows
            .iter()
            .map(|(s, h)| (s.as_str(), h.figure.as_str()))
            .collect();
        assert_eq!(figures, [("physics", "old p"), ("clouds", "new c")]);
        // Written twice, the same: nothing accumulates between the markers.
        let again = with_table(&out, &[row("clouds", "new c")], &order, "docs/b.md");
        assert_eq!(again.as_deref(), Ok(out.as_str()));
    }

    #[test]
    fn missing_or_repeated_markers_are_an_error_and_the_file_stays() {
        let fresh = [row("soak", "f")];
        assert!(with_table("no markers", &fresh, &["soak"], "r").is_err());
        let twice = format!("{BEGIN}\n{END}\n{BEGIN}\n{END}\n");
        assert!(with_table(&twice, &fresh, &["soak"], "r").is_err());
        let reversed = format!("{END}\n{BEGIN}\n");
        assert!(with_table(&reversed, &fresh, &["soak"], "r").is_err());
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("README.md");
        std::fs::write(&path, "a README without markers\n").expect("write");
        assert!(write_table(&path, &fresh, &["soak"], "r").is_err());
        let kept = std::fs::read_to_string(&path).expect("read");
        assert_eq!(kept, "a README without markers\n");
    }
}
