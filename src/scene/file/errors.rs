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
    crate::suggest::describe_ron_error(error, file_term)
}
