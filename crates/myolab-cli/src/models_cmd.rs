//! `myolab models`.

use anyhow::Result;
use myolab_core::model::{FourElement, ParamInfo, TwoElement};
use serde::Serialize;

#[derive(Serialize)]
struct ModelDoc {
    kind: &'static str,
    summary: &'static str,
    source: &'static str,
    state: &'static str,
    presets: Vec<String>,
    parameters: Vec<ParamInfo>,
}

fn docs() -> Vec<ModelDoc> {
    let insects: Vec<String> = myolab_core::model::presets::BLUEMEL_TABLE1
        .iter()
        .map(|m| format!("stick_insect_{}", m.0))
        .collect();
    vec![
        ModelDoc {
            kind: "two_element",
            summary: "contractile element (Otten force-length × Hill force-velocity) in series with a piecewise-exponential tendon; forces in N",
            source: "Perreault, Heckman & Sandercock, eq. 1; curves: Otten 1987, Hill 1938, Thelen 2003 (tendon form)",
            state: "fibre_length_mm",
            presets: vec!["cat_soleus".into()],
            parameters: TwoElement::parameter_info(),
        },
        ModelDoc {
            kind: "four_element",
            summary: "CE ∥ PE ∥ asymmetric damper, in series with a quadratic SE; D-line mass (stiff); forces in mN",
            source: "Blümel et al. 2012, eqs. 5-14 and Fig. 1",
            state: "ce_length_mm, ce_velocity_mm_per_s",
            presets: insects.clone(),
            parameters: FourElement::parameter_info(),
        },
        ModelDoc {
            kind: "four_element_massless",
            summary: "four_element without the D-line mass: force balance solved for the CE velocity in closed form",
            source: "massless limit of Blümel et al. 2012",
            state: "ce_length_mm",
            presets: insects,
            parameters: FourElement::parameter_info(),
        },
    ]
}

pub fn print(json: bool) -> Result<()> {
    let d = docs();
    if json {
        println!("{}", serde_json::to_string_pretty(&d)?);
        return Ok(());
    }
    for m in d {
        println!(
            "{}\n  {}\n  source: {}\n  state: {}\n  presets: {}",
            m.kind,
            m.summary,
            m.source,
            m.state,
            m.presets.join(", ")
        );
        println!(
            "  {:<30} {:>12}  {:<11} meaning — source",
            "parameter", "default", "unit"
        );
        for p in m.parameters {
            println!(
                "  {:<30} {:>12.6}  {:<11} {} — {}",
                p.name, p.default, p.unit, p.meaning, p.source
            );
        }
        println!();
    }
    println!("activation dynamics: low_pass (tau_s | filter [+ filter_dt_s], scaling), first_order (tau_act_s, tau_deact_s, scaling), prescribed (path), constant (value)");
    println!("boundaries: isometric (length_mm), length_controlled (length: constant | ramp | sine | band_limited | file), isotonic (set_length_mm, threshold_force_mn | threshold_force_n)");
    println!("integrators: rk4 (step_s), heun (step_s), dormand_prince (rtol, atol, max_step_s), sdirk2 (step_s, newton_tol)");
    Ok(())
}
