//! Figures of simulated traces.

use myolab_core::trace::Trace;
use myolab_report::{Figure, Panel, Series};

/// Force (with stimulus ticks), length and activation against time.
pub fn trace_figure(title: &str, trace: &Trace, spikes: &[f64]) -> Figure {
    let t = trace.column("time_s").unwrap_or(&[]).to_vec();
    let (fname, f) = trace
        .column_starting("force_")
        .map(|(n, c)| (n.to_string(), c.to_vec()))
        .unwrap_or_default();
    let unit = fname.trim_start_matches("force_");
    let mut force =
        Panel::new(format!("force ({unit})")).with(Series::new("simulated", t.clone(), f));
    if !spikes.is_empty() {
        force = force.events("stimulus", spikes.to_vec());
    }
    let mut fig = Figure::new(title, "time (s)").with(force);
    if let Some(l) = trace.column("length_mm") {
        fig = fig.with(
            Panel::new("muscle length (mm)")
                .with(Series::new("length", t.clone(), l.to_vec()).color("#0072B2")),
        );
    }
    if let Some(a) = trace.column("activation") {
        fig = fig.with(
            Panel::new("activation")
                .with(Series::new("activation", t, a.to_vec()).color("#D55E00")),
        );
    }
    fig
}
