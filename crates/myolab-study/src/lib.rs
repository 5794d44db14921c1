//! # myolab-study
//!
//! Runs the many simulations of a study, each a [`Task`], with three guarantees:
//!
//! - **Deterministic**: a task's random seed is [`task_seed`]`(base_seed, key)`, a fixed
//!   function of the study seed and the task's identity. Results are returned in task
//!   order, so they are bit-identical for 1 or N threads and any scheduling.
//! - **Resumable**: each finished task is stored as `<store>/<digest>.json`, written
//!   atomically, where the digest covers the task's key, its input fingerprint and the seed.
//!   A rerun loads what is stored and runs only the rest. A task whose inputs changed gets a
//!   new digest and runs again. An interrupted run (cancelled, or killed) loses at most the
//!   tasks in flight.
//! - **Visible**: a progress bar on stderr when it is a terminal, nothing otherwise.

pub mod bluemel;
pub mod perreault;

use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use thiserror::Error;

/// One unit of a study.
pub trait Task: Sync {
    type Output: Serialize + DeserializeOwned + Send;
    /// Stable identity within the study (`"config=a/muscle=E/condition=iso40"`).
    fn key(&self) -> String;
    /// Everything the result depends on besides the seed, serialised (parameters, inputs,
    /// model version), so that changed inputs are not mistaken for finished work.
    fn fingerprint(&self) -> String;
    /// Run with the task's own seed.
    fn run(&self, seed: u64) -> Result<Self::Output, String>;
}

#[derive(Debug, Error)]
pub enum StudyError {
    #[error("task `{key}` failed: {message}")]
    Task { key: String, message: String },
    #[error("interrupted after {done} of {total} tasks; run again to resume")]
    Interrupted { done: usize, total: usize },
    #[error("two tasks share the key `{0}`")]
    DuplicateKey(String),
    #[error(transparent)]
    Io(#[from] myolab_io::IoError),
    #[error("{path}: stored result unreadable: {message}")]
    Store { path: PathBuf, message: String },
}

/// 64-bit FNV-1a of `bytes` (a fixed, documented hash: std's hasher may change between
/// Rust versions, which would silently change every seed).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// SplitMix64 finaliser: spreads nearby inputs over the whole range.
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of the task `key` in a study seeded with `base_seed`.
pub fn task_seed(base_seed: u64, key: &str) -> u64 {
    splitmix(base_seed ^ fnv1a(key.as_bytes()))
}

#[derive(Serialize, Deserialize)]
struct Stored<O> {
    key: String,
    fingerprint: String,
    seed: u64,
    output: O,
}

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RunStats {
    pub total: usize,
    pub loaded: usize,
    pub ran: usize,
}

/// Runs tasks; see the crate documentation.
#[derive(Debug, Clone)]
pub struct Runner {
    pub store: PathBuf,
    pub base_seed: u64,
    pub threads: usize,
    /// Set to stop scheduling new tasks (tasks in flight finish and are stored).
    pub cancel: Arc<AtomicBool>,
    pub progress: bool,
}

impl Runner {
    pub fn new(store: impl Into<PathBuf>, base_seed: u64) -> Self {
        Self {
            store: store.into(),
            base_seed,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            cancel: Arc::new(AtomicBool::new(false)),
            progress: true,
        }
    }

    fn path_of(&self, key: &str, fingerprint: &str, seed: u64) -> PathBuf {
        let digest = fnv1a(format!("{key}\u{0}{fingerprint}\u{0}{seed}").as_bytes());
        self.store.join(format!("{digest:016x}.json"))
    }

    fn load<O: DeserializeOwned>(
        path: &Path,
        key: &str,
        fingerprint: &str,
        seed: u64,
    ) -> Result<Option<O>, StudyError> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => {
                return Err(StudyError::Store {
                    path: path.into(),
                    message: e.to_string(),
                })
            }
        };
        let stored: Stored<O> = serde_json::from_str(&text).map_err(|e| StudyError::Store {
            path: path.into(),
            message: e.to_string(),
        })?;
        // a digest collision or a hand-edited file must not pass for this task
        Ok(
            (stored.key == key && stored.fingerprint == fingerprint && stored.seed == seed)
                .then_some(stored.output),
        )
    }

    /// Run every task not already stored; results in task order.
    pub fn run<T: Task>(&self, tasks: &[T]) -> Result<(Vec<T::Output>, RunStats), StudyError> {
        std::fs::create_dir_all(&self.store).map_err(|e| StudyError::Store {
            path: self.store.clone(),
            message: e.to_string(),
        })?;
        let mut seen = std::collections::HashSet::new();
        let ids: Vec<(String, String, u64)> = tasks
            .iter()
            .map(|t| {
                let key = t.key();
                let seed = task_seed(self.base_seed, &key);
                (key, t.fingerprint(), seed)
            })
            .collect();
        for (k, _, _) in &ids {
            if !seen.insert(k.clone()) {
                return Err(StudyError::DuplicateKey(k.clone()));
            }
        }
        let mut results: Vec<Option<T::Output>> = Vec::with_capacity(tasks.len());
        let mut todo = Vec::new();
        for (i, (k, f, s)) in ids.iter().enumerate() {
            let out = Self::load(&self.path_of(k, f, *s), k, f, *s)?;
            if out.is_none() {
                todo.push(i);
            }
            results.push(out);
        }
        let loaded = tasks.len() - todo.len();
        let bar = if self.progress {
            indicatif::ProgressBar::new(tasks.len() as u64)
        } else {
            indicatif::ProgressBar::hidden()
        };
        bar.set_position(loaded as u64);
        let next = AtomicUsize::new(0);
        let slots: Vec<Mutex<Option<T::Output>>> =
            (0..tasks.len()).map(|_| Mutex::new(None)).collect();
        let failure: Mutex<Option<StudyError>> = Mutex::new(None);
        let ran = AtomicUsize::new(0);
        std::thread::scope(|scope| {
            for _ in 0..self.threads.max(1).min(todo.len().max(1)) {
                scope.spawn(|| loop {
                    if self.cancel.load(Ordering::SeqCst)
                        || failure.lock().expect("not poisoned").is_some()
                    {
                        return;
                    }
                    let j = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&i) = todo.get(j) else { return };
                    let (k, f, s) = &ids[i];
                    let outcome = tasks[i]
                        .run(*s)
                        .map_err(|message| StudyError::Task {
                            key: k.clone(),
                            message,
                        })
                        .and_then(|out| {
                            let stored = Stored {
                                key: k.clone(),
                                fingerprint: f.clone(),
                                seed: *s,
                                output: out,
                            };
                            let text = serde_json::to_string(&stored).expect("outputs serialise");
                            myolab_io::atomic::write_string_atomic(&self.path_of(k, f, *s), &text)?;
                            Ok(stored.output)
                        });
                    match outcome {
                        Ok(out) => {
                            *slots[i].lock().expect("not poisoned") = Some(out);
                            ran.fetch_add(1, Ordering::SeqCst);
                            bar.inc(1);
                        }
                        Err(e) => {
                            failure.lock().expect("not poisoned").get_or_insert(e);
                            return;
                        }
                    }
                });
            }
        });
        bar.finish_and_clear();
        if let Some(e) = failure.into_inner().expect("not poisoned") {
            return Err(e);
        }
        for (i, slot) in slots.into_iter().enumerate() {
            if let Some(out) = slot.into_inner().expect("not poisoned") {
                results[i] = Some(out);
            }
        }
        let done = results.iter().filter(|r| r.is_some()).count();
        if done < tasks.len() {
            return Err(StudyError::Interrupted {
                done,
                total: tasks.len(),
            });
        }
        let stats = RunStats {
            total: tasks.len(),
            loaded,
            ran: ran.into_inner(),
        };
        Ok((
            results
                .into_iter()
                .map(|r| r.expect("all present"))
                .collect(),
            stats,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_fixed_and_distinct() {
        // pinned values: a change here changes every study's results
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
        let a = task_seed(1, "muscle=A");
        assert_eq!(a, task_seed(1, "muscle=A"));
        assert_ne!(a, task_seed(1, "muscle=B"));
        assert_ne!(a, task_seed(2, "muscle=A"));
    }
}
