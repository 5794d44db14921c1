//! Screening (Perreault et al., section II.D): is a trial's force a non-negative
//! combination of reference responses? Naturally activated trials are kept when their force
//! is matched, within a percent-RMS threshold, by a combination of the responses to constant
//! stimulation at 10, 20 and 30 Hz under the same length perturbation.

use crate::error::{Error, Result};
use myolab_core::metrics::percent_rms;
use myolab_fit::nnls::nnls;
use myolab_io::csv_source::ColumnMap;
use myolab_io::recording::Role;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// A force record: times and force.
pub struct Force {
    pub name: String,
    pub time_s: Vec<f64>,
    pub force: Vec<f64>,
    pub unit: String,
}

/// A recording's force channel, read with the column map `map`.
pub fn read_force(path: &Path, map: &ColumnMap) -> Result<Force> {
    let rec = myolab_io::open::read_recording(path, map)?;
    let (info, f) = rec
        .channel(Role::Force)
        .ok_or_else(|| Error::input(path, "no force channel"))?;
    Ok(Force {
        name: path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        time_s: rec.time_s.clone(),
        force: f.to_vec(),
        unit: info.unit.clone(),
    })
}

/// Linear interpolation of `r` at `t` (inside its span).
fn at(r: &Force, t: f64) -> f64 {
    let k = r
        .time_s
        .partition_point(|&x| x <= t)
        .clamp(1, r.time_s.len() - 1);
    let (t0, t1) = (r.time_s[k - 1], r.time_s[k]);
    let u = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    r.force[k - 1] + u * (r.force[k] - r.force[k - 1])
}

#[derive(Debug, Clone, Serialize)]
pub struct Contribution {
    pub reference: String,
    pub weight: f64,
    /// Mean force this reference contributes over the trial (`weight · mean(R)`).
    pub mean_force: f64,
    /// Its share of the fitted force (the firing-rate distribution of the paper's Fig. 3C).
    pub fraction: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Screened {
    pub trial: String,
    pub samples: usize,
    pub percent_rms: f64,
    pub threshold: f64,
    pub accepted: bool,
    pub contributions: Vec<Contribution>,
}

/// Screen one trial against the references (all read already).
pub fn screen_one(refs: &[Force], trial: &Force, threshold: f64) -> Result<Screened> {
    for r in refs {
        if r.unit != trial.unit {
            return Err(Error::trial(
                &trial.name,
                format!(
                    "in {}, but reference {} is in {}",
                    trial.unit, r.name, r.unit
                ),
            ));
        }
    }
    // the trial's samples inside every reference's span
    let lo = refs
        .iter()
        .map(|r| r.time_s[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let hi = refs
        .iter()
        .map(|r| r.time_s[r.time_s.len() - 1])
        .fold(f64::INFINITY, f64::min);
    let idx: Vec<usize> = (0..trial.time_s.len())
        .filter(|&k| trial.time_s[k] >= lo && trial.time_s[k] <= hi)
        .collect();
    if idx.len() < refs.len() + 1 {
        return Err(Error::trial(
            &trial.name,
            format!(
                "only {} samples inside the references' common span {lo} to {hi} s",
                idx.len()
            ),
        ));
    }
    let b: Vec<f64> = idx.iter().map(|&k| trial.force[k]).collect();
    let cols: Vec<Vec<f64>> = refs
        .iter()
        .map(|r| idx.iter().map(|&k| at(r, trial.time_s[k])).collect())
        .collect();
    let sol = nnls(&cols, &b).map_err(|e| Error::trial(&trial.name, e))?;
    let fitted: Vec<f64> = (0..b.len())
        .map(|i| (0..refs.len()).map(|j| sol.x[j] * cols[j][i]).sum())
        .collect();
    let err = percent_rms(&b, &fitted).map_err(|e| Error::trial(&trial.name, e))?;
    let means: Vec<f64> = (0..refs.len())
        .map(|j| sol.x[j] * cols[j].iter().sum::<f64>() / b.len() as f64)
        .collect();
    let total: f64 = means.iter().sum();
    Ok(Screened {
        trial: trial.name.clone(),
        samples: b.len(),
        percent_rms: err,
        threshold,
        accepted: err <= threshold,
        contributions: refs
            .iter()
            .zip(&sol.x)
            .zip(&means)
            .map(|((r, &w), &m)| Contribution {
                reference: r.name.clone(),
                weight: w,
                mean_force: m,
                fraction: if total > 0.0 { m / total } else { 0.0 },
            })
            .collect(),
    })
}

/// Every recording in a folder (by extension), sorted by name.
pub fn folder(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::input(dir, format!("cannot read the folder: {e}")))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            matches!(
                p.extension()
                    .and_then(|e| e.to_str())
                    .map(|e| e.to_ascii_lowercase())
                    .as_deref(),
                Some("csv" | "ddf" | "sto" | "mot")
            )
        })
        .collect();
    v.sort();
    if v.is_empty() {
        return Err(Error::input(
            dir,
            "no recordings (.csv, .ddf, .sto, .mot) in the folder",
        ));
    }
    Ok(v)
}

/// The trials to screen: `trial`, and every recording in `trials_dir` that is not one of the
/// references.
pub fn trial_paths(
    references: &[PathBuf],
    trial: Option<&Path>,
    trials_dir: Option<&Path>,
) -> Result<Vec<PathBuf>> {
    let mut paths: Vec<PathBuf> = trial.map(|t| vec![t.to_path_buf()]).unwrap_or_default();
    if let Some(d) = trials_dir {
        let refs_canon: Vec<PathBuf> = references
            .iter()
            .filter_map(|r| r.canonicalize().ok())
            .collect();
        paths.extend(folder(d)?.into_iter().filter(|p| {
            !p.canonicalize()
                .map(|c| refs_canon.contains(&c))
                .unwrap_or(false)
        }));
    }
    Ok(paths)
}

/// Screen each trial against the references, all read with the column map `map`.
pub fn screen(
    references: &[PathBuf],
    trials: &[PathBuf],
    threshold: f64,
    map: &ColumnMap,
) -> Result<Vec<Screened>> {
    if references.is_empty() {
        return Err(Error::Plan("give at least one reference"));
    }
    if trials.is_empty() {
        return Err(Error::Plan("give a trial or a folder of trials"));
    }
    if !(threshold > 0.0) {
        return Err(myolab_core::ParamError::new(
            "threshold",
            threshold,
            "must be a positive percentage",
        )
        .into());
    }
    let refs: Vec<Force> = references
        .iter()
        .map(|p| read_force(p, map))
        .collect::<Result<_>>()?;
    trials
        .iter()
        .map(|p| screen_one(&refs, &read_force(p, map)?, threshold))
        .collect()
}

/// What `screen --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct Screening {
    pub threshold: f64,
    pub references: Vec<PathBuf>,
    pub accepted: usize,
    pub rejected: usize,
    pub trials: Vec<Screened>,
}

impl Screening {
    pub fn new(threshold: f64, references: &[PathBuf], trials: Vec<Screened>) -> Self {
        let accepted = trials.iter().filter(|r| r.accepted).count();
        Self {
            threshold,
            references: references.to_vec(),
            accepted,
            rejected: trials.len() - accepted,
            trials,
        }
    }
}
