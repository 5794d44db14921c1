//! Shared by the parity tests: reading the peers' reference CSVs.

use std::path::Path;

/// Header and rows of `tests/reference/<dir>/<name>`; empty cells (ragged files) are NaN.
pub fn reference(dir: &str, name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/reference")
        .join(dir)
        .join(name);
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|c| {
                    if c.is_empty() {
                        f64::NAN
                    } else {
                        c.parse::<f64>().unwrap()
                    }
                })
                .collect()
        })
        .collect();
    (header, rows)
}

/// Index of column `name`.
pub fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// The harness's isostep excitation: piecewise linear through (0, 0.05) (0.10, 0.05)
/// (0.11, 1) (0.60, 1) (0.61, 0.05) (1, 0.05), as both peers were driven.
pub fn isostep_excitation(t: f64) -> f64 {
    const PTS: [(f64, f64); 6] = [
        (0.0, 0.05),
        (0.10, 0.05),
        (0.11, 1.0),
        (0.60, 1.0),
        (0.61, 0.05),
        (1.0, 0.05),
    ];
    for w in PTS.windows(2) {
        let ((t0, u0), (t1, u1)) = (w[0], w[1]);
        if t <= t1 {
            return u0 + (u1 - u0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        }
    }
    PTS[PTS.len() - 1].1
}

/// Integrate a two-state muscle `[a, ·]` from sample to sample of a reference with
/// Dormand-Prince (rtol 1e-11) and check, at every sample, activation to 1e-9 and tendon
/// force to 1e-3 N (1e-6 of the harness's F_max). `tendon_force(t, y)` reads the force from
/// the state; `extra(t, y, row)` may check more. Returns the worst force difference (N).
#[allow(dead_code)] // not every parity test uses it
pub fn check_trajectory<S: myolab_core::integrate::OdeSystem<2>>(
    file: &str,
    header: &[String],
    rows: &[Vec<f64>],
    ode: &mut S,
    y0: [f64; 2],
    tendon_force: impl Fn(f64, &[f64; 2]) -> f64,
    extra: impl Fn(f64, &[f64; 2], &[f64]),
) -> f64 {
    use myolab_core::integrate::{DormandPrince, Integrator};
    let (t, a, ft) = (
        col(header, "time"),
        col(header, "activation"),
        col(header, "tendon_force"),
    );
    let mut dp = DormandPrince::new(1e-11, 1e-13, 1e-3).unwrap();
    let mut y = y0;
    let mut worst: f64 = 0.0;
    for (k, r) in rows.iter().enumerate() {
        if k > 0 {
            dp.advance(ode, rows[k - 1][t], r[t], &mut y).unwrap();
        }
        let f = tendon_force(r[t], &y);
        assert!(
            (y[0] - r[a]).abs() < 1e-9,
            "{file} activation at {}: {} vs {}",
            r[t],
            y[0],
            r[a]
        );
        assert!(
            (f - r[ft]).abs() < 1e-3,
            "{file} tendon force at {}: {f} vs {}",
            r[t],
            r[ft]
        );
        extra(r[t], &y, r);
        worst = worst.max((f - r[ft]).abs());
    }
    worst
}

/// [`check_trajectory`] for an OpenSim muscle whose state holds the fibre length (Thelen,
/// Millard): its dynamics use the muscle-tendon length only, and the tendon force is read
/// from the state. Starts from the reference's first row.
#[allow(dead_code)]
pub fn check_fiber_length_trajectory(
    file: &str,
    header: &[String],
    rows: &[Vec<f64>],
    muscle: &dyn myolab_core::model::opensim::common::OpenSimMuscle,
    excitation: impl Fn(f64) -> f64 + Copy,
    length: impl Fn(f64) -> f64 + Copy,
) -> f64 {
    let (a, lm) = (col(header, "activation"), col(header, "fiber_length"));
    let mut ode = myolab_core::model::opensim::common::OpenSimOde {
        muscle,
        excitation,
        kinematics: |t| (length(t), 0.0),
    };
    check_trajectory(
        file,
        header,
        rows,
        &mut ode,
        [rows[0][a], rows[0][lm]],
        |t, y| muscle.tendon_force(y, length(t)),
        |_, _, _| {},
    )
}
