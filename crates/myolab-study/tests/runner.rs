//! The runner's guarantees, each shown by a test.

use myolab_study::{Runner, StudyError, Task};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// A task whose output depends on its seed through a few thousand pseudo-random draws, and
/// which can cancel the run when it is reached.
struct Draws {
    id: usize,
    param: f64,
    runs: Arc<AtomicUsize>,
    cancel_at: Option<(usize, Arc<std::sync::atomic::AtomicBool>)>,
}

impl Task for Draws {
    type Output = Vec<f64>;
    fn key(&self) -> String {
        format!("task={}", self.id)
    }
    fn fingerprint(&self) -> String {
        format!("param={}", self.param)
    }
    fn run(&self, seed: u64) -> Result<Vec<f64>, String> {
        self.runs.fetch_add(1, Ordering::SeqCst);
        if let Some((at, flag)) = &self.cancel_at {
            if *at == self.id {
                flag.store(true, Ordering::SeqCst);
            }
        }
        let mut x = seed;
        let mut out = Vec::new();
        for i in 0..2000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            if i % 500 == 0 {
                out.push((x >> 11) as f64 / (1u64 << 53) as f64 * self.param);
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
        Ok(out)
    }
}

fn tasks(
    n: usize,
    runs: &Arc<AtomicUsize>,
    cancel_at: Option<(usize, Arc<std::sync::atomic::AtomicBool>)>,
) -> Vec<Draws> {
    (0..n)
        .map(|id| Draws {
            id,
            param: 1.0 + id as f64,
            runs: runs.clone(),
            cancel_at: cancel_at.clone(),
        })
        .collect()
}

fn runner(dir: &std::path::Path, threads: usize) -> Runner {
    let mut r = Runner::new(dir, 42);
    r.threads = threads;
    r.progress = false;
    r
}

#[test]
fn results_are_identical_for_one_or_many_threads() {
    let runs = Arc::new(AtomicUsize::new(0));
    let (one, many) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (a, _) = runner(one.path(), 1).run(&tasks(40, &runs, None)).unwrap();
    let (b, _) = runner(many.path(), 4).run(&tasks(40, &runs, None)).unwrap();
    assert_eq!(a, b);
    assert_ne!(a[0], a[1], "tasks get different seeds");
}

#[test]
fn a_rerun_skips_finished_work_and_reruns_changed_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let runs = Arc::new(AtomicUsize::new(0));
    let (first, s1) = runner(dir.path(), 2).run(&tasks(10, &runs, None)).unwrap();
    assert_eq!((s1.loaded, s1.ran), (0, 10));
    let (again, s2) = runner(dir.path(), 2).run(&tasks(10, &runs, None)).unwrap();
    assert_eq!((s2.loaded, s2.ran), (10, 0));
    assert_eq!(first, again);
    assert_eq!(runs.load(Ordering::SeqCst), 10);
    let mut changed = tasks(10, &runs, None);
    changed[3].param = 99.0;
    let (_, s3) = runner(dir.path(), 2).run(&changed).unwrap();
    assert_eq!((s3.loaded, s3.ran), (9, 1));
}

#[test]
fn an_interrupted_run_resumes_to_the_same_results() {
    let reference = {
        let dir = tempfile::tempdir().unwrap();
        runner(dir.path(), 2)
            .run(&tasks(30, &Arc::new(AtomicUsize::new(0)), None))
            .unwrap()
            .0
    };
    let dir = tempfile::tempdir().unwrap();
    let runs = Arc::new(AtomicUsize::new(0));
    let r = runner(dir.path(), 2);
    let err = r
        .run(&tasks(30, &runs, Some((12, r.cancel.clone()))))
        .unwrap_err();
    let done = match err {
        StudyError::Interrupted { done, total } => {
            assert!(done < total && done >= 12, "done {done}");
            done
        }
        other => panic!("{other}"),
    };
    let stored = std::fs::read_dir(dir.path()).unwrap().count();
    assert_eq!(stored, done, "every finished task is on disk, nothing else");
    let (resumed, stats) = runner(dir.path(), 2).run(&tasks(30, &runs, None)).unwrap();
    assert_eq!(stats.loaded, done);
    assert_eq!(stats.ran, 30 - done);
    assert_eq!(resumed, reference);
}

#[test]
fn a_failing_task_is_named_and_duplicate_keys_are_refused() {
    struct Fails;
    impl Task for Fails {
        type Output = u8;
        fn key(&self) -> String {
            "bad".into()
        }
        fn fingerprint(&self) -> String {
            String::new()
        }
        fn run(&self, _: u64) -> Result<u8, String> {
            Err("no equilibrium".into())
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let e = runner(dir.path(), 1).run(&[Fails]).unwrap_err().to_string();
    assert_eq!(e, "task `bad` failed: no equilibrium");
    let e = runner(dir.path(), 1)
        .run(&[Fails, Fails])
        .unwrap_err()
        .to_string();
    assert!(e.contains("two tasks share the key `bad`"));
}

/// Killed for real: this test runs itself as a child process on a study of slow tasks,
/// kills it (SIGKILL) once some results are on disk, then resumes in the same store.
#[test]
fn a_killed_run_resumes_to_the_same_results() {
    const N: usize = 60;
    let slow = |runs: &Arc<AtomicUsize>| -> Vec<Slow> {
        (0..N)
            .map(|id| {
                Slow(Draws {
                    id,
                    param: 1.0,
                    runs: runs.clone(),
                    cancel_at: None,
                })
            })
            .collect()
    };
    if let Ok(dir) = std::env::var("MYOLAB_STUDY_CHILD") {
        let _ = runner(std::path::Path::new(&dir), 2).run(&slow(&Arc::new(AtomicUsize::new(0))));
        std::process::exit(0);
    }
    let dir = tempfile::tempdir().unwrap();
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "a_killed_run_resumes_to_the_same_results",
            "--nocapture",
        ])
        .env("MYOLAB_STUDY_CHILD", dir.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let results = |p: &std::path::Path| {
        std::fs::read_dir(p).map_or(0, |d| {
            d.filter(|e| {
                e.as_ref()
                    .unwrap()
                    .path()
                    .extension()
                    .is_some_and(|x| x == "json")
            })
            .count()
        })
    };
    let start = std::time::Instant::now();
    while results(dir.path()) < 10 && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let done = results(dir.path());
    assert!((10..N).contains(&done), "killed with {done} of {N} done");
    let runs = Arc::new(AtomicUsize::new(0));
    let (resumed, stats) = runner(dir.path(), 2).run(&slow(&runs)).unwrap();
    assert_eq!(stats.loaded + stats.ran, N);
    assert!(
        stats.loaded >= done,
        "loaded {} of {done} stored",
        stats.loaded
    );
    let reference = {
        let fresh = tempfile::tempdir().unwrap();
        runner(fresh.path(), 1)
            .run(&slow(&Arc::new(AtomicUsize::new(0))))
            .unwrap()
            .0
    };
    assert_eq!(resumed, reference);
}

/// [`Draws`] slowed down so that a kill lands midway.
struct Slow(Draws);
impl Task for Slow {
    type Output = Vec<f64>;
    fn key(&self) -> String {
        self.0.key()
    }
    fn fingerprint(&self) -> String {
        self.0.fingerprint()
    }
    fn run(&self, seed: u64) -> Result<Vec<f64>, String> {
        std::thread::sleep(std::time::Duration::from_millis(20));
        self.0.run(seed)
    }
}

#[test]
fn edited_or_truncated_entries_are_recomputed_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let runs = Arc::new(AtomicUsize::new(0));
    let (reference, _) = runner(dir.path(), 2).run(&tasks(6, &runs, None)).unwrap();
    let mut files: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    // one entry edited so that it still parses (a changed value), one cut short
    let text = std::fs::read_to_string(&files[0]).unwrap();
    let at = text.find("\"output\":[").unwrap() + "\"output\":[".len();
    let mut edited = text.clone();
    edited.replace_range(at..at + 1, if &text[at..at + 1] == "1" { "2" } else { "1" });
    assert!(serde_json::from_str::<serde_json::Value>(&edited).is_ok());
    std::fs::write(&files[0], edited).unwrap();
    let text = std::fs::read_to_string(&files[1]).unwrap();
    std::fs::write(&files[1], &text[..text.len() / 2]).unwrap();
    let (again, stats) = runner(dir.path(), 2).run(&tasks(6, &runs, None)).unwrap();
    assert_eq!(again, reference, "an edited entry was used");
    assert_eq!((stats.loaded, stats.ran), (4, 2));
    assert_eq!(stats.warnings.len(), 2, "{:?}", stats.warnings);
    assert!(
        stats.warnings.iter().any(|w| w.contains("checksum")),
        "{:?}",
        stats.warnings
    );
    // and the recomputed entries verify again
    let (_, stats) = runner(dir.path(), 2).run(&tasks(6, &runs, None)).unwrap();
    assert_eq!((stats.loaded, stats.warnings.len()), (6, 0));
}

#[test]
fn stale_temporaries_in_the_store_are_removed() {
    if !std::path::Path::new("/proc/self").exists() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let stale = dir.path().join(".0123456789abcdef.json.4999999.tmp");
    std::fs::write(&stale, "{").unwrap();
    let runs = Arc::new(AtomicUsize::new(0));
    let (_, stats) = runner(dir.path(), 1).run(&tasks(2, &runs, None)).unwrap();
    assert!(!stale.exists());
    assert_eq!(stats.warnings.len(), 1, "{:?}", stats.warnings);
}
