//! Scene-file errors in the file's own terms: unknown fields and variants name the
//! closest valid one.

/// How a scene file names the struct `outer` in error messages.
fn file_term(outer: &str) -> &str {
    match outer {
        "SceneFile" => "the scene",
        "SpawnFile" => "spawn",
        "SunFile" => "sun",
        "EntityFile" => "an entity",
        "MaterialDesc" => "a material",
        "MaterialMaps" => "maps",
        "Hitbox" => "a hitbox",
        "LightColors" => "colors",
        "Attenuation" => "attenuation",
        "LightFile" => "light",
        "Shape" => "mesh",
        other => other,
    }
}

/// A RON error in the file's terms; unknown fields and variants get the closest valid
/// name and the list of valid ones.
pub(super) fn describe(error: &ron::Error) -> String {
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
    let mut text = format!("unknown {kind} '{found}'");
    if let Some(outer) = outer {
        text += &format!(" in {}", file_term(outer));
    }
    if let Some(near) = closest_name(found, expected) {
        text += &format!("; did you mean '{near}'?");
    }
    let names: Vec<_> = expected.iter().map(|n| format!("'{n}'")).collect();
    text += &format!(" (valid: {})", names.join(", "));
    text
}

/// The name in `valid` closest to `typo`, if one is close enough to be a likely typo.
///
/// Closeness is the edit distance (with swapped neighbours as one edit) to the whole
/// name or to one of its `_`-separated words, so `colour` finds `base_color`.
pub(super) fn closest_name(typo: &str, valid: &[&'static str]) -> Option<&'static str> {
    let typo = typo.to_lowercase();
    let score = |name: &str| {
        let name = name.to_lowercase();
        let whole = edit_distance(&typo, &name);
        let word = name
            .split('_')
            .map(|w| edit_distance(&typo, w))
            .min()
            .unwrap_or(whole);
        whole.min(word)
    };
    let (best, distance) = valid
        .iter()
        .map(|&name| (name, score(name)))
        .min_by_key(|&(_, d)| d)?;
    // Beyond about a third of the word it is another word, not a typo.
    (distance <= 2.max(typo.chars().count() / 3)).then_some(best)
}

/// Optimal-string-alignment distance: insertions, deletions, substitutions and swaps of
/// two neighbouring characters each count one.
pub(super) fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    // d[i][j]: distance between the first i characters of a and the first j of b.
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = best;
        }
    }
    d[a.len()][b.len()]
}
