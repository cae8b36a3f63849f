//! Work the render thread must not wait for: decoding textures and building meshes run
//! on a few worker threads, and their results are picked up when they are ready.
//!
//! The window's frame only ever polls ([`Pending::ready`]), so a slow decode shows the
//! stand-in for a frame or two instead of stalling the frame. Offscreen renders need every
//! frame to be the same on every run, so they wait ([`Pending::wait_all`]); that is the
//! one place anything here blocks.

use std::collections::HashSet;
use std::hash::Hash;
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Mutex};

type Job = Box<dyn FnOnce() + Send>;

/// A handle to a small pool of worker threads; clones share the pool. The threads end
/// when the last handle is dropped and the jobs already given have run.
#[derive(Clone)]
pub struct Workers {
    jobs: Sender<Job>,
}

impl Workers {
    /// Starts `count` (at least 1) worker threads named `name`.
    pub fn new(count: usize, name: &str) -> Self {
        let (jobs, queue) = mpsc::channel::<Job>();
        let queue = Arc::new(Mutex::new(queue));
        for i in 0..count.max(1) {
            let queue = Arc::clone(&queue);
            let started = std::thread::Builder::new()
                .name(format!("{name} {i}"))
                .spawn(move || work(&queue));
            if let Err(e) = started {
                // Fewer threads only make loading slower; with none, every job's
                // reply says so (its sender is dropped unrun, see `Reply`).
                log::warn!("cannot start a {name} thread: {e}");
            }
        }
        Self { jobs }
    }

    /// Threads for loading assets: the cores there are, at most 4.
    pub fn for_assets() -> Self {
        let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
        Self::new(cores.min(4), "vidda loader")
    }

    fn run(&self, job: Job) {
        // A send fails only when no thread is left to receive: the job is dropped
        // unrun, and its reply reports that.
        let _ = self.jobs.send(job);
    }
}

/// A worker's loop: one job at a time until every [`Workers`] handle is gone.
fn work(queue: &Mutex<Receiver<Job>>) {
    loop {
        // The lock is held only while taking a job; a poisoned lock still holds the queue.
        let job = match queue.lock() {
            Ok(queue) => queue.recv(),
            Err(poisoned) => poisoned.into_inner().recv(),
        };
        let Ok(job) = job else { return };
        // Jobs catch their own panics (see `Pending::submit`); this keeps the thread
        // alive should one slip through.
        let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job));
    }
}

/// What a job sends back: its key and its value, or why there is none.
pub type Done<K, T> = (K, Result<T, String>);

/// Sends a job's result exactly once: when the job finishes, or, if it is dropped
/// without finishing (its thread gone, the pool closed), an error for its key. So
/// every submitted key gets its own answer and [`Pending::wait_all`] cannot hang.
struct Reply<K, T> {
    key: Option<K>,
    to: Sender<Done<K, T>>,
}

impl<K, T> Reply<K, T> {
    fn send(mut self, result: Result<T, String>) {
        if let Some(key) = self.key.take() {
            let _ = self.to.send((key, result));
        }
    }
}

impl<K, T> Drop for Reply<K, T> {
    fn drop(&mut self) {
        if let Some(key) = self.key.take() {
            let why = "the loading thread stopped before it finished".to_string();
            let _ = self.to.send((key, Err(why)));
        }
    }
}

/// Jobs of one kind in flight, keyed by what they make; each key has at most one.
pub struct Pending<K, T> {
    to: Sender<Done<K, T>>,
    from: Receiver<Done<K, T>>,
    waiting: HashSet<K>,
}

impl<K, T> Default for Pending<K, T> {
    fn default() -> Self {
        let (to, from) = mpsc::channel();
        Self {
            to,
            from,
            waiting: HashSet::new(),
        }
    }
}

impl<K, T> Pending<K, T>
where
    K: Clone + Eq + Hash + Send + 'static,
    T: Send + 'static,
{
    /// Runs `make` for `key` on `workers`, unless `key` is already in flight. A panic
    /// in `make` becomes that key's error, named by `what`.
    pub fn submit(
        &mut self,
        workers: &Workers,
        key: K,
        what: String,
        make: impl FnOnce() -> T + Send + 'static,
    ) {
        if !self.waiting.insert(key.clone()) {
            return;
        }
        let reply = Reply {
            key: Some(key),
            to: self.to.clone(),
        };
        workers.run(Box::new(move || {
            let made = std::panic::catch_unwind(std::panic::AssertUnwindSafe(make));
            reply.send(
                made.map_err(|panic| {
                    format!("{what}: making it panicked ({})", panic_text(&*panic))
                }),
            );
        }));
    }

    /// Whether `key` is in flight.
    pub fn is_waiting(&self, key: &K) -> bool {
        self.waiting.contains(key)
    }

    /// How many keys are in flight.
    pub fn len(&self) -> usize {
        self.waiting.len()
    }

    /// Whether nothing is in flight.
    pub fn is_empty(&self) -> bool {
        self.waiting.is_empty()
    }

    /// The results that have arrived, without waiting.
    pub fn ready(&mut self) -> Vec<Done<K, T>> {
        let arrived: Vec<_> = self.from.try_iter().collect();
        for (key, _) in &arrived {
            self.waiting.remove(key);
        }
        arrived
    }

    /// Every result still to come: blocks until each key in flight has answered.
    pub fn wait_all(&mut self) -> Vec<Done<K, T>> {
        let mut arrived = self.ready();
        while !self.waiting.is_empty() {
            // `self.to` keeps the channel open, and every job answers (see `Reply`).
            let Ok(done) = self.from.recv() else { break };
            self.waiting.remove(&done.0);
            arrived.push(done);
        }
        arrived
    }
}

/// The message of a caught panic, when it has one.
fn panic_text(panic: &(dyn std::any::Any + Send)) -> &str {
    panic
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| panic.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("no message")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panicking_decode_fails_its_own_slot_only() {
        // Moved here from render/materials.rs with the decoding threads. "b" panics:
        // once its whole thread's results vanished and the zip gave "a" and "b" the
        // textures of "d" and "e"; each key must get its own answer.
        let workers = Workers::new(2, "test");
        let mut pending = Pending::default();
        for name in ["a", "b", "c", "d", "e"] {
            pending.submit(&workers, name, name.to_string(), move || {
                assert_ne!(name, "b", "a decoder bug");
                name.to_uppercase()
            });
        }
        let mut results = pending.wait_all();
        results.sort_by_key(|(key, _)| *key);
        assert_eq!(results.len(), 5, "one result per key");
        assert_eq!(results[0], ("a", Ok("A".to_string())));
        let err = results[1].1.clone().unwrap_err();
        assert!(err.contains("b:") && err.contains("a decoder bug"), "{err}");
        let rest: Vec<_> = results[2..].iter().map(|(_, r)| r.clone()).collect();
        assert_eq!(rest, [Ok("C".into()), Ok("D".into()), Ok("E".into())]);
        assert!(pending.is_empty() && pending.wait_all().is_empty());
    }

    #[test]
    fn ready_never_blocks_and_a_key_runs_once_at_a_time() {
        let workers = Workers::new(1, "test");
        let (release, gate) = mpsc::channel::<()>();
        let mut pending = Pending::default();
        pending.submit(&workers, 1, "slow".into(), move || gate.recv().is_ok());
        pending.submit(&workers, 1, "again".into(), || {
            unreachable!("in flight already")
        });
        assert!(pending.ready().is_empty(), "the job waits for the gate");
        assert!(pending.is_waiting(&1) && pending.len() == 1);
        release.send(()).expect("the job holds the gate");
        assert_eq!(pending.wait_all(), [(1, Ok(true))]);
        assert!(!pending.is_waiting(&1));
    }

    #[test]
    fn a_job_that_never_runs_still_answers() {
        // No thread to run it: the dropped job's reply is that key's error.
        let (jobs, queue) = mpsc::channel::<Job>();
        drop(queue);
        let workers = Workers { jobs };
        let mut pending = Pending::<u8, u8>::default();
        pending.submit(&workers, 7, "lost".into(), || 1);
        let results = pending.wait_all();
        assert_eq!(results.len(), 1);
        assert!(results[0].1.as_ref().is_err_and(|e| e.contains("stopped")));
    }
}
