//! The noise cache: generated volumes kept on disk so a second start loads them.
//!
//! A file holds a magic tag, the parameters it was made from, the volume sizes and an
//! FNV-1a checksum of the texels. Anything that does not match — another version,
//! other parameters, a short or flipped byte — is reported and regenerated, never
//! trusted.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::noise::{CloudNoise, NoiseParams, Volume, generate};

/// Bumped whenever the generator's output changes, so old caches are regenerated.
const MAGIC: &[u8; 8] = b"VIDDANZ2";

/// How the noise was obtained, for reports.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct NoiseLoad {
    /// "cache", "generated" or "generated (cache …)" with the reason.
    pub source: String,
    /// Wall time, ms.
    pub ms: f64,
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn header(params: &NoiseParams, checksum: u64) -> Vec<u8> {
    let mut h = MAGIC.to_vec();
    for v in [params.seed, params.base_size, params.detail_size] {
        h.extend_from_slice(&v.to_le_bytes());
    }
    h.extend_from_slice(&checksum.to_le_bytes());
    h
}

/// The file name for `params`: different parameters never share a file.
pub fn file_name(params: &NoiseParams) -> String {
    format!(
        "clouds-{:08x}-{}-{}.noise",
        params.seed, params.base_size, params.detail_size
    )
}

/// Serialises the volumes with their header.
pub fn encode(noise: &CloudNoise) -> Vec<u8> {
    let mut body = noise.base.texels.clone();
    body.extend_from_slice(&noise.detail.texels);
    let mut out = header(&noise.params, fnv1a(&body));
    out.extend_from_slice(&body);
    out
}

/// Reads volumes made from `params` back, or says why the bytes cannot be trusted.
pub fn decode(bytes: &[u8], params: &NoiseParams) -> Result<CloudNoise, String> {
    let head = header(params, 0).len();
    if bytes.len() < head || &bytes[..8] != MAGIC {
        return Err("not a vidda noise file (or an older version)".into());
    }
    if bytes[8..head - 8] != header(params, 0)[8..head - 8] {
        return Err("made from other parameters".into());
    }
    let voxels = |n: u32| (n as usize).pow(3) * 4;
    let (base_len, detail_len) = (voxels(params.base_size), voxels(params.detail_size));
    let body = &bytes[head..];
    if body.len() != base_len + detail_len {
        return Err(format!(
            "{} bytes of texels, expected {}",
            body.len(),
            base_len + detail_len
        ));
    }
    let stored = u64::from_le_bytes(
        bytes[head - 8..head]
            .try_into()
            .map_err(|_| "short header")?,
    );
    if fnv1a(body) != stored {
        return Err("checksum mismatch (corrupt)".into());
    }
    Ok(CloudNoise {
        params: *params,
        base: Volume {
            size: params.base_size,
            texels: body[..base_len].to_vec(),
        },
        detail: Volume {
            size: params.detail_size,
            texels: body[base_len..].to_vec(),
        },
    })
}

/// Where the noise is cached: `$VIDDA_CACHE`, else the platform's cache folder
/// (`~/.cache/vidda`, `~/Library/Caches/vidda`, `%LOCALAPPDATA%\vidda`).
pub fn cache_dir(env: impl Fn(&str) -> Option<String>) -> Option<PathBuf> {
    if let Some(dir) = env("VIDDA_CACHE").filter(|v| !v.is_empty()) {
        return Some(PathBuf::from(dir));
    }
    crate::config::platform_folder(crate::config::Folder::Cache, env)
}

/// Loads the noise for `params` from `dir` if a valid file is there; otherwise
/// generates it and (with a `dir`) writes the file for next time.
pub fn load_or_generate(params: NoiseParams, dir: Option<&Path>) -> (CloudNoise, NoiseLoad) {
    let start = Instant::now();
    let ms = |start: Instant| start.elapsed().as_secs_f64() * 1e3;
    let Some(dir) = dir else {
        let noise = generate(params);
        return (
            noise,
            NoiseLoad {
                source: "generated".into(),
                ms: ms(start),
            },
        );
    };
    let path = dir.join(file_name(&params));
    let why = match std::fs::read(&path) {
        Ok(bytes) => match decode(&bytes, &params) {
            Ok(noise) => {
                return (
                    noise,
                    NoiseLoad {
                        source: "cache".into(),
                        ms: ms(start),
                    },
                );
            }
            Err(e) => {
                log::warn!("cloud noise cache {}: {e}; regenerating", path.display());
                e
            }
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => "none yet".to_string(),
        Err(e) => format!("unreadable: {e}"),
    };
    let noise = generate(params);
    let saved = std::fs::create_dir_all(dir)
        .map_err(|e| e.to_string())
        .and_then(|_| crate::fs::write_atomically(&path, &encode(&noise)));
    if let Err(e) = saved {
        log::warn!("cannot cache the cloud noise in {}: {e}", dir.display());
    }
    let source = format!("generated (cache: {why})");
    (
        noise,
        NoiseLoad {
            source,
            ms: ms(start),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> NoiseParams {
        NoiseParams {
            seed: 3,
            base_size: 16,
            detail_size: 8,
        }
    }

    #[test]
    fn a_second_start_loads_the_cache() {
        let dir = tempfile::tempdir().unwrap();
        let (made, first) = load_or_generate(small(), Some(dir.path()));
        assert!(first.source.starts_with("generated"), "{first:?}");
        let (loaded, second) = load_or_generate(small(), Some(dir.path()));
        assert_eq!(second.source, "cache");
        assert_eq!(loaded, made);
    }

    #[test]
    fn corrupt_short_and_stale_files_are_detected_and_regenerated() {
        let noise = generate(small());
        let good = encode(&noise);
        let mut flipped = good.clone();
        let last = flipped.len() - 1;
        flipped[last] ^= 1;
        assert!(decode(&flipped, &small()).unwrap_err().contains("checksum"));
        assert!(
            decode(&good[..good.len() - 4], &small())
                .unwrap_err()
                .contains("bytes")
        );
        assert!(decode(b"PNG....", &small()).is_err());
        let other = NoiseParams { seed: 4, ..small() };
        assert!(decode(&good, &other).unwrap_err().contains("parameters"));
        assert_eq!(decode(&good, &small()).as_ref(), Ok(&noise));

        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(file_name(&small())), &flipped).unwrap();
        let (regenerated, load) = load_or_generate(small(), Some(dir.path()));
        assert!(load.source.contains("checksum"), "{load:?}");
        assert_eq!(regenerated, noise);
        let (_, again) = load_or_generate(small(), Some(dir.path()));
        assert_eq!(again.source, "cache", "the bad file was replaced");
    }

    #[test]
    fn the_cache_folder_follows_vidda_cache_then_the_platform() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |key: &str| {
                pairs
                    .iter()
                    .find(|(k, _)| *k == key)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert_eq!(
            cache_dir(env(&[("VIDDA_CACHE", "/c")])),
            Some(PathBuf::from("/c"))
        );
        if cfg!(target_os = "linux") {
            assert_eq!(
                cache_dir(env(&[("HOME", "/h")])),
                Some(PathBuf::from("/h/.cache/vidda"))
            );
        }
    }
}
