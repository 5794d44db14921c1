//! The catalogue of models (`myolab models`): every model kind, its parameters with units,
//! defaults, meanings and sources.

use myolab_core::model::{presets, FourElement, ParamInfo, TwoElement};
use serde::Serialize;

/// One model kind.
#[derive(Debug, Clone, Serialize)]
pub struct ModelDoc {
    pub kind: &'static str,
    pub summary: &'static str,
    pub source: &'static str,
    pub state: &'static str,
    pub presets: Vec<String>,
    /// The defaults' table: the first preset's values.
    pub parameters: Vec<ParamDoc>,
    /// The other presets' values, each with what it rests on (two_element only: the history
    /// kinds start from the same presets).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub other_presets: Vec<PresetDoc>,
}

/// A preset besides the default, and its table.
#[derive(Debug, Clone, Serialize)]
pub struct PresetDoc {
    pub name: &'static str,
    pub muscle: &'static str,
    pub parameters: Vec<ParamDoc>,
}

/// One parameter of a model.
#[derive(Debug, Clone, Serialize)]
pub struct ParamDoc {
    pub name: String,
    pub unit: &'static str,
    pub default: f64,
    pub basis: myolab_core::model::Basis,
    pub meaning: String,
    pub source: String,
}

impl From<ParamInfo> for ParamDoc {
    fn from(p: ParamInfo) -> Self {
        Self {
            name: p.name.into(),
            unit: p.unit,
            default: p.default,
            basis: p.basis,
            meaning: p.meaning.into(),
            source: p.source.into(),
        }
    }
}

/// An OpenSim muscle's properties with OpenSim 4.6's defaults, from its parameter struct
/// (whose field names are OpenSim's property names; a curve object's as `Curve.property`;
/// optional properties left unset are omitted).
fn opensim_params(defaults: serde_json::Value) -> Vec<ParamDoc> {
    fn unit(name: &str) -> &'static str {
        match name {
            "max_isometric_force" => "N",
            "optimal_fiber_length" | "tendon_slack_length" => "m",
            "pennation_angle_at_optimal" | "maximum_pennation_angle" => "rad",
            "activation_time_constant" | "deactivation_time_constant" => "s",
            "max_contraction_velocity" => "l_opt/s",
            _ => "-",
        }
    }
    let mut out = Vec::new();
    let mut add = |name: String, leaf: &str, v: &serde_json::Value| {
        if let Some(x) = v.as_f64() {
            out.push(ParamDoc {
                unit: unit(leaf),
                default: x,
                basis: myolab_core::model::Basis::Assumed,
                meaning: "OpenSim property of the same name (docs/models.md §9)".into(),
                source: "OpenSim 4.6 default".into(),
                name,
            });
        }
    };
    if let serde_json::Value::Object(m) = defaults {
        for (k, v) in &m {
            match v {
                serde_json::Value::Object(inner) => {
                    for (k2, v2) in inner {
                        add(format!("{k}.{k2}"), k2, v2);
                    }
                }
                _ => add(k.clone(), k, v),
            }
        }
    }
    out
}

fn two_element_presets() -> Vec<String> {
    presets::two_element_names()
        .into_iter()
        .map(Into::into)
        .collect()
}

/// Every model myolab simulates, in the order `myolab models` lists them.
pub fn models() -> Vec<ModelDoc> {
    let insects: Vec<String> = presets::BLUEMEL_TABLE1
        .iter()
        .map(|m| format!("stick_insect_{}", m.0))
        .collect();
    vec![
        ModelDoc {
            other_presets: presets::TWO_ELEMENT_PRESETS[1..]
                .iter()
                .map(|p| PresetDoc {
                    name: p.name,
                    muscle: p.muscle,
                    parameters: (p.info)().into_iter().map(Into::into).collect(),
                })
                .collect(),
            kind: "two_element",
            summary: "contractile element (Otten force-length × Hill force-velocity) in series with a piecewise-exponential tendon; forces in N",
            source: "Perreault, Heckman & Sandercock, eq. 1; curves: Otten 1987, Hill 1938, Thelen 2003 (tendon form)",
            state: "fibre_length_mm",
            presets: two_element_presets(),
            parameters: TwoElement::parameter_info().into_iter().map(Into::into).collect(),
        },
        ModelDoc {
            other_presets: vec![],
            kind: "two_element_titin",
            summary: "two_element with a titin element that binds while active: after an active stretch it carries k·s (s: the stretch taken while bound), releasing with τ_r once the muscle relaxes (residual and passive force enhancement); forces in N",
            source: "reduced sticky-spring titin after Rode, Siebert & Blickhan 2009 (J Theor Biol 259:350); myolab's form, docs/models.md §11",
            state: "fibre_length_mm, titin_bound_stretch_mm",
            presets: two_element_presets(),
            parameters: TwoElement::parameter_info()
                .into_iter()
                .chain(myolab_core::model::history::TitinParams::parameter_info())
                .map(Into::into)
                .collect(),
        },
        ModelDoc {
            other_presets: vec![],
            kind: "two_element_enhanced",
            summary: "two_element with phenomenological history terms: the active force scaled by 1 + c_fe·e/l_opt − c_fd·w (e: stretch while active; w: work of active shortening), fading with τ_h once relaxed (force enhancement after stretch, depression after shortening; no passive enhancement); forces in N",
            source: "after McGowan, Neptune & Herzog 2013 (J Biomech 46:151) and McGowan et al. 2010; myolab's form, docs/models.md §12",
            state: "fibre_length_mm, active_stretch_mm, active_shortening_work",
            presets: two_element_presets(),
            parameters: TwoElement::parameter_info()
                .into_iter()
                .chain(myolab_core::model::history::EnhancementParams::parameter_info())
                .map(Into::into)
                .collect(),
        },
        ModelDoc {
            other_presets: vec![],
            kind: "four_element",
            summary: "CE ∥ PE ∥ asymmetric damper, in series with a quadratic SE; D-line mass (stiff under the default [model] mass_reading = \"physical\"; \"normalized_force\" is the reading the paper's 1 ms improved Euler can run, docs/models.md §5.2); forces in mN",
            source: "Blümel et al. 2012, eqs. 5-14 and Fig. 1",
            state: "ce_length_mm, ce_velocity_mm_per_s",
            presets: insects.clone(),
            parameters: FourElement::parameter_info().into_iter().map(Into::into).collect(),
        },
        ModelDoc {
            other_presets: vec![],
            kind: "four_element_massless",
            summary: "four_element without the D-line mass: force balance solved for the CE velocity in closed form; what `myolab characterize --model four_element` fits and `myolab predict` simulates",
            source: "massless limit of Blümel et al. 2012",
            state: "ce_length_mm",
            presets: insects,
            parameters: FourElement::parameter_info().into_iter().map(Into::into).collect(),
        },
        ModelDoc {
            other_presets: vec![],
            kind: "van_soest_hatze",
            summary: "van Soest & Bobbert's Hill model (CE with Hill's a and b, force-length parabola with exponential tails, eccentric branch to fasymp) ∥ quadratic PEE, in series with a quadratic SEE, driven by Hatze's length-dependent calcium dynamics from blocks of stimulation (one per pulse train); SI units; a muscle file holds the authors' keys (`myolab predict`); defaults are Reuvers & Kistemaker's rat 1",
            source: "van Soest & Bobbert 1993 (Biol Cybern 69:195); Hatze 1981; Reuvers & Kistemaker 2025 (bioRxiv 10.1101/2025.09.29.678508), equal to their simulations (tests/reuvers.rs)",
            state: "gamma (relative free calcium), lce_rel (CE length ÷ optimum)",
            presets: vec![],
            parameters: myolab_core::model::van_soest_hatze::VanSoestHatze::parameter_info().into_iter().map(Into::into).collect(),
        },
        ModelDoc {
            other_presets: vec![],
            kind: "stimulus_activation",
            summary: "activation from a recording's own stimulus times: a pulse of the active-state width per stimulus, delayed by the EMD, through first-order (τ_act, τ_deact) or low-pass (τ) dynamics with gain 1; the activation of `myolab characterize` and `myolab predict`",
            source: "Zajac 1989 (first-order activation); Blümel et al. 2012 eqs. 3-4 (pulse raster, low-pass); myolab's parameterisation, docs/characterize.md",
            state: "activation (solved exactly, piecewise exponential)",
            presets: vec![],
            parameters: myolab_core::activation::StimulusActivation::parameter_info().into_iter().map(Into::into).collect(),
        },
        ModelDoc {
            other_presets: vec![],
            kind: "Thelen2003Muscle",
            summary: "OpenSim's Thelen 2003 muscle, elastic tendon, fixed-width pennation; SI units; `myolab osim` simulates it from an .osim file",
            source: "Thelen 2003, J Biomech Eng 125:70; OpenSim 4.6 (equal to its outputs, tests/opensim_thelen_parity.rs)",
            state: "activation, fiber_length_m",
            presets: vec![],
            parameters: opensim_params(serde_json::to_value(myolab_core::model::opensim::thelen::ThelenParams::default()).unwrap_or_default()),
        },
        ModelDoc {
            other_presets: vec![],
            kind: "Millard2012EquilibriumMuscle",
            summary: "OpenSim's Millard 2012 muscle: quintic-Bézier curves, fibre damping, elastic tendon, fixed-width pennation; SI units",
            source: "Millard et al. 2013, J Biomech Eng 135:021005; OpenSim 4.6 (tests/opensim_millard_parity.rs)",
            state: "activation, fiber_length_m",
            presets: vec![],
            parameters: opensim_params(serde_json::to_value(myolab_core::model::opensim::millard::MillardParams::default()).unwrap_or_default()),
        },
        ModelDoc {
            other_presets: vec![],
            kind: "DeGrooteFregly2016Muscle",
            summary: "OpenSim's De Groote 2016 muscle, explicit tendon-force state, fixed-width pennation; SI units",
            source: "De Groote et al. 2016, Ann Biomed Eng 44:2922; OpenSim 4.6 (tests/opensim_degroote_parity.rs)",
            state: "activation, normalized_tendon_force",
            presets: vec![],
            parameters: opensim_params(serde_json::to_value(myolab_core::model::opensim::degroote::DeGrooteParams::default()).unwrap_or_default()),
        },
    ]
}
