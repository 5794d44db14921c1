//! Figures of simulated traces and of predictions against recordings.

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

/// A recording and a model's prediction of it: force (measured and model), the error, the
/// length, and the activation when it is not zero throughout.
pub struct Prediction<'a> {
    pub title: &'a str,
    pub time_s: &'a [f64],
    /// The force axis's label, with its unit ("force (N)", "force above rest (N)").
    pub force_axis: &'a str,
    pub measured: &'a [f64],
    /// The model's name in the legend.
    pub model: &'a str,
    pub predicted: &'a [f64],
    pub length_axis: &'a str,
    pub length_mm: &'a [f64],
    /// The model's length, when it predicts one (against an isotonic lever).
    pub predicted_length_mm: Option<&'a [f64]>,
    pub activation: Option<&'a [f64]>,
    /// Stimulus times, ticked on the activation panel.
    pub stimuli: &'a [f64],
    /// Spans (label, start, end) shaded across every panel.
    pub shaded: &'a [(String, f64, f64)],
}

impl Prediction<'_> {
    pub fn figure(&self) -> Figure {
        let t = self.time_s.to_vec();
        let err: Vec<f64> = self
            .predicted
            .iter()
            .zip(self.measured)
            .map(|(p, m)| p - m)
            .collect();
        let unit = self
            .force_axis
            .rsplit_once('(')
            .map_or("", |(_, u)| u.trim_end_matches(')'));
        let mut fig = Figure::new(self.title, "time (s)")
            .with(
                Panel::new(self.force_axis)
                    .with(
                        Series::new("measured", t.clone(), self.measured.to_vec()).color("#444444"),
                    )
                    .with(
                        Series::new(self.model, t.clone(), self.predicted.to_vec())
                            .color("#D55E00")
                            .width(1.8),
                    ),
            )
            .with(
                Panel::new(format!("model − measured ({unit})"))
                    .with(Series::new("error", t.clone(), err).color("#CC79A7")),
            )
            .with({
                let measured = if self.predicted_length_mm.is_some() {
                    "measured length"
                } else {
                    "length"
                };
                let mut panel = Panel::new(self.length_axis).with(
                    Series::new(measured, t.clone(), self.length_mm.to_vec()).color("#0072B2"),
                );
                if let Some(l) = self.predicted_length_mm {
                    panel = panel.with(
                        Series::new(self.model, t.clone(), l.to_vec())
                            .color("#D55E00")
                            .width(1.8),
                    );
                }
                panel
            });
        if let Some(a) = self.activation.filter(|a| a.iter().any(|&x| x != 0.0)) {
            let mut panel = Panel::new("activation (0-1)")
                .with(Series::new("activation", t, a.to_vec()).color("#009E73"));
            if !self.stimuli.is_empty() {
                panel = panel.events("stimulus", self.stimuli.to_vec());
            }
            fig = fig.with(panel);
        }
        for (label, a, b) in self.shaded {
            fig = fig.shade(label.clone(), *a, *b);
        }
        fig
    }
}
