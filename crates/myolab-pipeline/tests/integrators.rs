//! The `[integrator]` table's methods on a shipped example: `rodas3` runs the stiff
//! four-element model under the isotonic lever and agrees with a converged SDIRK2 run.

use myolab_pipeline::experiment::experiment_from_text;
use myolab_pipeline::run_experiment;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The example's force trace with the `[integrator]` table `table` appended.
fn force_with(table: &str) -> Result<Vec<f64>, String> {
    let path = repo().join("examples/stick-insect-isotonic.toml");
    let text = std::fs::read_to_string(&path).unwrap() + "\n[integrator]\n" + table;
    let exp = experiment_from_text(&path, &text, &[]).map_err(|e| e.to_string())?;
    let out = run_experiment(&exp, path.parent().unwrap()).map_err(|e| e.to_string())?;
    Ok(out.sim.trace.column_starting("force_").unwrap().1.to_vec())
}

#[test]
fn rodas3_agrees_with_converged_sdirk2_on_the_isotonic_example() {
    let reference = force_with("kind = \"sdirk2\"\nstep_s = 1e-5").unwrap();
    let rodas = force_with("kind = \"rodas3\"\nrtol = 1e-3\natol = 1e-8").unwrap();
    let sdirk_1ms = force_with("kind = \"sdirk2\"\nstep_s = 1e-3").unwrap();
    let diff = |a: &[f64]| {
        a.iter()
            .zip(&reference)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let (e_rodas, e_sdirk) = (diff(&rodas), diff(&sdirk_1ms));
    println!("max force error: rodas3 rtol 1e-3 {e_rodas:.3e} mN, sdirk2 1 ms {e_sdirk:.3e} mN");
    assert!(e_rodas < 0.01, "{e_rodas} mN");
    // more accurate than the model's default integrator
    assert!(e_rodas < e_sdirk, "{e_rodas} vs {e_sdirk}");
}

#[test]
fn rodas3_settings_are_checked_by_key() {
    let e = force_with("kind = \"rodas3\"\nrtol = -1.0").unwrap_err();
    assert!(e.contains("rtol") && e.contains("-1"), "{e}");
    let e =
        force_with("kind = \"rodas3\"\nrtol = 1e-12\natol = 1e-15\nmax_steps = 20").unwrap_err();
    assert!(e.contains("more than 20 steps"), "{e}");
    let e = force_with("kind = \"rodas3\"\nstep_s = 1e-3").unwrap_err();
    assert!(e.contains("step_s"), "{e}");
}

/// Issue 37 item 8: a fixed step longer than the output interval is refused by key, not run
/// silently at the interval.
#[test]
fn a_fixed_step_longer_than_the_output_interval_is_refused() {
    for kind in ["rk4", "heun", "sdirk2"] {
        let e = force_with(&format!("kind = \"{kind}\"\nstep_s = 5e-3")).unwrap_err();
        assert!(
            e.contains("step_s") && e.contains("longer than the output interval"),
            "{kind}: {e}"
        );
    }
    // the interval itself is a step
    assert!(force_with("kind = \"sdirk2\"\nstep_s = 1e-3").is_ok());
}
