//! `myolab screen`: the pipeline's screening ([`myolab_pipeline::screen`], Perreault et al.
//! II.D) with the CLI's table and printout.

use crate::recordings_cmd::Columns;
use anyhow::{bail, Result};
use myolab_pipeline::screen::{screen, trial_paths, Screening};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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
    let paths = trial_paths(references, trial, trials_dir)?;
    if paths.is_empty() {
        bail!("give --trial FILE or --trials FOLDER");
    }
    myolab_io::output::Outputs::new()
        .reads_all("--reference", references)
        .reads_all("trial", &paths)
        .maybe_file("--out", out)
        .check()?;
    let results = screen(references, &paths, threshold, &sel.map()?)?;
    if let Some(o) = out {
        let mut s = String::from("trial,accepted,percent_rms,samples");
        // the references' names as every result lists them, in order
        for c in results.first().map_or(&[][..], |r| &r.contributions[..]) {
            write!(s, ",weight:{0},fraction:{0}", c.reference).expect("string write");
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
        let report = Screening::new(threshold, references, results);
        println!("{}", serde_json::to_string_pretty(&report)?);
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
