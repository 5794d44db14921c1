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
//!   tasks in flight; the temporaries of a killed run are removed by the next.
//! - **Checked**: each stored result carries a checksum of its output. An entry that was
//!   edited, truncated or otherwise does not verify is recomputed, with a warning
//!   ([`RunStats::warnings`]), never used and never a reason to abort.
//! - **Owned**: a study's folder records what made it ([`StudyFolder`]): another study or
//!   configuration is refused, and a lock file refuses a second run on the same folder.
//! - **Visible**: a progress bar on stderr when it is a terminal, nothing otherwise; and
//!   an observer told of each finished task (Python's progress).
//! - **Placeable**: pending tasks run on the runner's threads, or on a [`Remote`] executor
//!   (Python's Ray executor): a worker there rebuilds each task from its [`Task::spec`] and
//!   the study's shared context ([`Runner::in_study`]) with [`run_specs`], and sends the
//!   output back as JSON; the driver checks and stores it exactly as a local result, so
//!   results, store and resumption are the same wherever a task ran, and no worker writes
//!   a file.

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
    /// What a worker elsewhere needs, besides the study's context, to rebuild this task
    /// (JSON, read by the study's `run_spec`); `None` when the task cannot leave the driver.
    fn spec(&self) -> Option<String> {
        None
    }
}

/// A batch of pending tasks handed to a [`Remote`] executor.
#[derive(Debug, Clone)]
pub struct Batch<'a> {
    /// The study whose [`run_specs`] rebuilds the tasks (`"bluemel"`, `"perreault"`).
    pub study: &'a str,
    /// The study's shared context (JSON): sent once, used by every task.
    pub context: &'a str,
    pub pending: Vec<Pending>,
}

/// One pending task: its key, seed and spec ([`Task::spec`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pending {
    pub key: String,
    pub seed: u64,
    pub spec: String,
}

/// Runs a batch of pending tasks elsewhere (for example as Ray tasks, from Python).
///
/// `execute` sends the batch to its workers, which call [`run_specs`]`(batch.study,
/// batch.context, specs)`, and calls `done(i, key, output_json)` as the result of
/// `batch.pending[i]` comes back, in any order. The driver verifies the key, decodes the
/// output and stores it before `done` returns, so that an executor stopped part-way (an
/// error, an interrupt) loses only the tasks in flight. An error from `done` must end the
/// execution and be returned.
pub trait Remote: Send + Sync {
    fn execute(
        &self,
        batch: &Batch,
        done: &mut dyn FnMut(usize, &str, &str) -> Result<(), StudyError>,
    ) -> Result<(), StudyError>;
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
    #[error("{path}: {message}")]
    Folder { path: PathBuf, message: String },
    /// A remote executor or worker failed, or sent back something that is not the result of
    /// the task asked for.
    #[error("remote execution of `{key}`: {message}")]
    Remote { key: String, message: String },
}

/// The worker's side of a [`Remote`] executor: rebuild each task of `study` from its spec
/// and the study's `context`, run it with the seed given, and return `(key, output JSON)` per
/// spec, in order.
pub fn run_specs(
    study: &str,
    context: &str,
    specs: &[(String, u64)],
) -> Result<Vec<(String, String)>, StudyError> {
    match study {
        "bluemel" => bluemel::run_specs(context, specs),
        "perreault" => perreault::run_specs(context, specs),
        other => Err(StudyError::Remote {
            key: other.to_string(),
            message: format!("unknown study `{other}` (known: bluemel, perreault)"),
        }),
    }
}

/// A study's context, decoded on a worker.
pub(crate) fn decode_context<C: DeserializeOwned>(context: &str) -> Result<C, StudyError> {
    serde_json::from_str(context).map_err(|e| StudyError::Remote {
        key: "context".into(),
        message: format!("unreadable study context: {e}"),
    })
}

/// A spec a worker cannot rebuild a task from.
pub(crate) fn bad_spec(spec: &str, message: impl std::fmt::Display) -> StudyError {
    StudyError::Remote {
        key: spec.to_string(),
        message: format!("bad task spec: {message}"),
    }
}

/// Run one rebuilt task on a worker: its key and its output's JSON.
pub(crate) fn run_rebuilt<T: Task>(task: &T, seed: u64) -> Result<(String, String), StudyError> {
    let key = task.key();
    let out = task.run(seed).map_err(|message| StudyError::Task {
        key: key.clone(),
        message,
    })?;
    let json = serde_json::to_string(&out).expect("outputs serialise");
    Ok((key, json))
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

/// A stored result: the task's identity, the checksum of the output's JSON text, and the
/// output itself, kept as its exact text so that the checksum can be verified.
#[derive(Serialize, Deserialize)]
struct Stored<'a> {
    key: String,
    fingerprint: String,
    seed: u64,
    checksum: String,
    #[serde(borrow)]
    output: &'a serde_json::value::RawValue,
}

/// The checksum of a stored output: FNV-1a of its JSON text, in hex. It guards against
/// accidental edits and truncation, not against a forger.
fn checksum(output_json: &str) -> String {
    format!("{:016x}", fnv1a(output_json.as_bytes()))
}

/// What a run did.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RunStats {
    pub total: usize,
    pub loaded: usize,
    pub ran: usize,
    /// Stored entries that did not verify and were recomputed, and stale temporaries
    /// removed.
    pub warnings: Vec<String>,
}

/// Runs tasks; see the crate documentation.
#[derive(Clone)]
pub struct Runner {
    pub store: PathBuf,
    pub base_seed: u64,
    pub threads: usize,
    /// Set to stop scheduling new tasks (tasks in flight finish and are stored).
    pub cancel: Arc<AtomicBool>,
    pub progress: bool,
    /// Told `(finished, total)` of each [`Runner::run`] as its tasks finish (loaded ones
    /// count as finished from the start): Python's progress in a notebook, where standard
    /// error is not a terminal and the bar does not show.
    pub observer: Option<Arc<dyn Fn(usize, usize) + Send + Sync>>,
    /// Where pending tasks run: `None`, on `threads` threads here.
    pub remote: Option<Arc<dyn Remote>>,
    /// The study and its shared context, for a remote executor ([`Runner::in_study`]).
    context: Option<(String, Arc<str>)>,
}

impl std::fmt::Debug for Runner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Runner")
            .field("store", &self.store)
            .field("base_seed", &self.base_seed)
            .field("threads", &self.threads)
            .field("progress", &self.progress)
            .field("observer", &self.observer.is_some())
            .field("remote", &self.remote.is_some())
            .finish()
    }
}

impl Runner {
    pub fn new(store: impl Into<PathBuf>, base_seed: u64) -> Self {
        Self {
            store: store.into(),
            base_seed,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            cancel: Arc::new(AtomicBool::new(false)),
            progress: true,
            observer: None,
            remote: None,
            context: None,
        }
    }

    /// This runner, for the tasks of `study`: with a remote executor, `context()` (the
    /// JSON every worker needs to rebuild the study's tasks from their specs) is computed
    /// once here; without one it is never computed.
    pub fn in_study(&self, study: &str, context: impl FnOnce() -> String) -> Runner {
        let mut r = self.clone();
        if r.remote.is_some() {
            r.context = Some((study.to_string(), Arc::from(context())));
        }
        r
    }

    fn path_of(&self, key: &str, fingerprint: &str, seed: u64) -> PathBuf {
        let digest = fnv1a(format!("{key}\u{0}{fingerprint}\u{0}{seed}").as_bytes());
        self.store.join(format!("{digest:016x}.json"))
    }

    /// The stored output of a task: `Ok(None)` when there is none, `Err(reason)` when there
    /// is an entry that must not be used (unreadable, truncated, edited, another task's).
    fn load<O: DeserializeOwned>(
        path: &Path,
        key: &str,
        fingerprint: &str,
        seed: u64,
    ) -> Result<Option<O>, String> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e.to_string()),
        };
        let stored: Stored = serde_json::from_str(&text).map_err(|e| e.to_string())?;
        // a digest collision or a hand-edited identity must not pass for this task
        if stored.key != key || stored.fingerprint != fingerprint || stored.seed != seed {
            return Err("it belongs to another task".into());
        }
        if stored.checksum != checksum(stored.output.get()) {
            return Err("its checksum does not match its contents".into());
        }
        serde_json::from_str(stored.output.get())
            .map(Some)
            .map_err(|e| e.to_string())
    }

    fn store<O: Serialize>(
        &self,
        path: &Path,
        key: &str,
        fingerprint: &str,
        seed: u64,
        out: &O,
    ) -> Result<(), StudyError> {
        let output = serde_json::to_string(out).expect("outputs serialise");
        let raw = serde_json::value::RawValue::from_string(output).expect("valid JSON");
        let stored = Stored {
            key: key.to_string(),
            fingerprint: fingerprint.to_string(),
            seed,
            checksum: checksum(raw.get()),
            output: &raw,
        };
        let text = serde_json::to_string(&stored).expect("stored entries serialise");
        myolab_io::atomic::write_string_atomic(path, &text)?;
        Ok(())
    }

    /// Run every task not already stored; results in task order.
    pub fn run<T: Task>(&self, tasks: &[T]) -> Result<(Vec<T::Output>, RunStats), StudyError> {
        std::fs::create_dir_all(&self.store).map_err(|e| StudyError::Store {
            path: self.store.clone(),
            message: e.to_string(),
        })?;
        let mut warnings = Vec::new();
        let stale = myolab_io::output::remove_stale_temporaries(&self.store);
        if stale > 0 {
            warnings.push(format!(
                "{}: removed {stale} temporary file(s) of an interrupted run",
                self.store.display()
            ));
        }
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
            let path = self.path_of(k, f, *s);
            let out = match Self::load(&path, k, f, *s) {
                Ok(out) => out,
                Err(reason) => {
                    warnings.push(format!(
                        "{}: stored result of `{k}` not used ({reason}); recomputed",
                        path.display()
                    ));
                    None
                }
            };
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
        let tick = Tick {
            bar,
            observer: self.observer.as_deref(),
            done: AtomicUsize::new(loaded),
            total: tasks.len(),
        };
        tick.report();
        let slots: Vec<Mutex<Option<T::Output>>> =
            (0..tasks.len()).map(|_| Mutex::new(None)).collect();
        let ran = match &self.remote {
            None => self.run_here(tasks, &ids, &todo, &slots, &tick),
            Some(remote) => self.run_remote(remote.as_ref(), tasks, &ids, &todo, &slots, &tick),
        };
        tick.bar.finish_and_clear();
        let ran = ran?;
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
            ran,
            warnings,
        };
        Ok((
            results
                .into_iter()
                .map(|r| r.expect("all present"))
                .collect(),
            stats,
        ))
    }

    /// Run the pending tasks `todo` on this machine's threads; returns how many ran.
    fn run_here<T: Task>(
        &self,
        tasks: &[T],
        ids: &[(String, String, u64)],
        todo: &[usize],
        slots: &[Mutex<Option<T::Output>>],
        tick: &Tick,
    ) -> Result<usize, StudyError> {
        let next = AtomicUsize::new(0);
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
                            self.store(&self.path_of(k, f, *s), k, f, *s, &out)?;
                            Ok(out)
                        });
                    match outcome {
                        Ok(out) => {
                            *slots[i].lock().expect("not poisoned") = Some(out);
                            ran.fetch_add(1, Ordering::SeqCst);
                            tick.inc();
                        }
                        Err(e) => {
                            failure.lock().expect("not poisoned").get_or_insert(e);
                            return;
                        }
                    }
                });
            }
        });
        if let Some(e) = failure.into_inner().expect("not poisoned") {
            return Err(e);
        }
        Ok(ran.into_inner())
    }

    /// Hand the pending tasks `todo` to the remote executor, storing each result as it comes
    /// back (after checking that it is the task's); returns how many ran.
    fn run_remote<T: Task>(
        &self,
        remote: &dyn Remote,
        tasks: &[T],
        ids: &[(String, String, u64)],
        todo: &[usize],
        slots: &[Mutex<Option<T::Output>>],
        tick: &Tick,
    ) -> Result<usize, StudyError> {
        if todo.is_empty() {
            return Ok(0);
        }
        let (study, context) = self.context.as_ref().ok_or_else(|| StudyError::Remote {
            key: ids[todo[0]].0.clone(),
            message: "this study gave no context for remote workers (Runner::in_study)".into(),
        })?;
        let pending = todo
            .iter()
            .map(|&i| {
                let key = ids[i].0.clone();
                let spec = tasks[i].spec().ok_or_else(|| StudyError::Remote {
                    key: key.clone(),
                    message: "this task cannot run remotely (no spec)".into(),
                })?;
                Ok(Pending {
                    key,
                    seed: ids[i].2,
                    spec,
                })
            })
            .collect::<Result<Vec<_>, StudyError>>()?;
        let batch = Batch {
            study,
            context,
            pending,
        };
        let mut ran = 0;
        let mut done = |p: usize, key: &str, output: &str| -> Result<(), StudyError> {
            let bad = |message: String| StudyError::Remote {
                key: key.to_string(),
                message,
            };
            let &i = todo
                .get(p)
                .ok_or_else(|| bad(format!("result for pending task {p} of {}", todo.len())))?;
            let (k, f, s) = &ids[i];
            if key != k {
                return Err(bad(format!("sent back as the result of `{k}`")));
            }
            let mut slot = slots[i].lock().expect("not poisoned");
            if slot.is_some() {
                return Err(bad("its result came back twice".into()));
            }
            let out: T::Output =
                serde_json::from_str(output).map_err(|e| bad(format!("result unreadable: {e}")))?;
            self.store(&self.path_of(k, f, *s), k, f, *s, &out)?;
            *slot = Some(out);
            ran += 1;
            tick.inc();
            Ok(())
        };
        remote.execute(&batch, &mut done)?;
        Ok(ran)
    }
}

/// A run's progress: the bar on a terminal, and the observer.
struct Tick<'a> {
    bar: indicatif::ProgressBar,
    observer: Option<&'a (dyn Fn(usize, usize) + Send + Sync)>,
    done: AtomicUsize,
    total: usize,
}

impl Tick<'_> {
    fn inc(&self) {
        self.bar.inc(1);
        // each count is reported once (threads may report theirs out of order)
        let n = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if let Some(f) = self.observer {
            f(n, self.total);
        }
    }
    fn report(&self) {
        if let Some(f) = self.observer {
            f(self.done.load(Ordering::SeqCst), self.total);
        }
    }
}

/// What a study folder records about the study that made it (`study.json`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    pub study: String,
    /// [`fnv1a`] of the resolved configuration's canonical JSON, in hex.
    pub configuration_digest: String,
    pub myolab_version: String,
}

/// A study's output folder, owned for the duration of a run: `study.json` says which study
/// and configuration made it, and `.lock` (the holder's process id) keeps a second run
/// out. A lock left by a dead process is taken over. Dropping the value releases the lock.
#[derive(Debug)]
pub struct StudyFolder {
    root: PathBuf,
    lock: PathBuf,
    /// Things worth telling the user (a stale lock taken over, another version's folder).
    pub warnings: Vec<String>,
}

impl StudyFolder {
    pub const MANIFEST: &'static str = "study.json";
    pub const LOCK: &'static str = ".lock";

    /// Claim `root` for `study` with the resolved configuration `configuration` (any
    /// serialisable value; its canonical JSON is digested). Refused, before any work, when
    /// the folder holds another study or configuration, holds files but no manifest, or is
    /// locked by a live process.
    pub fn claim(
        root: &Path,
        study: &str,
        configuration: &impl Serialize,
    ) -> Result<Self, StudyError> {
        let folder_err = |message: String| StudyError::Folder {
            path: root.to_path_buf(),
            message,
        };
        let canonical = serde_json::to_value(configuration)
            .and_then(|v| serde_json::to_string(&v))
            .map_err(|e| folder_err(format!("configuration does not serialise: {e}")))?;
        let manifest = Manifest {
            study: study.to_string(),
            configuration_digest: format!("{:016x}", fnv1a(canonical.as_bytes())),
            myolab_version: env!("CARGO_PKG_VERSION").to_string(),
        };
        if root.exists() && !root.is_dir() {
            return Err(folder_err("exists and is not a folder".into()));
        }
        std::fs::create_dir_all(root).map_err(|e| folder_err(e.to_string()))?;
        let lock = root.join(Self::LOCK);
        let mut warnings = Vec::new();
        // take the lock first, so that two runs cannot both pass the manifest check
        loop {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&lock)
            {
                Ok(mut f) => {
                    use std::io::Write;
                    write!(f, "{}", std::process::id()).map_err(|e| folder_err(e.to_string()))?;
                    break;
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&lock).unwrap_or_default();
                    match holder.trim().parse::<u32>() {
                        Ok(pid) if !myolab_io::output::process_alive(pid) => {
                            warnings.push(format!(
                                "{}: lock of process {pid}, which is no longer running, taken over",
                                lock.display()
                            ));
                            std::fs::remove_file(&lock).map_err(|e| folder_err(e.to_string()))?;
                        }
                        Ok(pid) => {
                            return Err(folder_err(format!(
                                "another myolab run (process {pid}) is using this folder; \
                                 refused, not waited for (remove {} if that process is gone)",
                                lock.display()
                            )))
                        }
                        Err(_) => {
                            return Err(folder_err(format!(
                                "the lock file {} holds `{}`, not a process id; remove it if no run is using the folder",
                                lock.display(),
                                holder.trim()
                            )))
                        }
                    }
                }
                Err(e) => return Err(folder_err(e.to_string())),
            }
        }
        let this = Self {
            root: root.to_path_buf(),
            lock,
            warnings,
        };
        let manifest_path = root.join(Self::MANIFEST);
        match std::fs::read_to_string(&manifest_path) {
            Ok(text) => {
                let found: Manifest = serde_json::from_str(&text).map_err(|e| {
                    folder_err(format!("{}: unreadable ({e})", manifest_path.display()))
                })?;
                if found.study != manifest.study {
                    return Err(folder_err(format!(
                        "holds a `{}` study; this run is `{}`: choose another folder",
                        found.study, manifest.study
                    )));
                }
                if found.configuration_digest != manifest.configuration_digest {
                    return Err(folder_err(format!(
                        "holds a `{}` study of another configuration (digest {}, this run {}): \
                         choose another folder, or remove this one to start over",
                        found.study, found.configuration_digest, manifest.configuration_digest
                    )));
                }
                let mut this = this;
                if found.myolab_version != manifest.myolab_version {
                    this.warnings.push(format!(
                        "made by myolab {}, resumed by {} (stored results of changed tasks are recomputed)",
                        found.myolab_version, manifest.myolab_version
                    ));
                }
                Ok(this)
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let others = std::fs::read_dir(root)
                    .map_err(|e| folder_err(e.to_string()))?
                    .flatten()
                    .filter(|e| e.file_name() != Self::LOCK)
                    .count();
                if others > 0 {
                    return Err(folder_err(format!(
                        "holds files but no {} (not a myolab study folder, or one of an older version): choose a new or empty folder",
                        Self::MANIFEST
                    )));
                }
                let text = serde_json::to_string_pretty(&manifest).expect("serialises");
                myolab_io::atomic::write_string_atomic(&manifest_path, &text)?;
                Ok(this)
            }
            Err(e) => Err(folder_err(e.to_string())),
        }
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Write `run.json`: what this run did (kept apart from the results, which do not depend
    /// on whether the run was resumed).
    pub fn write_run_stats(
        &self,
        tasks_run: usize,
        tasks_loaded: usize,
        seconds: f64,
    ) -> Result<(), StudyError> {
        let text = serde_json::to_string_pretty(&serde_json::json!({
            "tasks_run": tasks_run,
            "tasks_loaded": tasks_loaded,
            "seconds": seconds,
            "myolab_version": env!("CARGO_PKG_VERSION"),
        }))
        .expect("serialises");
        myolab_io::atomic::write_string_atomic(&self.root.join("run.json"), &text)?;
        Ok(())
    }

    /// Where the runner keeps finished tasks.
    pub fn store(&self) -> PathBuf {
        self.root.join("store")
    }
}

impl Drop for StudyFolder {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.lock);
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
