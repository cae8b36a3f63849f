//! Shaders at run time: where `shaders/` is, compiling a WGSL source with its errors
//! located (file, line, column), and building pipelines so that a rejected one never
//! replaces the one in use. Passes start from their compiled-in copies; live reload
//! (the window) reads the folder.

use std::fmt;
use std::path::PathBuf;

/// Why a shader could not be used: where (line and column, 1-based, when wgpu knows
/// them) and what wgpu said.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShaderError {
    /// The file, as named to [`compile`] (e.g. `shaders/tonemap.wgsl`).
    pub file: String,
    /// Line and column of the first error, if it has a place in the source.
    pub location: Option<(u32, u32)>,
    /// wgpu's message, first line only (the rest repeats the source).
    pub message: String,
}

impl fmt::Display for ShaderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Some((line, column)) => write!(f, "{}:{line}:{column}: {}", self.file, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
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

/// Compiles `source` (the text of `file`) into a module, or says where it is wrong.
/// The device's error scope catches the failure, so nothing reaches the uncaptured
/// error handler and the caller keeps whatever it used before.
pub fn compile(
    device: &wgpu::Device,
    file: &str,
    source: &str,
) -> Result<wgpu::ShaderModule, ShaderError> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(file),
        source: wgpu::ShaderSource::Wgsl(source.into()),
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
    Err(ShaderError {
        file: file.to_string(),
        location: first
            .and_then(|m| m.location)
            .map(|l| (l.line_number, l.line_position)),
        message: first_line(&first.map_or_else(|| error.to_string(), |m| m.message.clone())),
    })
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
        };
        assert_eq!(e.to_string(), "shaders/a.wgsl:3:7: expected ';'");
        let e = ShaderError {
            location: None,
            ..e
        };
        assert_eq!(e.to_string(), "shaders/a.wgsl: expected ';'");
        assert_eq!(first_line("\nerror: bad thing\n  ┌─ x"), "bad thing");
        assert_eq!(
            first_line("Shader 'shaders/a.wgsl' parsing error: expected ';'"),
            "parsing error: expected ';'"
        );
    }
}
