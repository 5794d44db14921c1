//! The papers' studies: configuration, run (resumable, through `myolab-study`'s runner) and
//! the folder of results, tables and figures each writes.

pub mod bluemel;
pub mod perreault;

use std::sync::Arc;

/// Where and how a study's tasks run.
#[derive(Clone)]
pub struct Execution {
    /// Worker threads for the local runner (default: all cores).
    pub threads: Option<usize>,
    /// A progress bar on stderr when it is a terminal.
    pub progress: bool,
    /// Told `(finished, total)` of each stage as its tasks finish ([`myolab_study::Runner::observer`]).
    pub observer: Option<Arc<dyn Fn(usize, usize) + Send + Sync>>,
    /// Run pending tasks on this executor instead (Python's Ray executor): results come
    /// back to this process, which stores them and writes every output.
    pub remote: Option<Arc<dyn myolab_study::Remote>>,
}

impl Default for Execution {
    fn default() -> Self {
        Self {
            threads: None,
            progress: true,
            observer: None,
            remote: None,
        }
    }
}

impl Execution {
    /// The local runner on `threads` threads.
    pub fn local(threads: Option<usize>) -> Self {
        Self {
            threads,
            ..Self::default()
        }
    }

    pub(crate) fn runner(&self, store: std::path::PathBuf, seed: u64) -> myolab_study::Runner {
        let mut runner = myolab_study::Runner::new(store, seed);
        if let Some(n) = self.threads {
            runner.threads = n.max(1);
        }
        runner.progress = self.progress;
        runner.observer = self.observer.clone();
        runner.remote = self.remote.clone();
        runner
    }
}
