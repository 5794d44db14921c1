//! Parameter presets, each value with its source. "myolab choice" marks a value that the
//! papers do not print and that myolab chose (documented in `docs/models.md`); every value
//! can be overridden in an experiment file.

use crate::model::{Basis, FourElementParams, ParamInfo, TwoElementParams};

/// Pennation angle of cat soleus (deg).
const CAT_PENNATION_DEG: f64 = 7.0;
/// Optimal fibre length of cat soleus (mm).
const CAT_L_OPT_MM: f64 = 38.0;
/// Muscle-tendon length at optimal fibre length (mm).
const CAT_MTU_AT_LOPT_MM: f64 = 65.0;

/// Tendon slack length implied by a 65 mm muscle-tendon unit at `l_opt` with an unloaded
/// tendon: `65 − 38·cos 7°` = 27.28 mm.
pub fn cat_tendon_slack_mm() -> f64 {
    CAT_MTU_AT_LOPT_MM - CAT_L_OPT_MM * CAT_PENNATION_DEG.to_radians().cos()
}

/// Cat soleus, two-element model.
pub fn cat_soleus() -> TwoElementParams {
    TwoElementParams {
        f_max_n: 25.0,
        l_opt_mm: CAT_L_OPT_MM,
        tendon_slack_mm: cat_tendon_slack_mm(),
        pennation_deg: CAT_PENNATION_DEG,
        fl_omega: 1.26,
        fl_beta: 2.30,
        fl_rho: 1.62,
        v_max_lopt_per_s: 4.65,
        fv_curvature:
            crate::element::force_velocity::HillForceVelocity::curvature_from_half_speed_force(
                0.126,
            )
            .expect("0.126 is a valid half-speed force"),
        fv_f_ecc: 1.8,
        fv_ecc_slope_ratio: 2.0,
        tendon_strain_at_fmax: 0.046,
        tendon_k_toe: 3.0,
        force_capacity_floor: 0.01,
        pe_scale: 0.0,
        pe_shape: 5.0,
        pe_slack_lopt: 1.0,
    }
}

/// Activation time constants of the cat-soleus preset (s): activation, deactivation.
pub const CAT_TAU_ACT_S: f64 = 0.113;
pub const CAT_TAU_DEACT_S: f64 = 0.142;
/// Gain of the first-order activation for 1 ms unit pulses in the cat-soleus preset, chosen
/// so that a 100 Hz train settles at a mean activation of about 1 (mean ≈ g·q/(1+q),
/// q = 1 ms·rate·τ_deact/τ_act = 0.126 at 100 Hz). myolab choice; Perreault et al. obtain
/// activation by inversion of isometric force instead.
pub const CAT_PULSE_GAIN: f64 = 9.0;

pub fn cat_soleus_info() -> Vec<ParamInfo> {
    let p = cat_soleus();
    vec![
        ParamInfo { name: "f_max_n", unit: "N", default: p.f_max_n, basis: Basis::Assumed, meaning: "maximum isometric force", source: "myolab choice: round value at the level of the cat-soleus isometric forces in Herzog & Leonard (2002) (22-24 N, shared/data)" },
        ParamInfo { name: "l_opt_mm", unit: "mm", default: p.l_opt_mm, basis: Basis::Measured, meaning: "optimal fibre length", source: "Sacks & Roy (1982) J Morphol 173:185" },
        ParamInfo { name: "tendon_slack_mm", unit: "mm", default: p.tendon_slack_mm, basis: Basis::Derived, meaning: "tendon slack length", source: "derived: 65 mm muscle-tendon unit at l_opt (Sacks & Roy 1982) minus l_opt·cos α" },
        ParamInfo { name: "pennation_deg", unit: "deg", default: p.pennation_deg, basis: Basis::Measured, meaning: "pennation angle (constant)", source: "Sacks & Roy (1982)" },
        ParamInfo { name: "fl_omega", unit: "-", default: p.fl_omega, basis: Basis::Measured, meaning: "force-length width ω", source: "Otten (1987) form; slow-twitch values of Brown, Cheng & Loeb (1999) / Cheng, Brown & Loeb (2000)" },
        ParamInfo { name: "fl_beta", unit: "-", default: p.fl_beta, basis: Basis::Measured, meaning: "force-length skew β", source: "as fl_omega" },
        ParamInfo { name: "fl_rho", unit: "-", default: p.fl_rho, basis: Basis::Measured, meaning: "force-length roundness ρ", source: "as fl_omega" },
        ParamInfo { name: "v_max_lopt_per_s", unit: "l_opt/s", default: p.v_max_lopt_per_s, basis: Basis::Measured, meaning: "maximum shortening velocity", source: "Scott, Brown & Loeb (1996) J Muscle Res Cell Motil 17:207" },
        ParamInfo { name: "fv_curvature", unit: "-", default: p.fv_curvature, basis: Basis::Derived, meaning: "Hill curvature k = a/F0", source: "derived from F_FV(v_max/2) = 0.126 (Scott, Brown & Loeb 1996)" },
        ParamInfo { name: "fv_f_ecc", unit: "F_max", default: p.fv_f_ecc, basis: Basis::Assumed, meaning: "eccentric force asymptote", source: "Katz (1939) J Physiol 96:45: frog sartorius, taken for cat soleus" },
        ParamInfo { name: "fv_ecc_slope_ratio", unit: "-", default: p.fv_ecc_slope_ratio, basis: Basis::Assumed, meaning: "lengthening / shortening slope of F_FV at v = 0", source: "myolab choice (Katz 1939 reports lengthening slopes several times the shortening slope)" },
        ParamInfo { name: "tendon_strain_at_fmax", unit: "-", default: p.tendon_strain_at_fmax, basis: Basis::Measured, meaning: "tendon strain at F_max", source: "Scott & Loeb (1995) J Morphol 224:73" },
        ParamInfo { name: "tendon_k_toe", unit: "-", default: p.tendon_k_toe, basis: Basis::Assumed, meaning: "exponential toe curvature", source: "Thelen (2003) J Biomech Eng 125:70: a generic human value" },
        ParamInfo { name: "force_capacity_floor", unit: "F_max", default: p.force_capacity_floor, basis: Basis::Assumed, meaning: "floor δ of A·F_LT·cos α in the inverse force-velocity: the relaxed muscle pulls δ·F_max; 0 allowed when the activation stays above 0 (docs/models.md §5.1)", source: "myolab regularisation (cf. Thelen's minimum activation 0.01)" },
        ParamInfo { name: "pe_scale", unit: "F_max", default: p.pe_scale, basis: Basis::Assumed, meaning: "parallel-elastic level k (0 = no PE, the paper's model)", source: "Perreault et al. model no PE; fit it from a passive stretch (myolab fit)" },
        ParamInfo { name: "pe_shape", unit: "1/strain", default: p.pe_shape, basis: Basis::Assumed, meaning: "parallel-elastic exponent s, per fibre strain", source: "myolab choice, used only when pe_scale > 0" },
        ParamInfo { name: "pe_slack_lopt", unit: "l_opt", default: p.pe_slack_lopt, basis: Basis::Assumed, meaning: "fibre length at which the PE begins to carry force", source: "myolab choice: l_opt (cf. Thelen 2003, Millard 2012)" },
    ]
}

/// Newtons per gram-force: Johnson et al. (2011) give their forces in grams.
const NEWTONS_PER_GRAM_FORCE: f64 = 9.80665e-3;

/// The five values Johnson, Jindrich, Zhong, Roy & Edgerton (2011, IEEE Trans Biomed Eng
/// 58:3328) give per rat hindlimb muscle that a two-element preset takes: optimal fibre
/// length `l0`, pennation `θ0`, maximum isometric force and maximum shortening velocity as
/// measured in situ ("physiological"), and their model's tendon slack length. Means of their
/// table as transcribed in the UVA-MAMP-Lab/RatHindlimb repository
/// (`data/parameters/johnson_2011_parameters.csv`); the paper's own table could not be reached
/// from here to check them against (docs/models.md says so).
struct RatMuscle {
    l0_mm: f64,
    theta0_deg: f64,
    p0_g: f64,
    vmax_mm_per_s: f64,
    tendon_slack_mm: f64,
}

/// Johnson et al. (2011): soleus, l0 16.0 ± 5.1 mm, θ0 4 ± 9°, P0 234 ± 29 g, v_max
/// 93 ± 11 mm/s, tendon slack 9.5 ± 0.5 mm.
const RAT_SOLEUS: RatMuscle = RatMuscle {
    l0_mm: 16.0,
    theta0_deg: 4.0,
    p0_g: 234.0,
    vmax_mm_per_s: 93.0,
    tendon_slack_mm: 9.5,
};
/// Johnson et al. (2011): medial gastrocnemius, l0 14.6 ± 0.4 mm, θ0 13 ± 4°, P0 1364 ± 30 g,
/// v_max 238 ± 6 mm/s, tendon slack 9.1 ± 0.3 mm.
const RAT_MEDIAL_GASTROCNEMIUS: RatMuscle = RatMuscle {
    l0_mm: 14.6,
    theta0_deg: 13.0,
    p0_g: 1364.0,
    vmax_mm_per_s: 238.0,
    tendon_slack_mm: 9.1,
};
/// Johnson et al. (2011): extensor digitorum longus, l0 13.7 ± 1.0 mm, θ0 10 ± 3°,
/// P0 265 ± 65 g, v_max 205 ± 13 mm/s, tendon slack 9.0 ± 0.4 mm.
const RAT_EDL: RatMuscle = RatMuscle {
    l0_mm: 13.7,
    theta0_deg: 10.0,
    p0_g: 265.0,
    vmax_mm_per_s: 205.0,
    tendon_slack_mm: 9.0,
};

/// A rat muscle: Johnson et al.'s five values; every other value is cat soleus's, taken for
/// want of a measurement on this muscle (assumed, and what `myolab characterize` fits).
fn rat(m: &RatMuscle) -> TwoElementParams {
    TwoElementParams {
        f_max_n: m.p0_g * NEWTONS_PER_GRAM_FORCE,
        l_opt_mm: m.l0_mm,
        tendon_slack_mm: m.tendon_slack_mm,
        pennation_deg: m.theta0_deg,
        v_max_lopt_per_s: m.vmax_mm_per_s / m.l0_mm,
        ..cat_soleus()
    }
}

/// What each value of a rat preset rests on: the five of Johnson et al. (2011), the rest
/// cat soleus's rows marked assumed.
fn rat_info(m: &RatMuscle) -> Vec<ParamInfo> {
    const JOHNSON: &str = "Johnson et al. (2011) IEEE Trans Biomed Eng 58:3328 (their table, as transcribed; docs/models.md)";
    let p = rat(m);
    cat_soleus_info()
        .into_iter()
        .map(|row| {
            let (basis, source) = match row.name {
                "f_max_n" => (Basis::Measured, "Johnson et al. (2011) IEEE Trans Biomed Eng 58:3328: P0 measured in situ (g, × 9.807 mN/g)"),
                "l_opt_mm" | "pennation_deg" => (Basis::Measured, JOHNSON),
                "v_max_lopt_per_s" => (Basis::Derived, "derived: v_max measured in situ (mm/s, Johnson et al. 2011) / l_opt"),
                "tendon_slack_mm" => (Basis::Assumed, "Johnson et al. (2011): their hindlimb model's tendon slack length, a model value rather than a measurement of the isolated tendon"),
                // an assumption for cat soleus stays one, on its own source
                _ if row.basis == Basis::Assumed => (row.basis, row.source),
                _ => (Basis::Assumed, "cat_soleus's value, taken for want of a measurement on this muscle (fit it: myolab characterize)"),
            };
            ParamInfo {
                default: p.get(row.name).expect("cat soleus's rows name its parameters"),
                basis,
                source,
                ..row
            }
        })
        .collect()
}

pub fn rat_soleus() -> TwoElementParams {
    rat(&RAT_SOLEUS)
}
pub fn rat_medial_gastrocnemius() -> TwoElementParams {
    rat(&RAT_MEDIAL_GASTROCNEMIUS)
}
pub fn rat_edl() -> TwoElementParams {
    rat(&RAT_EDL)
}

/// A two-element preset: its name (`[model] preset`, `--preset`), the muscle, its values and
/// what each rests on.
pub struct TwoElementPreset {
    pub name: &'static str,
    pub muscle: &'static str,
    pub params: fn() -> TwoElementParams,
    pub info: fn() -> Vec<ParamInfo>,
}

/// Every two-element preset, the default (cat soleus) first. The only list: experiments,
/// plans, characterize and `myolab models` all read it.
pub const TWO_ELEMENT_PRESETS: [TwoElementPreset; 4] = [
    TwoElementPreset {
        name: "cat_soleus",
        muscle: "cat soleus (Felis catus), Perreault et al.'s muscle",
        params: cat_soleus,
        info: cat_soleus_info,
    },
    TwoElementPreset {
        name: "rat_soleus",
        muscle: "rat soleus (Rattus norvegicus), slow",
        params: rat_soleus,
        info: || rat_info(&RAT_SOLEUS),
    },
    TwoElementPreset {
        name: "rat_medial_gastrocnemius",
        muscle: "rat medial gastrocnemius (Rattus norvegicus), fast",
        params: rat_medial_gastrocnemius,
        info: || rat_info(&RAT_MEDIAL_GASTROCNEMIUS),
    },
    TwoElementPreset {
        name: "rat_edl",
        muscle: "rat extensor digitorum longus (Rattus norvegicus), fast",
        params: rat_edl,
        info: || rat_info(&RAT_EDL),
    },
];

/// The two-element preset `name`.
pub fn two_element(name: &str) -> Option<TwoElementParams> {
    TWO_ELEMENT_PRESETS
        .iter()
        .find(|p| p.name == name)
        .map(|p| (p.params)())
}

/// The two-element presets' names, the default first.
pub fn two_element_names() -> Vec<&'static str> {
    TWO_ELEMENT_PRESETS.iter().map(|p| p.name).collect()
}

/// Table 1 of Blümel et al. (2012): k1 (μN), k2 (1/mm), curv_ω for muscles A-I.
pub const BLUEMEL_TABLE1: [(char, f64, f64, f64); 9] = [
    ('A', 1.53, 4.87, 4.37),
    ('B', 4.37, 4.23, 3.65),
    ('C', 0.71, 5.58, 4.69),
    ('D', 4.77, 4.30, 6.93),
    ('E', 2.80, 4.49, 4.70),
    ('F', 4.06, 4.50, 6.17),
    ('G', 1.04, 5.27, 6.56),
    ('H', 0.43, 6.18, 5.49),
    ('I', 3.90, 4.19, 4.36),
];

/// Default set length of the stick-insect muscle on the lever (mm): puts `L_CE` near the
/// force-length peak (about 1.5 mm at the paper's activation levels) with the SE stretched
/// by `sqrt(F/k3)` ≈ 0.1 mm. myolab choice.
pub const STICK_INSECT_SET_LENGTH_MM: f64 = 1.65;

/// Stick-insect extensor tibiae muscle `name` (A-I), four-element model.
pub fn stick_insect(name: char) -> Option<FourElementParams> {
    let &(_, k1, k2, curv) = BLUEMEL_TABLE1
        .iter()
        .find(|m| m.0 == name.to_ascii_uppercase())?;
    Some(FourElementParams {
        f_max_mn: 100.0,
        k1_un: k1,
        k2_per_mm: k2,
        curv_omega: curv,
        k3_per_mm2: 100.0,
        gompertz_a: 15.0,
        gompertz_b: 0.2,
        c_pos: 0.25,
        c_neg: -1.5,
        v_max_scale_mm_per_s: 40.0,
        v_max_neg_mm_per_s: 10.0,
        damping_shortening_s_per_mm: 0.0015,
        damping_lengthening_s_per_mm: 0.045,
        mass_mg: 0.2,
    })
}

pub fn stick_insect_info() -> Vec<ParamInfo> {
    let p = stick_insect('A').expect("A exists");
    vec![
        ParamInfo { name: "f_max_mn", unit: "mN", default: p.f_max_mn, basis: Basis::Assumed, meaning: "maximum force at rest length", source: "myolab choice: extensor forces are tens of mN and nine of ten muscles lifted 40 mN (Blümel et al. 2012); across-muscle variation about fourfold" },
        ParamInfo { name: "k1_un", unit: "μN", default: p.k1_un, basis: Basis::Measured, meaning: "PE prefactor (eq. 7)", source: "Blümel et al. (2012) Table 1 (muscle-specific)" },
        ParamInfo { name: "k2_per_mm", unit: "1/mm", default: p.k2_per_mm, basis: Basis::Measured, meaning: "PE exponent (eq. 7)", source: "Blümel et al. (2012) Table 1" },
        ParamInfo { name: "curv_omega", unit: "-", default: p.curv_omega, basis: Basis::Measured, meaning: "force-length width parameter (eq. 10)", source: "Blümel et al. (2012) Table 1" },
        ParamInfo { name: "k3_per_mm2", unit: "F_max/mm²", default: p.k3_per_mm2, basis: Basis::Assumed, meaning: "SE stiffness (eq. 6)", source: "myolab choice: SE length 0.1 mm at F_max (quadratic SE: Guschlbauer et al. 2007)" },
        ParamInfo { name: "gompertz_a", unit: "-", default: p.gompertz_a, basis: Basis::Assumed, meaning: "A of the Gompertz factor in eqs. 11, 13", source: "myolab choice: G rises from ≈0 at act = 0 to ≈1 at act ≥ 0.5" },
        ParamInfo { name: "gompertz_b", unit: "-", default: p.gompertz_b, basis: Basis::Assumed, meaning: "B of the Gompertz factor (G(B) = 1/e)", source: "myolab choice (activation at 40 Hz with the paper's filter and scaling is about 0.2)" },
        ParamInfo { name: "c_pos", unit: "-", default: p.c_pos, basis: Basis::Assumed, meaning: "shortening curvature (eq. 11)", source: "myolab choice: Hill's a/F0 ≈ 0.25" },
        ParamInfo { name: "c_neg", unit: "-", default: p.c_neg, basis: Basis::Assumed, meaning: "lengthening curvature (eq. 13), must be < −1", source: "myolab choice: eccentric asymptote −c_neg − 1 + G = 1.5 at G = 1" },
        ParamInfo { name: "v_max_scale_mm_per_s", unit: "mm/s", default: p.v_max_scale_mm_per_s, basis: Basis::Assumed, meaning: "prefactor of eq. 12, v_max,pos = v·exp(−act/0.3)", source: "myolab choice: ≈ 7.6 mm/s (5 fibre lengths/s) at act = 0.5" },
        ParamInfo { name: "v_max_neg_mm_per_s", unit: "mm/s", default: p.v_max_neg_mm_per_s, basis: Basis::Assumed, meaning: "velocity scale of eq. 13", source: "myolab choice" },
        ParamInfo { name: "damping_shortening_s_per_mm", unit: "F_max·s/mm", default: p.damping_shortening_s_per_mm, basis: Basis::Assumed, meaning: "damper while L_CE shortens", source: "Blümel et al. (2012) section 2.4: the paper's model values, not measurements" },
        ParamInfo { name: "damping_lengthening_s_per_mm", unit: "F_max·s/mm", default: p.damping_lengthening_s_per_mm, basis: Basis::Assumed, meaning: "damper while L_CE lengthens", source: "Blümel et al. (2012) section 2.4: the paper's model values, not measurements" },
        ParamInfo { name: "mass_mg", unit: "mg", default: p.mass_mg, basis: Basis::Assumed, meaning: "D-line mass", source: "Blümel et al. (2012) section 2.4: the paper's model values, not measurements" },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{FourElement, TwoElement};

    #[test]
    fn all_presets_construct() {
        for p in &TWO_ELEMENT_PRESETS {
            TwoElement::new((p.params)()).unwrap();
        }
        assert!(two_element("mouse_soleus").is_none());
        for (m, ..) in BLUEMEL_TABLE1 {
            FourElement::new(stick_insect(m).unwrap()).unwrap();
        }
        assert!(stick_insect('Z').is_none());
        assert!((cat_tendon_slack_mm() - 27.28).abs() < 0.01);
    }

    #[test]
    fn every_preset_value_says_what_it_rests_on_as_its_source_does() {
        let infos: Vec<_> = TWO_ELEMENT_PRESETS
            .iter()
            .map(|p| (p.info)())
            .chain([stick_insect_info()])
            .collect();
        for p in infos.iter().flatten() {
            // a myolab choice or regularisation is assumed; a value computed from others is
            // derived; the rest cite a measurement, except where the source says the value is
            // another's or a default to fit
            if p.source.starts_with("myolab") {
                assert_eq!(p.basis, Basis::Assumed, "{}", p.name);
            }
            if p.source.starts_with("derived") {
                assert_eq!(p.basis, Basis::Derived, "{}", p.name);
            }
        }
        let count = |b| infos.iter().flatten().filter(|p| p.basis == b).count();
        // cat soleus: l_opt, pennation, the force-length shape (3), v_max, tendon strain;
        // each rat muscle: F_max, l_opt, pennation (v_max derived); stick insect: Table 1's
        // k1, k2, curv_omega
        assert_eq!(count(Basis::Measured), 10 + 3 * 3);
        assert_eq!(count(Basis::Derived), 2 + 3);
        assert_eq!(count(Basis::Assumed), 19 + 3 * 13);
    }

    #[test]
    fn a_preset_documents_the_values_it_holds() {
        for preset in &TWO_ELEMENT_PRESETS {
            let p = (preset.params)();
            let info = (preset.info)();
            assert_eq!(info.len(), crate::model::TwoElementParams::NAMES.len());
            for row in info {
                assert_eq!(
                    Some(row.default),
                    p.get(row.name),
                    "{} {}",
                    preset.name,
                    row.name
                );
            }
        }
    }

    #[test]
    fn rat_presets_hold_johnson_et_al_values_in_myolab_units() {
        // 234 g-force = 2.295 N; 93 mm/s over 16 mm = 5.81 l_opt/s
        let s = rat_soleus();
        assert!((s.f_max_n - 2.2948).abs() < 1e-3, "{}", s.f_max_n);
        assert!((s.v_max_lopt_per_s - 5.8125).abs() < 1e-9);
        // the fast muscles shorten about three times faster per fibre length
        let mg = rat_medial_gastrocnemius();
        assert!((mg.v_max_lopt_per_s - 238.0 / 14.6).abs() < 1e-9);
        assert!((mg.f_max_n - 13.376).abs() < 1e-3);
        assert!(rat_edl().v_max_lopt_per_s > 2.5 * s.v_max_lopt_per_s);
        // what Johnson et al. do not give is cat soleus's
        assert_eq!(s.fl_omega, cat_soleus().fl_omega);
        assert_eq!(mg.tendon_strain_at_fmax, cat_soleus().tendon_strain_at_fmax);
    }

    #[test]
    fn passive_force_of_every_muscle_is_in_the_measured_range() {
        // Guschlbauer et al. (2007): 2-5 mN passive force over the joint range. At the
        // default set length with L_CE near 1.5 mm every muscle should be within 0.5-10 mN.
        for (_, k1, k2, _) in BLUEMEL_TABLE1 {
            let f = k1 * 1e-3 * (k2 * 1.5f64).exp();
            assert!((0.5..10.0).contains(&f), "F_P = {f} mN");
        }
    }
}
