//! myolab's side of `bench/peers/run.sh`: the reference harness's simulations (one muscle
//! on a prescribed slider, 1 s, output every 1 ms) with myolab's Thelen2003 and DeGroote
//! muscles (Dormand-Prince at several tolerances, and RK4 at a fixed 1 ms step) and MuJoCo's
//! muscle (Euler at 1 ms). Each run's error is the max |tendon force − OpenSim reference|
//! over the 1 ms samples. Usage: peers REFERENCE_DIR OUT.json

use myolab_core::integrate::{DormandPrince, Integrator, OdeSystem, Rk4};
use myolab_core::model::degroote::{DeGroote, DeGrooteOde, DeGrooteParams};
use myolab_core::model::mujoco::{euler_rollout, MujocoMuscle};
use myolab_core::model::thelen::{Thelen, ThelenOde, ThelenParams};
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

fn reference(dir: &str, file: &str) -> (Vec<f64>, [f64; 2], [f64; 2]) {
    let text = std::fs::read_to_string(format!("{dir}/{file}")).expect("reference CSV");
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    let f = rows.iter().map(|r| r[col("tendon_force")]).collect();
    let th = [rows[0][col("activation")], rows[0][col("fiber_length")]];
    let dg = if head.contains(&"state:normalized_tendon_force") {
        [
            rows[0][col("activation")],
            rows[0][col("state:normalized_tendon_force")],
        ]
    } else {
        [0.0; 2]
    };
    (f, th, dg)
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

/// Integrate 1 s with output every 1 ms; the tendon force at each sample.
fn run<const N: usize, S: OdeSystem<N>, I: Integrator<N>>(
    ode: &mut S,
    integ: &mut I,
    y0: [f64; N],
    force: impl Fn(f64, &[f64; N]) -> f64,
) -> Vec<f64> {
    let mut y = y0;
    let mut out = vec![force(0.0, &y)];
    for k in 1..=1000 {
        integ
            .advance(ode, (k - 1) as f64 * 1e-3, k as f64 * 1e-3, &mut y)
            .unwrap();
        out.push(force(k as f64 * 1e-3, &y));
    }
    out
}

fn err(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Dormand-Prince at three tolerances and RK4 at 1 ms on one muscle and scenario: a JSON row
/// each with the time per simulated second and the force error against the reference.
fn time_integrators<S: OdeSystem<2>>(
    muscle: &str,
    scenario: &str,
    ode: impl Fn() -> S,
    y0: [f64; 2],
    force: impl Fn(f64, &[f64; 2]) -> f64 + Copy,
    fref: &[f64],
) -> Vec<String> {
    let row = |integrator: String, secs: f64, f: Vec<f64>| {
        format!(
            r#"{{"muscle":"{muscle}","scenario":"{scenario}","integrator":"{integrator}","seconds_per_sim_s":{secs},"max_force_error_n":{}}}"#,
            err(&f, fref)
        )
    };
    let mut rows = Vec::new();
    for rtol in [1e-4, 1e-6, 1e-8] {
        let (secs, f) = timed(|| {
            run(
                &mut ode(),
                &mut DormandPrince::new(rtol, rtol * 1e-2, 1e-3).unwrap(),
                y0,
                force,
            )
        });
        rows.push(row(format!("dopri rtol {rtol:e}"), secs, f));
    }
    let (secs, f) = timed(|| run(&mut ode(), &mut Rk4::new(1e-3).unwrap(), y0, force));
    rows.push(row("rk4 1 ms".into(), secs, f));
    rows
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (dir, out) = (&args[1], &args[2]);
    let mut rows = Vec::new();
    let thelen = Thelen::new(ThelenParams::default()).unwrap();
    // the reference harness's DeGroote muscle is OpenSim's default one
    let degroote = DeGroote::new(DeGrooteParams::default()).unwrap();
    for scenario in ["isostep", "sine"] {
        let exc = move |t: f64| {
            if scenario == "isostep" {
                isostep(t)
            } else {
                0.5
            }
        };
        let len = move |t: f64| {
            if scenario == "isostep" {
                0.3
            } else {
                0.30 + 0.02 * (2.0 * PI * t).sin()
            }
        };
        let kin = move |t: f64| {
            if scenario == "isostep" {
                (0.3, 0.0)
            } else {
                (len(t), 0.04 * PI * (2.0 * PI * t).cos())
            }
        };
        // Thelen
        let (fref, y0, _) = reference(dir, &format!("opensim_thelen_{scenario}.csv"));
        let fth = |t: f64, y: &[f64; 2]| thelen.state(y[0], y[1], len(t)).unwrap().tendon_force;
        let ode = || ThelenOde {
            muscle: &thelen,
            excitation: exc,
            length: len,
        };
        rows.extend(time_integrators("thelen", scenario, ode, y0, fth, &fref));
        // DeGroote
        let (fref, _, y0) = reference(dir, &format!("opensim_degroote_{scenario}.csv"));
        let fdg = |t: f64, y: &[f64; 2]| {
            let (l, v) = kin(t);
            degroote.state(y[0], y[1], l, v).unwrap().tendon_force
        };
        let ode = || DeGrooteOde {
            muscle: &degroote,
            excitation: exc,
            kinematics: kin,
        };
        rows.extend(time_integrators("degroote", scenario, ode, y0, fdg, &fref));
        // MuJoCo's muscle, rigid tendon, Euler at 1 ms
        let mj = MujocoMuscle::new(
            [0.75, 1.05, 1000.0, 200.0, 0.5, 1.6, 10.0, 1.3, 1.2],
            [0.275, 0.305],
            1.0,
        )
        .unwrap();
        let (secs, _) = timed(|| euler_rollout(&mj, &[0.015, 0.06, 0.0], 1e-3, 1000, kin, exc));
        rows.push(format!(r#"{{"muscle":"mujoco","scenario":"{scenario}","integrator":"euler 1 ms","seconds_per_sim_s":{secs},"max_force_error_n":null}}"#));
    }
    let json = format!("[\n{}\n]\n", rows.join(",\n"));
    let tmp = format!("{out}.tmp");
    std::fs::write(&tmp, json).unwrap();
    std::fs::rename(&tmp, out).unwrap();
}
