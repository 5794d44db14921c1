//! A muscle of an OpenSim `.osim` model (Thelen2003Muscle, Millard2012EquilibriumMuscle or
//! DeGrooteFregly2016Muscle), with the file's properties and OpenSim's defaults for the rest,
//! simulated under a prescribed muscle-tendon length and excitation: the harness of myolab's
//! OpenSim parity references (a muscle on a prescribed slider), started where OpenSim's
//! `equilibrateMuscles` starts it. `myolab osim` and Python's `myolab.osim` call [`run`].
//!
//! Units are OpenSim's: metres, seconds, newtons, radians.

use crate::error::{ConfigError, Error, Result};
use myolab_core::integrate::DormandPrince;
use myolab_core::model::opensim::common::{OpenSimMuscle, OpenSimOde};
use myolab_core::model::opensim::degroote::DeGroote;
use myolab_core::model::opensim::millard::Millard;
use myolab_core::model::opensim::thelen::Thelen;
use myolab_io::atomic::write_atomic;
use myolab_io::osim::{read_any, AnyOsimMuscle};
use myolab_report::{Figure, Panel, Series};
use serde_json::json;
use std::f64::consts::PI;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct OsimRun {
    /// The `.osim` file.
    pub model: PathBuf,
    /// The muscle (needed when the file holds more than one that myolab implements).
    pub muscle: Option<String>,
    /// Muscle-tendon length (m), or the mean of the sine; `None`: the optimal fibre along
    /// the tendon plus a slack tendon.
    pub length_m: Option<f64>,
    /// Sinusoidal length: `L = length + amplitude·sin(2πft)` (m, Hz).
    pub amplitude_m: f64,
    pub frequency_hz: f64,
    /// A constant (`0.5`) or `time:value` points joined linearly and held after the last
    /// (`0:0.05,0.1:0.05,0.11:1`), values in [0, 1] ([`parse_excitation`]).
    pub excitation: String,
    /// Simulated time (s) and output rate (Hz).
    pub duration_s: f64,
    pub rate_hz: f64,
}

impl OsimRun {
    /// One second at 1 kHz, constant length, the defaults of `myolab osim`.
    pub fn new(model: impl Into<PathBuf>, excitation: impl Into<String>) -> Self {
        Self {
            model: model.into(),
            muscle: None,
            length_m: None,
            amplitude_m: 0.0,
            frequency_hz: 1.0,
            excitation: excitation.into(),
            duration_s: 1.0,
            rate_hz: 1000.0,
        }
    }
}

/// The trace's columns.
pub const COLUMNS: [&str; 9] = [
    "time_s",
    "mtu_length_m",
    "mtu_speed_m_per_s",
    "excitation",
    "activation",
    "fiber_length_m",
    "fiber_velocity_m_per_s",
    "pennation_angle_rad",
    "tendon_force_N",
];

/// A simulated muscle: one row per output sample ([`COLUMNS`]) and the summary `myolab osim
/// --json` prints (without its `out`).
#[derive(Debug, Clone)]
pub struct OsimTrace {
    pub rows: Vec<[f64; 9]>,
    pub summary: serde_json::Value,
    pub name: String,
    pub class: String,
    /// Properties the file did not give (OpenSim's defaults used).
    pub defaulted: Vec<String>,
    /// Values changed as OpenSim changes them (Millard's).
    pub adjustments: Vec<String>,
}

impl OsimTrace {
    /// Column `j` of [`COLUMNS`].
    pub fn column(&self, j: usize) -> Vec<f64> {
        self.rows.iter().map(|r| r[j]).collect()
    }

    /// The trace as CSV, each number as its shortest round-trip text; whole or not at all.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        write_atomic(path, |w: &mut dyn Write| {
            writeln!(w, "{}", COLUMNS.join(","))?;
            for r in &self.rows {
                let cells: Vec<String> = r.iter().map(|&x| cell(x)).collect();
                writeln!(w, "{}", cells.join(","))?;
            }
            Ok(())
        })?;
        Ok(())
    }

    /// Tendon force, lengths, excitation and activation on one time axis.
    pub fn figure(&self) -> Figure {
        figure(&format!("{} ({})", self.name, self.class), &self.rows)
    }
}

/// An excitation: a constant or `t:u` points with increasing times, values in [0, 1].
pub fn parse_excitation(text: &str) -> Result<Vec<(f64, f64)>> {
    let bad = |message: String| Error::from(ConfigError::new("", "excitation", message));
    let mut pts = Vec::new();
    for (k, item) in text.split(',').enumerate() {
        let item_no = k + 1;
        let number = |s: &str, what: &str| -> Result<f64> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    bad(format!(
                        "excitation, item {item_no} (`{item}`): {what} `{s}` is not a number"
                    ))
                })
        };
        let (t, u) = match item.split_once(':') {
            Some((t, u)) => (number(t, "the time")?, number(u, "the value")?),
            None if text.split(',').count() == 1 => (0.0, number(item, "the value")?),
            None => {
                return Err(bad(format!(
                    "excitation, item {item_no} (`{item}`): expected time:value"
                )))
            }
        };
        if !(0.0..=1.0).contains(&u) {
            return Err(bad(format!(
                "excitation, item {item_no} (`{item}`): excitation {u} is outside [0, 1]"
            )));
        }
        if let Some(&(t0, _)) = pts.last() {
            if t <= t0 {
                return Err(bad(format!("excitation, item {item_no} (`{item}`): time {t} s does not increase (previous {t0} s)")));
            }
        }
        pts.push((t, u));
    }
    Ok(pts)
}

/// Piecewise-linear interpolation, constant beyond the ends.
fn interpolate(pts: &[(f64, f64)], t: f64) -> f64 {
    match pts.iter().position(|&(ti, _)| ti >= t) {
        None => pts[pts.len() - 1].1,
        Some(0) => pts[0].1,
        Some(i) => {
            let ((t0, u0), (t1, u1)) = (pts[i - 1], pts[i]);
            u0 + (u1 - u0) * (t - t0) / (t1 - t0)
        }
    }
}

/// Simulate: read the muscle, start it in equilibrium at the excitation at 0 (OpenSim's
/// harness), integrate by Dormand-Prince 5(4) at rtol 1e-10 with dense output.
pub fn run(r: &OsimRun) -> Result<OsimTrace> {
    let positive = |x: f64, key: &str, what: &str| -> Result<()> {
        if x > 0.0 && x.is_finite() {
            Ok(())
        } else {
            Err(ConfigError::new(
                "",
                key,
                format!("{key} {x}: must be a positive number of {what}"),
            )
            .into())
        }
    };
    positive(r.duration_s, "duration", "seconds")?;
    positive(r.rate_hz, "rate", "samples per second")?;
    // the size limits every simulation has (docs/reliability.md), before anything is read
    myolab_core::limits::output_samples(r.duration_s, r.rate_hz).map_err(|e| {
        let key = if e.field == "output_rate_hz" {
            "rate"
        } else {
            "duration"
        };
        Error::from(ConfigError::new(
            "",
            key,
            format!("{key} {}: {}", cell(e.value), e.reason),
        ))
    })?;
    let refuse = |key: &str, m: String| -> Error { ConfigError::new("", key, m).into() };
    if !(r.amplitude_m.is_finite()) {
        return Err(refuse(
            "amplitude",
            format!(
                "amplitude {}: must be a finite number of metres",
                cell(r.amplitude_m)
            ),
        ));
    }
    if !(r.frequency_hz.is_finite() && r.frequency_hz >= 0.0) {
        return Err(refuse(
            "frequency",
            format!(
                "frequency {}: must be a finite, non-negative number of Hz",
                cell(r.frequency_hz)
            ),
        ));
    }
    // a sine faster than half the output rate cannot be seen in the output (and at 1e12 Hz
    // the error-controlled integration never ends)
    if r.amplitude_m != 0.0 && r.frequency_hz > 0.5 * r.rate_hz {
        return Err(refuse(
            "frequency",
            format!(
                "frequency {} Hz: above half the output rate ({} Hz), the output cannot show the sine; raise --rate or lower --frequency",
                cell(r.frequency_hz),
                cell(r.rate_hz)
            ),
        ));
    }
    let pts = parse_excitation(&r.excitation)?;
    let read = read_any(&r.model, r.muscle.as_deref())?;
    let refused = |e: myolab_core::ParamError, name: &str| {
        Error::input(&r.model, format!("muscle `{name}`: {e}"))
    };
    let (muscle, parameters, adjustments): (
        Box<dyn OpenSimMuscle>,
        serde_json::Value,
        Vec<String>,
    ) = match &read {
        AnyOsimMuscle::Thelen(m) => (
            Box::new(Thelen::new(m.params).map_err(|e| refused(e, &m.name))?),
            serde_json::to_value(m.params).expect("parameters serialise"),
            Vec::new(),
        ),
        AnyOsimMuscle::Millard(m) => {
            let built = Millard::new(m.params).map_err(|e| refused(e, &m.name))?;
            let adj = built.adjustments().to_vec();
            let p = serde_json::to_value(built.params()).expect("parameters serialise");
            (Box::new(built), p, adj)
        }
        AnyOsimMuscle::DeGroote(m) => (
            Box::new(DeGroote::new(m.params).map_err(|e| refused(e, &m.name))?),
            serde_json::to_value(m.params).expect("parameters serialise"),
            Vec::new(),
        ),
    };
    let natural = default_length(&parameters);
    let length = r.length_m.unwrap_or(natural);
    // a muscle-tendon length is positive throughout the sine, and within a plausible
    // multiple of the muscle's own (its optimal fibre along a slack tendon): 1e300 m once
    // gave 2.4e304 N
    let (shortest, longest) = (length - r.amplitude_m.abs(), length + r.amplitude_m.abs());
    if !(shortest > 0.0) {
        return Err(refuse(
            "length",
            format!(
                "muscle-tendon length {} m with amplitude {} m reaches {} m: a muscle-tendon length must stay above 0 m",
                cell(length),
                cell(r.amplitude_m),
                cell(shortest)
            ),
        ));
    }
    if natural > 0.0 && longest > MAX_LENGTH_MULTIPLE * natural {
        return Err(refuse(
            "length",
            format!(
                "muscle-tendon length up to {} m: more than {MAX_LENGTH_MULTIPLE} times the muscle's own {} m (its optimal fibre along a slack tendon); not a length this muscle can have",
                cell(longest),
                cell(natural)
            ),
        ));
    }
    let (amp, w) = (r.amplitude_m, 2.0 * PI * r.frequency_hz);
    let kin = |t: f64| (length + amp * (w * t).sin(), amp * w * (w * t).cos());
    let exc = |t: f64| interpolate(&pts, t);
    let (l0, v0) = kin(0.0);
    // OpenSim's harness: initial activation = excitation(0), then equilibrateMuscles
    let Some(y0) = muscle.initial_state(exc(0.0), l0, v0) else {
        return Err(Error::input(
            &r.model,
            format!(
                "muscle `{}` has no equilibrium at length {l0} m (speed {v0} m/s) and activation {}",
                read.name(),
                exc(0.0)
            ),
        ));
    };
    let mut ode = OpenSimOde {
        muscle: muscle.as_ref(),
        excitation: exc,
        kinematics: kin,
    };
    // dense output: the error control picks the steps, the samples come from the method's
    // continuous extension
    let mut dp = DormandPrince::new(1e-10, 1e-12, 1e-2)?;
    let n = (r.duration_s * r.rate_hz).round() as usize;
    let times: Vec<f64> = (0..=n).map(|k| k as f64 / r.rate_hz).collect();
    let mut states = Vec::with_capacity(n + 1);
    dp.sample(&mut ode, 0.0, y0, &times, |_, _, y| states.push(*y))
        .map_err(|e| Error::input(&r.model, format!("integrating `{}`: {e}", read.name())))?;
    let mut rows = Vec::with_capacity(n + 1);
    for (&t, y) in times.iter().zip(&states) {
        let (l, v) = kin(t);
        let Some(o) = muscle.outputs(y, l, v) else {
            return Err(Error::input(
                &r.model,
                format!(
                    "muscle `{}`: the force balance is singular at t = {t} s (activation {}, state {})",
                    read.name(),
                    y[0],
                    y[1]
                ),
            ));
        };
        rows.push([
            t,
            l,
            v,
            exc(t),
            o.activation,
            o.fiber_length,
            o.fiber_velocity,
            o.pennation_angle,
            o.tendon_force,
        ]);
    }
    let (peak, at) = rows
        .iter()
        .map(|r| (r[8], r[0]))
        .fold(
            (f64::NEG_INFINITY, 0.0),
            |m, x| if x.0 > m.0 { x } else { m },
        );
    let defaulted: Vec<String> = read.defaulted().iter().map(|s| s.to_string()).collect();
    let summary = json!({
        "model": r.model.display().to_string(),
        "muscle": read.name(),
        "class": read.class(),
        "parameters": parameters,
        "defaulted": defaulted,
        "adjustments": adjustments,
        "initial_state": { "activation": y0[0], muscle.second_state(): y0[1] },
        "mtu_length_m": length,
        "samples": rows.len(),
        "peak_tendon_force_N": peak,
        "peak_time_s": at,
        "integrator": "Dormand-Prince 5(4) with dense output, rtol 1e-10, atol 1e-12",
    });
    Ok(OsimTrace {
        rows,
        summary,
        name: read.name().to_string(),
        class: read.class().to_string(),
        defaulted,
        adjustments,
    })
}

/// How many times its own length (optimal fibre along a slack tendon) a muscle-tendon
/// length may be: a muscle stretched to three times its length has torn long before.
pub const MAX_LENGTH_MULTIPLE: f64 = 3.0;

/// A number as its shortest round-trip text, in exponent form when tiny or huge.
fn cell(x: f64) -> String {
    if x != 0.0 && !(1e-3..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Optimal fibre along the tendon plus a slack tendon.
fn default_length(p: &serde_json::Value) -> f64 {
    let g = |k: &str| p.get(k).and_then(|v| v.as_f64()).unwrap_or(0.0);
    g("optimal_fiber_length") * g("pennation_angle_at_optimal").cos() + g("tendon_slack_length")
}

fn figure(title: &str, rows: &[[f64; 9]]) -> Figure {
    let col = |i: usize| rows.iter().map(|r| r[i]).collect::<Vec<_>>();
    let t = col(0);
    Figure::new(title, "time (s)")
        .with(Panel::new("tendon force (N)").with(Series::new("tendon force", t.clone(), col(8))))
        .with(
            Panel::new("length (mm)")
                .with(
                    Series::new("fibre", t.clone(), col(5).iter().map(|x| x * 1e3).collect())
                        .color("#0072B2"),
                )
                .with(
                    Series::new(
                        "MTU − 200 mm",
                        t.clone(),
                        col(1).iter().map(|x| x * 1e3 - 200.0).collect(),
                    )
                    .color("#999999"),
                ),
        )
        .with(
            Panel::new("excitation, activation")
                .with(Series::new("excitation", t.clone(), col(3)).color("#999999"))
                .with(Series::new("activation", t, col(4)).color("#D55E00")),
        )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn excitation_is_a_constant_or_increasing_points() {
        assert_eq!(parse_excitation("0.5").unwrap(), vec![(0.0, 0.5)]);
        let p = parse_excitation("0:0.05, 0.1:0.05,0.11:1").unwrap();
        assert!((interpolate(&p, 0.105) - 0.525).abs() < 1e-12);
        assert_eq!(interpolate(&p, 5.0), 1.0);
        for (bad, says) in [
            (
                "0:0.1,0:0.2",
                "item 2 (`0:0.2`): time 0 s does not increase",
            ),
            (
                "0:0.1,x:0.2",
                "item 2 (`x:0.2`): the time `x` is not a number",
            ),
            ("1.5", "excitation 1.5 is outside [0, 1]"),
            ("0:0.1,0.5", "item 2 (`0.5`): expected time:value"),
        ] {
            let e = parse_excitation(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
    }
}
