//! myolab's side of `bench/peers/run.sh`: the reference harness's simulations (one muscle
//! on a prescribed slider, 1 s, output every 1 ms) with myolab's Thelen2003, Millard2012 and
//! DeGroote muscles, each from its own OpenSim initial state, with
//! - RK4 at a fixed 1 ms step (one step per output sample),
//! - Dormand-Prince with dense output at several tolerances (steps chosen by the error
//!   control, the 1 ms samples read from the continuous extension),
//!
//! and MuJoCo's muscle (Euler at 1 ms). Each run's error is the max |tendon force − OpenSim
//! reference| over the 1 ms samples. Usage: peers REFERENCE_DIR OUT.json

use myolab_core::integrate::{DormandPrince, Integrator, Rk4};
use myolab_core::model::mujoco::{euler_rollout, MujocoMuscle};
use myolab_core::model::opensim::common::{OpenSimMuscle, OpenSimOde};
use myolab_core::model::opensim::degroote::{DeGroote, DeGrooteParams};
use myolab_core::model::opensim::millard::{Millard, MillardParams};
use myolab_core::model::opensim::thelen::{Thelen, ThelenParams};
use std::f64::consts::PI;
use std::time::Instant;

fn isostep(t: f64) -> f64 {
    const P: [(f64, f64); 6] = [
        (0.0, 0.05),
        (0.10, 0.05),
        (0.11, 1.0),
        (0.60, 1.0),
        (0.61, 0.05),
        (1.0, 0.05),
    ];
    for w in P.windows(2) {
        if t <= w[1].0 {
            return w[0].1 + (w[1].1 - w[0].1) * ((t - w[0].0) / (w[1].0 - w[0].0)).clamp(0.0, 1.0);
        }
    }
    0.05
}

/// The reference's tendon force at its 1 ms samples.
fn reference_force(dir: &str, file: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(format!("{dir}/{file}")).expect("reference CSV");
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = head.iter().position(|h| *h == "tendon_force").unwrap();
    lines
        .map(|l| l.split(',').nth(c).unwrap().parse().unwrap())
        .collect()
}

/// Median wall time of 5 runs (after one warm-up) and the result of the last.
fn timed<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let mut last = f();
    let mut t = Vec::new();
    for _ in 0..5 {
        let s = Instant::now();
        last = f();
        t.push(s.elapsed().as_secs_f64());
    }
    t.sort_by(f64::total_cmp);
    (t[2], last)
}

fn err(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The integrator configurations on one muscle and scenario: a JSON row each with the time
/// per simulated second, the steps taken and the force error against the reference.
fn time_integrators(
    name: &str,
    scenario: &str,
    muscle: &dyn OpenSimMuscle,
    excitation: impl Fn(f64) -> f64 + Copy,
    kinematics: impl Fn(f64) -> (f64, f64) + Copy,
    fref: &[f64],
) -> Vec<String> {
    let (l0, v0) = kinematics(0.0);
    let y0 = muscle
        .initial_state(excitation(0.0), l0, v0)
        .expect("initial state");
    let force = |t: f64, y: &[f64; 2]| muscle.tendon_force(y, kinematics(t).0);
    let ode = || OpenSimOde {
        muscle,
        excitation,
        kinematics,
    };
    let times: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
    let row = |integrator: &str, secs: f64, steps: u64, f: &[f64]| {
        format!(
            r#"{{"muscle":"{name}","scenario":"{scenario}","integrator":"{integrator}","seconds_per_sim_s":{secs},"steps":{steps},"max_force_error_n":{}}}"#,
            err(f, fref)
        )
    };
    let mut rows = Vec::new();
    let (secs, f) = timed(|| {
        let mut rk = Rk4::new(1e-3).unwrap();
        let mut y = y0;
        let mut f = vec![force(0.0, &y)];
        for k in 1..times.len() {
            rk.advance(&mut ode(), times[k - 1], times[k], &mut y)
                .unwrap();
            f.push(force(times[k], &y));
        }
        f
    });
    rows.push(row("rk4 1 ms", secs, 1000, &f));
    for rtol in [1e-3, 1e-4, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 1e-8] {
        let (secs, (f, steps)) = timed(|| {
            let mut dp = DormandPrince::new(rtol, rtol * 1e-2, 1.0).unwrap();
            let mut f = Vec::with_capacity(times.len());
            dp.sample(&mut ode(), 0.0, y0, &times, |_, t, y| f.push(force(t, y)))
                .unwrap();
            (f, <DormandPrince as Integrator<2>>::stats(&dp).steps)
        });
        rows.push(row(&format!("dopri dense rtol {rtol:e}"), secs, steps, &f));
    }
    rows
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (dir, out) = (&args[1], &args[2]);
    let mut rows = Vec::new();
    // the reference harness's muscles (opensim_params.json): OpenSim's defaults but for the
    // time constants (0.015/0.060 s for all three)
    let thelen = Thelen::new(ThelenParams {
        deactivation_time_constant: 0.06,
        ..ThelenParams::default()
    })
    .unwrap();
    let millard = Millard::new(MillardParams {
        activation_time_constant: 0.015,
        deactivation_time_constant: 0.06,
        ..MillardParams::default()
    })
    .unwrap();
    let degroote = DeGroote::new(DeGrooteParams::default()).unwrap();
    let muscles: [(&str, &dyn OpenSimMuscle); 3] = [
        ("thelen", &thelen),
        ("millard", &millard),
        ("degroote", &degroote),
    ];
    for scenario in ["isostep", "sine"] {
        let exc = move |t: f64| {
            if scenario == "isostep" {
                isostep(t)
            } else {
                0.5
            }
        };
        let kin = move |t: f64| {
            if scenario == "isostep" {
                (0.3, 0.0)
            } else {
                (
                    0.30 + 0.02 * (2.0 * PI * t).sin(),
                    0.04 * PI * (2.0 * PI * t).cos(),
                )
            }
        };
        for (name, muscle) in muscles {
            let fref = reference_force(dir, &format!("opensim_{name}_{scenario}.csv"));
            rows.extend(time_integrators(name, scenario, muscle, exc, kin, &fref));
        }
        // MuJoCo's muscle, rigid tendon, Euler at 1 ms
        let mj = MujocoMuscle::new(
            [0.75, 1.05, 1000.0, 200.0, 0.5, 1.6, 10.0, 1.3, 1.2],
            [0.275, 0.305],
            1.0,
        )
        .unwrap();
        let (secs, _) = timed(|| euler_rollout(&mj, &[0.015, 0.06, 0.0], 1e-3, 1000, kin, exc));
        rows.push(format!(r#"{{"muscle":"mujoco","scenario":"{scenario}","integrator":"euler 1 ms","seconds_per_sim_s":{secs},"steps":1000,"max_force_error_n":null}}"#));
    }
    let json = format!("[\n{}\n]\n", rows.join(",\n"));
    let tmp = format!("{out}.tmp");
    std::fs::write(&tmp, json).unwrap();
    std::fs::rename(&tmp, out).unwrap();
}
