//! Writes a changed value into RON text by editing only where it differs: two
//! serialisations (the value as the file holds it, and as it is now) are compared
//! field by field, and only fields whose text differs are replaced, inserted or
//! removed in the file. Comments, blank lines, field order and layout elsewhere stay
//! byte for byte.

use std::ops::Range;

use super::tree::{Body, Group, Node};

/// Replacements of byte ranges, applied together.
#[derive(Debug, Default)]
pub struct Edits(Vec<(Range<usize>, String)>);

impl Edits {
    /// Replaces `range` with `with`.
    pub fn replace(&mut self, range: Range<usize>, with: String) {
        self.0.push((range, with));
    }

    fn insert(&mut self, at: usize, text: String) {
        self.0.push((at..at, text));
    }

    /// `text` with every edit made. Deletions may overlap (they merge); any other
    /// overlap is an error (a bug in the caller).
    pub fn apply(mut self, text: &str) -> Result<String, String> {
        // Insertions before a deletion at the same place; stable, so insertions at one
        // place keep the order they were made in.
        self.0.sort_by_key(|(r, _)| (r.start, r.end));
        let mut out = String::with_capacity(text.len());
        let (mut at, mut deleting) = (0, false);
        for (range, with) in self.0 {
            if range.start < at {
                if !(deleting && with.is_empty()) {
                    return Err(format!("two edits overlap at byte {}", range.start));
                }
                at = at.max(range.end);
                continue;
            }
            out.push_str(&text[at..range.start]);
            out.push_str(&with);
            at = range.end;
            deleting = with.is_empty() && !range.is_empty();
        }
        out.push_str(&text[at..]);
        Ok(out)
    }
}

/// A RON text and its scanned tree.
#[derive(Clone, Copy)]
pub struct Doc<'a> {
    /// The text.
    pub text: &'a str,
    /// A value in it.
    pub node: &'a Node,
}

impl<'a> Doc<'a> {
    fn at(self, node: &'a Node) -> Self {
        Doc {
            text: self.text,
            node,
        }
    }

    fn source(self) -> &'a str {
        &self.text[self.node.span.clone()]
    }

    fn ident(self) -> Option<&'a str> {
        self.node.ident.clone().map(|r| &self.text[r])
    }
}

/// How new text is laid out where it goes.
#[derive(Clone, Copy)]
pub struct Layout<'a> {
    /// The file's line ending (`\n` or `\r\n`).
    pub newline: &'a str,
    /// The enclosing brackets hold one line: new text goes in compact.
    pub inline: bool,
}

/// Makes `file` (a value in the file) hold `new` where `old` (the file's value as
/// serialised) differs from it, recursing into struct fields and tuple items so that
/// an unchanged part keeps its bytes.
pub fn patch_value(
    file: Doc<'_>,
    old: Doc<'_>,
    new: Doc<'_>,
    layout: Layout<'_>,
    edits: &mut Edits,
) {
    if old.source() == new.source() {
        return;
    }
    // A plain struct may carry its type's name in the file; a variant's name matters.
    let same_name = new
        .ident()
        .is_none_or(|n| file.ident() == Some(n) && old.ident() == Some(n));
    match (&file.node.body, &old.node.body, &new.node.body) {
        (Body::Struct(f), Body::Struct(o), Body::Struct(n)) if same_name => {
            patch_fields(file, f, (old, o), (new, n), layout.newline, edits);
        }
        (Body::Tuple(f), Body::Tuple(o), Body::Tuple(n))
            if same_name && f.items.len() == n.items.len() && o.items.len() == n.items.len() =>
        {
            let inner = Layout {
                inline: is_inline(file.text, f),
                ..layout
            };
            for ((fi, oi), ni) in f.items.iter().zip(&o.items).zip(&n.items) {
                patch_value(file.at(fi), old.at(oi), new.at(ni), inner, edits);
            }
        }
        _ => {
            let text = render(new, file.text, file.node.span.start, layout);
            edits.replace(file.node.span.clone(), text);
        }
    }
}

type Side<'a, 'b> = (Doc<'a>, &'b Group<super::tree::Field>);

fn patch_fields(
    file: Doc<'_>,
    group: &Group<super::tree::Field>,
    (old, o): Side<'_, '_>,
    (new, n): Side<'_, '_>,
    newline: &str,
    edits: &mut Edits,
) {
    let layout = Layout {
        newline,
        inline: is_inline(file.text, group),
    };
    let name = |doc: Doc<'_>, f: &super::tree::Field| doc.text[f.name.clone()].to_string();
    let find = |doc: Doc<'_>, g: &Group<super::tree::Field>, wanted: &str| {
        g.items
            .iter()
            .position(|f| doc.text[f.name.clone()] == *wanted)
    };
    // Fields the value no longer has are removed first, so that an insertion never
    // hangs off a field that goes.
    let mut removed = vec![false; group.items.len()];
    for of in &o.items {
        let field = name(old, of);
        if find(new, n, &field).is_none()
            && let Some(i) = find(file, group, &field)
        {
            removed[i] = true;
        }
    }
    let spans: Vec<_> = group.items.iter().map(|f| f.span()).collect();
    for (i, _) in removed.iter().enumerate().filter(|(_, r)| **r) {
        remove_item(file.text, group, &spans, i, &removed, edits);
    }
    for nf in &n.items {
        let field = name(new, nf);
        let now = new.at(&nf.value);
        let before = find(old, o, &field).map(|i| old.at(&o.items[i].value));
        if before.is_some_and(|b| b.source() == now.source()) {
            continue;
        }
        match (find(file, group, &field), before) {
            (Some(i), Some(before)) => {
                patch_value(file.at(&group.items[i].value), before, now, layout, edits);
            }
            (Some(i), None) => {
                let at = &group.items[i].value;
                edits.replace(
                    at.span.clone(),
                    render(now, file.text, at.span.start, layout),
                );
            }
            (None, _) => {
                let item = |indent_at: usize| {
                    format!("{field}: {}", render(now, file.text, indent_at, layout))
                };
                insert_item(file.text, group, &spans, &removed, layout, item, edits);
            }
        }
    }
}

/// Makes the list `file` hold `new`'s items: `matching[j]` is the file item that new
/// item `j` was (patched in place), `None` for one to append; file items no new item
/// was are removed. `old` is the file's list as serialised, item for item.
pub fn patch_list(
    file: Doc<'_>,
    old: Doc<'_>,
    new: Doc<'_>,
    matching: &[Option<usize>],
    newline: &str,
    edits: &mut Edits,
) -> Result<(), String> {
    let (Body::List(f), Body::List(o), Body::List(n)) =
        (&file.node.body, &old.node.body, &new.node.body)
    else {
        return Err("a list was expected".into());
    };
    if f.items.len() != o.items.len() || n.items.len() != matching.len() {
        return Err("the list does not match its serialisation".into());
    }
    let layout = Layout {
        newline,
        inline: is_inline(file.text, f),
    };
    let mut removed = vec![true; f.items.len()];
    for &i in matching.iter().flatten() {
        *removed.get_mut(i).ok_or("a list item out of range")? = false;
    }
    let spans: Vec<_> = f.items.iter().map(|i| i.span.clone()).collect();
    for (i, _) in removed.iter().enumerate().filter(|(_, r)| **r) {
        remove_item(file.text, f, &spans, i, &removed, edits);
    }
    for (j, m) in matching.iter().enumerate() {
        let now = new.at(&n.items[j]);
        match m {
            Some(i) => patch_value(
                file.at(&f.items[*i]),
                old.at(&o.items[*i]),
                now,
                layout,
                edits,
            ),
            None => {
                let item = |indent_at: usize| render(now, file.text, indent_at, layout);
                insert_item(file.text, f, &spans, &removed, layout, item, edits);
            }
        }
    }
    Ok(())
}

/// Whether the group's brackets are on one line.
fn is_inline<T>(text: &str, group: &Group<T>) -> bool {
    !text[group.open..group.close].contains('\n')
}

/// The blanks that start the line holding byte `at`.
fn indent_of(text: &str, at: usize) -> &str {
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = &text[start..];
    &line[..line.len() - line.trim_start_matches([' ', '\t']).len()]
}

/// `new`'s text laid out for the file: its later lines re-indented from where it sat
/// in its own text to the line of byte `at` in `file`, or joined into one line.
fn render(new: Doc<'_>, file: &str, at: usize, layout: Layout<'_>) -> String {
    let source = new.source();
    if layout.inline {
        return compact(source);
    }
    let from = indent_of(new.text, new.node.span.start);
    let to = indent_of(file, at);
    let mut lines = source.lines();
    let mut out = lines.next().unwrap_or_default().to_string();
    for line in lines {
        out.push_str(layout.newline);
        out.push_str(to);
        out.push_str(line.strip_prefix(from).unwrap_or(line));
    }
    out
}

/// Pretty RON on one line: `(\n    a: 1,\n)` becomes `(a: 1)`. Serialised text only:
/// it holds no comments, and strings hold no raw line breaks.
fn compact(source: &str) -> String {
    let pieces: Vec<&str> = source
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    let mut out = String::new();
    for (i, piece) in pieces.iter().enumerate() {
        let next = pieces.get(i + 1).copied().unwrap_or_default();
        let closes = next.starts_with([')', ']', '}']);
        let piece = match closes {
            true => piece.strip_suffix(',').unwrap_or(piece),
            false => piece,
        };
        out.push_str(piece);
        if !(closes || next.is_empty() || piece.ends_with(['(', '[', '{'])) {
            out.push(' ');
        }
    }
    out
}

/// Byte after a `,` that follows `end` (blanks between), if one does.
fn comma_after(text: &str, end: usize) -> Option<usize> {
    let rest = &text[end..];
    let trimmed = rest.trim_start();
    trimmed
        .starts_with(',')
        .then(|| end + rest.len() - trimmed.len() + 1)
}

/// Removes item `i` (with its comma, and its line where it has one to itself).
fn remove_item<T>(
    text: &str,
    group: &Group<T>,
    spans: &[Range<usize>],
    i: usize,
    removed: &[bool],
    edits: &mut Edits,
) {
    let span = &spans[i];
    let (mut start, mut end) = (span.start, span.end);
    let inline = is_inline(text, group);
    if let Some(after) = comma_after(text, end) {
        end = after;
    } else if let Some(prev) = (0..i).rev().find(|&p| !removed[p])
        && inline
    {
        // The last item on a line goes: the comma before it goes with it (a trailing
        // comma on a line of its own may stay).
        start = spans[prev].end;
    }
    if !inline {
        let line_start = text[..start].rfind('\n').map_or(0, |p| p + 1);
        if text[line_start..start].trim().is_empty() {
            start = line_start;
        }
        // The rest of its line goes too when it is blank or the item's own comment.
        let rest = &text[end..group.close];
        if let Some(nl) = rest.find('\n')
            && (rest[..nl].trim().is_empty() || rest[..nl].trim_start().starts_with("//"))
        {
            end += nl + 1;
        }
    } else if comma_after(text, span.end).is_some() {
        end += text[end..].len() - text[end..].trim_start_matches(' ').len();
    }
    edits.replace(start..end, String::new());
}

/// Appends an item after the group's last kept one, on a line of its own in a
/// multi-line group; `item(at)` renders it indented like the line of byte `at`.
fn insert_item<T>(
    text: &str,
    group: &Group<T>,
    spans: &[Range<usize>],
    removed: &[bool],
    layout: Layout<'_>,
    item: impl Fn(usize) -> String,
    edits: &mut Edits,
) {
    let last = (0..spans.len()).rev().find(|&i| !removed[i]);
    let Some(last) = last else {
        // Empty (or emptied): the item goes right after the opening bracket.
        let at = group.open + 1;
        match layout.inline {
            true => edits.insert(at, item(at)),
            false => {
                let outer = indent_of(text, group.open);
                let inner = format!("{outer}    ");
                let body =
                    item(group.open).replace(layout.newline, &format!("{}    ", layout.newline));
                edits.insert(at, format!("{nl}{inner}{body},", nl = layout.newline));
            }
        }
        return;
    };
    let end = spans[last].end;
    let comma = comma_after(text, end);
    let line_end = text[comma.unwrap_or(end)..]
        .find('\n')
        .map(|p| p + comma.unwrap_or(end))
        .filter(|&p| p < group.close);
    match (layout.inline, line_end) {
        (false, Some(mut line_end)) => {
            if comma.is_none() {
                edits.insert(end, ",".into());
            }
            if text[..line_end].ends_with('\r') {
                line_end -= 1;
            }
            let indent = indent_of(text, spans[last].start);
            let body = item(spans[last].start);
            edits.insert(line_end, format!("{}{indent}{body},", layout.newline));
        }
        // On the item's line, right after it: a comma there, or a removed item after
        // it, stays behind the new one.
        _ => edits.insert(end, format!(", {}", item(spans[last].start))),
    }
}

#[cfg(test)]
mod tests;
