//! `myolab screen`: is a trial's force a non-negative combination of reference responses?
//! (Perreault et al., section II.D: naturally activated trials are kept when their force is
//! matched, within a percent-RMS threshold, by a combination of the responses to constant
//! stimulation at 10, 20 and 30 Hz under the same length perturbation.)

use crate::recordings_cmd::Columns;
use anyhow::{anyhow, bail, Context, Result};
use myolab_core::metrics::percent_rms;
use myolab_fit::nnls::nnls;
use myolab_io::recording::Role;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A force record: times and force.
struct Force {
    name: String,
    time_s: Vec<f64>,
    force: Vec<f64>,
    unit: String,
}

fn read_force(path: &Path, sel: &Columns) -> Result<Force> {
    let rec = myolab_io::open::read_recording(path, &sel.map()?)?;
    let (info, f) = rec
        .channel(Role::Force)
        .ok_or_else(|| anyhow!("{}: no force channel", path.display()))?;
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
fn screen_one(refs: &[Force], trial: &Force, threshold: f64) -> Result<Screened> {
    for r in refs {
        if r.unit != trial.unit {
            bail!(
                "reference {} is in {}, trial {} in {}",
                r.name,
                r.unit,
                trial.name,
                trial.unit
            );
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
        bail!(
            "trial {}: only {} samples inside the references' common span {lo} to {hi} s",
            trial.name,
            idx.len()
        );
    }
    let b: Vec<f64> = idx.iter().map(|&k| trial.force[k]).collect();
    let cols: Vec<Vec<f64>> = refs
        .iter()
        .map(|r| idx.iter().map(|&k| at(r, trial.time_s[k])).collect())
        .collect();
    let sol = nnls(&cols, &b)?;
    let fitted: Vec<f64> = (0..b.len())
        .map(|i| (0..refs.len()).map(|j| sol.x[j] * cols[j][i]).sum())
        .collect();
    let err = percent_rms(&b, &fitted).map_err(|e| anyhow!("trial {}: {e}", trial.name))?;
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
fn folder(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot read the folder", dir.display()))?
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
        bail!(
            "{}: no recordings (.csv, .ddf, .sto, .mot) in the folder",
            dir.display()
        );
    }
    Ok(v)
}

#[allow(clippy::too_many_arguments, clippy::neg_cmp_op_on_partial_ord)]
pub fn screen_cmd(
    references: &[PathBuf],
    trial: Option<&Path>,
    trials_dir: Option<&Path>,
    threshold: f64,
    sel: &Columns,
    out: Option<&Path>,
    json: bool,
) -> Result<()> {
    if references.is_empty() {
        bail!("give at least one --reference");
    }
    if !(threshold > 0.0) {
        bail!("--threshold {threshold}: must be a positive percentage");
    }
    let refs: Vec<Force> = references
        .iter()
        .map(|p| read_force(p, sel))
        .collect::<Result<_>>()?;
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
    if paths.is_empty() {
        bail!("give --trial FILE or --trials FOLDER");
    }
    myolab_io::output::Outputs::new()
        .reads_all("--reference", references)
        .reads_all("trial", &paths)
        .maybe_file("--out", out)
        .check()?;
    let results: Vec<Screened> = paths
        .iter()
        .map(|p| screen_one(&refs, &read_force(p, sel)?, threshold))
        .collect::<Result<_>>()?;
    if let Some(o) = out {
        let mut s = String::from("trial,accepted,percent_rms,samples");
        for r in &refs {
            write!(s, ",weight:{0},fraction:{0}", r.name).expect("string write");
        }
        s.push('\n');
        for r in &results {
            write!(
                s,
                "{},{},{:.4},{}",
                r.trial, r.accepted, r.percent_rms, r.samples
            )
            .expect("string write");
            for c in &r.contributions {
                write!(s, ",{:.6},{:.4}", c.weight, c.fraction).expect("string write");
            }
            s.push('\n');
        }
        myolab_io::atomic::write_string_atomic(o, &s)?;
    }
    if json {
        let accepted = results.iter().filter(|r| r.accepted).count();
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "threshold": threshold,
                "references": references,
                "accepted": accepted,
                "rejected": results.len() - accepted,
                "trials": results,
            }))?
        );
        return Ok(());
    }
    for r in &results {
        let parts: Vec<String> = r
            .contributions
            .iter()
            .map(|c| format!("{} {:.1} %", c.reference, 100.0 * c.fraction))
            .collect();
        println!(
            "{:<32} {} percent RMS {:>6.2} % (threshold {threshold} %); force from {}",
            r.trial,
            if r.accepted { "ACCEPT" } else { "REJECT" },
            r.percent_rms,
            parts.join(", ")
        );
    }
    Ok(())
}
