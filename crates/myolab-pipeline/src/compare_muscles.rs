//! `myolab compare MUSCLE... --recordings R...`: muscle files (any kind `predict` takes:
//! characterized two-element or four-element muscles, a lab's `van_soest_hatze` model) that
//! predict the same held-out recordings, side by side on one scale: per recording and muscle
//! the RMS difference in % of one F_max over the accuracy paper's window
//! ([`crate::score`]), and per recording kind the mean and standard deviation.
//!
//! One scale: `fmax_n` where given, else the first muscle's F_max for every muscle (a
//! percentage of each muscle's own F_max would rank a muscle with a larger F_max better for
//! the same error in newtons).

use crate::error::{Error, Result};
use crate::muscle::{self, AnyMuscle, MuscleRecording};
use myolab_io::csv_source::ColumnMap;
use serde::Serialize;
use std::path::PathBuf;

/// One recording's scores under every muscle.
#[derive(Debug, Clone, Serialize)]
pub struct RecordingRow {
    pub file: String,
    pub kind: muscle::Kind,
    /// Per muscle, in the order of [`MuscleComparison::muscles`].
    pub rmse_percent_fmax: Vec<f64>,
    /// Per muscle: force above rest, percent RMS (Perreault et al.'s eq. 2).
    pub percent_rms: Vec<f64>,
}

/// The mean and standard deviation (population form, as Reuvers & Kistemaker's table) of
/// one recording kind's `rmse_percent_fmax` per muscle.
#[derive(Debug, Clone, Serialize)]
pub struct KindSummary {
    pub kind: muscle::Kind,
    pub recordings: usize,
    pub mean: Vec<f64>,
    pub sd: Vec<f64>,
}

/// What `compare --recordings` returns.
#[derive(Debug, Clone, Serialize)]
pub struct MuscleComparison {
    pub muscles: Vec<String>,
    /// Each muscle's `[model] kind`.
    pub models: Vec<String>,
    /// The force every percentage is of (N).
    pub fmax_n: f64,
    pub recordings: Vec<RecordingRow>,
    pub summary: Vec<KindSummary>,
    pub warnings: Vec<String>,
}

/// Predict `recordings` (read with `map`) by every muscle file of `muscles`.
pub fn compare_muscles(
    muscles: &[PathBuf],
    recordings: &[PathBuf],
    map: &ColumnMap,
    fmax_n: Option<f64>,
) -> Result<MuscleComparison> {
    if muscles.len() < 2 {
        return Err(Error::Plan("compare needs two or more muscle files"));
    }
    let loaded: Vec<AnyMuscle> = muscles
        .iter()
        .map(|m| AnyMuscle::load(m))
        .collect::<Result<_>>()?;
    let models: Vec<String> = loaded.iter().map(|m| m.kind().to_string()).collect();
    let scale = fmax_n.unwrap_or_else(|| loaded[0].fmax_n());
    let recs: Vec<MuscleRecording> = muscle::read_all(recordings, map)?;
    let mut warnings: Vec<String> = recs
        .iter()
        .flat_map(|r| {
            r.warnings
                .iter()
                .map(move |w| format!("{}: {w}", r.path.display()))
        })
        .collect();
    if fmax_n.is_none() {
        warnings.push(format!(
            "every percentage is of {} N, the first muscle's F_max (give --fmax-n to choose the scale)",
            scale
        ));
    }
    let mut rows = Vec::new();
    for r in &recs {
        let mut e = Vec::new();
        let mut p = Vec::new();
        for m in &loaded {
            let pred = muscle::predict_any(m, r, Some(scale))?;
            e.push(pred.lab.map_or(f64::NAN, |l| l.rmse_percent_fmax));
            p.push(pred.percent_rms);
        }
        rows.push(RecordingRow {
            file: r.path.display().to_string(),
            kind: r.kind,
            rmse_percent_fmax: e,
            percent_rms: p,
        });
    }
    let mut kinds: Vec<muscle::Kind> = rows.iter().map(|r| r.kind).collect();
    kinds.sort();
    kinds.dedup();
    let summary = kinds
        .into_iter()
        .map(|kind| {
            let of: Vec<&RecordingRow> = rows.iter().filter(|r| r.kind == kind).collect();
            let n = of.len() as f64;
            let mean: Vec<f64> = (0..loaded.len())
                .map(|j| of.iter().map(|r| r.rmse_percent_fmax[j]).sum::<f64>() / n)
                .collect();
            let sd = (0..loaded.len())
                .map(|j| {
                    (of.iter()
                        .map(|r| (r.rmse_percent_fmax[j] - mean[j]).powi(2))
                        .sum::<f64>()
                        / n)
                        .sqrt()
                })
                .collect();
            KindSummary {
                kind,
                recordings: of.len(),
                mean,
                sd,
            }
        })
        .collect();
    Ok(MuscleComparison {
        muscles: muscles.iter().map(|m| m.display().to_string()).collect(),
        models,
        fmax_n: scale,
        recordings: rows,
        summary,
        warnings,
    })
}

impl MuscleComparison {
    /// The summary as a Markdown table: one row per recording kind, one column per muscle.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "RMS difference, % of {} N, over the accuracy paper's windows (mean ± SD)\n\n| kind | n |",
            self.fmax_n
        );
        for (m, k) in self.muscles.iter().zip(&self.models) {
            s.push_str(&format!(" {m} ({k}) |"));
        }
        s.push_str("\n|---|---|");
        s.push_str(&"---|".repeat(self.muscles.len()));
        s.push('\n');
        for k in &self.summary {
            s.push_str(&format!("| {} | {} |", k.kind.as_str(), k.recordings));
            for (m, sd) in k.mean.iter().zip(&k.sd) {
                s.push_str(&format!(" {m:.2} ± {sd:.2} |"));
            }
            s.push('\n');
        }
        s
    }

    /// Per recording and muscle, as CSV: `file,kind,muscle,model,rmse_percent_fmax,percent_rms`.
    pub fn csv(&self) -> String {
        let mut s = String::from("file,kind,muscle,model,rmse_percent_fmax,percent_rms\n");
        for r in &self.recordings {
            for (j, m) in self.muscles.iter().enumerate() {
                s.push_str(&format!(
                    "{},{},{},{},{},{}\n",
                    r.file,
                    r.kind.as_str(),
                    m,
                    self.models[j],
                    r.rmse_percent_fmax[j],
                    r.percent_rms[j]
                ));
            }
        }
        s
    }
}
