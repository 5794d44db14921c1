//! `myolab compare PLAN... [--out DIR] [--json]`: a shell over
//! [`myolab_pipeline::compare`]: checks the outputs, runs, writes the table and figures,
//! prints.

use anyhow::Result;
use myolab_io::atomic::write_string_atomic;
use myolab_io::output::{Outputs, StagedDir};
use myolab_pipeline::compare::compare;
use myolab_pipeline::validate::file_stem;
use std::path::{Path, PathBuf};

/// Begin the `--out` folder of a comparison with its three tables (JSON, CSV, Markdown); the
/// caller adds what else it writes and commits it.
fn write_tables(dir: &Path, json: &str, csv: &str, markdown: &str) -> Result<StagedDir> {
    let staged = StagedDir::begin(dir, "compare")?;
    write_string_atomic(&staged.path().join("compare.json"), json)?;
    write_string_atomic(&staged.path().join("compare.csv"), csv)?;
    write_string_atomic(&staged.path().join("compare.md"), markdown)?;
    Ok(staged)
}

pub fn compare_cmd(plans: &[PathBuf], out: Option<&Path>, json: bool) -> Result<()> {
    Outputs::new()
        .reads_all("plan", plans)
        .maybe_dir("--out", out)
        .check()?;
    let c = compare(plans, Some(&|s: &str| eprintln!("{s}")))?;
    for w in &c.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(dir) = out {
        let staged = write_tables(
            dir,
            &serde_json::to_string_pretty(&c)?,
            &c.csv(),
            &c.markdown(),
        )?;
        for (i, t) in c.trials.iter().enumerate() {
            write_string_atomic(
                &staged.path().join(format!("{}.svg", file_stem(t))),
                &c.figure(i).to_svg(),
            )?;
        }
        staged.commit()?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        print!("{}", c.markdown());
        if let Some(dir) = out {
            println!("-> {}", dir.display());
        }
    }
    Ok(())
}

/// `myolab compare MUSCLE... --recordings R...`: muscle files predicting the same recordings
/// ([`myolab_pipeline::compare_muscles`]).
pub fn compare_muscles_cmd(
    muscles: &[PathBuf],
    recordings: &[PathBuf],
    sel: &crate::recordings_cmd::Columns,
    fmax_n: Option<f64>,
    out: Option<&Path>,
    json: bool,
) -> Result<()> {
    if let Some(f) = fmax_n {
        if !(f.is_finite() && f > 0.0) {
            anyhow::bail!("--fmax-n {f}: must be a finite force > 0 (N)");
        }
    }
    Outputs::new()
        .reads_all("muscle file", muscles)
        .reads_all(
            "recording",
            &myolab_pipeline::muscle::input_files(recordings),
        )
        .maybe_dir("--out", out)
        .check()?;
    let c = myolab_pipeline::compare_muscles::compare_muscles(
        muscles,
        recordings,
        &sel.map()?,
        fmax_n,
    )?;
    for w in &c.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(dir) = out {
        write_tables(
            dir,
            &serde_json::to_string_pretty(&c)?,
            &c.csv(),
            &c.markdown(),
        )?
        .commit()?;
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        print!("{}", c.markdown());
    }
    Ok(())
}
