//! `myolab osim`: a muscle of an OpenSim `.osim` model (Thelen2003Muscle,
//! Millard2012EquilibriumMuscle or DeGrooteFregly2016Muscle), with the file's properties
//! and OpenSim's defaults for the rest, simulated under a prescribed muscle-tendon length and
//! excitation: the harness of myolab's OpenSim parity references (a muscle on a prescribed
//! slider), started where OpenSim's `equilibrateMuscles` starts it.

use anyhow::{bail, Context, Result};
use myolab_core::integrate::DormandPrince;
use myolab_core::model::opensim::common::{OpenSimMuscle, OpenSimOde};
use myolab_core::model::opensim::degroote::DeGroote;
use myolab_core::model::opensim::millard::Millard;
use myolab_core::model::opensim::thelen::Thelen;
use myolab_io::atomic::{write_atomic, write_string_atomic};
use myolab_io::osim::{read_any, AnyOsimMuscle};
use myolab_report::{Figure, Panel, Series};
use serde_json::json;
use std::f64::consts::PI;
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct OsimArgs {
    /// OpenSim model file (.osim).
    pub model: PathBuf,
    /// Muscle to simulate (needed when the file holds more than one that myolab implements).
    #[arg(long)]
    pub muscle: Option<String>,
    /// Muscle-tendon length (m), or the mean of a sine with --amplitude. Default: the length
    /// at which the fibre is at its optimal length with a slack tendon.
    #[arg(long)]
    pub length: Option<f64>,
    /// Amplitude of a sinusoidal muscle-tendon length (m): L = length + amplitude·sin(2πft).
    #[arg(long, default_value_t = 0.0)]
    pub amplitude: f64,
    /// Frequency of the sinusoidal length (Hz).
    #[arg(long, default_value_t = 1.0)]
    pub frequency: f64,
    /// Excitation: a constant (`0.5`) or time:value points joined linearly and held after the
    /// last (`0:0.05,0.1:0.05,0.11:1,0.6:1,0.61:0.05`); values in [0, 1].
    #[arg(long)]
    pub excitation: String,
    /// Simulated time (s).
    #[arg(long, default_value_t = 1.0)]
    pub duration: f64,
    /// Output rate (Hz).
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Output trace (CSV).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write an SVG figure of tendon force, fibre length and activation.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    #[arg(long)]
    pub json: bool,
}

/// `--excitation`: a constant or `t:u` points with increasing times.
pub fn parse_excitation(text: &str) -> Result<Vec<(f64, f64)>> {
    let mut pts = Vec::new();
    for (k, item) in text.split(',').enumerate() {
        let item_no = k + 1;
        let number = |s: &str, what: &str| -> Result<f64> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .with_context(|| {
                    format!("--excitation, item {item_no} (`{item}`): {what} `{s}` is not a number")
                })
        };
        let (t, u) = match item.split_once(':') {
            Some((t, u)) => (number(t, "the time")?, number(u, "the value")?),
            None if text.split(',').count() == 1 => (0.0, number(item, "the value")?),
            None => bail!("--excitation, item {item_no} (`{item}`): expected time:value"),
        };
        if !(0.0..=1.0).contains(&u) {
            bail!("--excitation, item {item_no} (`{item}`): excitation {u} is outside [0, 1]");
        }
        if let Some(&(t0, _)) = pts.last() {
            if t <= t0 {
                bail!("--excitation, item {item_no} (`{item}`): time {t} s does not increase (previous {t0} s)");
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

pub fn osim_cmd(a: &OsimArgs) -> Result<()> {
    myolab_io::output::Outputs::new()
        .reads("model", &a.model)
        .file("--out", &a.out)
        .maybe_file("--plot", a.plot.as_deref())
        .check()?;
    let read = read_any(&a.model, a.muscle.as_deref())?;
    let (muscle, parameters, adjustments): (
        Box<dyn OpenSimMuscle>,
        serde_json::Value,
        Vec<String>,
    ) = match &read {
        AnyOsimMuscle::Thelen(m) => (
            Box::new(
                Thelen::new(m.params)
                    .with_context(|| format!("{}: muscle `{}`", a.model.display(), m.name))?,
            ),
            serde_json::to_value(m.params)?,
            Vec::new(),
        ),
        AnyOsimMuscle::Millard(m) => {
            let built = Millard::new(m.params)
                .with_context(|| format!("{}: muscle `{}`", a.model.display(), m.name))?;
            let adj = built.adjustments().to_vec();
            let p = serde_json::to_value(built.params())?;
            (Box::new(built), p, adj)
        }
        AnyOsimMuscle::DeGroote(m) => (
            Box::new(
                DeGroote::new(m.params)
                    .with_context(|| format!("{}: muscle `{}`", a.model.display(), m.name))?,
            ),
            serde_json::to_value(m.params)?,
            Vec::new(),
        ),
    };
    if !(a.duration > 0.0 && a.duration.is_finite()) {
        bail!(
            "--duration {}: must be a positive number of seconds",
            a.duration
        );
    }
    if !(a.rate > 0.0 && a.rate.is_finite()) {
        bail!(
            "--rate {}: must be a positive number of samples per second",
            a.rate
        );
    }
    let pts = parse_excitation(&a.excitation)?;
    let length = a.length.unwrap_or_else(|| default_length(&parameters));
    let (amp, w) = (a.amplitude, 2.0 * PI * a.frequency);
    let kin = |t: f64| (length + amp * (w * t).sin(), amp * w * (w * t).cos());
    let exc = |t: f64| interpolate(&pts, t);
    let (l0, v0) = kin(0.0);
    // OpenSim's harness: initial activation = excitation(0), then equilibrateMuscles
    let Some(y0) = muscle.initial_state(exc(0.0), l0, v0) else {
        bail!(
            "{}: muscle `{}` has no equilibrium at length {l0} m (speed {v0} m/s) and activation {}",
            a.model.display(),
            read.name(),
            exc(0.0)
        );
    };
    let mut ode = OpenSimOde {
        muscle: muscle.as_ref(),
        excitation: exc,
        kinematics: kin,
    };
    // dense output: the error control picks the steps, the samples come from the method's
    // continuous extension
    let mut dp = DormandPrince::new(1e-10, 1e-12, 1e-2)?;
    let n = (a.duration * a.rate).round() as usize;
    let times: Vec<f64> = (0..=n).map(|k| k as f64 / a.rate).collect();
    let mut states = Vec::with_capacity(n + 1);
    dp.sample(&mut ode, 0.0, y0, &times, |_, _, y| states.push(*y))
        .with_context(|| format!("integrating {}", read.name()))?;
    let mut rows = Vec::with_capacity(n + 1);
    for (&t, y) in times.iter().zip(&states) {
        let (l, v) = kin(t);
        let Some(o) = muscle.outputs(y, l, v) else {
            bail!(
                "the muscle's force balance is singular at t = {t} s (activation {}, state {})",
                y[0],
                y[1]
            );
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
    const HEADER: &str = "time_s,mtu_length_m,mtu_speed_m_per_s,excitation,activation,fiber_length_m,fiber_velocity_m_per_s,pennation_angle_rad,tendon_force_N";
    write_atomic(&a.out, |w: &mut dyn Write| {
        writeln!(w, "{HEADER}")?;
        for r in &rows {
            let cells: Vec<String> = r.iter().map(|&x| cell(x)).collect();
            writeln!(w, "{}", cells.join(","))?;
        }
        Ok(())
    })?;
    if let Some(p) = &a.plot {
        write_string_atomic(
            p,
            &figure(&format!("{} ({})", read.name(), read.class()), &rows).to_svg(),
        )?;
    }
    let (peak, at) = rows
        .iter()
        .map(|r| (r[8], r[0]))
        .fold(
            (f64::NEG_INFINITY, 0.0),
            |m, x| if x.0 > m.0 { x } else { m },
        );
    let summary = json!({
        "model": a.model.display().to_string(),
        "muscle": read.name(),
        "class": read.class(),
        "parameters": parameters,
        "defaulted": read.defaulted(),
        "adjustments": adjustments,
        "initial_state": { "activation": y0[0], muscle.second_state(): y0[1] },
        "mtu_length_m": length,
        "samples": rows.len(),
        "peak_tendon_force_N": peak,
        "peak_time_s": at,
        "integrator": "Dormand-Prince 5(4) with dense output, rtol 1e-10, atol 1e-12",
        "out": a.out.display().to_string(),
    });
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        eprintln!(
            "{} `{}`: {} samples, peak tendon force {peak:.3} N at {at} s; wrote {}",
            read.class(),
            read.name(),
            rows.len(),
            a.out.display()
        );
        if !read.defaulted().is_empty() {
            eprintln!("OpenSim defaults used for: {}", read.defaulted().join(", "));
        }
        for adj in &adjustments {
            eprintln!("adjusted as OpenSim does: {adj}");
        }
    }
    Ok(())
}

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
