//! Each suite's one line in the README's performance table: its headline figure, the
//! reference that figure is measured against, the spread over blocks and the verdict
//! on its goal. A suite writes it into its JSON; `vidda bench all` gathers the lines.

use serde::{Deserialize, Serialize};

use super::harness::Spread;
use super::verdict::Verdict;

/// One suite's row of the performance table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Headline {
    /// The figure a reader looks for, with its unit and size ("… ms at 1280x720").
    pub figure: String,
    /// What it is measured against (a closed form, an f64 reference, a real crate).
    pub against: String,
    /// The spread over blocks of the figure's ratio, or "—" where one run is all.
    pub spread: String,
    /// The verdict on the suite's goal, the goal named ("met (≤ 0.45×)"), or
    /// "no goal".
    pub verdict: String,
}

impl Headline {
    /// A headline whose goal is a ratio measured in blocks.
    pub fn with_goal(
        figure: String,
        against: &str,
        ratios: &Spread,
        verdict: Verdict,
        goal: &str,
    ) -> Self {
        Self {
            figure,
            against: against.to_string(),
            spread: ratios.times(2),
            verdict: format!("{verdict} ({goal})"),
        }
    }

    /// A headline without a goal (a figure reported for what it is).
    pub fn without_goal(figure: String, against: &str, spread: String) -> Self {
        Self {
            figure,
            against: against.to_string(),
            spread,
            verdict: "no goal".into(),
        }
    }

    /// The row's cells, '|' escaped so a figure cannot break the table.
    pub fn cells(&self, suite: &str) -> [String; 5] {
        let cell = |s: &str| {
            let s = s.trim();
            if s.is_empty() {
                "—".to_string()
            } else {
                s.replace('|', "\\|").replace('\n', " ")
            }
        };
        [
            cell(suite),
            cell(&self.figure),
            cell(&self.against),
            cell(&self.spread),
            cell(&self.verdict),
        ]
    }
}

/// Writes `report` as JSON to `path` with `headline` beside its own fields.
pub fn write_json<T: Serialize>(
    path: &std::path::Path,
    report: &T,
    headline: &Headline,
) -> Result<(), String> {
    #[derive(Serialize)]
    struct WithHeadline<'a, T> {
        #[serde(flatten)]
        report: &'a T,
        headline: &'a Headline,
    }
    let bytes = serde_json::to_vec_pretty(&WithHeadline { report, headline })
        .map_err(|e| format!("{}: {e}", path.display()))?;
    crate::fs::write_atomically(path, &bytes)
}

/// The README's table's first line.
pub const TABLE_HEAD: &str = "| suite | headline figure | measured against | spread | verdict |";

/// The performance table: one row per suite in the order given.
pub fn table(rows: &[(String, Headline)]) -> String {
    let mut out = format!("{TABLE_HEAD}\n| --- | --- | --- | --- | --- |\n");
    for (suite, h) in rows {
        out.push_str(&format!("| {} |\n", h.cells(suite).join(" | ")));
    }
    out
}

/// Splits a table row into its trimmed cells ("| a | b |" → ["a", "b"]), keeping
/// escaped '|' inside a cell; `None` for a line that is not a row.
pub fn row_cells(line: &str) -> Option<Vec<String>> {
    let inner = line.trim().strip_prefix('|')?.strip_suffix('|')?;
    let mut cells = vec![String::new()];
    let mut escaped = false;
    for c in inner.chars() {
        match c {
            '|' if !escaped => cells.push(String::new()),
            _ => {
                if let Some(last) = cells.last_mut() {
                    last.push(c);
                }
            }
        }
        escaped = c == '\\';
    }
    Some(cells.into_iter().map(|c| c.trim().to_string()).collect())
}

/// The rows of a performance table in `text` (its header and rule skipped), as suite
/// and headline; `None` if `text` holds no table with [`TABLE_HEAD`]'s columns.
pub fn parse_table(text: &str) -> Option<Vec<(String, Headline)>> {
    let mut lines = text.lines().skip_while(|l| l.trim() != TABLE_HEAD);
    lines.next()?;
    let rule = row_cells(lines.next()?)?;
    if rule.len() != 5 || !rule.iter().all(|c| c.chars().all(|c| c == '-')) {
        return None;
    }
    let mut rows = Vec::new();
    for line in lines.take_while(|l| l.trim_start().starts_with('|')) {
        let cells = row_cells(line)?;
        let [suite, figure, against, spread, verdict]: [String; 5] = cells.try_into().ok()?;
        let unescape = |s: String| s.replace("\\|", "|");
        rows.push((
            unescape(suite),
            Headline {
                figure: unescape(figure),
                against: unescape(against),
                spread: unescape(spread),
                verdict: unescape(verdict),
            },
        ));
    }
    Some(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::verdict::{Better, verdict};

    #[test]
    fn a_table_parses_back_to_its_rows() {
        let ratios = Spread::of(&[0.40, 0.42, 0.47]);
        let rows = vec![
            (
                "scene".to_string(),
                Headline::with_goal(
                    "away 0.42× facing".into(),
                    "the same view facing the cubes",
                    &ratios,
                    verdict(&[0.40, 0.42, 0.47], 0.45, Better::Lower),
                    "≤ 0.45×",
                ),
            ),
            (
                "odd | suite".to_string(),
                Headline::without_goal("a | b".into(), "", "—".into()),
            ),
        ];
        let text = format!("before\n\n{}\nafter\n", table(&rows));
        let parsed = parse_table(&text).expect("a table");
        assert_eq!(parsed[0], rows[0]);
        assert_eq!(parsed[0].1.verdict, "within noise (≤ 0.45×)");
        assert_eq!(parsed[1].0, "odd | suite");
        assert_eq!(parsed[1].1.figure, "a | b");
        assert_eq!(parsed[1].1.against, "—", "an empty cell reads as a dash");
        assert_eq!(parsed.len(), 2, "the text after the table is not a row");
    }

    #[test]
    fn a_table_with_other_columns_is_not_taken() {
        assert!(parse_table("| suite | figure |\n| --- | --- |\n| a | b |\n").is_none());
        let short = format!("{TABLE_HEAD}\n| --- | --- | --- | --- | --- |\n| a | b |\n");
        assert!(parse_table(&short).is_none(), "a row of two cells");
    }
}
