//! `myolab models`: prints the catalogue ([`myolab_pipeline::catalogue`]).

use anyhow::Result;
use myolab_pipeline::catalogue::ParamDoc;

/// One table of parameters, each with what its value rests on.
fn table(value: &str, rows: &[ParamDoc]) {
    println!(
        "  {:<30} {:>12}  {:<11} {:<9} meaning — source",
        "parameter", value, "unit", "basis"
    );
    for p in rows {
        println!(
            "  {:<30} {:>12.6}  {:<11} {:<9} {} — {}",
            p.name,
            p.default,
            p.unit,
            p.basis.as_str(),
            p.meaning,
            p.source
        );
    }
}

pub fn print(json: bool) -> Result<()> {
    let d = myolab_pipeline::catalogue::models();
    if json {
        println!("{}", serde_json::to_string_pretty(&d)?);
        return Ok(());
    }
    for m in d {
        println!(
            "{}\n  {}\n  source: {}\n  state: {}",
            m.kind, m.summary, m.source, m.state
        );
        if !m.presets.is_empty() {
            println!("  presets: {}", m.presets.join(", "));
        }
        table("default", &m.parameters);
        for preset in &m.other_presets {
            println!("  preset {}: {}", preset.name, preset.muscle);
            table("value", &preset.parameters);
        }
        println!();
    }
    println!("activation dynamics: low_pass (tau_s | filter [+ filter_dt_s], scaling, eq3_reading = zero_order_hold | literal), first_order (tau_act_s, tau_deact_s, scaling), prescribed (path), constant (value)");
    println!("boundaries: isometric (length_mm), length_controlled (length: constant | ramp | sine | band_limited [replay_bandwidth_hz] | file), isotonic (set_length_mm, threshold_force_mn | threshold_force_n)");
    println!("integrators: rk4 (step_s), heun (step_s), dormand_prince (rtol, atol, max_step_s), sdirk2 (step_s, newton_tol), rodas3 (rtol, atol, max_step_s)");
    Ok(())
}
