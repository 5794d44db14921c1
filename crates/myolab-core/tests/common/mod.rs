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
