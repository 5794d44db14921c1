//! `myolab study bluemel`: runs [`myolab_pipeline::study::bluemel`] and prints its summary.

use anyhow::Result;
use std::path::Path;

pub fn bluemel_cmd(
    config: Option<&Path>,
    out: &Path,
    threads: Option<usize>,
    json: bool,
) -> Result<()> {
    let o = myolab_pipeline::study::bluemel::run(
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
    for c in &o.stats.configurations {
        println!(
            "({}) {:<62} NRMSD both {:>6.2} ± {:<5.2} isometric {:>6.2}  isotonic {:>6.2}",
            c.config, c.description, c.both.mean, c.both.sd, c.isometric.mean, c.isotonic.mean
        );
    }
    println!(
        "rm-ANOVA across configurations: p = {:.3e} (GG {:.3e}); {} tasks run, {} loaded, {:.2} s -> {}",
        o.stats.configs_both.p,
        o.stats.configs_both.p_gg,
        o.results.tasks_run,
        o.results.tasks_loaded,
        o.seconds,
        out.join("report.md").display()
    );
    Ok(())
}
