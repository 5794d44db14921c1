//! `analyze isometric` and `analyze workloop` as data: the batch of recordings read with
//! workloopR's corrections, each analysed by `myolab_io::lever` (definitions in
//! docs/analysis.md), and the batch summary with the optional time correction. The CLI writes
//! these values as files and figures; Python returns them as dicts.

use crate::error::Result;
use myolab_core::analysis::workloop::time_correct;
use myolab_io::lever::{
    self, Corrections, IsometricResult, LeverTrace, WorkloopOptions, WorkloopResult,
};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Recordings read and analysed, in the order of their (expanded, sorted) paths.
#[derive(Debug, Clone)]
pub struct Batch<R> {
    pub files: Vec<PathBuf>,
    pub traces: Vec<LeverTrace>,
    pub results: Vec<R>,
    /// The readers' warnings, `file: warning`.
    pub warnings: Vec<String>,
}

/// The recordings named by `inputs`: files, and folders expanded to their recordings
/// (sorted by name), as `analyze` takes them.
pub fn expand(inputs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    Ok(lever::expand_inputs(inputs)?)
}

fn read_batch<R>(
    files: &[PathBuf],
    corrections: Corrections,
    analyse: impl Fn(&LeverTrace) -> std::result::Result<R, myolab_io::IoError>,
) -> Result<Batch<R>> {
    let mut b = Batch {
        files: files.to_vec(),
        traces: Vec::new(),
        results: Vec::new(),
        warnings: Vec::new(),
    };
    for f in files {
        let t = LeverTrace::read(f, corrections)?;
        b.warnings
            .extend(t.warnings.iter().map(|w| format!("{}: {w}", f.display())));
        b.results.push(analyse(&t)?);
        b.traces.push(t);
    }
    Ok(b)
}

/// Twitch or tetanus kinetics of each file: `rising` and `relaxing` set points in percent
/// (`None`: 90, 50 for a twitch, none for a tetanus).
pub fn isometric(
    files: &[PathBuf],
    corrections: Corrections,
    rising: &[f64],
    relaxing: Option<&[f64]>,
) -> Result<Batch<IsometricResult>> {
    read_batch(files, corrections, |t| {
        lever::isometric(t, rising, relaxing)
    })
}

/// The object `analyze isometric --json` prints: one file's result, or `{"files": [...]}`.
pub fn isometric_json(b: &Batch<IsometricResult>) -> serde_json::Value {
    if b.results.len() == 1 {
        serde_json::to_value(&b.results[0]).expect("serialises")
    } else {
        serde_json::json!({ "files": b.results })
    }
}

/// One row of a work-loop batch's summary.
#[derive(Debug, Clone, Serialize)]
pub struct SummaryRow {
    pub file: String,
    /// `N pulses at F Hz`, or `-`.
    pub stimulus: String,
    #[serde(rename = "mean_work_J")]
    pub mean_work_j: f64,
    #[serde(rename = "mean_power_W")]
    pub mean_power_w: f64,
    /// File modification time (s since the Unix epoch; workloopR's `mtime`).
    pub mtime_s: f64,
    #[serde(
        rename = "time_corrected_work_J",
        skip_serializing_if = "Option::is_none"
    )]
    pub time_corrected_work_j: Option<f64>,
    #[serde(
        rename = "time_corrected_power_W",
        skip_serializing_if = "Option::is_none"
    )]
    pub time_corrected_power_w: Option<f64>,
}

/// A work-loop batch and its summary.
#[derive(Debug, Clone)]
pub struct WorkloopBatch {
    pub batch: Batch<WorkloopResult>,
    pub summary: Vec<SummaryRow>,
    pub time_corrected: bool,
}

/// A file's modification time, s since the Unix epoch (workloopR's `mtime`).
fn mtime(p: &Path) -> f64 {
    std::fs::metadata(p)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(f64::NAN, |d| d.as_secs_f64())
}

/// Work and net power per cycle of each file, and the batch summary; with `correct`, the
/// linear drift between the first and last trial removed (workloopR `time_correct`, by
/// modification time).
pub fn workloop(
    files: &[PathBuf],
    corrections: Corrections,
    opts: &WorkloopOptions,
    correct: bool,
) -> Result<WorkloopBatch> {
    let batch = read_batch(files, corrections, |t| lever::workloop(t, opts))?;
    let times: Vec<f64> = files.iter().map(|f| mtime(f)).collect();
    let work: Vec<f64> = batch.results.iter().map(|r| r.mean_work_j()).collect();
    let power: Vec<f64> = batch.results.iter().map(|r| r.mean_power_w()).collect();
    let (cw, cp) = (time_correct(&work, &times), time_correct(&power, &times));
    let summary = batch
        .results
        .iter()
        .enumerate()
        .map(|(i, r)| SummaryRow {
            file: r.file.clone(),
            stimulus: r
                .stimulus
                .map(|(n, hz)| format!("{n} pulses at {hz} Hz"))
                .unwrap_or_else(|| "-".into()),
            mean_work_j: work[i],
            mean_power_w: power[i],
            mtime_s: times[i],
            time_corrected_work_j: correct.then(|| cw[i]),
            time_corrected_power_w: correct.then(|| cp[i]),
        })
        .collect();
    Ok(WorkloopBatch {
        batch,
        summary,
        time_corrected: correct,
    })
}

/// The object `analyze workloop --json` prints: one file's result, or `{"files": [...],
/// "summary": [...]}`.
pub fn workloop_json(w: &WorkloopBatch) -> serde_json::Value {
    if w.batch.results.len() == 1 {
        serde_json::to_value(&w.batch.results[0]).expect("serialises")
    } else {
        serde_json::json!({ "files": w.batch.results, "summary": w.summary })
    }
}
