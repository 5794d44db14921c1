//! The toolkit's trace CSV: a header of unit-carrying names, then one row per sample.

use crate::atomic::write_atomic;
use crate::IoError;
use myolab_core::trace::Trace;
use std::io::Write;
use std::path::Path;

/// Write a trace as CSV, atomically. Numbers are written with Rust's shortest round-trip
/// representation, so reading the file back gives the same `f64` values bit for bit.
pub fn write_trace_csv(path: &Path, trace: &Trace) -> Result<(), IoError> {
    write_atomic(path, |w| write_trace(w, trace))
}

pub fn write_trace(w: &mut dyn Write, trace: &Trace) -> std::io::Result<()> {
    writeln!(w, "{}", trace.names().join(","))?;
    let cols = trace.columns();
    let mut line = String::new();
    for i in 0..trace.len() {
        line.clear();
        for (j, c) in cols.iter().enumerate() {
            if j > 0 {
                line.push(',');
            }
            use std::fmt::Write as _;
            let _ = write!(line, "{}", c[i]);
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// Read a trace CSV written by [`write_trace_csv`] (or any numeric CSV with a header).
pub fn read_trace_csv(path: &Path) -> Result<Trace, IoError> {
    let t = crate::columns::read_numeric_table(path)?;
    Ok(Trace::from_columns(t.names, t.columns))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact() {
        let tr = Trace::from_columns(
            vec!["time_s".into(), "force_mN".into()],
            vec![
                vec![0.0, 0.001, 0.002],
                vec![0.1 + 0.2, 1.0 / 3.0, -2.5e-300],
            ],
        );
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        write_trace_csv(&p, &tr).unwrap();
        assert_eq!(read_trace_csv(&p).unwrap(), tr);
    }
}
