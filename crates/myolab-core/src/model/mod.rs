//! Muscle models: compositions of elements with a force balance.
//!
//! A model's state is a small array (`N` entries). What holds the far end of the muscle is
//! a [`Drive`]: a prescribed muscle(-tendon) length or a prescribed force (the isotonic
//! phase of the servo lever).
//!
//! The folders are the families:
//! - [`seed`]: the two papers' models (the cat-soleus two-element model, the stick-insect
//!   four-element model) and their presets, re-exported here as `model::two_element`,
//!   `model::four_element`, `model::presets`;
//! - [`opensim`] and [`mujoco`]: the peers' muscles, reimplemented to match their references
//!   (OpenSim 4.6's Thelen, Millard and De Groote muscles; MuJoCo's muscle functions);
//! - [`huxley`]: the cross-bridge muscle that is the Perreault study's virtual truth;
//! - [`history`]: Hill models with an element that remembers (force enhancement after
//!   stretch: the titin element of [`history::titin`]);
//! - [`van_soest_hatze`]: van Soest & Bobbert's Hill model with Hatze's calcium dynamics, the
//!   model of Reuvers & Kistemaker's rat gastrocnemius (a lab's own model, as a peer).

pub mod history;
pub mod huxley;
pub mod mujoco;
pub mod opensim;
pub mod seed;
pub mod van_soest_hatze;

pub use seed::{four_element, presets, two_element};

pub use four_element::{FourElement, FourElementMassless, FourElementParams, MassReading};
pub use two_element::{TwoElement, TwoElementParams};

use crate::SimError;

/// What the muscle's far end is held by during one integration interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// Muscle-tendon length in mm.
    Length { length_mm: f64 },
    /// Force delivered by the load, in the model's force unit ([`MuscleModel::force_unit`]).
    Force { force: f64 },
}

/// Unit of a model's forces.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForceUnit {
    Newton,
    Millinewton,
}

impl ForceUnit {
    /// The suffix used in column and field names (`force_N`, `force_mN`).
    pub fn suffix(self) -> &'static str {
        match self {
            ForceUnit::Newton => "N",
            ForceUnit::Millinewton => "mN",
        }
    }

    /// Newtons per unit.
    pub fn in_newtons(self) -> f64 {
        match self {
            ForceUnit::Newton => 1.0,
            ForceUnit::Millinewton => 1e-3,
        }
    }
}

/// Documentation of one model parameter, for `myolab models` and `docs/models.md`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ParamInfo {
    pub name: &'static str,
    pub unit: &'static str,
    pub default: f64,
    /// What the default rests on.
    pub basis: Basis,
    pub meaning: &'static str,
    pub source: &'static str,
}

/// What a preset's value rests on (`myolab models`): a measurement of this muscle (or of its
/// species' muscle of the same kind) in the cited source, a value computed from such
/// measurements, or an assumption (myolab's choice, another muscle's value, a regularisation,
/// a default meant to be fitted).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Basis {
    Measured,
    Derived,
    Assumed,
}

impl Basis {
    pub fn as_str(self) -> &'static str {
        match self {
            Basis::Measured => "measured",
            Basis::Derived => "derived",
            Basis::Assumed => "assumed",
        }
    }
}

/// A muscle model with an `N`-dimensional state.
pub trait MuscleModel<const N: usize> {
    /// Everything that depends only on activation, computed once per activation value.
    type AtActivation: Copy;

    fn at_activation(&self, activation: f64) -> Self::AtActivation;

    /// `dy/dt` under `drive`.
    fn derivative(&self, p: &Self::AtActivation, drive: Drive, y: &[f64; N]) -> [f64; N];

    /// `∂(dy/dt)/∂y`, where the model has it in closed form.
    fn jacobian(
        &self,
        _p: &Self::AtActivation,
        _drive: Drive,
        _y: &[f64; N],
    ) -> Option<[[f64; N]; N]> {
        None
    }

    /// Derivative and Jacobian together (models that share work between them override it).
    fn derivative_and_jacobian(
        &self,
        p: &Self::AtActivation,
        drive: Drive,
        y: &[f64; N],
    ) -> ([f64; N], Option<[[f64; N]; N]>) {
        (self.derivative(p, drive, y), self.jacobian(p, drive, y))
    }

    /// Force at the muscle's far end (tendon / series-element force), in [`Self::force_unit`].
    fn output_force(&self, p: &Self::AtActivation, drive: Drive, y: &[f64; N]) -> f64;

    /// Muscle(-tendon) length in mm: the prescribed one, or under a force drive the length
    /// the elements take at that force.
    fn mtu_length(&self, drive: Drive, y: &[f64; N]) -> f64;

    /// The state at rest (zero velocity, forces balanced) at a given length and activation.
    fn equilibrium(&self, p: &Self::AtActivation, length_mm: f64) -> Result<[f64; N], SimError>;

    fn force_unit(&self) -> ForceUnit;

    /// Column names of the state entries, with units.
    fn state_names(&self) -> [&'static str; N];

    /// Names of further derived outputs (with units).
    fn extra_names(&self) -> &'static [&'static str] {
        &[]
    }

    /// Values of the further outputs, in the order of [`Self::extra_names`].
    fn extras(&self, _p: &Self::AtActivation, _drive: Drive, _y: &[f64; N], _out: &mut Vec<f64>) {}
}

/// Bisection for a sign change of `g` on `[lo, hi]` (`g(lo) > 0 >= g(hi)` expected).
pub(crate) fn bisect(mut lo: f64, mut hi: f64, g: impl Fn(f64) -> f64) -> Option<f64> {
    let (glo, ghi) = (g(lo), g(hi));
    if !(glo > 0.0 && ghi <= 0.0) {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Plain Newton for the root of a decreasing `g` from a close guess `x0` (a neighbouring
/// sample's root): the root when the iteration stays inside `(lo, hi)` with `g' < 0` and
/// its step falls below 1e-13 relative within 8 steps, else `None` (the caller then solves
/// by [`solve_bracketed`]). It saves computing and checking a bracket where the guess is
/// good.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN must decline
pub(crate) fn newton_near(x0: f64, lo: f64, hi: f64, g: impl Fn(f64) -> (f64, f64)) -> Option<f64> {
    let mut x = x0;
    for _ in 0..8 {
        if !(x > lo && x < hi) {
            return None;
        }
        let (gx, dg) = g(x);
        if !(dg < 0.0) || !gx.is_finite() {
            return None;
        }
        let dx = gx / dg;
        x -= dx;
        if dx.abs() <= 1e-13 * x.abs() {
            return (x > lo && x < hi).then_some(x);
        }
    }
    None
}

/// Safeguarded Newton (Numerical Recipes' `rtsafe`) for a root of `g` on `[lo, hi]`, with
/// `g(lo) > 0 >= g(hi)` expected; `g` returns its value and derivative. A Newton step that
/// leaves the bracket, or does not halve the bracket fast enough, is replaced by bisection,
/// so it converges wherever bisection does (kinks included) and in a few steps where `g` is
/// smooth. Stops at a relative width of 1e-13.
pub(crate) fn solve_bracketed(
    mut lo: f64,
    mut hi: f64,
    g: impl Fn(f64) -> (f64, f64),
) -> Option<f64> {
    let (glo, _) = g(lo);
    let (ghi, _) = g(hi);
    if !(glo > 0.0 && ghi <= 0.0) {
        return None;
    }
    let mut x = 0.5 * (lo + hi);
    let mut dx_old = hi - lo;
    let mut dx = dx_old;
    let (mut gx, mut dg) = g(x);
    for _ in 0..100 {
        let newton_out = dg == 0.0
            || ((x - hi) * dg - gx) * ((x - lo) * dg - gx) > 0.0
            || (2.0 * gx).abs() > (dx_old * dg).abs();
        dx_old = dx;
        if newton_out {
            dx = 0.5 * (hi - lo);
            x = lo + dx;
        } else {
            dx = gx / dg;
            x -= dx;
        }
        if dx.abs() <= 1e-13 * x.abs().max(1e-300) || hi - lo <= 1e-13 * x.abs() {
            return Some(x);
        }
        (gx, dg) = g(x);
        if gx > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
    }
    Some(x)
}

#[cfg(test)]
mod solver_tests {
    use super::*;

    #[test]
    fn newton_near_a_guess_converges_or_declines() {
        let g = |x: f64| (2.0 - x * x, -2.0 * x);
        let r = newton_near(1.4, 0.0, 3.0, g).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-14);
        // leaving the interval, a wrong-signed slope or no number: declined, not wrong
        assert!(newton_near(-1.0, 0.0, 3.0, g).is_none());
        assert!(newton_near(1.4, 0.0, 1.2, g).is_none());
        assert!(newton_near(1.4, 0.0, 3.0, |x| (x - 2f64.sqrt(), 1.0)).is_none());
        assert!(newton_near(f64::NAN, 0.0, 3.0, g).is_none());
    }

    #[test]
    fn bracketed_newton_finds_roots_of_smooth_and_kinked_functions() {
        let r = solve_bracketed(0.0, 3.0, |x| (2.0 - x * x, -2.0 * x)).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-12);
        // kink at the root's side: g = 1 − x for x < 1, 2·(1 − x) beyond
        let kink = |x: f64| {
            if x < 1.0 {
                (1.0 - x, -1.0)
            } else {
                (2.0 * (1.0 - x), -2.0)
            }
        };
        assert!((solve_bracketed(-5.0, 7.0, kink).unwrap() - 1.0).abs() < 1e-12);
        // no sign change: refused
        assert!(solve_bracketed(0.0, 1.0, |x| (1.0 + x, 1.0)).is_none());
        // flat derivative: bisection takes over
        let step = |x: f64| (if x < 0.3 { 1.0 } else { -1.0 }, 0.0);
        assert!((solve_bracketed(0.0, 1.0, step).unwrap() - 0.3).abs() < 1e-12);
    }
}
