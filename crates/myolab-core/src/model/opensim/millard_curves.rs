//! Millard2012EquilibriumMuscle's parameters and its four quintic-Bézier curves (OpenSim 4.6
//! `ActiveForceLengthCurve`, `ForceVelocityCurve`, `FiberForceLengthCurve`,
//! `TendonForceLengthCurve`), apart from the muscle ([`super::millard`]) so that the curve
//! elements ([`super::elements`]) and the muscle both build on them without depending on each
//! other.

use crate::element::bezier::{corner, scale_curviness, SegmentedBezier};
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
