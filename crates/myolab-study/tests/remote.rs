//! Remote execution (the protocol Python's Ray executor speaks): an executor that runs the
//! tasks through `run_specs` from their specs and the study's context, as a worker would,
//! gives the local runner's results bit for bit and the same store; finished tasks are not
//! sent again; a wrong or unreadable result is refused and loses nothing already stored.

use myolab_study::bluemel::{self, Design, Patterns, Source};
use myolab_study::{run_specs, Batch, Remote, Runner, StudyError};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

fn design(seed: u64) -> Design {
    let patterns = Patterns::synthetic(seed);
    let muscles = bluemel::virtual_population(seed, &patterns);
    Design {
        base_seed: seed,
        patterns,
        source: Source::Virtual { muscles },
    }
}

/// What can go wrong on the way back.
#[derive(Clone, Copy, PartialEq)]
enum Fault {
    None,
    /// The third result claims to be another task's.
    WrongKey,
    /// The third result is not JSON of the task's output.
    Garbage,
    /// The executor fails after delivering two results.
    StopAfterTwo,
}

/// Runs the batch in chunks of 7, last chunk first, each through `run_specs` on text only
/// (the context and specs as a worker receives them).
struct InProcess {
    sent: AtomicUsize,
    batches: Mutex<Vec<String>>,
    fault: Fault,
}

impl InProcess {
    fn new(fault: Fault) -> Arc<Self> {
        Arc::new(Self {
            sent: AtomicUsize::new(0),
            batches: Mutex::new(Vec::new()),
            fault,
        })
    }
}

impl Remote for InProcess {
    fn execute(
        &self,
        batch: &Batch,
        done: &mut dyn FnMut(usize, &str, &str) -> Result<(), StudyError>,
    ) -> Result<(), StudyError> {
        self.batches.lock().unwrap().push(batch.study.to_string());
        self.sent.fetch_add(batch.pending.len(), Ordering::SeqCst);
        let context = batch.context.to_string();
        let idx: Vec<usize> = (0..batch.pending.len()).collect();
        let mut delivered = 0;
        for chunk in idx.chunks(7).rev() {
            let specs: Vec<(String, u64)> = chunk
                .iter()
                .map(|&i| (batch.pending[i].spec.clone(), batch.pending[i].seed))
                .collect();
            let out = run_specs(batch.study, &context, &specs)?;
            for (&i, (key, json)) in chunk.iter().zip(out) {
                if self.fault == Fault::StopAfterTwo && delivered == 2 {
                    return Err(StudyError::Remote {
                        key: key.clone(),
                        message: "worker lost".into(),
                    });
                }
                match (self.fault, delivered) {
                    (Fault::WrongKey, 2) => done(i, "fit/Z/iso-40hz", &json)?,
                    (Fault::Garbage, 2) => done(i, &key, "{\"filter\": \"high\"}")?,
                    _ => done(i, &key, &json)?,
                }
                delivered += 1;
            }
        }
        Ok(())
    }
}

fn runner(dir: &std::path::Path, seed: u64, remote: Option<Arc<InProcess>>) -> Runner {
    let mut r = Runner::new(dir, seed);
    r.progress = false;
    r.remote = remote.map(|x| x as Arc<dyn Remote>);
    r
}

fn stored(dir: &std::path::Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

#[test]
fn remote_results_equal_local_ones_and_finished_tasks_are_not_sent_again() {
    let d = design(2);
    let (here, there) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let local = bluemel::run(&d, &runner(here.path(), 2, None)).unwrap();
    let remote = InProcess::new(Fault::None);
    let r = bluemel::run(&d, &runner(there.path(), 2, Some(remote.clone()))).unwrap();
    assert_eq!(
        serde_json::to_string(&local).unwrap(),
        serde_json::to_string(&r).unwrap()
    );
    let total = local.tasks_run;
    assert_eq!((r.tasks_run, r.tasks_loaded), (total, 0));
    assert_eq!(remote.sent.load(Ordering::SeqCst), total);
    // two stages, each one batch
    assert_eq!(*remote.batches.lock().unwrap(), vec!["bluemel", "bluemel"]);
    // the same store, file for file and byte for byte
    let (a, b) = (stored(here.path()), stored(there.path()));
    assert_eq!(a.len(), total);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.file_name(), y.file_name());
        assert_eq!(std::fs::read(x).unwrap(), std::fs::read(y).unwrap());
    }
    // resumed: nothing is sent when everything is stored, only the missing when some are
    let again = InProcess::new(Fault::None);
    let r2 = bluemel::run(&d, &runner(there.path(), 2, Some(again.clone()))).unwrap();
    assert_eq!((r2.tasks_run, again.sent.load(Ordering::SeqCst)), (0, 0));
    assert!(again.batches.lock().unwrap().is_empty());
    for f in b.iter().step_by(50) {
        std::fs::remove_file(f).unwrap();
    }
    let removed = b.iter().step_by(50).count();
    let third = InProcess::new(Fault::None);
    let r3 = bluemel::run(&d, &runner(there.path(), 2, Some(third.clone()))).unwrap();
    assert_eq!(third.sent.load(Ordering::SeqCst), removed);
    assert_eq!(r3.tasks_run, removed);
    assert_eq!(r3.nrmsd, local.nrmsd);
}

#[test]
fn a_wrong_or_unreadable_result_is_refused_and_what_was_stored_stays() {
    let d = design(2);
    for (fault, words) in [
        (Fault::WrongKey, "sent back as the result of"),
        (Fault::Garbage, "result unreadable"),
        (Fault::StopAfterTwo, "worker lost"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let err = bluemel::run(&d, &runner(dir.path(), 2, Some(InProcess::new(fault))))
            .unwrap_err()
            .to_string();
        assert!(err.contains(words), "{err}");
        // the two results delivered before the fault are stored, and only they
        assert_eq!(stored(dir.path()).len(), 2, "{err}");
        // a local run resumes from them
        let r = bluemel::run(&d, &runner(dir.path(), 2, None)).unwrap();
        assert_eq!(r.tasks_loaded, 2);
    }
}

#[test]
fn workers_refuse_what_they_cannot_rebuild() {
    let e = run_specs("bluemel", "{}", &[]).unwrap_err().to_string();
    assert!(e.contains("unreadable study context"), "{e}");
    let ctx = serde_json::to_string(&design(2)).unwrap();
    let e = run_specs(
        "bluemel",
        &ctx,
        &[(r#"{"Fit":{"muscle":40,"condition":0}}"#.into(), 1)],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("muscle 40") && e.contains("9 muscles"), "{e}");
    let e = run_specs("nope", &ctx, &[]).unwrap_err().to_string();
    assert!(e.contains("unknown study `nope`"), "{e}");
    let e = run_specs("perreault", "{}", &[]).unwrap_err().to_string();
    assert!(e.contains("unreadable study context"), "{e}");
}
