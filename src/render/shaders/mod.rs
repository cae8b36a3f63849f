//! Shaders at run time: where `shaders/` is, composing a shader from its parts
//! ([`compose`]), compiling it with its errors located (file, line, column of the part
//! a person wrote), and building pipelines so that a rejected one never replaces the
//! one in use. Passes start from their compiled-in copies ([`builtin_module`]); live
//! reload (the window) reads the folder.

pub mod compose;
pub mod files;

use std::fmt;
use std::path::PathBuf;

pub use compose::{Composed, Composition, compose};
pub use files::{Builtin, Edited, Folder, Layered, ShaderFile, ShaderFiles, wgsl_names};

/// Why a shader could not be used: where (line and column, 1-based, when wgpu knows
/// them) and what wgpu said.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShaderError {
    /// The file, as its [`ShaderFiles`] show it (e.g. `shaders/mesh/lighting.wgsl`).
    pub file: String,
    /// Line and column of the first error in `file`, if it has a place there.
    pub location: Option<(u32, u32)>,
    /// wgpu's message, first line only (the rest repeats the source).
    pub message: String,
    /// The top-level shader being composed, when `file` is one of its parts.
    pub part_of: Option<String>,
}

impl fmt::Display for ShaderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Some((line, column)) => write!(f, "{}:{line}:{column}: {}", self.file, self.message)?,
            None => write!(f, "{}: {}", self.file, self.message)?,
        }
        match &self.part_of {
            Some(shader) => write!(f, " (part of {shader})"),
            None => Ok(()),
        }
    }
}

impl std::error::Error for ShaderError {}

/// The folder shaders are reloaded from: `$VIDDA_SHADERS`, else `./shaders` if it
/// exists, else the `shaders` folder of the source tree this binary was built from.
pub fn shaders_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("VIDDA_SHADERS") {
        return dir.into();
    }
    let local = PathBuf::from("shaders");
    if local.is_dir() {
        return local;
    }
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders")
}

/// The first line of wgpu's message, without naga's "error: " prefix or the
/// "Shader 'label' " that repeats the file name.
fn first_line(message: &str) -> String {
    let line = message.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
    let line = line.trim();
    let line = line.strip_prefix("error: ").unwrap_or(line);
    let unnamed = line
        .strip_prefix("Shader '")
        .and_then(|rest| rest.split_once("' "))
        .map_or(line, |(_, rest)| rest);
    unnamed.to_string()
}

/// The compiled-in shader `name` (`mesh.wgsl`), composed.
pub fn builtin(name: &str) -> Result<Composed, ShaderError> {
    compose(&Builtin, name).result
}

/// The compiled-in shader `name` as a module, for a pass's first pipelines.
///
/// # Panics
///
/// If the shipped files do not compose: a defect of the build, which the tests of
/// [`compose`] and `tests/render/shaders.rs` catch, not something a person's edit does.
pub fn builtin_module(device: &wgpu::Device, name: &str) -> wgpu::ShaderModule {
    let composed = builtin(name).unwrap_or_else(|e| panic!("the built-in {name}: {e}"));
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(name),
        source: wgpu::ShaderSource::Wgsl(composed.text.into()),
    })
}

/// Compiles `composed` into a module, or says where it is wrong, in the file and line
/// of the part the error is in. The device's error scope catches the failure, so
/// nothing reaches the uncaptured error handler and the caller keeps what it had.
pub fn compile(
    device: &wgpu::Device,
    composed: &Composed,
) -> Result<wgpu::ShaderModule, ShaderError> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(composed.shown()),
        source: wgpu::ShaderSource::Wgsl(composed.text.as_str().into()),
    });
    let Some(error) = pollster::block_on(scope.pop()) else {
        return Ok(module);
    };
    // The compilation info holds the same error with its place in the source.
    let info = pollster::block_on(module.get_compilation_info());
    let first = info
        .messages
        .iter()
        .find(|m| m.message_type == wgpu::CompilationMessageType::Error);
    let place = first
        .and_then(|m| m.location)
        .map(|l| (l.line_number, l.line_position));
    let message = first.map_or_else(|| error.to_string(), |m| m.message.clone());
    Err(composed.error_at(place, first_line(&message)))
}

/// Runs `build` (pipeline creation from a module of `file`) inside a validation
/// scope: `Err` when wgpu rejected any of it (a missing entry point, bindings that do
/// not match the layout), so the caller keeps its old pipelines.
pub fn build<T>(
    device: &wgpu::Device,
    file: &str,
    build: impl FnOnce() -> T,
) -> Result<T, ShaderError> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let built = build();
    match pollster::block_on(scope.pop()) {
        None => Ok(built),
        Some(error) => Err(ShaderError {
            file: file.to_string(),
            location: None,
            message: first_line(&error.to_string()),
            part_of: None,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_file_line_and_column() {
        let e = ShaderError {
            file: "shaders/a.wgsl".into(),
            location: Some((3, 7)),
            message: "expected ';'".into(),
            part_of: None,
        };
        assert_eq!(e.to_string(), "shaders/a.wgsl:3:7: expected ';'");
        let e = ShaderError {
            location: None,
            ..e
        };
        assert_eq!(e.to_string(), "shaders/a.wgsl: expected ';'");
        let e = ShaderError {
            file: "shaders/mesh/lighting.wgsl".into(),
            location: Some((3, 7)),
            part_of: Some("mesh.wgsl".into()),
            ..e
        };
        assert_eq!(
            e.to_string(),
            "shaders/mesh/lighting.wgsl:3:7: expected ';' (part of mesh.wgsl)"
        );
        assert_eq!(first_line("\nerror: bad thing\n  ┌─ x"), "bad thing");
        assert_eq!(
            first_line("Shader 'shaders/a.wgsl' parsing error: expected ';'"),
            "parsing error: expected ';'"
        );
    }
}
