//! Writing a person's files: the one place that replaces a file on disk.
//!
//! Settings, `--state-file`, the cloud noise cache, `vidda render --out` and the
//! benchmark reports all go through [`write_atomically`], so a reader (another game,
//! an editor, a crash) sees either the old file or the new one, never a torn or empty
//! one.

use std::io::Write;
use std::path::{Path, PathBuf};

/// How many symbolic links [`write_atomically`] follows before it gives up (Linux's
/// own limit for path lookups).
const MAX_LINKS: usize = 40;

/// Writes `bytes` to `path` so a reader never sees a half-written file.
///
/// A regular file (or a new one) is written to a uniquely named temporary file in the
/// same folder, synced, renamed over it, and the folder synced: two writers at once
/// each rename a whole file and neither fails because the other renamed first. An
/// existing file keeps its permissions; a new one gets the usual ones (0666 less the
/// umask).
///
/// Anything else is never renamed over: a device, pipe or socket (the null device,
/// `/dev/stdout`) is written in place, since a rename would replace the node itself (as
/// root, a rename onto the null device turns it into a PNG); a folder is an error; a
/// symbolic link keeps pointing where it did and its target gets the bytes, even a
/// target that does not exist yet.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let target = follow_links(path)?;
    let cannot = |e: std::io::Error| format!("cannot write {}: {e}", target.display());
    match std::fs::metadata(&target) {
        Ok(meta) if meta.is_dir() => Err(format!(
            "cannot write {}: it is a folder, not a file",
            target.display()
        )),
        Ok(meta) if !meta.is_file() => std::fs::OpenOptions::new()
            .write(true)
            .open(&target)
            .and_then(|mut file| file.write_all(bytes))
            .map_err(cannot),
        Ok(meta) => replace(&target, bytes, Some(meta.permissions())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => replace(&target, bytes, None),
        Err(e) => Err(cannot(e)),
    }
}

/// Creates `path` as a new, empty file, so that no other writer picks the same name;
/// `Ok(false)` when it exists already. Its bytes come later, through
/// [`write_atomically`].
pub fn reserve_new(path: &Path) -> Result<bool, String> {
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
    {
        Ok(_) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
        Err(e) => Err(format!("cannot create {}: {e}", path.display())),
    }
}

/// The path `path`'s chain of symbolic links ends at (`path` itself when it is none).
fn follow_links(path: &Path) -> Result<PathBuf, String> {
    let mut current = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&current) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let target = std::fs::read_link(&current)
                    .map_err(|e| format!("cannot read the link {}: {e}", current.display()))?;
                // A relative target is relative to the link's folder.
                current = match current.parent() {
                    Some(dir) => dir.join(target),
                    None => target,
                };
            }
            _ => return Ok(current),
        }
    }
    Err(format!(
        "cannot write {}: more than {MAX_LINKS} symbolic links",
        path.display()
    ))
}

/// Writes a temporary file beside `path`, syncs it, renames it to `path` and syncs the
/// folder. `permissions`: those of the file replaced, kept on the new one.
fn replace(
    path: &Path,
    bytes: &[u8],
    permissions: Option<std::fs::Permissions>,
) -> Result<(), String> {
    let name = path
        .file_name()
        .ok_or_else(|| format!("{} is not a file path", path.display()))?;
    let dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    let mut prefix = std::ffi::OsString::from(".");
    prefix.push(name);
    prefix.push(".");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    if permissions.is_none() {
        use std::os::unix::fs::PermissionsExt;
        // tempfile's own default is 0600; a new file of ours is an ordinary file.
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let in_dir = |e: std::io::Error| format!("cannot write in {}: {e}", dir.display());
    let mut tmp = builder.tempfile_in(dir).map_err(in_dir)?;
    if let Some(permissions) = permissions {
        tmp.as_file().set_permissions(permissions).map_err(in_dir)?;
    }
    tmp.write_all(bytes).map_err(in_dir)?;
    // On disk before the rename, so a crash never leaves the new name on empty data.
    tmp.as_file().sync_all().map_err(in_dir)?;
    // On failure the temporary file is removed when `e.file` drops.
    tmp.persist(path)
        .map_err(|e| format!("cannot write {}: {}", path.display(), e.error))?;
    sync_folder(dir);
    Ok(())
}

/// Makes the rename itself durable. Some file systems cannot sync a folder; the file is
/// written either way, so that is not an error.
fn sync_folder(dir: &Path) {
    #[cfg(unix)]
    if let Err(e) = std::fs::File::open(dir).and_then(|d| d.sync_all()) {
        log::debug!("cannot sync the folder {}: {e}", dir.display());
    }
    #[cfg(not(unix))]
    let _ = dir;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> usize {
        std::fs::read_dir(dir).unwrap().count()
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.bin");
        write_atomically(&path, b"one").unwrap();
        write_atomically(&path, b"two").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        assert_eq!(entries(dir.path()), 1, "no temp file left");
    }

    #[test]
    #[cfg(unix)]
    fn a_pipe_is_written_in_place_never_renamed_over() {
        use std::os::unix::fs::FileTypeExt;
        // A FIFO stands in for the null device: not a regular file, and a test may make one.
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        assert!(made.is_ok_and(|s| s.success()), "mkfifo");
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        write_atomically(&fifo, b"png bytes").expect("writes into the pipe");
        assert_eq!(reader.join().unwrap(), b"png bytes");
        let kind = std::fs::symlink_metadata(&fifo).unwrap().file_type();
        assert!(kind.is_fifo(), "still a pipe, not replaced by a file");
        assert_eq!(entries(dir.path()), 1);
    }

    #[test]
    #[cfg(unix)]
    fn a_symlink_keeps_pointing_at_its_target() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.png");
        let link = dir.path().join("link.png");
        std::fs::write(&real, b"old").unwrap();
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomically(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
    }

    #[test]
    #[cfg(unix)]
    fn a_relative_link_to_a_file_not_yet_made_creates_the_target() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("real")).unwrap();
        let link = dir.path().join("settings.conf");
        std::os::unix::fs::symlink("real/settings.conf", &link).unwrap();
        write_atomically(&link, b"exposure = 2\n").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
        let target = dir.path().join("real/settings.conf");
        assert_eq!(std::fs::read(target).unwrap(), b"exposure = 2\n");
    }

    #[test]
    #[cfg(unix)]
    fn the_mode_of_the_file_replaced_is_kept() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("private.conf");
        std::fs::write(&path, b"old").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
        write_atomically(&path, b"new").unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600, "a private file stays private");
        let shared = dir.path().join("shared.conf");
        std::fs::write(&shared, b"old").unwrap();
        std::fs::set_permissions(&shared, std::fs::Permissions::from_mode(0o664)).unwrap();
        write_atomically(&shared, b"new").unwrap();
        let mode = std::fs::metadata(&shared).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o664, "a group-writable file stays so");
        let fresh = dir.path().join("fresh.conf");
        write_atomically(&fresh, b"new").unwrap();
        let mode = std::fs::metadata(&fresh).unwrap().permissions().mode() & 0o777;
        assert_ne!(
            mode & 0o044,
            0,
            "a new file is not tempfile's 0600: {mode:o}"
        );
    }

    #[test]
    fn a_folder_is_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let err = write_atomically(dir.path(), b"x").unwrap_err();
        assert!(err.contains("folder"), "{err}");
        assert!(dir.path().is_dir());
    }

    #[test]
    fn writers_at_once_never_leave_a_torn_file_and_never_fail() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("shared.bin");
        // Sizes differ, so a torn or short file shows as a wrong length or mixed bytes.
        let contents: Vec<Vec<u8>> = (0..3u8)
            .map(|i| vec![b'a' + i; 1000 + 7919 * usize::from(i)])
            .collect();
        write_atomically(&path, &contents[0]).unwrap();
        let stop = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|scope| {
            let writers: Vec<_> = contents
                .iter()
                .map(|bytes| {
                    let path = &path;
                    scope.spawn(move || {
                        for _ in 0..200 {
                            write_atomically(path, bytes)?;
                        }
                        Ok::<(), String>(())
                    })
                })
                .collect();
            let reader = scope.spawn(|| {
                let mut reads = 0;
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    let read = std::fs::read(&path).unwrap();
                    assert!(
                        contents.contains(&read),
                        "a torn read: {} bytes",
                        read.len()
                    );
                    reads += 1;
                }
                reads
            });
            for writer in writers {
                writer.join().unwrap().expect("no writer fails");
            }
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
            assert!(reader.join().unwrap() > 0);
        });
        assert_eq!(entries(dir.path()), 1, "no temp file left");
    }
}
