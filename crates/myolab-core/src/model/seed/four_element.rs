//! The four-element stick-insect model of Blümel et al. (2012), Fig. 1: contractile element
//! (CE) ∥ parallel elastic element (PE) ∥ damper (DP), in series with a series elastic
//! element (SE); the line D between the parallel group and the SE carries a mass.

use crate::element::damping::AsymmetricDamper;
use crate::element::elastic::{ExponentialSpring, QuadraticSpring};
use crate::element::force_length::{BluemelForceLength, BluemelForceLengthAt};
use crate::element::force_velocity::{BluemelForceVelocity, BluemelForceVelocityAt};
use crate::element::{ActivationDependent, Damping, Elastic, ForceLength, ForceVelocity};
use crate::model::{bisect, Drive, ForceUnit, MuscleModel, ParamInfo};
use crate::{positive, ParamError, SimError};
use serde::{Deserialize, Serialize};

/// Parameters of [`FourElement`]; units in the names. Which values come from the paper and
/// which are myolab's documented choices is listed in `presets` and `docs/models.md`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FourElementParams {
    pub f_max_mn: f64,
    pub k1_un: f64,
    pub k2_per_mm: f64,
    pub curv_omega: f64,
    pub k3_per_mm2: f64,
    pub gompertz_a: f64,
    pub gompertz_b: f64,
    pub c_pos: f64,
    pub c_neg: f64,
    pub v_max_scale_mm_per_s: f64,
    pub v_max_neg_mm_per_s: f64,
    pub damping_shortening_s_per_mm: f64,
    pub damping_lengthening_s_per_mm: f64,
    pub mass_mg: f64,
}

impl FourElementParams {
    /// The CE length (mm) at the peak of the force-length curve under full activation,
    /// `2.7 − π/ω(1)` (eq. 10, [`BluemelForceLength`]): where a lever's recordings of this
    /// muscle are usually centred. An error for a `curv_omega` that is not positive.
    pub fn optimal_ce_length_mm(&self) -> Result<f64, ParamError> {
        Ok(BluemelForceLength::new(self.curv_omega)?
            .at_activation(1.0)
            .optimal_length_mm())
    }

    /// Every parameter's name, as in the TOML files and [`Self::field_mut`].
    pub const NAMES: [&'static str; 14] = [
        "f_max_mn",
        "k1_un",
        "k2_per_mm",
        "curv_omega",
        "k3_per_mm2",
        "gompertz_a",
        "gompertz_b",
        "c_pos",
        "c_neg",
        "v_max_scale_mm_per_s",
        "v_max_neg_mm_per_s",
        "damping_shortening_s_per_mm",
        "damping_lengthening_s_per_mm",
        "mass_mg",
    ];

    /// The parameter called `name`, for fitters that address parameters by name.
    pub fn field_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "f_max_mn" => &mut self.f_max_mn,
            "k1_un" => &mut self.k1_un,
            "k2_per_mm" => &mut self.k2_per_mm,
            "curv_omega" => &mut self.curv_omega,
            "k3_per_mm2" => &mut self.k3_per_mm2,
            "gompertz_a" => &mut self.gompertz_a,
            "gompertz_b" => &mut self.gompertz_b,
            "c_pos" => &mut self.c_pos,
            "c_neg" => &mut self.c_neg,
            "v_max_scale_mm_per_s" => &mut self.v_max_scale_mm_per_s,
            "v_max_neg_mm_per_s" => &mut self.v_max_neg_mm_per_s,
            "damping_shortening_s_per_mm" => &mut self.damping_shortening_s_per_mm,
            "damping_lengthening_s_per_mm" => &mut self.damping_lengthening_s_per_mm,
            "mass_mg" => &mut self.mass_mg,
            _ => return None,
        })
    }

    pub fn get(&self, name: &str) -> Option<f64> {
        let mut p = *self;
        p.field_mut(name).map(|v| *v)
    }
}

impl Default for FourElementParams {
    fn default() -> Self {
        super::presets::stick_insect('A').expect("muscle A exists")
    }
}

/// The four-element model, mass-damper form (state `[L_CE (mm), v (mm/s)]`, `v = dL_CE/dt`,
/// lengthening positive). Forces are computed in units of F_max and reported in mN.
///
/// ```text
/// F_SE  = k3 · L_SE²,  L_SE = L_M − L_CE  (0 when L_SE ≤ 0)                 (eq. 6)
/// F_P   = (k1 / F_max) · exp(k2 · L_CE)                                      (eq. 7; k1 in μN → mN)
/// F_par = F_L(act, L_CE) · F_V(act, v) + F_P(L_CE) + d(v)·v                 (eq. 14 + damper)
/// m · dv/dt = F_max · (F_SE − F_par)        m in mg, forces in mN, v in mm/s:
///     dv/dt [mm/s²] = F_max[mN] · (F_SE − F_par) / (m[mg] · 1e-6)
/// ```
///
/// With `m = 0.2 mg` the D-line relaxes on a time scale of `m/(F_max·d) ≈ 1 μs`: the system
/// is very stiff, and is integrated with the L-stable [`crate::integrate::Sdirk2`] using the
/// closed-form Jacobian below. Its massless limit, [`FourElementMassless`], solves the force
/// balance `F_SE = F_par` for `v` instead.
#[derive(Debug, Clone, PartialEq)]
pub struct FourElement {
    params: FourElementParams,
    fl: BluemelForceLength,
    fv: BluemelForceVelocity,
    pe: ExponentialSpring,
    se: QuadraticSpring,
    damper: AsymmetricDamper,
    reading: MassReading,
    /// Converts a normalised force imbalance into the D line's acceleration (mm/s²), per
    /// [`MassReading`].
    accel_per_force: f64,
}

/// How `F = m·a` on the D line (Blümel et al. 2012, section 2.4: "m = 0.2 mg") reads its
/// units. The paper does not say; docs/models.md §5.2 gives the evidence for each reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MassReading {
    /// Physical units: the force imbalance `F_max·ΔF̃` in mN, the mass in mg,
    /// `a = F_max·ΔF̃ / (m·10⁻⁶)` mm/s². The D line then relaxes in about 1 µs and the
    /// paper's own integrator (improved Euler at 1 ms) cannot run the model.
    #[default]
    Physical,
    /// The paper's normalised force ("the model worked with forces normalized to F_max")
    /// over the mass entered in grams (0.2 mg = 2·10⁻⁴): `a = ΔF̃ / (m·10⁻³)` mm/s², an
    /// effective mass `10³·F_max` times the physical one (10⁵ at 100 mN). The one reading of
    /// the printed number under which improved Euler at 1 ms is stable and the D line shows
    /// no oscillation the paper's figures do not have (docs/models.md §5.2).
    NormalizedForce,
}

impl MassReading {
    pub fn is_physical(&self) -> bool {
        *self == MassReading::Physical
    }

    /// The reading named in experiment files (`[model] mass_reading`, the serde names).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "physical" => Some(MassReading::Physical),
            "normalized_force" => Some(MassReading::NormalizedForce),
            _ => None,
        }
    }

    /// Acceleration (mm/s²) per unit of normalised force imbalance.
    fn accel_per_force(self, f_max_mn: f64, mass_mg: f64) -> f64 {
        match self {
            MassReading::Physical => f_max_mn / (mass_mg * 1e-6),
            MassReading::NormalizedForce => 1.0 / (mass_mg * 1e-3),
        }
    }
}

/// Activation-dependent coefficients of the four-element model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FourElementAt {
    pub fl: BluemelForceLengthAt,
    pub fv: BluemelForceVelocityAt,
}

/// Parallel-group force and its partial derivatives.
#[derive(Debug, Clone, Copy)]
struct Parallel {
    force: f64,
    d_length: f64,
    d_velocity: f64,
}

impl FourElement {
    pub fn new(params: FourElementParams) -> Result<Self, ParamError> {
        let p = params;
        positive("f_max_mn", p.f_max_mn)?;
        positive("mass_mg", p.mass_mg)?;
        crate::non_negative("k1_un", p.k1_un)?;
        Ok(Self {
            fl: BluemelForceLength::new(p.curv_omega)?,
            fv: BluemelForceVelocity::new(
                p.gompertz_a,
                p.gompertz_b,
                p.c_pos,
                p.c_neg,
                p.v_max_scale_mm_per_s,
                p.v_max_neg_mm_per_s,
            )?,
            // k1 in μN, normalised by F_max in mN
            pe: ExponentialSpring::new(p.k1_un * 1e-3 / p.f_max_mn, p.k2_per_mm)?,
            se: QuadraticSpring::new(p.k3_per_mm2)?,
            damper: AsymmetricDamper::new(
                p.damping_shortening_s_per_mm,
                p.damping_lengthening_s_per_mm,
            )?,
            reading: MassReading::Physical,
            accel_per_force: MassReading::Physical.accel_per_force(p.f_max_mn, p.mass_mg),
            params,
        })
    }

    /// The same muscle with the D-line mass read as `reading`.
    pub fn with_mass_reading(mut self, reading: MassReading) -> Self {
        self.reading = reading;
        self.accel_per_force = reading.accel_per_force(self.params.f_max_mn, self.params.mass_mg);
        self
    }

    pub fn mass_reading(&self) -> MassReading {
        self.reading
    }

    pub fn params(&self) -> &FourElementParams {
        &self.params
    }

    /// The same muscle without the D-line mass.
    pub fn massless(self) -> FourElementMassless {
        FourElementMassless(self)
    }

    pub fn parameter_info() -> Vec<ParamInfo> {
        super::presets::stick_insect_info()
    }

    fn parallel(&self, p: &FourElementAt, l: f64, v: f64) -> Parallel {
        let fl = p.fl.force_length(l);
        let fv = p.fv.force_velocity(v);
        let pe = self.pe.elastic_force(l);
        let dp = self.damper.damping_force(v);
        Parallel {
            force: fl.value * fv.value + pe.value + dp.value,
            d_length: fl.slope * fv.value + pe.slope,
            d_velocity: fl.value * fv.slope + dp.slope,
        }
    }

    /// Normalised SE force and its derivative with respect to L_CE.
    fn series(&self, drive: Drive, l: f64) -> (f64, f64) {
        match drive {
            Drive::Length { length_mm } => {
                let e = self.se.elastic_force(length_mm - l);
                (e.value, -e.slope)
            }
            Drive::Force { force } => ((force / self.params.f_max_mn).max(0.0), 0.0),
        }
    }

    fn mtu_length_of(&self, drive: Drive, l: f64) -> f64 {
        match drive {
            Drive::Length { length_mm } => length_mm,
            Drive::Force { force } => {
                l + self.se.length_at((force / self.params.f_max_mn).max(0.0))
            }
        }
    }

    /// D-line velocity (mm/s) at which the parallel group carries the normalised force
    /// `target` at length `l`: the massless force balance, solved in closed form.
    ///
    /// With `P = F_L·G`, `R = target − F_P(L)`:
    /// - `R ≤ P` (shortening, `x = −v/v_max,pos`): `D x² + (c(P + D) + R) x − c(P − R) = 0`,
    ///   `c = c_pos`, `D = d_short·v_max,pos`; beyond `x = 1` (where `F_V = 0`) `x = −R/D`.
    /// - `R > P` (lengthening, `y = v/v_max,neg`): `D y² + (M + D K − W) y − W K = 0`, with
    ///   `K = −c_neg`, `M = F_L(K − 1)`, `W = R − P`, `D = d_len·v_max,neg`.
    ///
    /// Both quadratics have exactly one non-negative root (their constant terms are ≤ 0 and
    /// D > 0), taken in the cancellation-free form. The damper makes the balance solvable
    /// for every activation, including 0, and every length.
    fn balance_velocity(&self, p: &FourElementAt, l: f64, target: f64) -> f64 {
        let fl = p.fl.force_length(l).value;
        let pp = fl * p.fv.g;
        let r = target - self.pe.elastic_force(l).value;
        if r <= pp {
            let c = p.fv.c_pos;
            let d = self.damper.shortening() * p.fv.v_max_pos;
            let b = c * (pp + d) + r;
            let q = c * (pp - r); // ≥ 0
            let x = positive_root(d, b, q);
            let x = if x <= 1.0 { x } else { -r / d };
            -x * p.fv.v_max_pos
        } else {
            let k = -p.fv.c_neg;
            let m = fl * (k - 1.0);
            let w = r - pp;
            let d = self.damper.lengthening() * p.fv.v_max_neg;
            let b = m + d * k - w;
            let y = positive_root(d, b, w * k);
            y * p.fv.v_max_neg
        }
    }

    fn state_at_rest(&self, p: &FourElementAt, length_mm: f64) -> Result<f64, SimError> {
        // v = 0: F_SE(L_M − L) = F_L(L)·G + F_P(L); g(L) falls from > 0 to < 0 over the bracket
        let iso = |l: f64| p.fl.force_length(l).value * p.fv.g + self.pe.elastic_force(l).value;
        let f_hi = 1.1 * p.fl.amplitude * p.fv.g + self.pe.elastic_force(length_mm).value + 1e-9;
        let lo = length_mm - self.se.length_at(f_hi);
        let g = |l: f64| self.se.elastic_force(length_mm - l).value - iso(l);
        bisect(lo, length_mm, g).ok_or(SimError::NoEquilibrium { length_mm })
    }
}

/// The non-negative root of `a z² + b z − q = 0` (`a > 0`, `q ≥ 0`), without cancellation.
fn positive_root(a: f64, b: f64, q: f64) -> f64 {
    let disc = (b * b + 4.0 * a * q).sqrt();
    if b >= 0.0 {
        if disc + b == 0.0 {
            0.0
        } else {
            2.0 * q / (b + disc)
        }
    } else {
        (disc - b) / (2.0 * a)
    }
}

impl MuscleModel<2> for FourElement {
    type AtActivation = FourElementAt;

    fn at_activation(&self, activation: f64) -> FourElementAt {
        FourElementAt {
            fl: self.fl.at_activation(activation),
            fv: self.fv.at_activation(activation),
        }
    }

    fn derivative(&self, p: &FourElementAt, drive: Drive, y: &[f64; 2]) -> [f64; 2] {
        let (f_se, _) = self.series(drive, y[0]);
        let par = self.parallel(p, y[0], y[1]);
        [y[1], self.accel_per_force * (f_se - par.force)]
    }

    fn jacobian(&self, p: &FourElementAt, drive: Drive, y: &[f64; 2]) -> Option<[[f64; 2]; 2]> {
        self.derivative_and_jacobian(p, drive, y).1
    }

    fn derivative_and_jacobian(
        &self,
        p: &FourElementAt,
        drive: Drive,
        y: &[f64; 2],
    ) -> ([f64; 2], Option<[[f64; 2]; 2]>) {
        let (f_se, d_se) = self.series(drive, y[0]);
        let par = self.parallel(p, y[0], y[1]);
        let k = self.accel_per_force;
        (
            [y[1], k * (f_se - par.force)],
            Some([[0.0, 1.0], [k * (d_se - par.d_length), -k * par.d_velocity]]),
        )
    }

    fn output_force(&self, _p: &FourElementAt, drive: Drive, y: &[f64; 2]) -> f64 {
        self.series(drive, y[0]).0 * self.params.f_max_mn
    }

    fn mtu_length(&self, drive: Drive, y: &[f64; 2]) -> f64 {
        self.mtu_length_of(drive, y[0])
    }

    fn equilibrium(&self, p: &FourElementAt, length_mm: f64) -> Result<[f64; 2], SimError> {
        Ok([self.state_at_rest(p, length_mm)?, 0.0])
    }

    fn force_unit(&self) -> ForceUnit {
        ForceUnit::Millinewton
    }

    fn state_names(&self) -> [&'static str; 2] {
        ["ce_length_mm", "ce_velocity_mm_per_s"]
    }

    fn extra_names(&self) -> &'static [&'static str] {
        &["se_length_mm", "passive_force_mN"]
    }

    fn extras(&self, _p: &FourElementAt, drive: Drive, y: &[f64; 2], out: &mut Vec<f64>) {
        out.push(self.mtu_length_of(drive, y[0]) - y[0]);
        out.push(self.pe.elastic_force(y[0]).value * self.params.f_max_mn);
    }
}

/// Massless limit of [`FourElement`]: `F_SE = F_par(L_CE, v)` solved for `v` at every
/// instant (state `[L_CE]`). Used to check the mass-damper form and as a cheaper model
/// wherever the 0.2 mg of the D-line do not matter.
#[derive(Debug, Clone, PartialEq)]
pub struct FourElementMassless(pub FourElement);

impl MuscleModel<1> for FourElementMassless {
    type AtActivation = FourElementAt;

    fn at_activation(&self, activation: f64) -> FourElementAt {
        self.0.at_activation(activation)
    }

    fn derivative(&self, p: &FourElementAt, drive: Drive, y: &[f64; 1]) -> [f64; 1] {
        let (f_se, _) = self.0.series(drive, y[0]);
        [self.0.balance_velocity(p, y[0], f_se)]
    }

    fn output_force(&self, _p: &FourElementAt, drive: Drive, y: &[f64; 1]) -> f64 {
        self.0.series(drive, y[0]).0 * self.0.params.f_max_mn
    }

    fn mtu_length(&self, drive: Drive, y: &[f64; 1]) -> f64 {
        self.0.mtu_length_of(drive, y[0])
    }

    fn equilibrium(&self, p: &FourElementAt, length_mm: f64) -> Result<[f64; 1], SimError> {
        Ok([self.0.state_at_rest(p, length_mm)?])
    }

    fn force_unit(&self) -> ForceUnit {
        ForceUnit::Millinewton
    }

    fn state_names(&self) -> [&'static str; 1] {
        ["ce_length_mm"]
    }

    fn extra_names(&self) -> &'static [&'static str] {
        &["ce_velocity_mm_per_s", "se_length_mm", "passive_force_mN"]
    }

    fn extras(&self, p: &FourElementAt, drive: Drive, y: &[f64; 1], out: &mut Vec<f64>) {
        out.push(self.derivative(p, drive, y)[0]);
        out.push(self.0.mtu_length_of(drive, y[0]) - y[0]);
        out.push(self.0.pe.elastic_force(y[0]).value * self.0.params.f_max_mn);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn muscle() -> FourElement {
        FourElement::new(FourElementParams::default()).unwrap()
    }

    #[test]
    fn every_parameter_is_addressed_by_its_file_name() {
        // the Debug form names every field as serde does (no renames)
        let p = FourElementParams::default();
        let fields = format!("{p:?}");
        assert_eq!(fields.matches(": ").count(), FourElementParams::NAMES.len());
        for name in FourElementParams::NAMES {
            let value = p.get(name).unwrap();
            assert!(fields.contains(&format!("{name}: {value:?}")), "{name}");
            let mut q = p;
            *q.field_mut(name).unwrap() += 1.0;
            assert_ne!(q, p, "{name}");
        }
        assert!(p.get("f_max_n").is_none());
    }

    #[test]
    fn analytic_jacobian_matches_finite_differences() {
        let m = muscle();
        for &(act, l, v) in &[
            (0.3, 1.5, -2.0),
            (0.6, 1.4, 3.0),
            (0.0, 1.6, 0.5),
            (1.0, 1.2, -0.1),
        ] {
            let p = m.at_activation(act);
            let drive = Drive::Length { length_mm: 1.62 };
            let j = m.jacobian(&p, drive, &[l, v]).unwrap();
            for col in 0..2 {
                let mut y1 = [l, v];
                let mut y0 = [l, v];
                let h = 1e-7;
                y1[col] += h;
                y0[col] -= h;
                let (f1, f0) = (m.derivative(&p, drive, &y1), m.derivative(&p, drive, &y0));
                for row in 0..2 {
                    let fd = (f1[row] - f0[row]) / (2.0 * h);
                    let scale = fd.abs().max(j[row][col].abs()).max(1.0);
                    assert!(
                        (fd - j[row][col]).abs() < 1e-5 * scale,
                        "J[{row}][{col}] = {} vs {fd}",
                        j[row][col]
                    );
                }
            }
        }
    }

    #[test]
    fn massless_balance_velocity_solves_the_force_balance() {
        let m = muscle();
        for &act in &[0.0, 0.1, 0.3, 0.6, 1.2] {
            let p = m.at_activation(act);
            for &l in &[1.0, 1.3, 1.5, 1.7, 2.0] {
                for &target in &[0.0, 0.01, 0.1, 0.3, 0.6, 0.9, 1.5, 3.0] {
                    let v = m.balance_velocity(&p, l, target);
                    assert!(v.is_finite());
                    let f = m.parallel(&p, l, v).force;
                    assert!(
                        (f - target).abs() < 1e-9 * (1.0 + target),
                        "act {act} L {l} F {target}: v {v} gives {f}"
                    );
                }
            }
        }
    }

    #[test]
    fn equilibrium_has_zero_acceleration() {
        let m = muscle();
        for &act in &[0.0, 0.2, 0.5] {
            let p = m.at_activation(act);
            let y = m.equilibrium(&p, 1.6).unwrap();
            let d = m.derivative(&p, Drive::Length { length_mm: 1.6 }, &y);
            assert!(
                d[1].abs() * 1e-6 / m.accel_per_force < 1e-12,
                "act {act}: {d:?}"
            );
        }
    }

    #[test]
    fn no_nan_or_negative_force_over_a_grid() {
        let m = muscle();
        let ml = m.clone().massless();
        for ia in 0..=12 {
            let p = m.at_activation(ia as f64 / 10.0);
            for il in 0..=30 {
                let l = 0.8 + il as f64 * 0.05;
                for iv in -10..=10 {
                    let v = iv as f64 * 2.0;
                    let drive = Drive::Length { length_mm: 1.65 };
                    let d = m.derivative(&p, drive, &[l, v]);
                    let f = m.output_force(&p, drive, &[l, v]);
                    let par = m.parallel(&p, l, v);
                    assert!(d.iter().all(|x| x.is_finite()) && f >= 0.0 && par.force.is_finite());
                    let dm = ml.derivative(&p, drive, &[l]);
                    assert!(dm[0].is_finite());
                }
            }
        }
    }
}
