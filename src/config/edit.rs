//! Saving by editing the settings file in place, the way Cargo edits `Cargo.toml`:
//! only the lines of keys this run changed are rewritten, new keys are appended, and
//! every other byte (comments, blank lines, order, unknown keys, bad lines, a BOM, CRLF
//! line ends) stays as the person left it.

/// The UTF-8 byte order mark some editors put at the start of a text file.
pub const BOM: &[u8] = b"\xEF\xBB\xBF";

/// One line of the file: its bytes without the line end, and the line end itself
/// (`\n`, `\r\n`, or nothing on a last line without one).
struct Line<'a> {
    content: &'a [u8],
    end: &'a [u8],
}

/// `bytes` (without a BOM) cut into lines, as `str::lines` does but keeping the ends.
fn split_lines(bytes: &[u8]) -> Vec<Line<'_>> {
    let mut lines = Vec::new();
    let mut rest = bytes;
    while !rest.is_empty() {
        let (line, next) = match rest.iter().position(|&b| b == b'\n') {
            Some(i) => rest.split_at(i + 1),
            None => (rest, &rest[rest.len()..]),
        };
        let cut = if line.ends_with(b"\r\n") {
            line.len() - 2
        } else if line.ends_with(b"\n") {
            line.len() - 1
        } else {
            line.len()
        };
        let (content, end) = line.split_at(cut);
        lines.push(Line { content, end });
        rest = next;
    }
    lines
}

/// The lines of `bytes` as text (without a leading BOM), `None` for a line that is not
/// UTF-8; the same lines, numbered from 1 in the same order, as [`edit`] sees.
pub fn text_lines(bytes: &[u8]) -> Vec<Option<&str>> {
    let body = bytes.strip_prefix(BOM).unwrap_or(bytes);
    split_lines(body)
        .into_iter()
        .map(|line| std::str::from_utf8(line.content).ok())
        .collect()
}

/// The key a line sets (`key` in `key = value # comment`), if it is such a line.
pub fn line_key(line: &str) -> Option<&str> {
    let setting = line.split('#').next().unwrap_or("");
    let (key, _) = setting.split_once('=')?;
    Some(key.trim()).filter(|k| !k.is_empty())
}

/// `line` with its value replaced by `value`; the key, the spacing and a trailing
/// comment stay as they were.
fn with_value(line: &str, value: &str) -> String {
    let Some(eq) = line.find('=') else {
        return line.to_string();
    };
    let (before, after) = (&line[..=eq], &line[eq + 1..]);
    let (old, comment) = after.split_at(after.find('#').unwrap_or(after.len()));
    let lead = &old[..old.len() - old.trim_start().len()];
    let trail = if comment.is_empty() {
        ""
    } else {
        &old[old.trim_end().len()..]
    };
    format!("{before}{lead}{value}{trail}{comment}")
}

/// `original` with each `(key, value)` of `changes` written: the last line that sets
/// `key` gets the new value (the last one is the one that counts when the file is
/// read), a key no line sets is appended. `header` starts a file that was empty.
pub fn edit(original: &[u8], changes: &[(&str, String)], header: &str) -> Vec<u8> {
    let (bom, body) = match original.strip_prefix(BOM) {
        Some(body) => (BOM, body),
        None => (&[][..], original),
    };
    let lines = split_lines(body);
    // A file written with CRLF line ends gets CRLF on the lines added to it.
    let newline: &[u8] = match lines.iter().find(|l| !l.end.is_empty()) {
        Some(line) => line.end,
        None => b"\n",
    };
    let mut replaced: Vec<Option<String>> = vec![None; lines.len()];
    let mut appended = String::new();
    for (key, value) in changes {
        let last = lines.iter().rposition(|line| {
            std::str::from_utf8(line.content).is_ok_and(|text| line_key(text) == Some(*key))
        });
        match last {
            Some(i) => {
                let text = std::str::from_utf8(lines[i].content).unwrap_or_default();
                replaced[i] = Some(with_value(text, value));
            }
            None => appended += &format!("{key} = {value}\n"),
        }
    }
    let mut out = bom.to_vec();
    if lines.is_empty() && !appended.is_empty() {
        out.extend(
            header
                .replace('\n', std::str::from_utf8(newline).unwrap_or("\n"))
                .bytes(),
        );
    }
    for (line, new) in lines.iter().zip(&replaced) {
        match new {
            Some(text) => out.extend_from_slice(text.as_bytes()),
            None => out.extend_from_slice(line.content),
        }
        out.extend_from_slice(line.end);
    }
    if !appended.is_empty() {
        if lines.last().is_some_and(|l| l.end.is_empty()) {
            out.extend_from_slice(newline);
        }
        for line in appended.lines() {
            out.extend_from_slice(line.as_bytes());
            out.extend_from_slice(newline);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn changed(key: &str, value: &str) -> Vec<(&'static str, String)> {
        vec![(key.to_string().leak(), value.to_string())]
    }

    #[test]
    fn one_key_changed_differs_in_that_line_alone() {
        let original: &[u8] = b"\xEF\xBB\xBF# my settings, \xE9t\xE9 2026\n\
            \n\
            fov = 80   # wide, for the big screen\r\n\
            exposure=3.0\n\
            future_key = from a newer vidda\n\
            this line is nonsense\n\
            \x00binary\xFF\n\
            bloom = true";
        let saved = edit(original, &changed("exposure", "3.5"), "# header\n");
        let (old, new) = (split_lines(original), split_lines(&saved));
        assert_eq!(old.len(), new.len(), "no line added or lost");
        let differ: Vec<usize> = (0..old.len())
            .filter(|&i| (old[i].content, old[i].end) != (new[i].content, new[i].end))
            .collect();
        assert_eq!(differ, [3], "only the exposure line");
        assert_eq!(new[3].content, b"exposure=3.5", "its spacing is kept");
        assert!(saved.starts_with(BOM), "the BOM is kept");
        assert!(saved.ends_with(b"bloom = true"), "no line end added");
    }

    #[test]
    fn a_trailing_comment_and_the_spacing_survive_a_new_value() {
        let saved = edit(b"fov = 80   # wide\r\n", &changed("fov", "100"), "");
        assert_eq!(saved, b"fov = 100   # wide\r\n");
    }

    #[test]
    fn the_last_line_of_a_key_is_the_one_edited() {
        let saved = edit(b"fov = 70\nfov = 80\n", &changed("fov", "90"), "");
        assert_eq!(saved, b"fov = 70\nfov = 90\n");
    }

    #[test]
    fn a_new_key_is_appended_with_the_file_s_line_ends() {
        let saved = edit(
            b"# mine\r\nfov = 80",
            &changed("exposure", "2"),
            "# header\n",
        );
        assert_eq!(saved, b"# mine\r\nfov = 80\r\nexposure = 2\r\n");
        let commented = edit(b"# exposure = 5\n", &changed("exposure", "2"), "");
        assert_eq!(
            commented, b"# exposure = 5\nexposure = 2\n",
            "a commented-out line is the person's note, not a setting"
        );
    }

    #[test]
    fn an_empty_file_starts_with_the_header() {
        let saved = edit(b"", &changed("exposure", "2"), "# header\n");
        assert_eq!(saved, b"# header\nexposure = 2\n");
        assert_eq!(
            edit(b"", &[], "# header\n"),
            b"",
            "nothing to write, nothing written"
        );
    }

    #[test]
    fn lines_are_those_str_lines_gives() {
        let text = "a = 1\r\n\nb = 2\nc";
        let ours: Vec<_> = text_lines(text.as_bytes()).into_iter().flatten().collect();
        assert_eq!(ours, text.lines().collect::<Vec<_>>());
        assert_eq!(text_lines(b"\xEF\xBB\xBFa = 1\n"), [Some("a = 1")]);
        assert_eq!(text_lines(b"ok\n\xFF\n"), [Some("ok"), None]);
    }
}
