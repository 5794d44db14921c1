//! The simulation driver: activation signal + model + boundary + integrator → [`Trace`].

use crate::activation::ActivationSignal;
use crate::boundary::{Boundary, LeverMode, ServoLever};
use crate::integrate::{finite_difference_jacobian, Integrator, OdeSystem, Stats};
use crate::model::{Drive, MuscleModel};
use crate::signal::{Excitation, LengthProgram};
use crate::trace::Trace;
use crate::SimError;

/// Everything a simulation needs besides the model and the integrator.
#[derive(Debug, Clone, Copy)]
pub struct Protocol<'a> {
    pub activation: &'a ActivationSignal,
    /// The excitation behind the activation, written to the trace when given.
    pub excitation: Option<&'a Excitation>,
    pub boundary: &'a Boundary,
    pub duration_s: f64,
    pub output_rate_hz: f64,
}

/// A finished simulation.
#[derive(Debug, Clone)]
pub struct Simulated {
    pub trace: Trace,
    pub stats: Stats,
    /// Times (s) at which the servo lever changed phase.
    pub lever_switches_s: Vec<f64>,
    /// Set when an explicit fixed-step method ran beyond its stability limit.
    pub stability: Option<Stability>,
}

/// An explicit fixed-step method that did not resolve the run: the result may be wrong
/// (RK4 at 1 ms on the ±8 mm, 5 Hz perturbation is 10.6 N off, with no other sign).
/// Checked at every output sample along the computed trajectory: `h·ρ(J)` from the model's
/// Jacobian (`ρ` exact for one state, bounded by the largest absolute row sum for more)
/// against the method's stability limit on the negative real axis; and where `h·ρ > 1` (the
/// stiffest mode poorly resolved), step doubling: the interval is run again with half steps
/// from the same state, and a difference above 1e-5 relative flags it. The Jacobian alone
/// does not suffice: the wrong 1 ms trajectory stays where `h·ρ` is below the limit (up to
/// 2.53), while the true one would not. Runs under the isotonic lever are checked by the
/// Jacobian only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stability {
    /// First output time at which the limit was exceeded.
    pub first_t_s: f64,
    /// Largest `h·ρ(J)` seen.
    pub max_h_rho: f64,
    pub limit: f64,
    pub step_s: f64,
    /// A step that keeps the largest stiffness seen within the limit (with a 10 % margin).
    pub suggested_step_s: f64,
}

impl std::fmt::Display for Stability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the explicit integrator at step {} s does not resolve the run from t = {} s (h·|λ| up to {:.3}, stability limit {}; full and half steps disagree or the limit is passed): the result may be wrong; use step_s <= {:.2e} s or the sdirk2 integrator",
            self.step_s, self.first_t_s, self.max_h_rho, self.limit, self.suggested_step_s
        )
    }
}

/// Step doubling: full and half steps over an output interval may differ by this much
/// (relative to `1 + |y|`) before the step is called unresolved.
const DOUBLING_TOL: f64 = 1e-5;

/// `ρ(J)` for one state, else the largest absolute row sum (an upper bound of it).
fn spectral_bound<const N: usize>(j: &[[f64; N]; N]) -> f64 {
    if N == 1 {
        return j[0][0].abs();
    }
    j.iter()
        .map(|r| r.iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// Where the drive of the current interval comes from.
#[derive(Clone, Copy)]
enum DriveSource<'a> {
    Program(&'a LengthProgram),
    Fixed(Drive),
}

impl DriveSource<'_> {
    #[inline]
    fn at(&self, t: f64) -> Drive {
        match self {
            DriveSource::Program(p) => Drive::Length {
                length_mm: p.eval(t).0,
            },
            DriveSource::Fixed(d) => *d,
        }
    }
}

/// The model under its inputs as an ODE. Activation-dependent terms are cached for the
/// last time asked (the stages of RK4 and the Newton iterations of SDIRK repeat times).
struct MuscleOde<'a, const N: usize, M: MuscleModel<N>> {
    model: &'a M,
    activation: &'a ActivationSignal,
    drive: DriveSource<'a>,
    cached: Option<(f64, M::AtActivation)>,
}

impl<const N: usize, M: MuscleModel<N>> MuscleOde<'_, N, M> {
    #[inline]
    fn at(&mut self, t: f64) -> M::AtActivation {
        match self.cached {
            Some((tc, p)) if tc == t => p,
            _ => {
                let p = self.model.at_activation(self.activation.value(t));
                self.cached = Some((t, p));
                p
            }
        }
    }
}

impl<const N: usize, M: MuscleModel<N>> OdeSystem<N> for MuscleOde<'_, N, M> {
    #[inline]
    fn rhs(&mut self, t: f64, y: &[f64; N]) -> [f64; N] {
        let p = self.at(t);
        self.model.derivative(&p, self.drive.at(t), y)
    }
    fn jacobian(&mut self, t: f64, y: &[f64; N]) -> [[f64; N]; N] {
        self.rhs_and_jacobian(t, y).1
    }
    fn rhs_and_jacobian(&mut self, t: f64, y: &[f64; N]) -> ([f64; N], [[f64; N]; N]) {
        let p = self.at(t);
        match self.model.derivative_and_jacobian(&p, self.drive.at(t), y) {
            (f, Some(j)) => (f, j),
            (f, None) => (f, finite_difference_jacobian(self, t, y)),
        }
    }
}

/// Run one simulation. The initial state is the model's equilibrium at the initial length
/// and activation. Output rows are written at `k / output_rate_hz` for `k = 0 …` up to and
/// including `duration_s`.
pub fn simulate<const N: usize, M: MuscleModel<N>, I: Integrator<N>>(
    model: &M,
    integrator: &mut I,
    protocol: &Protocol<'_>,
) -> Result<Simulated, SimError> {
    // sizes first: nothing is allocated or integrated for a run beyond the limits
    let n_out = crate::limits::output_samples(protocol.duration_s, protocol.output_rate_hz)?;
    if let Some(h) = integrator.fixed_step_s() {
        crate::limits::fixed_steps(protocol.duration_s, h)?;
    }
    let dt = 1.0 / protocol.output_rate_hz;

    let unit = model.force_unit().suffix();
    let mut names: Vec<String> = vec![
        "time_s".into(),
        "length_mm".into(),
        "velocity_mm_per_s".into(),
        format!("force_{unit}"),
        "activation".into(),
    ];
    if protocol.excitation.is_some() {
        names.push("excitation".into());
    }
    let lever = match protocol.boundary {
        Boundary::Isotonic(l) => Some(*l),
        Boundary::LengthControlled(_) => None,
    };
    if lever.is_some() {
        names.push("lever_yielding".into());
    }
    names.extend(model.state_names().iter().map(|s| s.to_string()));
    names.extend(model.extra_names().iter().map(|s| s.to_string()));
    let mut trace = Trace::with_capacity(names, n_out);

    let a0 = protocol.activation.value(0.0);
    let mut y = model.equilibrium(
        &model.at_activation(a0),
        protocol.boundary.initial_length_mm(),
    )?;
    let mut mode = LeverMode::Holding;
    let mut switches = Vec::new();
    let mut ode = MuscleOde {
        model,
        activation: protocol.activation,
        drive: match protocol.boundary {
            Boundary::LengthControlled(p) => DriveSource::Program(p),
            Boundary::Isotonic(l) => DriveSource::Fixed(l.drive(mode)),
        },
        cached: None,
    };
    let mut row = Vec::with_capacity(trace.names().len());

    if let Some(l) = lever {
        if lever_wants_switch(model, &mut ode, &l, mode, 0.0, &y) {
            mode = LeverMode::Yielding;
            ode.drive = DriveSource::Fixed(l.drive(mode));
            switches.push(0.0);
        }
    }
    write_row(
        model,
        &mut ode,
        protocol,
        lever.map(|_| mode),
        0.0,
        &y,
        &mut row,
    );
    trace.push_row(&row);

    let check = integrator.fixed_step_s().zip(integrator.stability_limit());
    let mut stability: Option<Stability> = None;
    for k in 1..n_out {
        let t0 = (k - 1) as f64 * dt;
        let t1 = k as f64 * dt;
        let y_start = y;
        match lever {
            None => integrator.advance(&mut ode, t0, t1, &mut y)?,
            Some(l) => advance_with_lever(
                model,
                integrator,
                &mut ode,
                &l,
                &mut mode,
                t0,
                t1,
                &mut y,
                &mut switches,
            )?,
        }
        if let Some((h, limit)) = check {
            // the substeps never exceed the output interval
            let h = h.min(dt);
            let rho = spectral_bound(&ode.jacobian(t1, &y));
            // where the step resolves the stiffest mode poorly (h·ρ > 1), redo the interval
            // with half steps: a result that differs (step doubling) is not converged
            let unresolved = h * rho > 1.0
                && lever.is_none()
                && integrator.half_step().is_some_and(|mut half| {
                    let mut y2 = y_start;
                    half.advance(&mut ode, t0, t1, &mut y2).is_err()
                        || y.iter()
                            .zip(&y2)
                            .any(|(a, b)| (a - b).abs() > DOUBLING_TOL * (1.0 + b.abs()))
                });
            if h * rho > limit || unresolved {
                let s = stability.get_or_insert(Stability {
                    first_t_s: t1,
                    max_h_rho: 0.0,
                    limit,
                    step_s: h,
                    suggested_step_s: f64::INFINITY,
                });
                s.max_h_rho = s.max_h_rho.max(h * rho);
                // a step that resolves the stiffest mode seen: h·ρ <= 0.9
                s.suggested_step_s = s.suggested_step_s.min(0.9 / rho.max(1e-300));
            }
        }
        write_row(
            model,
            &mut ode,
            protocol,
            lever.map(|_| mode),
            t1,
            &y,
            &mut row,
        );
        trace.push_row(&row);
    }
    Ok(Simulated {
        trace,
        stats: integrator.stats(),
        lever_switches_s: switches,
        stability,
    })
}

fn lever_wants_switch<const N: usize, M: MuscleModel<N>>(
    model: &M,
    ode: &mut MuscleOde<'_, N, M>,
    lever: &ServoLever,
    mode: LeverMode,
    t: f64,
    y: &[f64; N],
) -> bool {
    let p = ode.at(t);
    let drive = lever.drive(mode);
    let force = model.output_force(&p, drive, y);
    let length = model.mtu_length(drive, y);
    let v_ce = model.derivative(&p, drive, y)[0];
    lever.wants_switch(mode, force, length, v_ce)
}

/// Advance over `[t0, t1]` under the lever, locating phase changes by bisection.
#[allow(clippy::too_many_arguments)]
fn advance_with_lever<const N: usize, M: MuscleModel<N>, I: Integrator<N>>(
    model: &M,
    integrator: &mut I,
    ode: &mut MuscleOde<'_, N, M>,
    lever: &ServoLever,
    mode: &mut LeverMode,
    t0: f64,
    t1: f64,
    y: &mut [f64; N],
    switches: &mut Vec<f64>,
) -> Result<(), SimError> {
    const MAX_SWITCHES_PER_INTERVAL: usize = 4;
    let mut start = t0;
    for _ in 0..MAX_SWITCHES_PER_INTERVAL {
        let y_start = *y;
        integrator.advance(ode, start, t1, y)?;
        if !lever_wants_switch(model, ode, lever, *mode, t1, y) {
            return Ok(());
        }
        // bisection for the first time in (start, t1] at which the lever switches
        let (mut lo, mut hi) = (start, t1);
        let mut y_hi = *y;
        for _ in 0..20 {
            let mid = 0.5 * (lo + hi);
            let mut y_mid = y_start;
            integrator.advance(ode, start, mid, &mut y_mid)?;
            if lever_wants_switch(model, ode, lever, *mode, mid, &y_mid) {
                hi = mid;
                y_hi = y_mid;
            } else {
                lo = mid;
            }
        }
        *y = y_hi;
        *mode = match *mode {
            LeverMode::Holding => LeverMode::Yielding,
            LeverMode::Yielding => LeverMode::Holding,
        };
        ode.drive = DriveSource::Fixed(lever.drive(*mode));
        ode.cached = None;
        switches.push(hi);
        if hi >= t1 {
            return Ok(());
        }
        start = hi;
    }
    integrator.advance(ode, start, t1, y)
}

fn write_row<const N: usize, M: MuscleModel<N>>(
    model: &M,
    ode: &mut MuscleOde<'_, N, M>,
    protocol: &Protocol<'_>,
    lever_mode: Option<LeverMode>,
    t: f64,
    y: &[f64; N],
    row: &mut Vec<f64>,
) {
    row.clear();
    let act = protocol.activation.value(t);
    let p = ode.at(t);
    let (drive, velocity) = match ode.drive {
        DriveSource::Program(prog) => {
            let (l, v) = prog.eval(t);
            (Drive::Length { length_mm: l }, v)
        }
        DriveSource::Fixed(d @ Drive::Length { .. }) => (d, 0.0),
        DriveSource::Fixed(d @ Drive::Force { .. }) => {
            let eps = 1e-7;
            let dy = model.derivative(&p, d, y);
            let mut y2 = *y;
            for i in 0..N {
                y2[i] += eps * dy[i];
            }
            // dL_MT/dt along the flow under constant force
            (d, (model.mtu_length(d, &y2) - model.mtu_length(d, y)) / eps)
        }
    };
    row.push(t);
    row.push(model.mtu_length(drive, y));
    row.push(velocity);
    row.push(model.output_force(&p, drive, y));
    row.push(act);
    if let Some(e) = protocol.excitation {
        row.push(e.value(t));
    }
    if let Some(m) = lever_mode {
        row.push(if m == LeverMode::Yielding { 1.0 } else { 0.0 });
    }
    row.extend_from_slice(y);
    model.extras(&p, drive, y, row);
}

#[cfg(test)]
mod tests;
