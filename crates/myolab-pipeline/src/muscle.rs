//! A muscle characterized from its own recordings, and predictions of its force from each
//! recording's own length and stimulus (`myolab characterize`, `myolab predict`).
//!
//! A recording here is one file that carries time, length, force and a stimulus (a `Stim`
//! channel, a 0/1 stimulus column, or an Aurora protocol). Forces are compared **above
//! rest**: the recording's force minus its resting baseline (the mean over the samples before
//! the first stimulus), against the model's force minus its own mean over the same samples.
//! Lever preparations carry a preload whose passive force the two-element model does not
//! represent; what the comparison measures is the force the stimulus and the movement add.

use crate::error::{Error, Result};
use crate::validate::{FittedFile, FittedModel};
use myolab_core::activation::{StimulusActivation, StimulusDynamics};
use myolab_core::metrics;
use myolab_core::model::TwoElement;
use myolab_fit::hill::{simulate_trace, TraceActivation, TraceWindow};
use myolab_io::csv_source::ColumnMap;
use myolab_io::recording::Role;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// RK4 step (s) for characterization and prediction: 0.1 ms keeps the cat-soleus model's
/// stiff series spring stable and its force error below 1e-4 of F_max on the papers'
/// perturbations (BENCHMARKS.md, the accurate settings).
pub const STEP_S: f64 = 1e-4;

/// What a recording is, from its signals (or its protocol's, which the readers expand to
/// stimuli and the length channel).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// No stimulus (a passive stretch, or rest).
    Passive,
    /// One stimulus at constant length.
    Twitch,
    /// A stimulus train at constant length.
    Tetanus,
    /// Stimuli while the length goes back and forth (at least two reversals).
    WorkLoop,
    /// Stimuli during a movement in one direction (a ramp, a stretch or a release).
    Ramp,
}

impl Kind {
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Passive => "passive",
            Kind::Twitch => "twitch",
            Kind::Tetanus => "tetanus",
            Kind::WorkLoop => "work_loop",
            Kind::Ramp => "ramp",
        }
    }

    pub fn is_isometric(self) -> bool {
        matches!(self, Kind::Twitch | Kind::Tetanus)
    }
}

/// One recording, read for characterization or prediction. Force in N.
#[derive(Debug, Clone)]
pub struct MuscleRecording {
    pub path: PathBuf,
    pub time_s: Vec<f64>,
    pub length_mm: Vec<f64>,
    pub force_n: Vec<f64>,
    pub stimuli_s: Vec<f64>,
    /// Resting force (N): the mean over the `rest_samples` before the first stimulus (the
    /// recording's first tenth without stimuli).
    pub baseline_n: f64,
    pub rest_samples: usize,
    pub kind: Kind,
    /// The readers' warnings.
    pub warnings: Vec<String>,
}

impl MuscleRecording {
    /// Force above rest (N).
    pub fn developed_n(&self) -> Vec<f64> {
        self.force_n.iter().map(|f| f - self.baseline_n).collect()
    }

    /// The recording as a trace window driven by its stimuli, force above rest.
    pub fn window(&self) -> TraceWindow {
        TraceWindow {
            name: self.path.display().to_string(),
            activation: TraceActivation::Stimuli(self.stimuli_s.clone()),
            times_s: self.time_s.clone(),
            lengths_mm: self.length_mm.clone(),
            forces_n: self.developed_n(),
            weight: 1.0,
            step_s: STEP_S,
            rest_samples: self.rest_samples,
        }
    }

    /// Length range (mm).
    pub fn length_range_mm(&self) -> f64 {
        let (lo, hi) = min_max(&self.length_mm);
        hi - lo
    }
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return 0.0;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The length noise (mm): the median absolute successive difference, scaled to a standard
/// deviation for white noise (`MAD · 1.4826 / √2`). A smooth movement sampled finely adds
/// little to it.
fn length_noise_mm(l: &[f64]) -> f64 {
    let d: Vec<f64> = l.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    median(d) * 1.4826 / std::f64::consts::SQRT_2
}

/// What a recording is, from its length and stimuli. The length "moves" when its range
/// exceeds 0.02 mm and ten times its sample noise; a movement with two or more reversals of
/// direction (in the length smoothed over 5 % of the recording) is a work loop.
pub fn classify(length_mm: &[f64], stimuli: usize) -> Kind {
    let (lo, hi) = min_max(length_mm);
    let moving = hi - lo > (10.0 * length_noise_mm(length_mm)).max(0.02);
    match (stimuli, moving) {
        (0, _) => Kind::Passive,
        (1, false) => Kind::Twitch,
        (_, false) => Kind::Tetanus,
        (_, true) => {
            // reversals of direction: a moving average over 5 % of the samples, then sign
            // changes of its differences beyond a tenth of the range
            let n = length_mm.len();
            let k = (n / 20).max(1);
            let smooth: Vec<f64> = (0..n.saturating_sub(k))
                .step_by(k)
                .map(|i| length_mm[i..i + k].iter().sum::<f64>() / k as f64)
                .collect();
            let mut reversals = 0;
            let mut dir = 0.0_f64;
            let mut anchor = smooth.first().copied().unwrap_or(0.0);
            for &x in &smooth {
                let d = x - anchor;
                if d.abs() > 0.1 * (hi - lo) {
                    if dir != 0.0 && d.signum() != dir {
                        reversals += 1;
                    }
                    dir = d.signum();
                    anchor = x;
                } else if dir != 0.0 && d.signum() == dir {
                    anchor = x;
                }
            }
            if reversals >= 2 {
                Kind::WorkLoop
            } else {
                Kind::Ramp
            }
        }
    }
}

/// Read a recording for characterization or prediction: time, length (mm), force (converted
/// to N) and the stimulus times, with the options of `import` (`map`).
pub fn read(path: &Path, map: &ColumnMap) -> Result<MuscleRecording> {
    let rec = myolab_io::open::read_recording(path, map)?;
    let (finfo, force) = rec
        .channel(Role::Force)
        .ok_or_else(|| Error::input(path, "the recording has no force channel"))?;
    let to_n = crate::recording::newtons_per(&finfo.unit).ok_or_else(|| {
        Error::input(
            path,
            format!("force in `{}` cannot be converted to N", finfo.unit),
        )
    })?;
    let (linfo, length) = rec
        .channel(Role::Length)
        .ok_or_else(|| Error::input(path, "the recording has no length channel"))?;
    let to_mm = match linfo.unit.as_str() {
        "mm" => 1.0,
        "m" => 1e3,
        "um" | "µm" => 1e-3,
        "Lo" | "L0" => {
            return Err(Error::input(
                path,
                "length in units of L0: give the length in mm (the model's geometry is in mm)",
            ))
        }
        u => {
            return Err(Error::input(
                path,
                format!("length in `{u}` cannot be converted to mm"),
            ))
        }
    };
    if rec.time_s.len() < 10 {
        return Err(Error::input(
            path,
            format!(
                "{} samples: too few to characterize or predict",
                rec.time_s.len()
            ),
        ));
    }
    let t0 = rec.time_s[0];
    let t_end = rec.time_s[rec.time_s.len() - 1];
    let stimuli: Vec<f64> = rec.stimulus_times_s.clone();
    if let Some(&t) = stimuli.iter().find(|&&t| t < t0 || t > t_end) {
        return Err(Error::input(
            path,
            format!("stimulus at {t} s lies outside the recording ({t0} to {t_end} s)"),
        ));
    }
    let force_n: Vec<f64> = force.iter().map(|f| f * to_n).collect();
    let length_mm: Vec<f64> = length.iter().map(|l| l * to_mm).collect();
    let rest_end = stimuli.first().copied().unwrap_or(t0 + 0.1 * (t_end - t0));
    let rest: Vec<f64> = rec
        .time_s
        .iter()
        .zip(&force_n)
        .filter(|(t, _)| **t < rest_end)
        .map(|(_, f)| *f)
        .collect();
    if rest.is_empty() {
        return Err(Error::input(
            path,
            format!("the first stimulus ({rest_end} s) comes at the first sample: the recording has no rest before it, so its baseline is unknown"),
        ));
    }
    let kind = classify(&length_mm, stimuli.len());
    Ok(MuscleRecording {
        path: path.to_path_buf(),
        baseline_n: rest.iter().sum::<f64>() / rest.len() as f64,
        rest_samples: rest.len(),
        kind,
        warnings: rec.header.warnings.clone(),
        time_s: rec.time_s,
        length_mm,
        force_n,
        stimuli_s: stimuli,
    })
}

/// A characterized muscle: the two-element model, the length offset (mm: muscle-tendon
/// length = offset + recorded length) and the activation from stimuli.
#[derive(Debug, Clone)]
pub struct Muscle {
    pub model: TwoElement,
    pub length_offset_mm: f64,
    pub activation: StimulusActivation,
}

/// The `[activation]` table of a muscle file (and of a plan): the kind and its values, and
/// optionally a slow component (`slow_fraction` with `tau_slow_s`, both or neither).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ActivationFile {
    FirstOrder {
        tau_act_s: f64,
        tau_deact_s: f64,
        pulse_width_s: f64,
        emd_s: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        slow_fraction: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tau_slow_s: Option<f64>,
    },
    LowPass {
        tau_s: f64,
        pulse_width_s: f64,
        emd_s: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        slow_fraction: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        tau_slow_s: Option<f64>,
    },
}

impl From<&StimulusActivation> for ActivationFile {
    fn from(a: &StimulusActivation) -> Self {
        let (slow_fraction, tau_slow_s) = match a.slow() {
            Some(s) => (Some(s.fraction), Some(s.tau_s)),
            None => (None, None),
        };
        match a.dynamics() {
            StimulusDynamics::FirstOrder {
                tau_act_s,
                tau_deact_s,
            } => ActivationFile::FirstOrder {
                tau_act_s,
                tau_deact_s,
                pulse_width_s: a.pulse_width_s(),
                emd_s: a.emd_s(),
                slow_fraction,
                tau_slow_s,
            },
            StimulusDynamics::LowPass { tau_s } => ActivationFile::LowPass {
                tau_s,
                pulse_width_s: a.pulse_width_s(),
                emd_s: a.emd_s(),
                slow_fraction,
                tau_slow_s,
            },
        }
    }
}

impl ActivationFile {
    /// `first_order` or `low_pass`, as in the `kind` key.
    pub fn kind(&self) -> &'static str {
        match self {
            ActivationFile::FirstOrder { .. } => "first_order",
            ActivationFile::LowPass { .. } => "low_pass",
        }
    }

    pub fn build(&self) -> std::result::Result<StimulusActivation, myolab_core::ParamError> {
        let (a, slow) = match *self {
            ActivationFile::FirstOrder {
                tau_act_s,
                tau_deact_s,
                pulse_width_s,
                emd_s,
                slow_fraction,
                tau_slow_s,
            } => (
                StimulusActivation::new(
                    StimulusDynamics::FirstOrder {
                        tau_act_s,
                        tau_deact_s,
                    },
                    emd_s,
                    pulse_width_s,
                )?,
                (slow_fraction, tau_slow_s),
            ),
            ActivationFile::LowPass {
                tau_s,
                pulse_width_s,
                emd_s,
                slow_fraction,
                tau_slow_s,
            } => (
                StimulusActivation::new(StimulusDynamics::LowPass { tau_s }, emd_s, pulse_width_s)?,
                (slow_fraction, tau_slow_s),
            ),
        };
        match slow {
            (None, None) => Ok(a),
            (Some(f), Some(tau)) => a.with_slow(f, tau),
            (Some(f), None) => Err(myolab_core::ParamError::new(
                "tau_slow_s",
                f,
                "a slow component needs both slow_fraction and tau_slow_s",
            )),
            (None, Some(tau)) => Err(myolab_core::ParamError::new(
                "slow_fraction",
                tau,
                "a slow component needs both slow_fraction and tau_slow_s",
            )),
        }
    }
}

/// Read a muscle file (written by `myolab characterize`; a `myolab fit` file with an
/// `[activation]` table is one too).
pub fn load_muscle(path: &Path) -> Result<Muscle> {
    let (f, model) = crate::validate::load_model_file(path)?;
    let bad = |problem: String| Error::Fitted {
        path: path.to_path_buf(),
        problem,
    };
    if f.model.kind != "two_element" {
        // refused, not ignored: predicting without the element would be another model
        return Err(bad(format!(
            "a {} model: `predict` takes two_element muscles (validate a plan with `--model` instead)",
            f.model.kind
        )));
    }
    let activation = f
        .activation
        .ok_or_else(|| {
            bad("no [activation] table: a muscle file says how its stimulus becomes activation (`myolab characterize` writes one)".into())
        })?
        .build()
        .map_err(|e| bad(format!("[activation] {e}")))?;
    Ok(Muscle {
        model,
        length_offset_mm: f.length_offset_mm,
        activation,
    })
}

/// The text of a muscle file: the model, the offset, the activation, and the report tables
/// (`fit`, `characterize`) as given.
pub fn muscle_toml(
    m: &Muscle,
    header: &str,
    fit: Option<toml::Value>,
    characterize: Option<toml::Value>,
) -> String {
    let file = FittedFile {
        model: FittedModel::new(*m.model.params(), None),
        length_offset_mm: m.length_offset_mm,
        activation: Some(ActivationFile::from(&m.activation)),
        fit,
        characterize,
    };
    let mut s = String::new();
    for line in header.lines() {
        s.push_str("# ");
        s.push_str(line);
        s.push('\n');
    }
    s.push_str(&toml::to_string(&file).expect("a muscle file serialises"));
    s
}

/// One recording predicted.
#[derive(Debug, Clone, Serialize)]
pub struct Predicted {
    pub file: String,
    pub kind: Kind,
    pub samples: usize,
    pub stimuli: usize,
    /// Eq. 2 of Perreault et al. on force above rest (%).
    pub percent_rms: f64,
    /// RMSE over the recorded range of force above rest (%).
    pub nrmsd: f64,
    /// N.
    pub rmse: f64,
    pub baseline_n: f64,
    /// Per sample: time (s), recorded length (mm), force above rest recorded and predicted
    /// (N), activation.
    #[serde(skip)]
    pub time_s: Vec<f64>,
    #[serde(skip)]
    pub length_mm: Vec<f64>,
    #[serde(skip)]
    pub measured_n: Vec<f64>,
    #[serde(skip)]
    pub predicted_n: Vec<f64>,
    #[serde(skip)]
    pub activation: Vec<f64>,
}

/// The object `predict --json` prints and writes as `predictions.json`.
pub fn predictions_json(muscle_file: &Path, results: &[Predicted]) -> serde_json::Value {
    serde_json::json!({
        "muscle": muscle_file.display().to_string(),
        "force": "above_rest",
        "recordings": results,
    })
}

/// Read every recording (each reader's warnings stay in its [`MuscleRecording::warnings`]).
pub fn read_all(paths: &[PathBuf], map: &ColumnMap) -> Result<Vec<MuscleRecording>> {
    paths.iter().map(|p| read(p, map)).collect()
}

/// Drive the muscle with the recording's own length and stimulus, and score the force.
pub fn predict(m: &Muscle, r: &MuscleRecording) -> Result<Predicted> {
    let w = r.window();
    let pred = simulate_trace(&m.model, m.length_offset_mm, Some(&m.activation), &w)
        .map_err(|e| Error::input(&r.path, format!("prediction: {e}")))?;
    let t0 = r.time_s[0];
    let rel: Vec<f64> = r.stimuli_s.iter().map(|t| t - t0).collect();
    let act = m.activation.signal(&rel)?;
    let activation = r.time_s.iter().map(|t| act.value(t - t0)).collect();
    let s = metrics::score(&w.forces_n, &pred)
        .map_err(|e| Error::input(&r.path, format!("score: {e}")))?;
    Ok(Predicted {
        file: r.path.display().to_string(),
        kind: r.kind,
        samples: r.time_s.len(),
        stimuli: r.stimuli_s.len(),
        percent_rms: s.percent_rms,
        nrmsd: s.nrmsd_percent,
        rmse: s.rmse,
        baseline_n: r.baseline_n,
        time_s: r.time_s.clone(),
        length_mm: r.length_mm.clone(),
        measured_n: w.forces_n,
        predicted_n: pred,
        activation,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recordings_are_classified_by_their_signals() {
        let t: Vec<f64> = (0..3000).map(|k| k as f64 * 1e-4).collect();
        let still: Vec<f64> = t.iter().map(|x| 1e-4 * (x * 1e4).sin()).collect();
        let sine: Vec<f64> = t
            .iter()
            .map(|x| 0.5 * (2.0 * std::f64::consts::PI * 20.0 * x).sin())
            .collect();
        let ramp: Vec<f64> = t.iter().map(|x| 3.0 * x).collect();
        assert_eq!(classify(&still, 0), Kind::Passive);
        assert_eq!(classify(&still, 1), Kind::Twitch);
        assert_eq!(classify(&still, 20), Kind::Tetanus);
        assert_eq!(classify(&sine, 20), Kind::WorkLoop);
        assert_eq!(classify(&ramp, 20), Kind::Ramp);
        // out and back (one reversal) is a stretch and release, not a loop
        let half: Vec<f64> = t
            .iter()
            .map(|x| (std::f64::consts::PI * x / 0.3).sin())
            .collect();
        assert_eq!(classify(&half, 5), Kind::Ramp);
    }

    #[test]
    fn median_and_noise() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), 2.5);
        // white noise of SD 0.01: the estimate is within 10 %
        let mut x = 1u64;
        let mut next = || {
            // xorshift, then Box-Muller
            let mut u = || {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 11) as f64 / (1u64 << 53) as f64
            };
            let (a, b) = (u().max(1e-300), u());
            (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
        };
        let l: Vec<f64> = (0..20000).map(|_| 0.01 * next()).collect();
        let s = length_noise_mm(&l);
        assert!((s / 0.01 - 1.0).abs() < 0.1, "{s}");
    }
}
