//! Watching files for live reload by polling their modification times from a thread:
//! a dozen files every 250 ms costs nothing measurable and needs no dependency.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, SystemTime};

/// What a file looks like from outside; a change in either means it was written.
type Stamp = Option<(Option<SystemTime>, u64)>;

fn stamp(path: &std::path::Path) -> Stamp {
    let meta = std::fs::metadata(path).ok()?;
    Some((meta.modified().ok(), meta.len()))
}

/// Reports files that were written, created or removed since the watcher started.
pub struct FileWatcher {
    changes: Receiver<PathBuf>,
}

impl FileWatcher {
    /// Looks at the files `list` names every `every` (asking `list` again each time,
    /// so files that appear in a folder are seen). The thread ends with the watcher.
    pub fn spawn(every: Duration, list: impl Fn() -> Vec<PathBuf> + Send + 'static) -> Self {
        let (tx, changes) = channel();
        let spawned = std::thread::Builder::new()
            .name("file watcher".into())
            .spawn(move || {
                let mut seen: HashMap<PathBuf, Stamp> =
                    list().into_iter().map(|p| (p.clone(), stamp(&p))).collect();
                loop {
                    std::thread::sleep(every);
                    for path in list() {
                        let now = stamp(&path);
                        if seen.insert(path.clone(), now) != Some(now) && tx.send(path).is_err() {
                            return; // the watcher is gone
                        }
                    }
                }
            });
        if let Err(e) = spawned {
            log::warn!("cannot start the file watcher ({e}); live reload is off");
        }
        Self { changes }
    }

    /// The files changed since the last call, each once, in the order first seen.
    pub fn changed(&self) -> Vec<PathBuf> {
        let mut paths: Vec<PathBuf> = Vec::new();
        for path in self.changes.try_iter() {
            if !paths.contains(&path) {
                paths.push(path);
            }
        }
        paths
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    fn wait_for(watcher: &FileWatcher) -> Vec<PathBuf> {
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(5) {
            let changed = watcher.changed();
            if !changed.is_empty() {
                return changed;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        Vec::new()
    }

    #[test]
    fn a_written_or_new_file_is_reported_once_and_an_untouched_one_never() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.wgsl"), dir.path().join("b.wgsl"));
        std::fs::write(&a, "one").unwrap();
        std::fs::write(&b, "two").unwrap();
        let folder = dir.path().to_path_buf();
        let watcher = FileWatcher::spawn(Duration::from_millis(20), move || {
            let mut files: Vec<PathBuf> = std::fs::read_dir(&folder)
                .map(|d| d.flatten().map(|e| e.path()).collect())
                .unwrap_or_default();
            files.sort();
            files
        });
        std::thread::sleep(Duration::from_millis(60));
        assert!(watcher.changed().is_empty(), "nothing was written yet");
        std::fs::write(&a, "one, longer").unwrap();
        assert_eq!(wait_for(&watcher), std::slice::from_ref(&a));
        let c = dir.path().join("c.wgsl");
        std::fs::write(&c, "new").unwrap();
        assert_eq!(wait_for(&watcher), [c]);
        std::thread::sleep(Duration::from_millis(60));
        assert!(watcher.changed().is_empty(), "b was never touched");
    }
}
