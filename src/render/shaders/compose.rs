//! Composing a shader from its parts. A line `#include "mesh/lighting.wgsl"` is
//! replaced by that file (named by its path under `shaders/`), each file at most once
//! per shader, so a part may include the parts it uses and two parts may share one.
//! A cycle, a missing part or a malformed directive is an error at the line that asked.
//!
//! The text is copied whole lines at a time, never rewritten: the GPU gets the parts'
//! own code, `override` constants keep their names, and every line of the result is
//! traced back to its file and line, so an error names the part a person edits.
//! (naga_oil 0.23, the release for naga 30, prefixes names declared in an imported
//! module, pipeline constants included, and gives naga IR rather than text; wesl's
//! current releases need a newer Rust than this project's, and also rename and reprint.)

use super::ShaderError;
use super::files::ShaderFiles;

/// A shader composed from its files: the WGSL text and where each line came from.
#[derive(Clone, Debug)]
pub struct Composed {
    /// The WGSL text, as the GPU gets it.
    pub text: String,
    /// The files it was made of, in the order first included: (name, shown).
    files: Vec<(String, String)>,
    /// For each line of `text`: its file (index into `files`) and line there, 1-based.
    lines: Vec<(usize, u32)>,
}

impl Composed {
    /// The top-level file's name (`mesh.wgsl`).
    pub fn name(&self) -> &str {
        &self.files[0].0
    }

    /// How messages name the top-level file.
    pub fn shown(&self) -> &str {
        &self.files[0].1
    }

    /// The names of the files it was made of, the top-level file first.
    pub fn files(&self) -> impl Iterator<Item = &str> {
        self.files.iter().map(|(name, _)| name.as_str())
    }

    /// Where line `line` (1-based) of [`Composed::text`] came from: the file, as
    /// shown, and its line there. `None` past the end.
    pub fn locate(&self, line: u32) -> Option<(&str, u32)> {
        let (file, line) = self.source_of(line)?;
        Some((&self.files[file].1, line))
    }

    fn source_of(&self, line: u32) -> Option<(usize, u32)> {
        let index = usize::try_from(line).ok()?.checked_sub(1)?;
        self.lines.get(index).copied()
    }

    /// The error `message` at `place` (line and column of [`Composed::text`]), told
    /// by the file and line a person wrote it in.
    pub fn error_at(&self, place: Option<(u32, u32)>, message: String) -> ShaderError {
        let located = place.and_then(|(line, column)| Some((self.source_of(line)?, column)));
        let Some(((file, line), column)) = located else {
            return ShaderError {
                file: self.shown().to_string(),
                location: None,
                message,
                part_of: None,
            };
        };
        ShaderError {
            file: self.files[file].1.clone(),
            location: Some((line, column)),
            message,
            part_of: (file != 0).then(|| self.name().to_string()),
        }
    }
}

/// What composing a shader gave, and the files it read or looked for either way, so
/// that a change to any of them (a missing part created, say) can compose it again.
#[derive(Debug)]
pub struct Composition {
    /// The shader, or the first error.
    pub result: Result<Composed, ShaderError>,
    /// Names of the files read or looked for, the top-level file first.
    pub files: Vec<String>,
}

/// Composes the top-level shader `name` of `files`.
pub fn compose(files: &dyn ShaderFiles, name: &str) -> Composition {
    let mut composer = Composer {
        files,
        top: name,
        out: Composed {
            text: String::new(),
            files: Vec::new(),
            lines: Vec::new(),
        },
        sought: Vec::new(),
        stack: Vec::new(),
    };
    let result = composer.include(name, None).map(|()| composer.out);
    Composition {
        result,
        files: composer.sought,
    }
}

/// Where a directive is: the file (index into the files read), line and column.
type Place = (usize, u32, u32);

struct Composer<'a> {
    files: &'a dyn ShaderFiles,
    top: &'a str,
    out: Composed,
    sought: Vec<String>,
    /// The files being included, outermost first (a cycle is one of them again).
    stack: Vec<String>,
}

impl Composer<'_> {
    /// Appends the file `name`, which the directive at `at` asked for (`None`: the
    /// top-level file), unless it is in already.
    fn include(&mut self, name: &str, at: Option<Place>) -> Result<(), ShaderError> {
        if self.stack.iter().any(|n| n == name) {
            let chain: Vec<&str> = self.stack.iter().map(String::as_str).collect();
            let message = format!("include cycle: {} → {name}", chain.join(" → "));
            return Err(self.error(at, name, message));
        }
        if self.out.files.iter().any(|(n, _)| n == name) {
            return Ok(());
        }
        if !self.sought.iter().any(|n| n == name) {
            self.sought.push(name.to_string());
        }
        let file = match self.files.read(name) {
            Ok(Some(file)) => file,
            Ok(None) if at.is_none() => return Err(self.error(at, name, "no such file".into())),
            Ok(None) => {
                let message = format!("no such file: {}", self.files.shown(name));
                return Err(self.error(at, name, message));
            }
            Err(e) => return Err(self.error(at, name, e)),
        };
        let index = self.out.files.len();
        self.out.files.push((name.to_string(), file.shown));
        self.stack.push(name.to_string());
        for (number, line) in (1..).zip(file.text.split_inclusive('\n')) {
            match directive(line) {
                None => self.push_line(index, number, line),
                Some((column, Ok(part))) => self.include(part, Some((index, number, column)))?,
                Some((column, Err(message))) => {
                    return Err(self.error(Some((index, number, column)), name, message));
                }
            }
        }
        self.stack.pop();
        Ok(())
    }

    fn push_line(&mut self, file: usize, number: u32, line: &str) {
        self.out.text.push_str(line);
        if !line.ends_with('\n') {
            // The file's last line: the next file's text starts on a line of its own.
            self.out.text.push('\n');
        }
        self.out.lines.push((file, number));
    }

    /// `message` at the directive `at`, or about the file `name` where no directive
    /// asked for it (the top-level file).
    fn error(&self, at: Option<Place>, name: &str, message: String) -> ShaderError {
        let Some((file, line, column)) = at else {
            return ShaderError {
                file: self.files.shown(name),
                location: None,
                message,
                part_of: None,
            };
        };
        ShaderError {
            file: self.out.files[file].1.clone(),
            location: Some((line, column)),
            message,
            part_of: (file != 0).then(|| self.top.to_string()),
        }
    }
}

/// The directive on `line`, if it is one (WGSL itself has no `#`): its 1-based column
/// and the part it includes, or what is wrong with it.
fn directive(line: &str) -> Option<(u32, Result<&str, String>)> {
    let text = line.trim_start();
    let rest = text.strip_prefix('#')?;
    let column = u32::try_from(line.len() - text.len() + 1).unwrap_or(u32::MAX);
    let text = text.trim_end();
    let Some(argument) = rest.strip_prefix("include") else {
        let message = format!("unknown directive `{text}`: the only one is #include \"part.wgsl\"");
        return Some((column, Err(message)));
    };
    let quoted = argument
        .trim()
        .strip_prefix('"')
        .and_then(|a| a.split_once('"'))
        .filter(|(_, after)| after.trim().is_empty() || after.trim().starts_with("//"));
    let Some((part, _)) = quoted else {
        let message =
            format!("`{text}`: a directive is #include \"mesh/lighting.wgsl\" alone on its line");
        return Some((column, Err(message)));
    };
    Some((column, check_name(part)))
}

/// A part's name: a relative path under `shaders/` of plain names, ending in `.wgsl`,
/// so that no include reads a file outside the shaders' folder.
fn check_name(part: &str) -> Result<&str, String> {
    let plain = |segment: &str| {
        !segment.is_empty()
            && !segment.starts_with('.')
            && segment
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
    };
    if part.ends_with(".wgsl") && part.split('/').all(plain) {
        Ok(part)
    } else {
        Err(format!(
            "#include \"{part}\": a part is named by its path under shaders/, \
             like \"mesh/lighting.wgsl\""
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::shaders::files::{Builtin, ShaderFile};

    /// Files held in memory, shown as `shaders/…`.
    struct Memory<'a>(&'a [(&'a str, &'a str)]);

    impl ShaderFiles for Memory<'_> {
        fn read(&self, name: &str) -> Result<Option<ShaderFile>, String> {
            Ok(self
                .0
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, text)| ShaderFile {
                    text: text.to_string(),
                    shown: self.shown(name),
                }))
        }

        fn shown(&self, name: &str) -> String {
            format!("shaders/{name}")
        }
    }

    fn composed(files: &[(&str, &str)], name: &str) -> Composed {
        compose(&Memory(files), name).result.expect("composes")
    }

    fn error(files: &[(&str, &str)], name: &str) -> ShaderError {
        compose(&Memory(files), name).result.expect_err("an error")
    }

    #[test]
    fn parts_are_put_in_once_each_and_every_line_keeps_its_origin() {
        // top includes a and b; b includes a again (once is enough) and c.
        let files = [
            (
                "top.wgsl",
                "// top\n#include \"p/a.wgsl\"\n  #include \"p/b.wgsl\" // b\nfn t() {}",
            ),
            ("p/a.wgsl", "fn a() {}\n"),
            (
                "p/b.wgsl",
                "#include \"p/a.wgsl\"\nfn b() {}\r\n#include \"c.wgsl\"\n",
            ),
            ("c.wgsl", "fn c() {}"),
        ];
        let c = composed(&files, "top.wgsl");
        assert_eq!(
            c.text,
            "// top\nfn a() {}\nfn b() {}\r\nfn c() {}\nfn t() {}\n"
        );
        assert_eq!(
            c.files().collect::<Vec<_>>(),
            ["top.wgsl", "p/a.wgsl", "p/b.wgsl", "c.wgsl"]
        );
        let origins: Vec<_> = (1..=5).map(|l| c.locate(l).expect("a line")).collect();
        assert_eq!(
            origins,
            [
                ("shaders/top.wgsl", 1),
                ("shaders/p/a.wgsl", 1),
                ("shaders/p/b.wgsl", 2),
                ("shaders/c.wgsl", 1),
                ("shaders/top.wgsl", 4),
            ]
        );
        assert_eq!(c.locate(0), None);
        assert_eq!(c.locate(6), None, "past the end");
        let e = c.error_at(Some((3, 7)), "expected ';'".into());
        assert_eq!(
            e.to_string(),
            "shaders/p/b.wgsl:2:7: expected ';' (part of top.wgsl)"
        );
        let e = c.error_at(Some((5, 2)), "x".into());
        assert_eq!(
            e.to_string(),
            "shaders/top.wgsl:4:2: x",
            "the top-level file's own line"
        );
        assert_eq!(
            c.error_at(None, "x".into()).to_string(),
            "shaders/top.wgsl: x"
        );
    }

    #[test]
    fn a_cycle_is_an_error_at_the_include_that_closes_it() {
        let files = [
            ("top.wgsl", "#include \"a.wgsl\"\n"),
            ("a.wgsl", "fn a() {}\n#include \"b.wgsl\"\n"),
            ("b.wgsl", "\n\n    #include \"a.wgsl\"\n"),
        ];
        let e = error(&files, "top.wgsl");
        assert_eq!(
            e.to_string(),
            "shaders/b.wgsl:3:5: include cycle: top.wgsl → a.wgsl → b.wgsl → a.wgsl \
             (part of top.wgsl)"
        );
        let e = error(&[("top.wgsl", "#include \"top.wgsl\"\n")], "top.wgsl");
        assert_eq!(e.location, Some((1, 1)), "{e}");
        assert!(e.message.contains("top.wgsl → top.wgsl"), "{e}");
    }

    #[test]
    fn a_missing_part_is_an_error_that_lists_what_was_looked_for() {
        let files = [("top.wgsl", "fn t() {}\n#include \"mesh/gone.wgsl\"\n")];
        let composition = compose(&Memory(&files), "top.wgsl");
        let e = composition.result.expect_err("no such part");
        assert_eq!(
            e.to_string(),
            "shaders/top.wgsl:2:1: no such file: shaders/mesh/gone.wgsl"
        );
        assert_eq!(
            composition.files,
            ["top.wgsl", "mesh/gone.wgsl"],
            "creating the part composes the shader again"
        );
        let e = error(&files, "nothing.wgsl");
        assert_eq!(e.to_string(), "shaders/nothing.wgsl: no such file");
    }

    #[test]
    fn malformed_directives_and_names_outside_the_folder_are_refused() {
        let cases = [
            ("#inclde \"a.wgsl\"", "unknown directive"),
            ("#include a.wgsl", "alone on its line"),
            ("#include \"a.wgsl", "alone on its line"),
            ("#include \"a.wgsl\" fn x() {}", "alone on its line"),
            ("#include \"../secret.wgsl\"", "path under shaders/"),
            ("#include \"/etc/a.wgsl\"", "path under shaders/"),
            ("#include \"mesh//a.wgsl\"", "path under shaders/"),
            ("#include \"a.txt\"", "path under shaders/"),
            ("#include \"\"", "path under shaders/"),
        ];
        for (line, expected) in cases {
            let text = format!("fn t() {{}}\n  {line}\n");
            let e = error(&[("top.wgsl", &text), ("a.wgsl", "")], "top.wgsl");
            assert_eq!(e.location, Some((2, 3)), "{line}: {e}");
            assert!(e.message.contains(expected), "{line}: {e}");
        }
    }

    #[test]
    fn every_builtin_shader_composes() {
        for name in Builtin::names().filter(|n| !n.contains('/')) {
            let c = compose(&Builtin, name)
                .result
                .unwrap_or_else(|e| panic!("{e}"));
            let unresolved = c.text.lines().find(|l| directive(l).is_some());
            assert_eq!(unresolved, None, "{name}: every directive resolved");
        }
        let mesh = compose(&Builtin, "mesh.wgsl").result.expect("composes");
        let parts: Vec<&str> = mesh.files().collect();
        assert_eq!(
            parts,
            [
                "mesh.wgsl",
                "mesh/lighting.wgsl",
                "mesh/clusters.wgsl",
                "mesh/shadows.wgsl",
                "mesh/debug.wgsl",
                "mesh/parallax.wgsl"
            ]
        );
        for overridden in [
            "LIGHT_DEBUG",
            "SHADOW_DEBUG",
            "SPOT_MAPS",
            "PCF_GRID",
            "UNIFORM_LIGHTS",
        ] {
            assert!(
                mesh.text.contains(&format!("override {overridden}: ")),
                "{overridden} keeps its name for the pipeline constants"
            );
        }
    }
}
