//! What characterize needs to know of each model family: its presets, its length scale and
//! reference length, and which of its parameters each stage frees.

use crate::muscle::Model;
use myolab_core::model::{
    presets, FourElementMassless, FourElementParams, TwoElement, TwoElementParams,
};
use myolab_fit::trace::TraceModel;
use myolab_fit::Bound;
use serde::Serialize;

/// The model characterize fits (`--model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// The two-element Hill model (forces in N, lengths relative to l_opt).
    TwoElement,
    /// Blümel et al.'s four-element model in its massless limit (forces in mN, lengths in
    /// absolute mm: its force-length curve is the stick insect's, fixed in millimetres).
    FourElement,
}

impl ModelKind {
    /// `two_element`, or `four_element` (also spelt `four_element_massless`, the kind its
    /// muscle files record).
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "two_element" => Some(ModelKind::TwoElement),
            "four_element" | "four_element_massless" => Some(ModelKind::FourElement),
            _ => None,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            ModelKind::TwoElement => "two_element",
            ModelKind::FourElement => "four_element",
        }
    }

    /// The presets characterize starts this model from.
    pub fn presets(self) -> Vec<String> {
        match self {
            ModelKind::TwoElement => TwoElement::preset_names(),
            ModelKind::FourElement => FourElementMassless::preset_names(),
        }
    }

    /// The preset used when none is named: cat soleus, stick-insect muscle A.
    pub fn default_preset(self) -> &'static str {
        match self {
            ModelKind::TwoElement => "cat_soleus",
            ModelKind::FourElement => "stick_insect_A",
        }
    }
}

/// A model family characterize fits.
pub(super) trait Family: TraceModel + Into<Model> {
    fn preset(name: &str) -> Option<Self::Params>;
    fn preset_names() -> Vec<String>;
    /// The length (mm) the thresholds on lengths are fractions of: l_opt, or the
    /// four-element CE's optimal length at full activation.
    fn length_scale_mm(p: &Self::Params) -> f64;
    /// The muscle-tendon length (mm) with the contractile element at that length and the
    /// series element unloaded: the reference length of a recording whose offset is not fitted.
    fn reference_mtu_mm(p: &Self::Params) -> f64;
    /// The name of F_max, and its unit in newtons (1 for N, 1e-3 for mN).
    const F_MAX: (&'static str, f64);
    /// Whether the model's force-length curve scales with its length scale (the two-element
    /// model's, in l_opt), so that a data-driven start may move it; the four-element
    /// model's is fixed in millimetres.
    const SCALES_WITH_LENGTH: bool = false;
    /// How much of a fibre length change the muscle-tendon length sees (the cosine of the
    /// pennation angle).
    fn length_projection(_p: &Self::Params) -> f64 {
        1.0
    }
    /// The length scale's parameter name, where it is one ([`Family::SCALES_WITH_LENGTH`]).
    const LENGTH_SCALE: &'static str = "";
    /// Set the length scale (mm) a data-driven start found.
    fn set_length_scale_mm(_p: &mut Self::Params, _mm: f64) {}
    /// The rest of the data-driven start, from the fastest shortening under stimulation (mm/s).
    fn start_speed(_p: &mut Self::Params, _fastest_shortening_mm_per_s: f64) {}
    /// The passive stage's parameters; `p` moved where the fit can leave it (a parallel
    /// element of zero level has no gradient in its shape).
    fn passive(p: &mut Self::Params) -> Vec<(String, Bound)>;
    /// The force-length stage's shape parameters (besides F_max and the offset); `shape`:
    /// five or more lengths over 0.3 of the length scale, which determine more than a width.
    fn force_length(shape: bool) -> Vec<(String, Bound)>;
    /// The series element's compliance.
    const SERIES: (&'static str, Bound);
    /// What shortening under stimulation determines.
    fn shortening() -> Vec<(String, Bound)>;
    /// What lengthening under stimulation alone determines.
    fn lengthening() -> Vec<(String, Bound)>;
    /// The parameters reported as assumed when not fitted (or given).
    const REPORTED: &'static [&'static str];
    /// The preset made a given muscle's before the given values are written in: the
    /// two-element model scales its tendon slack length with a given l_opt.
    fn scale_to_given(_p: &mut Self::Params, _given: &[(String, f64)]) {}
}

fn named(v: &[(&str, Bound)]) -> Vec<(String, Bound)> {
    v.iter().map(|(n, b)| (n.to_string(), *b)).collect()
}

impl Family for TwoElement {
    fn preset(name: &str) -> Option<TwoElementParams> {
        presets::two_element(name)
    }
    fn preset_names() -> Vec<String> {
        presets::two_element_names()
            .into_iter()
            .map(Into::into)
            .collect()
    }
    fn length_scale_mm(p: &TwoElementParams) -> f64 {
        p.l_opt_mm
    }
    fn reference_mtu_mm(p: &TwoElementParams) -> f64 {
        p.l_opt_mm * p.pennation_deg.to_radians().cos() + p.tendon_slack_mm
    }
    const F_MAX: (&'static str, f64) = ("f_max_n", 1.0);
    const SCALES_WITH_LENGTH: bool = true;
    fn set_length_scale_mm(p: &mut TwoElementParams, mm: f64) {
        p.l_opt_mm = mm;
    }
    /// v_max at least 1.5 times the fastest shortening (the fibre cannot outrun it).
    fn start_speed(p: &mut TwoElementParams, v: f64) {
        p.v_max_lopt_per_s = p.v_max_lopt_per_s.max(1.5 * v / p.l_opt_mm);
    }
    fn passive(p: &mut TwoElementParams) -> Vec<(String, Bound)> {
        if p.pe_scale == 0.0 {
            p.pe_scale = 0.05;
        }
        named(&[("pe_scale", Bound::Positive), ("pe_shape", Bound::Positive)])
    }
    fn force_length(shape: bool) -> Vec<(String, Bound)> {
        let mut f = named(&[("fl_omega", Bound::Positive)]);
        if shape {
            // ρ ≥ 1 keeps the curve differentiable at its peak (OttenForceLength::new)
            f.extend(named(&[
                ("fl_beta", Bound::Positive),
                ("fl_rho", Bound::Interval(1.0, 8.0)),
            ]));
        }
        f
    }
    /// Up to a strain of 1 at F_max: the series element of a lever preparation lumps tendon,
    /// aponeurosis, cross-bridges and the clamp or thread, and rat 1's quick releases ended
    /// on the tendon's 0.3 (the bound this was before).
    const SERIES: (&'static str, Bound) = ("tendon_strain_at_fmax", Bound::Interval(0.001, 1.0));
    fn shortening() -> Vec<(String, Bound)> {
        named(&[
            ("v_max_lopt_per_s", Bound::Positive),
            ("fv_curvature", Bound::Positive),
        ])
    }
    fn lengthening() -> Vec<(String, Bound)> {
        named(&[
            ("fv_f_ecc", Bound::Interval(1.0, 5.0)),
            ("fv_ecc_slope_ratio", Bound::Positive),
        ])
    }
    const REPORTED: &'static [&'static str] = &[
        "l_opt_mm",
        "tendon_slack_mm",
        "tendon_strain_at_fmax",
        "fl_omega",
        "fl_beta",
        "fl_rho",
        "v_max_lopt_per_s",
        "fv_curvature",
        "fv_f_ecc",
        "fv_ecc_slope_ratio",
        "pe_scale",
        "pe_shape",
    ];
    /// A given l_opt scales the tendon slack length with it (unless that is given too),
    /// keeping the preset's tendon-to-fibre ratio, as OpenSim's scaling keeps the ratio of
    /// tendon slack length to optimal fibre length.
    fn scale_to_given(p: &mut TwoElementParams, given: &[(String, f64)]) {
        let has = |n: &str| given.iter().any(|g| g.0 == n);
        if let Some((_, l)) = given.iter().find(|g| g.0 == "l_opt_mm") {
            if !has("tendon_slack_mm") {
                p.tendon_slack_mm *= l / p.l_opt_mm;
            }
        }
    }
}

impl Family for FourElementMassless {
    fn preset(name: &str) -> Option<FourElementParams> {
        let mut c = name.strip_prefix("stick_insect_")?.chars();
        match (c.next(), c.next()) {
            (Some(m), None) => presets::stick_insect(m),
            _ => None,
        }
    }
    fn preset_names() -> Vec<String> {
        presets::BLUEMEL_TABLE1
            .iter()
            .map(|m| format!("stick_insect_{}", m.0))
            .collect()
    }
    fn length_scale_mm(p: &FourElementParams) -> f64 {
        p.optimal_ce_length_mm()
            .expect("characterize checks the preset and the given values before")
    }
    /// The quadratic series element is slack at zero length: the reference is the CE's
    /// optimal length itself.
    fn reference_mtu_mm(p: &FourElementParams) -> f64 {
        Self::length_scale_mm(p)
    }
    const F_MAX: (&'static str, f64) = ("f_max_mn", 1e-3);
    fn passive(p: &mut FourElementParams) -> Vec<(String, Bound)> {
        if p.k1_un == 0.0 {
            p.k1_un = 1.0;
        }
        named(&[("k1_un", Bound::Positive), ("k2_per_mm", Bound::Positive)])
    }
    /// Blümel's curve has one shape parameter, its width.
    fn force_length(_shape: bool) -> Vec<(String, Bound)> {
        named(&[("curv_omega", Bound::Positive)])
    }
    const SERIES: (&'static str, Bound) = ("k3_per_mm2", Bound::Positive);
    fn shortening() -> Vec<(String, Bound)> {
        named(&[
            ("v_max_scale_mm_per_s", Bound::Positive),
            ("c_pos", Bound::Positive),
        ])
    }
    /// `c_neg < −1` (`BluemelForceVelocity::new`): within (−50, −1).
    fn lengthening() -> Vec<(String, Bound)> {
        named(&[
            ("v_max_neg_mm_per_s", Bound::Positive),
            ("c_neg", Bound::Interval(-50.0, -1.0)),
        ])
    }
    /// Every parameter but F_max, which every stage but the passive one fits.
    const REPORTED: &'static [&'static str] = FourElementParams::NAMES.split_at(1).1;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_a_family_frees_or_reports_is_its_own() {
        fn check<F: Family>() {
            let mut p = F::preset(&F::preset_names()[0]).expect("its first preset");
            let mut all = F::passive(&mut p);
            all.extend(F::force_length(true));
            all.extend(F::shortening());
            all.extend(F::lengthening());
            all.push((F::SERIES.0.into(), F::SERIES.1));
            all.push((F::F_MAX.0.into(), Bound::Positive));
            all.extend(F::REPORTED.iter().map(|n| (n.to_string(), Bound::Free)));
            for (n, _) in all {
                assert!(F::names().contains(&n.as_str()), "{n} of {}", F::KIND);
                assert!(F::get(&p, &n).is_some(), "{n}");
            }
            for name in F::preset_names() {
                F::build(F::preset(&name).unwrap()).unwrap();
            }
            assert!(F::preset("no_such_muscle").is_none());
        }
        check::<TwoElement>();
        check::<FourElementMassless>();
        assert!(FourElementMassless::preset("stick_insect_AB").is_none());
        // muscle A's CE optimum, the stick insect's reference length
        let a = FourElementMassless::preset("stick_insect_A").unwrap();
        assert!((FourElementMassless::reference_mtu_mm(&a) - 1.467).abs() < 0.01);
    }
}
