//! Generates vidda's textures and skybox procedurally and deterministically (same bytes
//! on every run): `cargo run --release --example gen_assets`.
//!
//! Writes `assets/textures/{tiles,stone}/{diffuse,specular,height,normal,ao}.png` and
//! `assets/skybox/{px,nx,py,ny,pz,nz}.png`, then prints every file's size and the total.
//! `-- --preview DIR` also writes check images (skybox cross, lit materials) into `DIR`.
//! Conventions are in `assets/README.md`.

mod maps;
mod noise;
mod preview;
mod sky;
mod stone;
mod tiles;

use std::error::Error;
use std::path::{Path, PathBuf};

use maps::{Texel, ao_map, normal_map, quantise, sample, write_l8, write_rgb8};

/// Texture edge length in texels. 1024 would quadruple the ~4 MB the two materials take
/// and break the 8 MB budget.
const SIZE: usize = 512;
/// Skybox face edge length in texels: ~0.18° per texel at a face centre.
const SKY_SIZE: usize = 512;
/// Samples per texel along each axis when evaluating a material.
const SUPERSAMPLE: usize = 2;
/// How far ambient occlusion searches for a horizon, in texels.
const AO_RADIUS: usize = 16;
/// Upper bound on all generated files together, in bytes.
const BUDGET: u64 = 8_000_000;

/// One material: its folder name, its per-texel description and its relief scales.
struct Material {
    name: &'static str,
    texel: fn(f32, f32) -> Texel,
    /// Bump strength of the normal map: texels of relief per unit of height.
    depth_px: f32,
    /// Relief assumed by the AO map, texels per unit of height.
    ao_depth_px: f32,
}

/// The materials written, in order.
const MATERIALS: [Material; 2] = [
    Material {
        name: "tiles",
        texel: tiles::texel,
        depth_px: tiles::DEPTH_PX,
        ao_depth_px: tiles::AO_DEPTH_PX,
    },
    Material {
        name: "stone",
        texel: stone::texel,
        depth_px: stone::DEPTH_PX,
        ao_depth_px: stone::AO_DEPTH_PX,
    },
];

/// Renders a material's five maps into `dir`, returning the paths written; with `preview`,
/// also a lit 2×2 check image there.
fn write_material(
    dir: &Path,
    m: &Material,
    preview: Option<&Path>,
) -> Result<Vec<PathBuf>, Box<dyn Error>> {
    std::fs::create_dir_all(dir)?;
    let sampled = sample(SIZE, SUPERSAMPLE, m.texel);
    let diffuse: Vec<u8> = sampled
        .colour
        .iter()
        .flatten()
        .map(|&c| quantise(c))
        .collect();
    let normal = normal_map(&sampled.height, m.depth_px);
    let ao = ao_map(&sampled.height, m.ao_depth_px, AO_RADIUS);
    let files = [
        ("diffuse.png", diffuse.clone(), true),
        ("specular.png", sampled.specular.to_l8(), false),
        ("height.png", sampled.height.to_l8(), false),
        ("normal.png", normal.clone(), true),
        ("ao.png", ao.to_l8(), false),
    ];
    let mut written = Vec::new();
    for (name, pixels, rgb) in files {
        let path = dir.join(name);
        if rgb {
            write_rgb8(&path, SIZE, &pixels)?
        } else {
            write_l8(&path, SIZE, &pixels)?
        }
        written.push(path);
    }
    if let Some(p) = preview {
        preview::write_lit(
            &p.join(format!("{}_lit.png", m.name)),
            &diffuse,
            &normal,
            SIZE,
        )?;
    }
    Ok(written)
}

/// Renders the six skybox faces into `dir`, returning the paths written; with `preview`,
/// also the cross layout there.
fn write_skybox(dir: &Path, preview: Option<&Path>) -> Result<Vec<PathBuf>, Box<dyn Error>> {
    std::fs::create_dir_all(dir)?;
    let faces: Vec<Vec<u8>> = (0..6).map(|f| sky::render_face(f, SKY_SIZE)).collect();
    let mut written = Vec::new();
    for (name, pixels) in sky::FACES.iter().zip(&faces) {
        let path = dir.join(format!("{name}.png"));
        write_rgb8(&path, SKY_SIZE, pixels)?;
        written.push(path);
    }
    if let Some(p) = preview {
        preview::write_cross(&p.join("skybox_cross.png"), &faces, SKY_SIZE)?;
    }
    Ok(written)
}

/// Parses `--preview DIR`, the only argument.
fn preview_dir() -> Result<Option<PathBuf>, Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    match (args.next().as_deref(), args.next(), args.next()) {
        (None, ..) => Ok(None),
        (Some("--preview"), Some(dir), None) => Ok(Some(PathBuf::from(dir))),
        _ => Err("usage: gen_assets [--preview DIR]".into()),
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let preview = preview_dir()?;
    if let Some(p) = &preview {
        std::fs::create_dir_all(p)?;
    }
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let mut written = Vec::new();
    for m in &MATERIALS {
        written.extend(write_material(
            &assets.join("textures").join(m.name),
            m,
            preview.as_deref(),
        )?);
    }
    written.extend(write_skybox(&assets.join("skybox"), preview.as_deref())?);

    let mut total = 0;
    for path in &written {
        let bytes = std::fs::metadata(path)?.len();
        total += bytes;
        let shown = path.strip_prefix(&assets).unwrap_or(path);
        println!("{bytes:>9}  assets/{}", shown.display());
    }
    println!(
        "{total:>9}  total ({:.2} MB of the {:.0} MB budget)",
        total as f64 / 1e6,
        BUDGET as f64 / 1e6
    );
    if total > BUDGET {
        return Err(
            format!("generated assets take {total} bytes, over the {BUDGET}-byte budget").into(),
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mean absolute height step between column `x` and the next (wrapping) one.
    fn column_step(h: &maps::Grey, x: i64) -> f32 {
        let n = h.size as i64;
        (0..n)
            .map(|y| (h.at(x, y) - h.at(x + 1, y)).abs())
            .sum::<f32>()
            / n as f32
    }

    /// Mean absolute height step between row `y` and the next (wrapping) one.
    fn row_step(h: &maps::Grey, y: i64) -> f32 {
        let n = h.size as i64;
        (0..n)
            .map(|x| (h.at(x, y) - h.at(x, y + 1)).abs())
            .sum::<f32>()
            / n as f32
    }

    #[test]
    fn materials_tile_seamlessly() {
        for m in &MATERIALS {
            let h = sample(SIZE, 1, m.texel).height;
            let last = SIZE as i64 - 1;
            let typical_col = (0..last).map(|x| column_step(&h, x)).sum::<f32>() / last as f32;
            let typical_row = (0..last).map(|y| row_step(&h, y)).sum::<f32>() / last as f32;
            // A seam would be a step far above what neighbouring columns show anywhere.
            assert!(
                column_step(&h, last) < 2.0 * typical_col,
                "{}: the last column must continue into the first",
                m.name
            );
            assert!(
                row_step(&h, last) < 2.0 * typical_row,
                "{}: the last row must continue into the first",
                m.name
            );
        }
    }
}
