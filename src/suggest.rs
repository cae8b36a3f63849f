//! "Did you mean …?": the one edit distance and closest-name search for everything a
//! person types a name into (scene files, input scripts, settings), and RON's
//! unknown-field and unknown-variant errors described with it.
//!
//! Names past [`MAX_NAME_CHARS`] get no suggestion: a hostile file's 10 MB field name
//! is rejected at once instead of being compared character by character.

/// The longest name a suggestion is searched for, in characters; longer ones are not
/// typos of any name the game knows.
pub const MAX_NAME_CHARS: usize = 64;

/// Whether `s` is at most [`MAX_NAME_CHARS`] characters; never reads far past them.
fn within_cap(s: &str) -> bool {
    // A char is at most 4 bytes: a longer byte string is past the cap without counting.
    s.len() <= 4 * MAX_NAME_CHARS && s.chars().count() <= MAX_NAME_CHARS
}

/// Optimal-string-alignment distance between `a` and `b`: insertions, deletions,
/// substitutions and swaps of two neighbouring characters each count one. `None` when
/// either is longer than [`MAX_NAME_CHARS`] (checked before anything is allocated).
///
/// Three rolling rows over the shorter string: memory is O(shorter length).
pub fn edit_distance(a: &str, b: &str) -> Option<usize> {
    if !within_cap(a) || !within_cap(b) {
        return None;
    }
    let (long, short) = if a.chars().count() >= b.chars().count() {
        (a, b)
    } else {
        (b, a)
    };
    let short: Vec<char> = short.chars().collect();
    // Rows i−2, i−1 and i of d[i][j], the distance between the first i characters of
    // `long` and the first j of `short`.
    let mut before: Vec<usize> = vec![0; short.len() + 1];
    let mut last: Vec<usize> = (0..=short.len()).collect();
    let mut row: Vec<usize> = vec![0; short.len() + 1];
    let mut previous_char = None;
    for (i, c) in long.chars().enumerate() {
        row[0] = i + 1;
        for j in 1..=short.len() {
            let cost = usize::from(c != short[j - 1]);
            let mut best = (last[j] + 1).min(row[j - 1] + 1).min(last[j - 1] + cost);
            if j > 1 && previous_char == Some(short[j - 1]) && c == short[j - 2] {
                best = best.min(before[j - 2] + 1);
            }
            row[j] = best;
        }
        previous_char = Some(c);
        // Roll: i−1 becomes i−2, i becomes i−1; the old i−2 row is overwritten next.
        std::mem::swap(&mut before, &mut last);
        std::mem::swap(&mut last, &mut row);
    }
    Some(last[short.len()])
}

/// The name among `valid` closest to `typo`, if one is close enough to be a likely
/// typo; `None` for a `typo` longer than [`MAX_NAME_CHARS`].
///
/// Case is ignored. Closeness is the [`edit_distance`] to the whole name or to one of
/// its `_`-separated words, so `colour` finds `base_color` and `bottom` finds
/// `cloud_bottom`; beyond a third of the typo's length (at least 2) it is another word.
/// Ties go to the first name in `valid`.
pub fn closest_name<'a>(typo: &str, valid: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    if !within_cap(typo) {
        return None;
    }
    let typo = typo.to_lowercase();
    let score = |name: &str| {
        let name = name.to_lowercase();
        let whole = edit_distance(&typo, &name);
        let word = name
            .split('_')
            .filter_map(|w| edit_distance(&typo, w))
            .min();
        match (whole, word) {
            (Some(w), Some(v)) => Some(w.min(v)),
            (w, v) => w.or(v),
        }
    };
    let (best, distance) = valid
        .into_iter()
        .filter_map(|name| Some((name, score(name)?)))
        .min_by_key(|&(_, d)| d)?;
    (distance <= 2.max(typo.chars().count() / 3)).then_some(best)
}

/// `name` as an error message shows it: whole up to [`MAX_NAME_CHARS`] characters,
/// else its start and its length, so a 10 MB name makes a one-line message.
pub fn shown_name(name: &str) -> String {
    if within_cap(name) {
        return name.to_string();
    }
    let start: String = name.chars().take(MAX_NAME_CHARS).collect();
    format!("{start}… ({} characters)", name.chars().count())
}

/// A RON error in the reader's terms: `term` turns a Rust type name into what the
/// file calls it (`"EntityFile"` → `"an entity"`). Unknown fields and variants get the
/// [`closest_name`] and the list of valid ones; other errors RON's own text.
pub fn describe_ron_error(error: &ron::Error, term: impl Fn(&str) -> &str) -> String {
    let (kind, expected, found, outer) = match error {
        ron::Error::NoSuchStructField {
            expected,
            found,
            outer,
        } => ("field", *expected, found, outer),
        ron::Error::NoSuchEnumVariant {
            expected,
            found,
            outer,
        } => ("variant", *expected, found, outer),
        other => return other.to_string(),
    };
    let mut text = format!("unknown {kind} '{}'", shown_name(found));
    if let Some(outer) = outer {
        text += &format!(" in {}", term(outer));
    }
    if let Some(near) = closest_name(found, expected.iter().copied()) {
        text += &format!("; did you mean '{near}'?");
    }
    let names: Vec<_> = expected.iter().map(|n| format!("'{n}'")).collect();
    text += &format!(" (valid: {})", names.join(", "));
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_each_edit_and_a_swap_as_one() {
        assert_eq!(
            edit_distance("sacle", "scale"),
            Some(1),
            "a swap is one edit"
        );
        assert_eq!(edit_distance("", "abc"), Some(3));
        assert_eq!(edit_distance("abc", ""), Some(3));
        assert_eq!(edit_distance("kitten", "sitting"), Some(3));
        assert_eq!(edit_distance("sitting", "kitten"), Some(3), "symmetric");
        // OSA, not Damerau: "ca" → "ac" → "abc" edits a swapped pair again.
        assert_eq!(edit_distance("ca", "abc"), Some(3));
        assert_eq!(
            edit_distance("ünïcode", "unicode"),
            Some(2),
            "characters, not bytes"
        );
    }

    #[test]
    fn names_past_the_cap_get_no_distance_and_no_suggestion() {
        let at_cap = "a".repeat(MAX_NAME_CHARS);
        let past = "a".repeat(MAX_NAME_CHARS + 1);
        assert_eq!(edit_distance(&at_cap, "a"), Some(MAX_NAME_CHARS - 1));
        assert_eq!(edit_distance(&past, "a"), None);
        assert_eq!(edit_distance("a", &past), None);
        assert_eq!(
            closest_name(&at_cap, [at_cap.as_str()]),
            Some(at_cap.as_str())
        );
        assert_eq!(
            closest_name(&past, [past.as_str(), "a"]),
            None,
            "a typo past {MAX_NAME_CHARS} characters is no typo"
        );
        // 65 four-byte characters: past the cap though only its bytes are looked at.
        assert_eq!(closest_name(&"😀".repeat(65), ["😀"]), None);
        let shown = shown_name(&"x".repeat(10_000_000));
        assert!(
            shown.len() < 100 && shown.ends_with("(10000000 characters)"),
            "{shown}"
        );
    }

    #[test]
    fn closest_name_matches_whole_names_or_words_within_a_third() {
        assert_eq!(
            closest_name("COLOUR", ["name", "base_color"]),
            Some("base_color")
        );
        assert_eq!(
            closest_name("bottom", ["cloud_top", "cloud_bottom"]),
            Some("cloud_bottom")
        );
        assert_eq!(
            closest_name("exposre", ["exposure", "fov"]),
            Some("exposure")
        );
        assert_eq!(closest_name("wobble", ["position", "scale"]), None);
        assert_eq!(closest_name("x", []), None);
    }
}
