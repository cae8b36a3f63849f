//! Where each value of a RON text lies: a tree of byte spans over the text, with
//! comments and layout left where they are, so a save can rewrite one value and keep
//! every other byte. Only text that `ron` already parsed is scanned; malformed text
//! gives an error, never a panic.

use std::ops::Range;

/// One value: an optional leading identifier (`Some`, `Point`, `Cube`) and a body.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// The whole value, identifier included.
    pub span: Range<usize>,
    /// The identifier before the body, if any.
    pub ident: Option<Range<usize>>,
    /// What follows the identifier.
    pub body: Body,
}

/// The part of a value after its identifier.
#[derive(Clone, Debug, PartialEq)]
pub enum Body {
    /// A number, string, char, bare identifier or anything without inner structure.
    Atom,
    /// `(name: value, …)`: a struct or struct variant.
    Struct(Group<Field>),
    /// `(value, …)`: a tuple, tuple variant or `Some(x)`.
    Tuple(Group<Node>),
    /// `[value, …]`.
    List(Group<Node>),
    /// `{key: value, …}`, kept whole.
    Map,
}

/// The items between a pair of brackets.
#[derive(Clone, Debug, PartialEq)]
pub struct Group<T> {
    /// Where the opening bracket is.
    pub open: usize,
    /// Where the closing bracket is.
    pub close: usize,
    /// The items, in order.
    pub items: Vec<T>,
}

/// `name: value` in a struct.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// The field name's span.
    pub name: Range<usize>,
    /// Its value.
    pub value: Node,
}

impl Field {
    /// From the field's name to the end of its value.
    pub fn span(&self) -> Range<usize> {
        self.name.start..self.value.span.end
    }
}

/// A struct body's fields, or `None` for any other body.
impl Node {
    /// The fields of a struct body.
    pub fn fields(&self) -> Option<&[Field]> {
        match &self.body {
            Body::Struct(g) => Some(&g.items),
            _ => None,
        }
    }

    /// The field called `name` of a struct body.
    pub fn field<'a>(&'a self, text: &str, name: &str) -> Option<&'a Field> {
        self.fields()?
            .iter()
            .find(|f| &text[f.name.clone()] == name)
    }
}

/// Parses the value that makes up `text` (after any `#![enable(…)]` attributes).
pub fn parse(text: &str) -> Result<Node, String> {
    let mut s = Scanner { text, at: 0 };
    s.skip_attributes()?;
    let node = s.value()?;
    s.skip_blank()?;
    match s.at == text.len() {
        true => Ok(node),
        false => Err(s.error("text after the value")),
    }
}

struct Scanner<'a> {
    text: &'a str,
    at: usize,
}

impl<'a> Scanner<'a> {
    fn rest(&self) -> &'a str {
        &self.text[self.at..]
    }

    fn peek(&self) -> Option<char> {
        self.rest().chars().next()
    }

    fn error(&self, what: &str) -> String {
        let line = self.text[..self.at].matches('\n').count() + 1;
        format!("line {line}: {what}")
    }

    /// Skips whitespace and comments (`//` to the line's end, nested `/* */`).
    fn skip_blank(&mut self) -> Result<(), String> {
        loop {
            let trimmed = self.rest().trim_start();
            self.at = self.text.len() - trimmed.len();
            if trimmed.starts_with("//") {
                self.at += trimmed.find('\n').unwrap_or(trimmed.len());
            } else if trimmed.starts_with("/*") {
                self.skip_block_comment()?;
            } else {
                return Ok(());
            }
        }
    }

    fn skip_block_comment(&mut self) -> Result<(), String> {
        let mut depth = 0usize;
        let bytes = self.text.as_bytes();
        while self.at + 1 < bytes.len() {
            match &bytes[self.at..self.at + 2] {
                b"/*" => {
                    depth += 1;
                    self.at += 2;
                }
                b"*/" => {
                    depth -= 1;
                    self.at += 2;
                    if depth == 0 {
                        return Ok(());
                    }
                }
                _ => self.at += 1,
            }
        }
        Err(self.error("unclosed comment"))
    }

    fn skip_attributes(&mut self) -> Result<(), String> {
        loop {
            self.skip_blank()?;
            if !self.rest().starts_with("#!") {
                return Ok(());
            }
            self.at += 2;
            self.skip_blank()?;
            self.group(b'[', b']', Self::value)?;
        }
    }

    /// An identifier (`Some`, `r#type`), if one starts here.
    fn ident(&mut self) -> Option<Range<usize>> {
        let start = self.at;
        let rest = self.rest();
        let body = rest.strip_prefix("r#").unwrap_or(rest);
        let first = body.chars().next()?;
        if !(first.is_alphabetic() || first == '_') {
            return None;
        }
        let len = body
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(body.len());
        self.at += rest.len() - body.len() + len;
        Some(start..self.at)
    }

    fn value(&mut self) -> Result<Node, String> {
        self.skip_blank()?;
        let start = self.at;
        let ident = self.ident();
        if ident.is_some() {
            // A bracket right after an identifier (blanks between allowed) is its body.
            let after = self.at;
            self.skip_blank()?;
            if self.peek() != Some('(') {
                self.at = after;
                return Ok(self.node(start, ident, Body::Atom));
            }
        }
        let body = match self.peek() {
            Some('(') => self.parenthesised()?,
            Some('[') => Body::List(self.group(b'[', b']', Self::value)?),
            Some('{') => {
                self.group(b'{', b'}', Self::map_entry)?;
                Body::Map
            }
            Some(_) => {
                self.atom()?;
                Body::Atom
            }
            None => return Err(self.error("a value is missing")),
        };
        Ok(self.node(start, ident, body))
    }

    fn node(&self, start: usize, ident: Option<Range<usize>>, body: Body) -> Node {
        Node {
            span: start..self.at,
            ident,
            body,
        }
    }

    /// `(` starts a struct when a `name:` (not `name::`) comes first, else a tuple.
    fn parenthesised(&mut self) -> Result<Body, String> {
        let open = self.at;
        self.at += 1;
        self.skip_blank()?;
        let is_struct = self.ident().is_some() && {
            self.skip_blank()?;
            self.rest().starts_with(':') && !self.rest().starts_with("::")
        };
        self.at = open;
        Ok(match is_struct {
            true => Body::Struct(self.group(b'(', b')', Self::field)?),
            false => Body::Tuple(self.group(b'(', b')', Self::value)?),
        })
    }

    fn field(&mut self) -> Result<Field, String> {
        self.skip_blank()?;
        let name = self.ident().ok_or_else(|| self.error("a field name"))?;
        self.skip_blank()?;
        if !self.rest().starts_with(':') {
            return Err(self.error("':' after a field name"));
        }
        self.at += 1;
        let value = self.value()?;
        Ok(Field { name, value })
    }

    fn map_entry(&mut self) -> Result<Node, String> {
        let key = self.value()?;
        self.skip_blank()?;
        if !self.rest().starts_with(':') {
            return Err(self.error("':' after a map key"));
        }
        self.at += 1;
        self.value()?;
        Ok(key)
    }

    /// Items separated by commas (a trailing one allowed) between `open` and `close`.
    fn group<T>(
        &mut self,
        open: u8,
        close: u8,
        mut item: impl FnMut(&mut Self) -> Result<T, String>,
    ) -> Result<Group<T>, String> {
        let start = self.at;
        if self.text.as_bytes().get(start) != Some(&open) {
            return Err(self.error("an opening bracket"));
        }
        self.at += 1;
        let mut items = Vec::new();
        loop {
            self.skip_blank()?;
            if self.text.as_bytes().get(self.at) == Some(&close) {
                self.at += 1;
                return Ok(Group {
                    open: start,
                    close: self.at - 1,
                    items,
                });
            }
            items.push(item(self)?);
            self.skip_blank()?;
            match self.text.as_bytes().get(self.at) {
                Some(b',') => self.at += 1,
                Some(&c) if c == close => {}
                _ => return Err(self.error("',' or a closing bracket")),
            }
        }
    }

    /// A string, raw string, char or any run of characters up to a delimiter.
    fn atom(&mut self) -> Result<(), String> {
        let rest = self.rest();
        if rest.starts_with('"') || rest.starts_with('\'') {
            return self.quoted();
        }
        if let Some(hashes) = rest
            .strip_prefix('r')
            .map(|r| r.len() - r.trim_start_matches('#').len())
            && rest[1 + hashes..].starts_with('"')
        {
            let end = format!("\"{}", "#".repeat(hashes));
            let body = 2 + hashes;
            let len = rest[body..]
                .find(&end)
                .ok_or_else(|| self.error("unclosed raw string"))?;
            self.at += body + len + end.len();
            return Ok(());
        }
        let len = rest
            .find(|c: char| c.is_whitespace() || ",()[]{}:".contains(c) || c == '/')
            .unwrap_or(rest.len());
        if len == 0 {
            return Err(self.error("a value"));
        }
        self.at += len;
        Ok(())
    }

    fn quoted(&mut self) -> Result<(), String> {
        let quote = self.rest().as_bytes()[0];
        let mut chars = self.rest().char_indices().skip(1);
        while let Some((i, c)) = chars.next() {
            match c {
                '\\' => {
                    chars.next();
                }
                c if c as u32 == quote as u32 => {
                    self.at += i + 1;
                    return Ok(());
                }
                _ => {}
            }
        }
        Err(self.error("unclosed string"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text_of<'a>(text: &'a str, span: &Range<usize>) -> &'a str {
        &text[span.clone()]
    }

    #[test]
    fn structs_tuples_lists_and_wrapped_values_are_told_apart() {
        let text = "// head\n(\n  a: Some((x: 1, y: \"a, (b)\")), // note\n  b: [1, /* c */ 2,],\n  c: Cube,\n  d: Point(range: None),\n  e: (1.0, -2e3, inf),\n)";
        let root = parse(text).expect("valid");
        let fields = root.fields().expect("a struct");
        let names: Vec<_> = fields.iter().map(|f| text_of(text, &f.name)).collect();
        assert_eq!(names, ["a", "b", "c", "d", "e"]);
        let a = &fields[0].value;
        assert_eq!(text_of(text, &a.span), "Some((x: 1, y: \"a, (b)\"))");
        let Body::Tuple(inner) = &a.body else {
            panic!("Some(x) is a tuple: {:?}", a.body)
        };
        let y = inner.items[0].field(text, "y").expect("y");
        assert_eq!(text_of(text, &y.value.span), "\"a, (b)\"");
        let Body::List(list) = &fields[1].value.body else {
            panic!("a list")
        };
        assert_eq!(list.items.len(), 2, "the trailing comma makes no item");
        assert_eq!(fields[2].value.body, Body::Atom);
        assert_eq!(text_of(text, &fields[2].value.span), "Cube");
        assert!(
            matches!(fields[3].value.body, Body::Struct(_)),
            "a struct variant"
        );
        let Body::Tuple(e) = &fields[4].value.body else {
            panic!("a tuple")
        };
        assert_eq!(e.items.len(), 3);
    }

    #[test]
    fn the_scene_files_scan_whole() {
        let doc = include_str!("../../../docs/scene-format.md");
        let default = std::fs::read_to_string("assets/scenes/default.ron").expect("readable");
        let example = doc
            .split("```ron\n")
            .nth(1)
            .and_then(|s| s.split("```").next());
        for text in [default.as_str(), example.expect("an example")] {
            let root = parse(text).expect("scans");
            let entities = root.field(text, "entities").expect("entities");
            assert!(matches!(&entities.value.body, Body::List(l) if !l.items.is_empty()));
        }
    }

    #[test]
    fn malformed_text_is_an_error_not_a_panic() {
        for bad in [
            "(a: ", "(a: 1", "[1, 2", "\"open", "(a: 1) x", "/* open", "(a 1)", "",
        ] {
            assert!(parse(bad).is_err(), "{bad:?}");
        }
        assert!(parse("#![enable(implicit_some)]\n(a: 1)").is_ok());
        assert!(parse("(a: r#\"x\"# , b: 'c')").is_ok());
    }
}
