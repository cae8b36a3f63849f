//! Where a shader's files come from: the copies compiled into the binary, a folder on
//! disk (`$VIDDA_SHADERS`, the watched `shaders/`), or either with a file or two
//! replaced. Files are named by their path under `shaders/` with `/` between folders
//! (`mesh.wgsl`, `mesh/lighting.wgsl`), whatever the platform.

use std::path::{Path, PathBuf};

/// Every file of `shaders/`, top-level shaders and their parts, as compiled in. The
/// test below keeps it equal to the folder, so a new part cannot be left out.
const BUILTIN: [(&str, &str); 18] = [
    ("bloom.wgsl", include_str!("../../../shaders/bloom.wgsl")),
    (
        "cloud_shadow.wgsl",
        include_str!("../../../shaders/cloud_shadow.wgsl"),
    ),
    ("clouds.wgsl", include_str!("../../../shaders/clouds.wgsl")),
    (
        "gauss_bloom.wgsl",
        include_str!("../../../shaders/gauss_bloom.wgsl"),
    ),
    ("mesh.wgsl", include_str!("../../../shaders/mesh.wgsl")),
    (
        "seed_bloom.wgsl",
        include_str!("../../../shaders/seed_bloom.wgsl"),
    ),
    (
        "selection.wgsl",
        include_str!("../../../shaders/selection.wgsl"),
    ),
    ("shadow.wgsl", include_str!("../../../shaders/shadow.wgsl")),
    ("skybox.wgsl", include_str!("../../../shaders/skybox.wgsl")),
    (
        "tonemap.wgsl",
        include_str!("../../../shaders/tonemap.wgsl"),
    ),
    ("ui.wgsl", include_str!("../../../shaders/ui.wgsl")),
    (
        "common/cloud_density.wgsl",
        include_str!("../../../shaders/common/cloud_density.wgsl"),
    ),
    (
        "common/fullscreen.wgsl",
        include_str!("../../../shaders/common/fullscreen.wgsl"),
    ),
    (
        "mesh/clusters.wgsl",
        include_str!("../../../shaders/mesh/clusters.wgsl"),
    ),
    (
        "mesh/debug.wgsl",
        include_str!("../../../shaders/mesh/debug.wgsl"),
    ),
    (
        "mesh/lighting.wgsl",
        include_str!("../../../shaders/mesh/lighting.wgsl"),
    ),
    (
        "mesh/parallax.wgsl",
        include_str!("../../../shaders/mesh/parallax.wgsl"),
    ),
    (
        "mesh/shadows.wgsl",
        include_str!("../../../shaders/mesh/shadows.wgsl"),
    ),
];

/// One shader file's text and how messages name it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShaderFile {
    /// The WGSL text, directives included.
    pub text: String,
    /// The path a person can open (`shaders/mesh/lighting.wgsl`).
    pub shown: String,
}

/// A set of shader files by name (`mesh/lighting.wgsl`).
pub trait ShaderFiles {
    /// The file `name`; `Ok(None)` when there is no such file, `Err` when it exists
    /// but cannot be read.
    fn read(&self, name: &str) -> Result<Option<ShaderFile>, String>;

    /// How messages name the file `name`, there or not.
    fn shown(&self, name: &str) -> String;
}

/// The shaders compiled into the binary, named `shaders/…` as in the source tree.
pub struct Builtin;

impl Builtin {
    /// The compiled-in text of `name`, if there is such a file.
    pub fn text(name: &str) -> Option<&'static str> {
        BUILTIN
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, text)| *text)
    }

    /// The names of every compiled-in file.
    pub fn names() -> impl Iterator<Item = &'static str> {
        BUILTIN.iter().map(|(name, _)| *name)
    }
}

impl ShaderFiles for Builtin {
    fn read(&self, name: &str) -> Result<Option<ShaderFile>, String> {
        Ok(Self::text(name).map(|text| ShaderFile {
            text: text.to_string(),
            shown: self.shown(name),
        }))
    }

    fn shown(&self, name: &str) -> String {
        format!("shaders/{name}")
    }
}

/// The files of a folder laid out as `shaders/` is.
pub struct Folder(pub PathBuf);

impl Folder {
    /// The folder `dir`.
    pub fn new(dir: &Path) -> Self {
        Self(dir.to_path_buf())
    }

    fn path(&self, name: &str) -> PathBuf {
        name.split('/')
            .fold(self.0.clone(), |path, part| path.join(part))
    }
}

impl ShaderFiles for Folder {
    fn read(&self, name: &str) -> Result<Option<ShaderFile>, String> {
        match std::fs::read_to_string(self.path(name)) {
            Ok(text) => Ok(Some(ShaderFile {
                text,
                shown: self.shown(name),
            })),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(format!("cannot read {}: {e}", self.shown(name))),
        }
    }

    fn shown(&self, name: &str) -> String {
        self.path(name).display().to_string()
    }
}

/// The files of `over` where it has them, else those of `under` (`vidda bench shaders
/// --dir`: a folder of edited files over the shipped ones).
pub struct Layered<'a> {
    /// Read first.
    pub over: &'a dyn ShaderFiles,
    /// Read for the files `over` lacks.
    pub under: &'a dyn ShaderFiles,
}

impl ShaderFiles for Layered<'_> {
    fn read(&self, name: &str) -> Result<Option<ShaderFile>, String> {
        match self.over.read(name)? {
            Some(file) => Ok(Some(file)),
            None => self.under.read(name),
        }
    }

    fn shown(&self, name: &str) -> String {
        self.over.shown(name)
    }
}

/// `base` with the file `name` replaced by `text` (named as `base` names it), for an
/// edit that is not on disk.
pub struct Edited<'a> {
    /// The other files.
    pub base: &'a dyn ShaderFiles,
    /// The replaced file.
    pub name: &'a str,
    /// Its new text.
    pub text: &'a str,
}

impl ShaderFiles for Edited<'_> {
    fn read(&self, name: &str) -> Result<Option<ShaderFile>, String> {
        if name != self.name {
            return self.base.read(name);
        }
        Ok(Some(ShaderFile {
            text: self.text.to_string(),
            shown: self.base.shown(name),
        }))
    }

    fn shown(&self, name: &str) -> String {
        self.base.shown(name)
    }
}

/// The `.wgsl` files under `dir` as names (`mesh/lighting.wgsl`), sorted, down to
/// `depth` folders below it; hidden entries are skipped.
pub fn wgsl_names(dir: &Path, depth: usize) -> Vec<String> {
    let mut names = Vec::new();
    collect(dir, "", depth, &mut names);
    names.sort();
    names
}

fn collect(dir: &Path, prefix: &str, depth: usize, names: &mut Vec<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let Some(file_name) = entry.file_name().to_str().map(str::to_string) else {
            continue;
        };
        if file_name.starts_with('.') {
            continue;
        }
        let path = entry.path();
        let name = format!("{prefix}{file_name}");
        if path.is_dir() {
            if depth > 0 {
                collect(&path, &format!("{name}/"), depth - 1, names);
            }
        } else if file_name.ends_with(".wgsl") {
            names.push(name);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtin_copies_are_every_file_of_the_shaders_folder() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
        let mut builtin: Vec<String> = Builtin::names().map(str::to_string).collect();
        builtin.sort();
        assert_eq!(
            builtin,
            wgsl_names(&dir, 4),
            "BUILTIN lists each file of shaders/ (add a new part there)"
        );
        for name in Builtin::names() {
            let on_disk = Folder::new(&dir).read(name).expect("readable");
            assert_eq!(
                on_disk.map(|f| f.text).as_deref(),
                Builtin::text(name),
                "{name}"
            );
        }
    }

    #[test]
    fn files_are_read_from_the_first_set_that_has_them() {
        let dir = tempfile::tempdir().expect("a temporary folder");
        std::fs::create_dir(dir.path().join("mesh")).expect("a part folder");
        std::fs::write(dir.path().join("mesh/lighting.wgsl"), "// edited\n").expect("write");
        let folder = Folder::new(dir.path());
        let layered = Layered {
            over: &folder,
            under: &Builtin,
        };
        let part = layered.read("mesh/lighting.wgsl").expect("readable");
        let part = part.expect("in the folder");
        assert_eq!(part.text, "// edited\n");
        assert!(part.shown.ends_with("lighting.wgsl"), "{}", part.shown);
        let top = layered
            .read("mesh.wgsl")
            .expect("readable")
            .expect("built in");
        assert_eq!(top.shown, "shaders/mesh.wgsl", "the shipped file, named so");
        assert_eq!(folder.read("mesh.wgsl"), Ok(None), "not in the folder");
        let edited = Edited {
            base: &Builtin,
            name: "tonemap.wgsl",
            text: "x",
        };
        let file = edited
            .read("tonemap.wgsl")
            .expect("readable")
            .expect("edited");
        assert_eq!(
            (file.text.as_str(), file.shown.as_str()),
            ("x", "shaders/tonemap.wgsl")
        );
        assert_eq!(edited.read("nothing.wgsl"), Ok(None));
    }
}
