//! `myolab study perreault`: runs [`myolab_pipeline::study::perreault`] and prints its
//! summary.

use anyhow::Result;
use myolab_pipeline::study::perreault::err_of;
use myolab_study::perreault::{PERTURBATIONS, RATES_HZ};
use std::path::Path;

pub fn perreault_cmd(
    config: Option<&Path>,
    out: &Path,
    threads: Option<usize>,
    json: bool,
) -> Result<()> {
    let o = myolab_pipeline::study::perreault::run(
        config,
        out,
        &myolab_pipeline::study::Execution::local(threads),
    )?;
    for w in &o.warnings {
        eprintln!("warning: {w}");
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&o.summary)?);
        return Ok(());
    }
    let r = &o.results;
    println!("percent RMS error, constant-interval stimulation:");
    print!("  {:<14}", "perturbation");
    for rate in RATES_HZ {
        print!(" {:>8}", format!("{rate} Hz"));
    }
    println!();
    for p in &PERTURBATIONS {
        print!("  {:<14}", p.key());
        for rate in RATES_HZ {
            print!(" {:>7.1}%", err_of(&r.electrical, rate, false, p));
        }
        println!();
    }
    let accepted = r.screening.iter().filter(|s| s.accepted).count();
    println!(
        "screening: {accepted} of {} natural trials accepted (threshold {} %); {} tasks run, {} loaded, {:.1} s -> {}",
        r.screening.len(),
        o.threshold_percent,
        r.tasks_run,
        r.tasks_loaded,
        o.seconds,
        out.join("report.md").display()
    );
    Ok(())
}
