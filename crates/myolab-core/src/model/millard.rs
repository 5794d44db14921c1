//! OpenSim's `Millard2012EquilibriumMuscle` (Millard, Uchida, Seth & Delp 2013, J Biomech Eng
//! 135:021005; opensim-core 4.6 `Millard2012EquilibriumMuscle.cpp` and its curve classes),
//! elastic tendon, with OpenSim's property names. SI units (m, m/s, N), lengthening positive,
//! fibre velocity normalised by `max_contraction_velocity · optimal_fiber_length`.
//!
//! ```text
//! curves (segmented quintic Bézier, element::bezier; x = normalised length or velocity):
//!   f_AL   ActiveForceLengthCurve: 5 corners through (x0, y_low) (x01, y01) (x1s, y1s) (1, 1)
//!          (x23, ½) (x3, y_low), x0/x1/x3 = min/transition/max_norm_active_fiber_length,
//!          shoulder half-width 0.05, curviness 1
//!   f_V    ForceVelocityCurve: 4 corners through (−1, 0) (−0.9, ·) (0, 1) (0.9, ·) (1, f_ecc)
//!   f_V⁻¹  the same corners with x and y exchanged and end slopes ½ of the near-vmax slopes
//!   f_PE   FiberForceLengthCurve: 2 corners from (1 + ε0, 0) to (1 + ε1, 1); defaults
//!          k_low 0.2, k_iso 2/(ε1 − ε0), curviness 0.75
//!   f_SE   TendonForceLengthCurve: 2 corners from (1, 0) to the toe end (x_toe, F_toe) on the
//!          line of slope k_iso through (1 + ε_iso, 1); defaults k_iso 1.375/ε_iso,
//!          F_toe 2/3, curviness 0.5
//! activation:  da/dt = (u − a)/τ,  τ = τ_act(0.5 + 1.5a) if u > a, τ_deact/(0.5 + 1.5a) else
//!              (u clamped to [0, 1], a to [minimum_activation, 1])
//! pennation:   fixed width h = l_opt sin φ_opt,  sin φ = h/l_M,  l_T = L − l_M cos φ
//! damped balance (fiber_damping β ≥ 0.001):
//!   (a·f_AL·f_V(ṽ) + f_PE + β·ṽ)·cos φ = f_SE     solved for ṽ in the Bézier parameter of
//!   the f_V segment that holds it (the left side increases with ṽ at least as fast as
//!   β cos φ, so the root is unique)
//! undamped balance (β < 0.001, the classic Hill form): ṽ = f_V⁻¹((f_SE/cos φ − f_PE)/(a·f_AL))
//! clamp:       l_M ≥ l_min = max(min_norm_active_fiber_length·l_opt, h/sin φ_max); at the
//!              bound a shortening fibre stops (ṽ = 0)
//! ```
//!
//! Like OpenSim, the constructor adjusts the curves for the chosen balance: the damped model
//! sets `f_AL`'s minimum value and the slopes at ±vmax to 0, the undamped model raises the
//! minimum value to 0.1 and the slopes at ±vmax to half the near-vmax slopes (OpenSim logs
//! these changes; myolab lists them in [`Millard::adjustments`]). Rigid tendons
//! (`ignore_tendon_compliance`) are not implemented.

use super::opensim_common::{first_order_activation_rate, FixedWidthPennation};
use super::opensim_elements::{
    millard_fiber_force_length, millard_tendon_force_length, BezierElastic,
    MillardActiveForceLength, MillardForceVelocity,
};
use crate::element::bezier::{corner, scale_curviness, SegmentedBezier};
use crate::element::Eval;
use crate::element::{Elastic, ForceLength, ForceVelocity};
use crate::{positive, ParamError};
use serde::{Deserialize, Serialize};

/// OpenSim's `ActiveForceLengthCurve` properties.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActiveForceLengthParams {
    pub min_norm_active_fiber_length: f64,
    pub transition_norm_fiber_length: f64,
    pub max_norm_active_fiber_length: f64,
    pub shallow_ascending_slope: f64,
    pub minimum_value: f64,
}

impl Default for ActiveForceLengthParams {
    fn default() -> Self {
        Self {
            min_norm_active_fiber_length: 0.4441,
            transition_norm_fiber_length: 0.73,
            max_norm_active_fiber_length: 1.8123,
            shallow_ascending_slope: 0.8616,
            minimum_value: 0.1,
        }
    }
}

/// OpenSim's `ForceVelocityCurve` properties.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForceVelocityParams {
    pub concentric_slope_at_vmax: f64,
    pub concentric_slope_near_vmax: f64,
    pub isometric_slope: f64,
    pub eccentric_slope_at_vmax: f64,
    pub eccentric_slope_near_vmax: f64,
    pub max_eccentric_velocity_force_multiplier: f64,
    pub concentric_curviness: f64,
    pub eccentric_curviness: f64,
}

impl Default for ForceVelocityParams {
    fn default() -> Self {
        Self {
            concentric_slope_at_vmax: 0.0,
            concentric_slope_near_vmax: 0.25,
            isometric_slope: 5.0,
            eccentric_slope_at_vmax: 0.0,
            eccentric_slope_near_vmax: 0.15,
            max_eccentric_velocity_force_multiplier: 1.4,
            concentric_curviness: 0.6,
            eccentric_curviness: 0.9,
        }
    }
}

/// OpenSim's `FiberForceLengthCurve` properties; the three optional ones are set all
/// together or not at all (then OpenSim's defaults apply).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FiberForceLengthParams {
    pub strain_at_zero_force: f64,
    pub strain_at_one_norm_force: f64,
    pub stiffness_at_low_force: Option<f64>,
    pub stiffness_at_one_norm_force: Option<f64>,
    pub curviness: Option<f64>,
}

impl Default for FiberForceLengthParams {
    fn default() -> Self {
        Self {
            strain_at_zero_force: 0.0,
            strain_at_one_norm_force: 0.7,
            stiffness_at_low_force: None,
            stiffness_at_one_norm_force: None,
            curviness: None,
        }
    }
}

/// OpenSim's `TendonForceLengthCurve` properties; the optional ones all together or none.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TendonForceLengthParams {
    pub strain_at_one_norm_force: f64,
    pub stiffness_at_one_norm_force: Option<f64>,
    pub norm_force_at_toe_end: Option<f64>,
    pub curviness: Option<f64>,
}

impl Default for TendonForceLengthParams {
    fn default() -> Self {
        Self {
            strain_at_one_norm_force: 0.049,
            stiffness_at_one_norm_force: None,
            norm_force_at_toe_end: None,
            curviness: None,
        }
    }
}

/// Millard2012EquilibriumMuscle properties with OpenSim's names (SI units); the curve
/// objects keep their `.osim` element names.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
#[allow(non_snake_case)]
pub struct MillardParams {
    pub max_isometric_force: f64,
    pub optimal_fiber_length: f64,
    pub tendon_slack_length: f64,
    pub pennation_angle_at_optimal: f64,
    pub max_contraction_velocity: f64,
    pub fiber_damping: f64,
    pub activation_time_constant: f64,
    pub deactivation_time_constant: f64,
    pub minimum_activation: f64,
    pub maximum_pennation_angle: f64,
    pub ActiveForceLengthCurve: ActiveForceLengthParams,
    pub ForceVelocityCurve: ForceVelocityParams,
    pub FiberForceLengthCurve: FiberForceLengthParams,
    pub TendonForceLengthCurve: TendonForceLengthParams,
}

impl Default for MillardParams {
    /// OpenSim 4.6's defaults (`Muscle` and `Millard2012EquilibriumMuscle::
    /// constructProperties`): note τ = 0.010/0.040 s, not the reference harness's 0.015/0.060.
    fn default() -> Self {
        Self {
            max_isometric_force: 1000.0,
            optimal_fiber_length: 0.1,
            tendon_slack_length: 0.2,
            pennation_angle_at_optimal: 0.0,
            max_contraction_velocity: 10.0,
            fiber_damping: 0.1,
            activation_time_constant: 0.010,
            deactivation_time_constant: 0.040,
            minimum_activation: 0.01,
            maximum_pennation_angle: 0.1f64.acos(),
            ActiveForceLengthCurve: ActiveForceLengthParams::default(),
            ForceVelocityCurve: ForceVelocityParams::default(),
            FiberForceLengthCurve: FiberForceLengthParams::default(),
            TendonForceLengthCurve: TendonForceLengthParams::default(),
        }
    }
}

/// Below this damping coefficient OpenSim switches to the undamped (classic Hill) balance.
pub const MIN_NONZERO_DAMPING: f64 = 0.001;

/// `createFiberActiveForceLengthCurve` (x2 = 1, curviness 1 as `ActiveForceLengthCurve` uses).
pub fn active_force_length_curve(
    p: &ActiveForceLengthParams,
) -> Result<SegmentedBezier, ParamError> {
    let (x0, x1, x3) = (
        p.min_norm_active_fiber_length,
        p.transition_norm_fiber_length,
        p.max_norm_active_fiber_length,
    );
    let (x2, ylow, dydx) = (1.0, p.minimum_value, p.shallow_ascending_slope);
    let root_eps = f64::EPSILON.sqrt();
    if !(x0 >= 0.0 && x1 > x0 + root_eps && x2 > x1 + root_eps && x3 > x2 + root_eps) {
        return Err(ParamError::new(
            "ActiveForceLengthCurve",
            x1,
            "needs 0 <= min_norm_active_fiber_length < transition_norm_fiber_length < 1 < max_norm_active_fiber_length",
        ));
    }
    if ylow < 0.0 {
        return Err(ParamError::new("minimum_value", ylow, "must be >= 0"));
    }
    if !(dydx >= 0.0 && dydx < (1.0 - ylow) / (x2 - x1)) {
        return Err(ParamError::new(
            "shallow_ascending_slope",
            dydx,
            "must be in [0, (1 − minimum_value)/(1 − transition_norm_fiber_length))",
        ));
    }
    let c = scale_curviness(1.0);
    let xdelta = 0.05 * x2;
    let xs = x2 - xdelta;
    let y1 = 1.0 - dydx * (xs - x1);
    let dydx01 = 1.25 * y1 / (x1 - x0);
    let (x01, y01) = (x0 + 0.5 * (x1 - x0), 0.5 * y1);
    let (x1s, y1s) = (x1 + 0.5 * (xs - x1), y1 + 0.5 * (1.0 - y1));
    let x23 = (x2 + xdelta) + 0.5 * (x3 - (x2 + xdelta));
    let y23 = 0.5;
    let dydx23 = -1.0 / ((x3 - xdelta) - (x2 + xdelta));
    let pts = [
        (x0, ylow, 0.0),
        (x01, y01, dydx01),
        (x1s, y1s, dydx),
        (x2, 1.0, 0.0),
        (x23, y23, dydx23),
        (x3, ylow, 0.0),
    ];
    let segs = pts
        .windows(2)
        .map(|w| corner(w[0], w[1], c))
        .collect::<Result<Vec<_>, _>>()?;
    SegmentedBezier::new(segs, 0.0, 0.0)
}

/// The four corners of `createFiberForceVelocityCurve`, with the end slopes given.
fn force_velocity_corners(
    p: &ForceVelocityParams,
    slope_at_cvmax: f64,
    slope_at_evmax: f64,
) -> Result<Vec<crate::element::bezier::Segment>, ParamError> {
    let fmax = p.max_eccentric_velocity_force_multiplier;
    let (cc, ce) = (
        scale_curviness(p.concentric_curviness),
        scale_curviness(p.eccentric_curviness),
    );
    let (nc, ne) = (p.concentric_slope_near_vmax, p.eccentric_slope_near_vmax);
    let y_near_c = 0.5 * nc * 0.1 + 0.5 * slope_at_cvmax * 0.1;
    let y_near_e = fmax - 0.5 * ne * 0.1 - 0.5 * slope_at_evmax * 0.1;
    Ok(vec![
        corner((-1.0, 0.0, slope_at_cvmax), (-0.9, y_near_c, nc), cc)?,
        corner((-0.9, y_near_c, nc), (0.0, 1.0, p.isometric_slope), cc)?,
        corner((0.0, 1.0, p.isometric_slope), (0.9, y_near_e, ne), ce)?,
        corner((0.9, y_near_e, ne), (1.0, fmax, slope_at_evmax), ce)?,
    ])
}

fn check_force_velocity(p: &ForceVelocityParams) -> Result<(), ParamError> {
    let fmax = p.max_eccentric_velocity_force_multiplier;
    let checks: [(&'static str, f64, bool, &'static str); 7] = [
        (
            "max_eccentric_velocity_force_multiplier",
            fmax,
            fmax > 1.0,
            "must be > 1",
        ),
        (
            "concentric_slope_at_vmax",
            p.concentric_slope_at_vmax,
            (0.0..1.0).contains(&p.concentric_slope_at_vmax),
            "must be in [0, 1)",
        ),
        (
            "concentric_slope_near_vmax",
            p.concentric_slope_near_vmax,
            p.concentric_slope_near_vmax > p.concentric_slope_at_vmax
                && p.concentric_slope_near_vmax < 1.0,
            "must be in (concentric_slope_at_vmax, 1)",
        ),
        (
            "isometric_slope",
            p.isometric_slope,
            p.isometric_slope > 1.0,
            "must be > 1",
        ),
        (
            "eccentric_slope_at_vmax",
            p.eccentric_slope_at_vmax,
            p.eccentric_slope_at_vmax >= 0.0 && p.eccentric_slope_at_vmax < fmax - 1.0,
            "must be in [0, max_eccentric_velocity_force_multiplier − 1)",
        ),
        (
            "eccentric_slope_near_vmax",
            p.eccentric_slope_near_vmax,
            p.eccentric_slope_near_vmax >= p.eccentric_slope_at_vmax
                && p.eccentric_slope_near_vmax < fmax - 1.0,
            "must be in [eccentric_slope_at_vmax, max_eccentric_velocity_force_multiplier − 1)",
        ),
        (
            "concentric_curviness",
            p.concentric_curviness,
            (0.0..=1.0).contains(&p.concentric_curviness)
                && (0.0..=1.0).contains(&p.eccentric_curviness),
            "concentric and eccentric curviness must be in [0, 1]",
        ),
    ];
    for (name, v, ok, why) in checks {
        if !ok {
            return Err(ParamError::new(name, v, why));
        }
    }
    if p.concentric_slope_near_vmax < f64::EPSILON.sqrt()
        || p.eccentric_slope_near_vmax < f64::EPSILON.sqrt()
    {
        return Err(ParamError::new(
            "concentric_slope_near_vmax",
            p.concentric_slope_near_vmax
                .min(p.eccentric_slope_near_vmax),
            "the slopes near vmax must be >= 1.49e-8",
        ));
    }
    Ok(())
}

/// `createFiberForceVelocityCurve`.
pub fn force_velocity_curve(p: &ForceVelocityParams) -> Result<SegmentedBezier, ParamError> {
    check_force_velocity(p)?;
    SegmentedBezier::new(
        force_velocity_corners(p, p.concentric_slope_at_vmax, p.eccentric_slope_at_vmax)?,
        p.concentric_slope_at_vmax,
        p.eccentric_slope_at_vmax,
    )
}

/// The inverse force-velocity curve as the Millard muscle builds it
/// (`createFiberForceVelocityInverseCurve` with the end slopes set to half the near-vmax
/// slopes, so that it stays invertible with finite end slopes).
pub fn force_velocity_inverse_curve(
    p: &ForceVelocityParams,
) -> Result<SegmentedBezier, ParamError> {
    let (sc, se) = (
        0.5 * p.concentric_slope_near_vmax,
        0.5 * p.eccentric_slope_near_vmax,
    );
    SegmentedBezier::new(force_velocity_corners(p, sc, se)?, sc, se)?.inverse()
}

/// The fibre curve's optional properties in use (OpenSim's defaults when unset).
pub fn fiber_force_length_in_use(
    p: &FiberForceLengthParams,
) -> Result<(f64, f64, f64), ParamError> {
    match (p.stiffness_at_low_force, p.stiffness_at_one_norm_force, p.curviness) {
        (Some(kl), Some(ki), Some(c)) => Ok((kl, ki, c)),
        (None, None, None) => Ok((
            0.2,
            2.0 / (p.strain_at_one_norm_force - p.strain_at_zero_force),
            0.75,
        )),
        _ => Err(ParamError::new(
            "FiberForceLengthCurve",
            f64::NAN,
            "stiffness_at_low_force, stiffness_at_one_norm_force and curviness must be set all together or not at all",
        )),
    }
}

/// `createFiberForceLengthCurve`.
pub fn fiber_force_length_curve(p: &FiberForceLengthParams) -> Result<SegmentedBezier, ParamError> {
    let (klow, kiso, curv) = fiber_force_length_in_use(p)?;
    let (e0, e1) = (p.strain_at_zero_force, p.strain_at_one_norm_force);
    if e1 <= e0 {
        return Err(ParamError::new(
            "strain_at_one_norm_force",
            e1,
            "must exceed strain_at_zero_force",
        ));
    }
    if kiso <= 1.0 / (e1 - e0) {
        return Err(ParamError::new(
            "stiffness_at_one_norm_force",
            kiso,
            "must exceed 1/(strain_at_one_norm_force − strain_at_zero_force)",
        ));
    }
    if !(klow > 0.0 && klow < 1.0 / (e1 - e0)) {
        return Err(ParamError::new(
            "stiffness_at_low_force",
            klow,
            "must be in (0, 1/(strain_at_one_norm_force − strain_at_zero_force))",
        ));
    }
    let c = scale_curviness(curv);
    let (x_zero, x_iso) = (1.0 + e0, 1.0 + e1);
    let delta = (0.1 / kiso).min(0.1 * (x_iso - x_zero));
    let x_low = x_zero + delta;
    let x_foot = x_zero + 0.5 * (x_low - x_zero);
    let y_low = klow * (x_low - x_foot);
    SegmentedBezier::new(
        vec![
            corner((x_zero, 0.0, 0.0), (x_low, y_low, klow), c)?,
            corner((x_low, y_low, klow), (x_iso, 1.0, kiso), c)?,
        ],
        0.0,
        kiso,
    )
}

/// The tendon curve's optional properties in use (OpenSim's defaults when unset).
pub fn tendon_force_length_in_use(
    p: &TendonForceLengthParams,
) -> Result<(f64, f64, f64), ParamError> {
    match (p.stiffness_at_one_norm_force, p.norm_force_at_toe_end, p.curviness) {
        (Some(k), Some(f), Some(c)) => Ok((k, f, c)),
        (None, None, None) => Ok((1.375 / p.strain_at_one_norm_force, 2.0 / 3.0, 0.5)),
        _ => Err(ParamError::new(
            "TendonForceLengthCurve",
            f64::NAN,
            "stiffness_at_one_norm_force, norm_force_at_toe_end and curviness must be set all together or not at all",
        )),
    }
}

/// `createTendonForceLengthCurve`; x is tendon length / tendon slack length.
pub fn tendon_force_length_curve(
    p: &TendonForceLengthParams,
) -> Result<SegmentedBezier, ParamError> {
    let (kiso, ftoe, curv) = tendon_force_length_in_use(p)?;
    let eiso = positive("strain_at_one_norm_force", p.strain_at_one_norm_force)?;
    if !(ftoe > 0.0 && ftoe < 1.0) {
        return Err(ParamError::new(
            "norm_force_at_toe_end",
            ftoe,
            "must be in (0, 1)",
        ));
    }
    if kiso <= 1.0 / eiso {
        return Err(ParamError::new(
            "stiffness_at_one_norm_force",
            kiso,
            "must exceed 1/strain_at_one_norm_force",
        ));
    }
    let c = scale_curviness(curv);
    let x_iso = 1.0 + eiso;
    let x_toe = (ftoe - 1.0) / kiso + x_iso;
    let x_foot = 1.0 + (x_toe - 1.0) / 10.0;
    let y_toe_mid = 0.5 * ftoe;
    let x_toe_mid = (y_toe_mid - 1.0) / kiso + x_iso;
    let dydx_toe_mid = y_toe_mid / (x_toe_mid - x_foot);
    let x_toe_ctrl = x_foot + 0.5 * (x_toe_mid - x_foot);
    let y_toe_ctrl = dydx_toe_mid * (x_toe_ctrl - x_foot);
    SegmentedBezier::new(
        vec![
            corner((1.0, 0.0, 0.0), (x_toe_ctrl, y_toe_ctrl, dydx_toe_mid), c)?,
            corner(
                (x_toe_ctrl, y_toe_ctrl, dydx_toe_mid),
                (x_toe, ftoe, kiso),
                c,
            )?,
        ],
        0.0,
        kiso,
    )
}

/// The muscle, checked, with its curves built.
#[derive(Debug, Clone, PartialEq)]
pub struct Millard {
    p: MillardParams,
    damped: bool,
    // the elements (model/opensim_elements.rs), composed
    afl: MillardActiveForceLength,
    fv: MillardForceVelocity,
    fv_inv: SegmentedBezier,
    fpe: BezierElastic,
    fse: BezierElastic,
    pennation: FixedWidthPennation,
    min_fiber_length: f64,
    adjustments: Vec<String>,
}

/// Everything about the muscle at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MillardState {
    /// Fibre length after the lower clamp (m).
    pub fiber_length: f64,
    pub pennation_angle: f64,
    pub tendon_length: f64,
    pub tendon_force: f64,
    pub active_force_length: f64,
    pub passive_force_length: f64,
    pub force_velocity: f64,
    /// Normalised fibre velocity.
    pub norm_fiber_velocity: f64,
    /// Fibre velocity (m/s); 0 while the fibre is held at its lower bound.
    pub fiber_velocity: f64,
    /// Whether the fibre is at its lower bound and held there.
    pub clamped: bool,
}

impl Millard {
    pub fn new(mut p: MillardParams) -> Result<Self, ParamError> {
        for (n, v) in [
            ("max_isometric_force", p.max_isometric_force),
            ("optimal_fiber_length", p.optimal_fiber_length),
            ("tendon_slack_length", p.tendon_slack_length),
            ("max_contraction_velocity", p.max_contraction_velocity),
            ("activation_time_constant", p.activation_time_constant),
            ("deactivation_time_constant", p.deactivation_time_constant),
        ] {
            positive(n, v)?;
        }
        if !(0.0..1.0).contains(&p.minimum_activation) {
            return Err(ParamError::new(
                "minimum_activation",
                p.minimum_activation,
                "must be in [0, 1)",
            ));
        }
        if p.fiber_damping < 0.0 || !p.fiber_damping.is_finite() {
            return Err(ParamError::new(
                "fiber_damping",
                p.fiber_damping,
                "must be >= 0",
            ));
        }
        let mut adjustments = Vec::new();
        let mut adjust = |what: &str, from: f64, to: f64, target: &mut f64| {
            adjustments.push(format!("{what} was {from} and is now {to}"));
            *target = to;
        };
        let damped = p.fiber_damping >= MIN_NONZERO_DAMPING;
        let fvp = &mut p.ForceVelocityCurve;
        if damped {
            let afl = &mut p.ActiveForceLengthCurve;
            if afl.minimum_value > 0.0 {
                adjust(
                    "ActiveForceLengthCurve minimum_value",
                    afl.minimum_value,
                    0.0,
                    &mut afl.minimum_value,
                );
            }
            if fvp.concentric_slope_at_vmax > 0.0 {
                adjust(
                    "ForceVelocityCurve concentric_slope_at_vmax",
                    fvp.concentric_slope_at_vmax,
                    0.0,
                    &mut fvp.concentric_slope_at_vmax,
                );
            }
            if fvp.eccentric_slope_at_vmax > 0.0 {
                adjust(
                    "ForceVelocityCurve eccentric_slope_at_vmax",
                    fvp.eccentric_slope_at_vmax,
                    0.0,
                    &mut fvp.eccentric_slope_at_vmax,
                );
            }
        } else {
            if p.fiber_damping != 0.0 {
                adjust("fiber_damping", p.fiber_damping, 0.0, &mut p.fiber_damping);
            }
            if p.minimum_activation < 0.01 {
                return Err(ParamError::new(
                    "minimum_activation",
                    p.minimum_activation,
                    "must be >= 0.01 for the undamped (classic Hill) model with an elastic tendon",
                ));
            }
            let afl = &mut p.ActiveForceLengthCurve;
            if afl.minimum_value < 0.1 {
                adjust(
                    "ActiveForceLengthCurve minimum_value",
                    afl.minimum_value,
                    0.1,
                    &mut afl.minimum_value,
                );
            }
            let half_c = 0.5 * fvp.concentric_slope_near_vmax;
            if fvp.concentric_slope_at_vmax < half_c {
                adjust(
                    "ForceVelocityCurve concentric_slope_at_vmax",
                    fvp.concentric_slope_at_vmax,
                    half_c,
                    &mut fvp.concentric_slope_at_vmax,
                );
            }
            let half_e = 0.5 * fvp.eccentric_slope_near_vmax;
            if fvp.eccentric_slope_at_vmax < half_e {
                adjust(
                    "ForceVelocityCurve eccentric_slope_at_vmax",
                    fvp.eccentric_slope_at_vmax,
                    half_e,
                    &mut fvp.eccentric_slope_at_vmax,
                );
            }
        }
        let pennation = FixedWidthPennation::new(
            p.optimal_fiber_length,
            p.pennation_angle_at_optimal,
            p.maximum_pennation_angle,
        )?;
        let min_fiber_length = (p.ActiveForceLengthCurve.min_norm_active_fiber_length
            * p.optimal_fiber_length)
            .max(pennation.minimum_fiber_length())
            .max(SIGNIFICANT_REAL);
        Ok(Self {
            afl: MillardActiveForceLength::new(&p.ActiveForceLengthCurve)?,
            fv: MillardForceVelocity::new(&p.ForceVelocityCurve)?,
            fv_inv: force_velocity_inverse_curve(&p.ForceVelocityCurve)?,
            fpe: millard_fiber_force_length(&p.FiberForceLengthCurve)?,
            fse: millard_tendon_force_length(&p.TendonForceLengthCurve)?,
            damped,
            pennation,
            min_fiber_length,
            adjustments,
            p,
        })
    }

    /// The properties in use (after the adjustments).
    pub fn params(&self) -> &MillardParams {
        &self.p
    }

    /// What the constructor changed, as OpenSim's log would say it.
    pub fn adjustments(&self) -> &[String] {
        &self.adjustments
    }

    /// Whether the damped balance is used.
    pub fn is_damped(&self) -> bool {
        self.damped
    }

    /// Lower bound of the fibre length (m).
    pub fn minimum_fiber_length(&self) -> f64 {
        self.min_fiber_length
    }

    pub fn active_force_length(&self, norm_fiber_length: f64) -> Eval {
        self.afl.force_length(norm_fiber_length)
    }
    pub fn passive_force_length(&self, norm_fiber_length: f64) -> Eval {
        self.fpe.elastic_force(norm_fiber_length)
    }
    pub fn force_velocity(&self, norm_fiber_velocity: f64) -> Eval {
        self.fv.force_velocity(norm_fiber_velocity)
    }
    pub fn force_velocity_inverse(&self, force_velocity: f64) -> Eval {
        self.fv_inv.eval(force_velocity)
    }
    /// At normalised tendon length (tendon length / slack length).
    pub fn tendon_force_length(&self, norm_tendon_length: f64) -> Eval {
        self.fse.elastic_force(norm_tendon_length)
    }

    /// Activation rate (1/s).
    pub fn activation_derivative(&self, a: f64, u: f64) -> f64 {
        first_order_activation_rate(
            a,
            u,
            self.p.activation_time_constant,
            self.p.deactivation_time_constant,
            self.p.minimum_activation,
        )
    }

    /// The muscle at activation state `a` and fibre length state `lm` (m) under
    /// muscle-tendon length `l`. `None` where OpenSim raises: the undamped balance at zero
    /// activation or force-length, or 90° pennation.
    pub fn state(&self, a: f64, lm: f64, l: f64) -> Option<MillardState> {
        let b = self.balance(a, lm, l)?;
        let p = &self.p;
        Some(MillardState {
            fiber_length: b.lm,
            pennation_angle: b.phi,
            tendon_length: b.lt,
            tendon_force: b.fse * p.max_isometric_force,
            active_force_length: b.fal,
            passive_force_length: b.fpe,
            force_velocity: if b.clamped {
                1.0
            } else {
                self.fv.curve().value(b.v)
            },
            norm_fiber_velocity: b.v,
            fiber_velocity: b.v * p.max_contraction_velocity * p.optimal_fiber_length,
            clamped: b.clamped,
        })
    }

    /// Fibre velocity (m/s) alone: [`Self::state`] without the outputs the dynamics do not
    /// need (the integrators' path).
    pub fn fiber_velocity(&self, a: f64, lm: f64, l: f64) -> Option<f64> {
        let b = self.balance(a, lm, l)?;
        Some(b.v * self.p.max_contraction_velocity * self.p.optimal_fiber_length)
    }

    /// Lengths, multipliers and the normalised fibre velocity from the force balance.
    fn balance(&self, a: f64, lm: f64, l: f64) -> Option<Balance> {
        let p = &self.p;
        let a = a.clamp(p.minimum_activation, 1.0);
        let lm = lm.max(self.min_fiber_length);
        let phi = self.pennation.angle(lm);
        let cos_phi = phi.cos();
        if cos_phi <= SIGNIFICANT_REAL {
            return None;
        }
        let lt = l - lm * cos_phi;
        let ln = lm / p.optimal_fiber_length;
        let fal = self.afl.curve().value(ln);
        let fpe = self.fpe.curve().value(ln);
        let fse = self.fse.curve().value(lt / p.tendon_slack_length);
        let v = if self.damped {
            self.damped_velocity(a, fal, fpe, fse, cos_phi)?
        } else {
            if a <= SIGNIFICANT_REAL || fal <= SIGNIFICANT_REAL {
                return None;
            }
            self.fv_inv.value((fse / cos_phi - fpe) / (a * fal))
        };
        // lm is clamped already: at the bound, a shortening fibre is held
        let clamped = lm <= self.min_fiber_length && v <= 0.0;
        Some(Balance {
            lm,
            phi,
            lt,
            fal,
            fpe,
            fse,
            v: if clamped { 0.0 } else { v },
            clamped,
        })
    }

    /// Tendon force (N) at fibre length `lm` under muscle-tendon length `l`: the length-level
    /// part of [`Self::state`], without the velocity solve.
    pub fn tendon_force(&self, lm: f64, l: f64) -> f64 {
        let lm = lm.max(self.min_fiber_length);
        let lt = l - lm * self.pennation.angle(lm).cos();
        self.fse.curve().value(lt / self.p.tendon_slack_length) * self.p.max_isometric_force
    }

    /// Root of `g(ṽ) = (a·f_AL·f_V(ṽ) + f_PE + β·ṽ)·cos φ − f_SE`. `g' ≥ β cos φ > 0`, so the
    /// root is unique; it is found in the Bézier parameter of the force-velocity segment that
    /// holds it ([`SegmentedBezier::solve_affine`]), to rounding. (OpenSim runs Newton's method
    /// in ṽ from the undamped solution and stops at a residual of 1e-10·F_max.)
    fn damped_velocity(&self, a: f64, fal: f64, fpe: f64, fse: f64, cos_phi: f64) -> Option<f64> {
        let beta = self.p.fiber_damping * cos_phi;
        let v = self
            .fv
            .curve()
            .solve_affine(a * fal * cos_phi, beta, fse - fpe * cos_phi);
        v.is_finite().then_some(v)
    }

    /// Static equilibrium (OpenSim's initialisation, `computeFiberEquilibrium` with zero
    /// velocity): the fibre length at which `f_SE = (a·f_AL + f_PE)·cos φ` under muscle-tendon
    /// length `l`. Bisection from a short fibre (tendon stretched) to a slack tendon.
    pub fn static_equilibrium(&self, a: f64, l: f64) -> Option<f64> {
        let p = &self.p;
        let a = a.clamp(p.minimum_activation, 1.0);
        let g = |lm: f64| {
            let cos_phi = self.pennation.angle(lm).cos();
            let ln = lm / p.optimal_fiber_length;
            self.fse
                .curve()
                .value((l - lm * cos_phi) / p.tendon_slack_length)
                - (a * self.afl.curve().value(ln) + self.fpe.curve().value(ln)) * cos_phi
        };
        let lo = self.min_fiber_length;
        if g(lo) <= 0.0 {
            return Some(lo); // OpenSim: "at its minimum fiber length"
        }
        let hi = (l - p.tendon_slack_length).max(lo) + p.optimal_fiber_length;
        super::bisect(lo, hi, g)
    }
}

/// What the force balance gives at one state.
struct Balance {
    lm: f64,
    phi: f64,
    lt: f64,
    fal: f64,
    fpe: f64,
    fse: f64,
    /// Normalised fibre velocity.
    v: f64,
    clamped: bool,
}

/// SimTK's `SignificantReal` (ε^(7/8)).
const SIGNIFICANT_REAL: f64 = 1.942_890_293_094_024e-14;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::element::testing::check_slope;

    #[test]
    fn curves_pass_their_defining_points() {
        let m = Millard::new(MillardParams::default()).unwrap();
        assert!((m.active_force_length(1.0).value - 1.0).abs() < 1e-12);
        assert!(m.active_force_length(0.3).value.abs() < 1e-15);
        assert!((m.force_velocity(0.0).value - 1.0).abs() < 1e-12);
        assert!((m.force_velocity(0.0).slope - 5.0).abs() < 1e-6);
        assert!((m.force_velocity(1.5).value - 1.4).abs() < 1e-12);
        assert!((m.passive_force_length(1.7).value - 1.0).abs() < 1e-12);
        assert!((m.tendon_force_length(1.049).value - 1.0).abs() < 1e-12);
        assert_eq!(m.tendon_force_length(0.99).value, 0.0);
        for x in [0.5, 0.8, 0.97, 1.1, 1.5] {
            check_slope(|x| m.active_force_length(x), x, 1e-6, 1e-6);
            check_slope(|x| m.passive_force_length(x), x, 1e-6, 1e-6);
        }
        for v in [-0.95, -0.5, 0.0, 0.5, 0.95] {
            check_slope(|v| m.force_velocity(v), v, 1e-6, 1e-6);
            // the inverse curve has other end slopes, which move its near-vmax points, so it
            // inverts the forward curve only approximately (OpenSim uses it for a first guess)
            let f = m.force_velocity(v).value;
            assert!((m.force_velocity_inverse(f).value - v).abs() < 0.05, "{v}");
        }
    }

    #[test]
    fn fast_curve_evaluation_equals_a_bisection_on_every_curve() {
        // the one-Newton-step shortcut of SegmentedBezier::locate, checked on the curves it
        // serves, at default and at extreme curviness
        for curviness in [None, Some(0.0), Some(1.0)] {
            let mut p = MillardParams::default();
            if let Some(c) = curviness {
                p.ForceVelocityCurve.concentric_curviness = c;
                p.ForceVelocityCurve.eccentric_curviness = c;
                p.FiberForceLengthCurve.stiffness_at_low_force = Some(0.2);
                p.FiberForceLengthCurve.stiffness_at_one_norm_force = Some(2.0 / 0.7);
                p.FiberForceLengthCurve.curviness = Some(c);
                p.TendonForceLengthCurve.stiffness_at_one_norm_force = Some(1.375 / 0.049);
                p.TendonForceLengthCurve.norm_force_at_toe_end = Some(2.0 / 3.0);
                p.TendonForceLengthCurve.curviness = Some(c);
            }
            let curves = [
                active_force_length_curve(&p.ActiveForceLengthCurve).unwrap(),
                force_velocity_curve(&p.ForceVelocityCurve).unwrap(),
                force_velocity_inverse_curve(&p.ForceVelocityCurve).unwrap(),
                fiber_force_length_curve(&p.FiberForceLengthCurve).unwrap(),
                tendon_force_length_curve(&p.TendonForceLengthCurve).unwrap(),
            ];
            for c in &curves {
                let (x0, x1) = c.domain();
                for k in 0..=4000 {
                    let x = x0 + (x1 - x0) * k as f64 / 4000.0;
                    let (fast, slow) = (c.value(x), c.value_by_bisection(x));
                    // both sides solve x(u) = x to 100 ε in x (OpenSim's tolerance), which
                    // moves y by up to the slope times that
                    let slope = c.eval(x).slope.abs();
                    let tol = 1e-13 * slow.abs().max(1.0) + slope * 200.0 * f64::EPSILON;
                    assert!(
                        (fast - slow).abs() <= tol,
                        "{x}: {fast} vs {slow} (slope {slope})"
                    );
                }
            }
        }
    }

    #[test]
    fn damped_velocity_satisfies_the_balance_and_undamped_adjusts_its_curves() {
        let m = Millard::new(MillardParams::default()).unwrap();
        assert!(m.is_damped() && m.adjustments()[0].contains("minimum_value"));
        for (a, lm) in [(0.5, 0.095), (0.01, 0.105), (1.0, 0.09), (0.3, 0.08)] {
            let s = m.state(a, lm, 0.3).unwrap();
            let lhs = a * s.active_force_length * s.force_velocity
                + s.passive_force_length
                + 0.1 * s.norm_fiber_velocity;
            assert!((lhs * 1000.0 - s.tendon_force).abs() < 1e-9, "{a} {lm}");
        }
        let u = Millard::new(MillardParams {
            fiber_damping: 0.0,
            ..MillardParams::default()
        })
        .unwrap();
        assert!(!u.is_damped() && u.params().ForceVelocityCurve.concentric_slope_at_vmax == 0.125);
        let s = u.state(0.5, 0.095, 0.3).unwrap();
        let f = 0.5 * s.active_force_length * s.force_velocity + s.passive_force_length;
        assert!((f * 1000.0 - s.tendon_force).abs() < 1e-8);
    }

    #[test]
    fn a_shortening_fibre_stops_at_its_lower_bound() {
        // undamped, so that the short fibre still pulls (minimum_value 0.1)
        let m = Millard::new(MillardParams {
            fiber_damping: 0.0,
            ..MillardParams::default()
        })
        .unwrap();
        let lmin = m.minimum_fiber_length();
        assert!((lmin - 0.04441).abs() < 1e-15);
        // a slack tendon (L = 0.2 m) lets the active fibre shorten at its lower bound: held
        let free = m.state(1.0, 1.2 * lmin, 0.2).unwrap();
        assert!(!free.clamped && free.fiber_velocity < 0.0);
        let s = m.state(1.0, lmin, 0.2).unwrap();
        assert!(s.force_velocity == 1.0);
        assert!(s.clamped && s.fiber_velocity == 0.0 && s.fiber_length == lmin);
    }
}
