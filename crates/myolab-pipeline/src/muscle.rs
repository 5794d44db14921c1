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
use myolab_core::model::history::History;
use myolab_core::model::{FourElementMassless, TwoElement};
use myolab_fit::hill::{TraceActivation, TraceBoundary, TraceIntegrator, TraceWindow};
use myolab_fit::trace::{simulate_lever_window, simulate_window, TraceModel};
use myolab_io::csv_source::ColumnMap;
use myolab_io::recording::Role;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// RK4 step (s) for characterization and prediction: 0.1 ms keeps the cat-soleus model's
/// stiff series spring stable and its force error below 1e-4 of F_max on the papers'
/// perturbations (BENCHMARKS.md, the accurate settings).
pub const STEP_S: f64 = 1e-4;

/// The default integration of characterize and predict: RK4 at [`STEP_S`].
pub const DEFAULT_INTEGRATOR: TraceIntegrator = TraceIntegrator::Rk4 { step_s: STEP_S };

/// SDIRK2's step (s) for `--integrator sdirk2`: 1 ms, within 0.01 N of RK4 at 0.1 ms on
/// slow (3 mm/s) stretches; not for fast movements ([`TraceIntegrator::Sdirk2`]).
pub const SDIRK2_STEP_S: f64 = 1e-3;

/// The integrations characterize offers by name: `rk4` ([`DEFAULT_INTEGRATOR`]) and
/// `sdirk2` (SDIRK2 at [`SDIRK2_STEP_S`]).
pub fn integrator_named(name: &str) -> Option<TraceIntegrator> {
    match name {
        "rk4" => Some(DEFAULT_INTEGRATOR),
        "sdirk2" => Some(TraceIntegrator::Sdirk2 {
            step_s: SDIRK2_STEP_S,
        }),
        _ => None,
    }
}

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
    /// Stimuli during a movement in one direction (a ramp, a stretch, a step-ramp).
    Ramp,
    /// A quick release (or quick stretch) under stimulation: a length step, most of its
    /// change made within 10 ms, to a length then held.
    QuickRelease,
    /// An afterloaded isotonic contraction on a servo lever (Blümel et al. 2012, section
    /// 2.4): held at its set length until its force reaches the lever's threshold, the muscle
    /// shortens at that force and is returned to the set length as it relaxes
    /// ([`IsotonicLever`]).
    Isotonic,
}

impl Kind {
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Passive => "passive",
            Kind::Twitch => "twitch",
            Kind::Tetanus => "tetanus",
            Kind::WorkLoop => "work_loop",
            Kind::Ramp => "ramp",
            Kind::QuickRelease => "quick_release",
            Kind::Isotonic => "isotonic",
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
    /// The end of each stimulus pulse (s), one per stimulus, where the file records it (a
    /// stimulus channel); empty where it does not (a protocol, a description's train).
    pub stimulus_ends_s: Vec<f64>,
    /// Resting force (N): the mean over the `rest_samples` before the first stimulus (the
    /// recording's first tenth without stimuli).
    pub baseline_n: f64,
    pub rest_samples: usize,
    pub kind: Kind,
    /// The lever of an isotonic recording ([`Kind::Isotonic`]).
    pub lever: Option<IsotonicLever>,
    /// The readers' warnings.
    pub warnings: Vec<String>,
}

/// The servo lever an isotonic recording was made on, as read from the recording
/// ([`detect_isotonic`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsotonicLever {
    /// The length it holds the muscle at (mm, on the recording's scale): the mean length at
    /// rest, an estimate whose error the fit carries into its standard errors.
    pub set_length_mm: f64,
    /// The force it yields at (N above rest): the median force above rest while the muscle
    /// is away from the set length. Above rest, as characterize compares every force: the
    /// model's lever yields at this much above the model's own force at rest at the set
    /// length (`threshold_above_rest`, [`myolab_fit::hill::TraceBoundary`]), whatever
    /// preload the recording's baseline holds.
    pub threshold_n: f64,
    /// The weight of its length residuals: the force noise over the length noise (N/mm),
    /// so that a millimetre of length counts as its noise does against the force's.
    pub weight_n_per_mm: f64,
}

/// The width given to a lone stimulus pulse where the file does not record the pulses' ends
/// (a protocol's stimuli, a description's train), for the pulse trains (s); pulses with
/// neighbours are given half the median interval between them.
pub const ASSUMED_PULSE_WIDTH_S: f64 = 1e-3;

impl MuscleRecording {
    /// The stimulus pulses as `(start, end)` (s): the recorded ends; where the file records
    /// none, each pulse half the median interval between successive pulses wide (so that a
    /// regular train stays one train, as a stimulator's pulses of about half the period make
    /// it on a recorded channel), a lone pulse [`ASSUMED_PULSE_WIDTH_S`].
    pub fn pulses(&self) -> Vec<(f64, f64)> {
        if self.stimulus_ends_s.len() == self.stimuli_s.len() {
            return self
                .stimuli_s
                .iter()
                .copied()
                .zip(self.stimulus_ends_s.iter().copied())
                .collect();
        }
        let intervals: Vec<f64> = self.stimuli_s.windows(2).map(|w| w[1] - w[0]).collect();
        let width = if intervals.is_empty() {
            ASSUMED_PULSE_WIDTH_S
        } else {
            0.5 * median(intervals)
        };
        self.stimuli_s.iter().map(|&t| (t, t + width)).collect()
    }

    /// The pulse trains, each from its first pulse's start to its last pulse's end, as
    /// Reuvers & Kistemaker group them ([`myolab_core::model::van_soest_hatze::pulse_trains`]).
    pub fn trains(&self) -> Vec<(f64, f64)> {
        myolab_core::model::van_soest_hatze::pulse_trains(&self.pulses())
    }

    /// Force above rest (N).
    pub fn developed_n(&self) -> Vec<f64> {
        self.force_n.iter().map(|f| f - self.baseline_n).collect()
    }

    /// The recording as a trace window driven by its stimuli: force above rest compared,
    /// or, on an isotonic lever, the length (weighted by [`IsotonicLever::weight_n_per_mm`];
    /// the rest samples' count then says how many the set length is the mean of).
    pub fn window(&self, integrator: TraceIntegrator) -> TraceWindow {
        let (boundary, weight) = match self.lever {
            None => (TraceBoundary::Length, 1.0),
            Some(l) => (
                TraceBoundary::Isotonic {
                    set_length_mm: l.set_length_mm,
                    threshold_n: l.threshold_n,
                    threshold_above_rest: true,
                },
                l.weight_n_per_mm,
            ),
        };
        TraceWindow {
            name: self.path.display().to_string(),
            activation: TraceActivation::Stimuli(self.stimuli_s.clone()),
            times_s: self.time_s.clone(),
            lengths_mm: self.length_mm.clone(),
            forces_n: self.developed_n(),
            weight,
            integrator,
            rest_samples: self.rest_samples,
            boundary,
        }
    }

    /// Resting length (mm): the mean length over the `rest_samples`, where the baseline force
    /// is measured too.
    pub fn rest_length_mm(&self) -> f64 {
        let rest = &self.length_mm[..self.rest_samples.clamp(1, self.length_mm.len())];
        rest.iter().sum::<f64>() / rest.len() as f64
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
pub(crate) fn length_noise_mm(l: &[f64]) -> f64 {
    sample_noise(l)
}

/// A signal's sample noise: the median absolute successive difference, scaled to a standard
/// deviation for white noise.
pub(crate) fn sample_noise(x: &[f64]) -> f64 {
    myolab_core::metrics::sample_noise(x)
}

/// The floors of the noise estimates behind an isotonic window's weight: 0.1 µm (below a
/// lever's resolution) and 1 µN, so that a noiseless channel gives a finite weight.
const LENGTH_NOISE_FLOOR_MM: f64 = 1e-4;
const FORCE_NOISE_FLOOR_N: f64 = 1e-6;

/// The afterloaded isotonic lever a stimulated recording with movement was made on, if it
/// was (noises measured over the rest samples, or the whole recording when there are fewer
/// than 10): away from its resting (set) length the force stays at one level, which it never
/// exceeds, and the muscle is away from that length on the shortening side. In numbers,
/// with `a` the samples farther from the set length than a tenth of the largest excursion
/// and five times the length noise (at least 20 samples and 2 % of the recording), and
/// `F` their median force above rest (more than 20 times the force noise): 90 % of `a`
/// within `tol = max(0.05·F, 4·force noise)` of `F`, the force (a 5-sample moving mean) never
/// above `F + tol`, and the median excursion of `a` a shortening. A length-controlled ramp
/// under stimulation fails the first two (its force falls as it shortens and stood higher
/// before); a ramp so slow that its force stays within 5 % would pass, and be fitted
/// against a lever it was not on.
pub fn detect_isotonic(
    length_mm: &[f64],
    developed_n: &[f64],
    rest_samples: usize,
) -> Option<IsotonicLever> {
    let n = length_mm.len();
    let rest_n = rest_samples.clamp(1, n);
    let rest = &length_mm[..rest_n];
    let set = rest.iter().sum::<f64>() / rest.len() as f64;
    // the noises at rest, where the lever holds the length and no force is developed: over
    // the movement, successive differences measure the speed as well (at 2 kHz a fibre
    // shortening at 90 mm/s moves 0.045 mm a sample, nine times a typical noise)
    let at_rest = |x: &[f64]| sample_noise(&x[..if rest_n >= 10 { rest_n } else { n }]);
    let (noise_l, noise_f) = (at_rest(length_mm), at_rest(developed_n));
    let excursion = length_mm
        .iter()
        .map(|l| (l - set).abs())
        .fold(0.0, f64::max);
    let away_from = (0.1 * excursion).max(5.0 * noise_l);
    let away: Vec<usize> = (0..n)
        .filter(|&k| (length_mm[k] - set).abs() > away_from)
        .collect();
    if away.len() < 20 || (away.len() as f64) < 0.02 * n as f64 {
        return None;
    }
    let plateau = median(away.iter().map(|&k| developed_n[k]).collect());
    // (written so that a NaN force refuses too)
    if !(plateau > 20.0 * noise_f) {
        return None;
    }
    let tol = (0.05 * plateau).max(4.0 * noise_f);
    let near = away
        .iter()
        .filter(|&&k| (developed_n[k] - plateau).abs() <= tol)
        .count();
    let highest = developed_n
        .windows(5.min(n))
        .map(|w| w.iter().sum::<f64>() / w.len() as f64)
        .fold(f64::NEG_INFINITY, f64::max);
    let shortening = median(away.iter().map(|&k| length_mm[k] - set).collect()) < 0.0;
    (near as f64 >= 0.9 * away.len() as f64 && highest <= plateau + tol && shortening).then(|| {
        IsotonicLever {
            set_length_mm: set,
            threshold_n: plateau,
            weight_n_per_mm: noise_f.max(FORCE_NOISE_FLOOR_N) / noise_l.max(LENGTH_NOISE_FLOOR_MM),
        }
    })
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
            if reversals(length_mm, (length_mm.len() / 20).max(1), 0.1 * (hi - lo)) >= 2 {
                Kind::WorkLoop
            } else {
                Kind::Ramp
            }
        }
    }
}

/// Reversals of direction of `x` averaged over blocks of `block` samples: sign changes of
/// the movement between block means, each movement counted once it exceeds `threshold`.
fn reversals(x: &[f64], block: usize, threshold: f64) -> usize {
    let n = x.len();
    let k = block.max(1);
    let smooth: Vec<f64> = (0..n.saturating_sub(k))
        .step_by(k)
        .map(|i| x[i..i + k].iter().sum::<f64>() / k as f64)
        .collect();
    let mut count = 0;
    let mut dir = 0.0_f64;
    let mut anchor = smooth.first().copied().unwrap_or(0.0);
    for &v in &smooth {
        let d = v - anchor;
        if d.abs() > threshold {
            if dir != 0.0 && d.signum() != dir {
                count += 1;
            }
            dir = d.signum();
            anchor = v;
        } else if dir != 0.0 && d.signum() == dir {
            anchor = v;
        }
    }
    count
}

/// A 5-sample running median: single-sample glitches of a length channel (a lever's
/// velocity spikes of a few m/s) do not survive it; a movement sampled finely does.
pub(crate) fn median5(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(2), (k + 3).min(n));
            median(x[a..b].to_vec())
        })
        .collect()
}

/// The coefficient of determination of the least-squares fit of `y` by the columns `xs`
/// (and a constant).
fn r_squared(y: &[f64], xs: &[&[f64]]) -> f64 {
    let n = y.len();
    let m = xs.len() + 1;
    let col = |j: usize, k: usize| if j < xs.len() { xs[j][k] } else { 1.0 };
    // normal equations, solved by Gaussian elimination with partial pivoting
    let mut a = vec![vec![0.0; m + 1]; m];
    for k in 0..n {
        for i in 0..m {
            for j in 0..m {
                a[i][j] += col(i, k) * col(j, k);
            }
            a[i][m] += col(i, k) * y[k];
        }
    }
    for c in 0..m {
        let p = (c..m)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .expect("rows");
        a.swap(c, p);
        if a[c][c].abs() < 1e-300 {
            return 0.0;
        }
        for r in 0..m {
            if r != c {
                let f = a[r][c] / a[c][c];
                for j in c..=m {
                    a[r][j] -= f * a[c][j];
                }
            }
        }
    }
    let beta: Vec<f64> = (0..m).map(|i| a[i][m] / a[i][i]).collect();
    let mean = y.iter().sum::<f64>() / n as f64;
    let (mut ss_res, mut ss_tot) = (0.0, 0.0);
    for k in 0..n {
        let fit: f64 = (0..m).map(|j| beta[j] * col(j, k)).sum();
        ss_res += (y[k] - fit).powi(2);
        ss_tot += (y[k] - mean).powi(2);
    }
    if ss_tot > 0.0 {
        1.0 - ss_res / ss_tot
    } else {
        1.0
    }
}

/// What a recording is, judged as a real lever records it (issue 31): the "fixed" length of
/// an isometric trial moves by the compliance of thread and servo, a few tenths of a
/// millimetre, as its force rises and falls. On the length with single-sample glitches
/// removed ([`median5`]), with `net` the change from the resting length (the median over
/// the rest before the first stimulus) to the final one (the median over the last tenth)
/// and `tol = max(0.02 mm, 20 × the length noise at rest)`:
/// - **isometric** (twitch, tetanus) when the length comes back (`net ≤ tol`) and its
///   movement is the servo's transient: explained by the force and its rate (R² ≥ 0.8 of a
///   linear fit), or farther than half its largest excursion for less than 25 ms in all;
/// - **work loop** when the length, averaged over 50 ms (or 5 % of the recording, if longer),
///   reverses its direction twice or more by a quarter of its range or more;
/// - **quick release** when, otherwise, the length moves to a new length (`net > tol`) and
///   half or more of that change is made within 10 ms;
/// - otherwise as [`classify`] says (work loop, ramp, passive, or isometric when still).
///
/// On Reuvers et al.'s rat recordings the isometric trials give R² 0.93-0.98 or dwell
/// 0-13 ms, their quick releases move 0.87-2.1 times their net change within 10 ms and
/// their step-ramps 0.20-0.24 times: every one of the 88 is recognised as recorded
/// (`tests/reuvers.rs`).
pub fn recognise(
    time_s: &[f64],
    length_mm: &[f64],
    force_n: &[f64],
    stimuli: usize,
    rest_samples: usize,
) -> Kind {
    let basic = classify(length_mm, stimuli);
    let n = length_mm.len();
    if stimuli == 0 || basic.is_isometric() || n < 20 {
        return basic;
    }
    let l = median5(length_mm);
    let rest_n = rest_samples.clamp(1, n);
    let rest = median(l[..rest_n].to_vec());
    let noise = length_noise_mm(&length_mm[..if rest_n >= 10 { rest_n } else { n }]);
    let tail = median(l[n - (n / 10).max(1)..].to_vec());
    let net = tail - rest;
    let tol = (20.0 * noise).max(0.02);
    let isometric = if stimuli == 1 {
        Kind::Twitch
    } else {
        Kind::Tetanus
    };
    if net.abs() <= tol {
        let d: Vec<f64> = l.iter().map(|x| x - rest).collect();
        let excursion = d.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let dwell_s: f64 = (1..n)
            .filter(|&k| d[k].abs() > 0.5 * excursion)
            .map(|k| time_s[k] - time_s[k - 1])
            .sum();
        let f = median5(force_n);
        let rate: Vec<f64> = (0..n)
            .map(|k| {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                (f[b] - f[a]) / (time_s[b] - time_s[a])
            })
            .collect();
        if dwell_s < 0.025 || r_squared(&d, &[&f, &rate]) >= 0.8 {
            return isometric;
        }
        return basic;
    }
    // cycles: two or more reversals of a quarter of the range or more, on the length averaged
    // over 50 ms (or 5 % of the recording), where a servo's transients, 10-20 ms long, are
    // averaged away
    let (lo, hi) = min_max(&l);
    let dt = (time_s[n - 1] - time_s[0]) / (n - 1) as f64;
    let block = ((0.05 / dt).round() as usize).max(n / 20);
    if reversals(&l, block, 0.25 * (hi - lo)) >= 2 {
        return Kind::WorkLoop;
    }
    // the largest change within 10 ms against the net change
    let mut largest = 0.0_f64;
    let mut j = 0;
    for k in 0..n {
        while time_s[k] - time_s[j] > 0.01 {
            j += 1;
        }
        largest = largest.max((l[k] - l[j]).abs());
    }
    if largest >= 0.5 * net.abs() {
        return Kind::QuickRelease;
    }
    basic
}

/// A recording described by a TOML file (a `*.toml` among the recordings of `characterize`
/// and `predict`): the data file, its column selection (the fields of `--columns MAP.toml`),
/// and, for a recording whose file has no stimulus channel, the stimulus train of its
/// protocol. One description per recording, so that recordings of one multi-trial CSV (the
/// Herzog & Leonard files) can be given together, each with its own trial and stimulus.
/// The selection fields repeat [`ColumnMap`]'s rather than flatten it, because serde's
/// `flatten` disables `deny_unknown_fields`, and a misspelt key must be refused.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Described {
    /// Relative to the description's folder.
    file: PathBuf,
    #[serde(default)]
    trial: Option<String>,
    #[serde(default)]
    columns: std::collections::BTreeMap<String, String>,
    #[serde(default)]
    units: std::collections::BTreeMap<String, String>,
    #[serde(default)]
    gear_ratio: Option<f64>,
    #[serde(default)]
    invert_position: bool,
    #[serde(default)]
    stimulus: Option<StimulusTrain>,
    /// What the recording is, where the recognition from its signals should not decide
    /// (`isometric`, `passive`, `twitch`, `tetanus`, `work_loop`, `ramp`, `quick_release`,
    /// `isotonic`; `isometric` is a twitch or a tetanus by its stimuli).
    #[serde(default)]
    kind: Option<String>,
}

/// `[stimulus]` of a recording description: stimuli at `start_s + k/rate_hz` for every
/// `k ≥ 0` before `stop_s` (s, on the recording's time base;
/// [`myolab_core::signal::SpikeTrain::constant_rate`], which checks the values and the count).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StimulusTrain {
    start_s: f64,
    stop_s: f64,
    rate_hz: f64,
}

/// Every file the recordings `paths` read: each path, and for a recording description the
/// data file it names (for the output guard: no command writes over what it reads). A
/// description that cannot be read is left to [`read`] to report.
pub fn input_files(paths: &[PathBuf]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for p in paths {
        out.push(p.clone());
        if is_description(p) {
            if let Ok((d, _)) = crate::text::load_toml::<Described>(p) {
                out.push(p.parent().unwrap_or(Path::new("")).join(d.file));
            }
        }
    }
    out
}

fn is_description(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
}

/// Read a recording for characterization or prediction: time, length (mm), force (converted
/// to N) and the stimulus times, with the options of `import` (`map`), or as a recording
/// description (`*.toml`, [`Described`]) says.
pub fn read(path: &Path, map: &ColumnMap) -> Result<MuscleRecording> {
    if !is_description(path) {
        return read_data(path, map, None);
    }
    if map.selects_columns() || map.gear_ratio.is_some() || map.invert_position {
        return Err(Error::input(
            path,
            "a recording description selects its own columns: give `trial`, `columns`, `units`, `gear_ratio` or `invert_position` in it, not on the command line",
        ));
    }
    let (d, text): (Described, String) = crate::text::load_toml(path)?;
    let data = path.parent().unwrap_or(Path::new("")).join(&d.file);
    let own = ColumnMap {
        trial: d.trial,
        columns: d.columns,
        units: d.units,
        gear_ratio: d.gear_ratio,
        invert_position: d.invert_position,
    };
    let stimuli = match &d.stimulus {
        None => None,
        Some(t) => Some(
            myolab_core::signal::SpikeTrain::constant_rate(t.rate_hz, t.start_s, t.stop_s)
                .map_err(|e| {
                    crate::text::locate(
                        path,
                        &text,
                        crate::ConfigError::param("stimulus", e).into(),
                    )
                })?
                .times_s()
                .to_vec(),
        ),
    };
    let mut r = read_data(&data, &own, stimuli)?;
    if let Some(k) = &d.kind {
        let kind = match k.as_str() {
            "isometric" if r.stimuli_s.len() == 1 => Kind::Twitch,
            "isometric" => Kind::Tetanus,
            other => serde_json::from_value(serde_json::Value::String(other.into())).map_err(|_| {
                crate::text::locate(
                    path,
                    &text,
                    crate::ConfigError::new(
                        "",
                        "kind",
                        format!("unknown kind `{other}` (isometric, passive, twitch, tetanus, work_loop, ramp, quick_release, isotonic)"),
                    )
                    .into(),
                )
            })?,
        };
        if kind == Kind::Isotonic && r.lever.is_none() {
            return Err(crate::text::locate(
                path,
                &text,
                crate::ConfigError::new(
                    "",
                    "kind",
                    "`isotonic`, but the recording shows no afterloaded lever (a force that holds one level away from the resting length): its set length and threshold cannot be read",
                )
                .into(),
            ));
        }
        if kind != Kind::Isotonic {
            r.lever = None;
        }
        if kind != r.kind {
            r.warnings.insert(
                0,
                format!(
                    "recognised as `{}`, taken as `{}` as the description says",
                    r.kind.as_str(),
                    kind.as_str()
                ),
            );
        }
        r.kind = kind;
    }
    r.path = path.to_path_buf();
    r.warnings
        .insert(0, format!("data from {}", data.display()));
    Ok(r)
}

/// [`read`] of a data file; `given_stimuli` replaces a stimulus channel the file lacks.
fn read_data(
    path: &Path,
    map: &ColumnMap,
    given_stimuli: Option<Vec<f64>>,
) -> Result<MuscleRecording> {
    let rec = myolab_io::open::read_recording(path, map)?;
    for role in [Role::Force, Role::Length] {
        let named: Vec<&str> = rec
            .header
            .channels
            .iter()
            .filter(|c| c.role == role)
            .map(|c| c.name.as_str())
            .collect();
        if named.len() > 1 {
            return Err(Error::input(
                path,
                format!(
                    "{} {} channels ({}): choose one with `--column {}=\"{}\"` (or `[columns]` in a column map or description); the others are then left out",
                    named.len(),
                    role.as_str(),
                    named.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", "),
                    role.as_str(),
                    named[0]
                ),
            ));
        }
    }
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
    let stimulus_ends_s = match given_stimuli {
        None => rec.stimulus_ends_s.clone(),
        Some(_) => Vec::new(),
    };
    let stimuli: Vec<f64> = match given_stimuli {
        None => rec.stimulus_times_s.clone(),
        Some(_) if !rec.stimulus_times_s.is_empty() => {
            // refused, not overridden: two sources of one stimulus would disagree silently
            return Err(Error::input(
                path,
                format!(
                    "the description gives a [stimulus] train, but the file has {} stimuli of its own",
                    rec.stimulus_times_s.len()
                ),
            ));
        }
        Some(given) => given,
    };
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
    let baseline_n = rest.iter().sum::<f64>() / rest.len() as f64;
    let mut kind = recognise(&rec.time_s, &length_mm, &force_n, stimuli.len(), rest.len());
    let lever = matches!(kind, Kind::Ramp | Kind::WorkLoop)
        .then(|| {
            let developed: Vec<f64> = force_n.iter().map(|f| f - baseline_n).collect();
            detect_isotonic(&length_mm, &developed, rest.len())
        })
        .flatten();
    if lever.is_some() {
        kind = Kind::Isotonic;
    }
    Ok(MuscleRecording {
        path: path.to_path_buf(),
        baseline_n,
        rest_samples: rest.len(),
        kind,
        lever,
        warnings: rec.header.warnings.clone(),
        time_s: rec.time_s,
        length_mm,
        force_n,
        stimuli_s: stimuli,
        stimulus_ends_s,
    })
}

/// The model of a characterized muscle: the two-element model, or the four-element model
/// in its massless limit (`--model four_element`; the D line's 0.2 mg relax in about a
/// microsecond and change no force a lever records).
// one per muscle, never in bulk: the variants' sizes do not matter
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Model {
    TwoElement(TwoElement),
    FourElement(FourElementMassless),
}

impl From<TwoElement> for Model {
    fn from(m: TwoElement) -> Self {
        Model::TwoElement(m)
    }
}

impl From<FourElementMassless> for Model {
    fn from(m: FourElementMassless) -> Self {
        Model::FourElement(m)
    }
}

impl Model {
    /// The kind, as in the muscle file's `[model] kind`.
    pub fn kind(&self) -> &'static str {
        match self {
            Model::TwoElement(_) => <TwoElement as TraceModel>::KIND,
            Model::FourElement(_) => <FourElementMassless as TraceModel>::KIND,
        }
    }

    /// The two-element model, if it is one.
    pub fn two_element(&self) -> Option<&TwoElement> {
        match self {
            Model::TwoElement(m) => Some(m),
            Model::FourElement(_) => None,
        }
    }

    /// The parameter called `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        match self {
            Model::TwoElement(m) => m.params().get(name),
            Model::FourElement(m) => TraceModel::params(m).get(name),
        }
    }

    /// The parameters, as the muscle file's `[model.parameters]` holds them.
    pub fn parameters_json(&self) -> serde_json::Value {
        match self {
            Model::TwoElement(m) => serde_json::to_value(m.params()),
            Model::FourElement(m) => serde_json::to_value(TraceModel::params(m)),
        }
        .expect("parameters serialise")
    }

    /// The maximal isometric force (N).
    pub fn fmax_n(&self) -> f64 {
        match self {
            Model::TwoElement(m) => m.params().f_max_n,
            Model::FourElement(m) => TraceModel::params(m).f_max_mn * 1e-3,
        }
    }

    /// Its name in figure legends.
    pub fn label(&self) -> &'static str {
        match self {
            Model::TwoElement(_) => "Hill model",
            Model::FourElement(_) => "four-element model",
        }
    }

    /// The `[model]` table of a model or muscle file: kind and parameters, and for the
    /// two-element model its history element's table (`history`; never the four-element
    /// model's, which has none).
    pub fn table(&self, history: Option<History>) -> toml::Value {
        match self {
            Model::TwoElement(two) => {
                toml::Value::try_from(FittedModel::new(*two.params(), history))
            }
            Model::FourElement(four) => {
                debug_assert!(
                    history.is_none(),
                    "the four-element model has no history element"
                );
                toml::Value::try_from(ModelTable {
                    kind: self.kind().to_string(),
                    parameters: *TraceModel::params(four),
                })
            }
        }
        .expect("a model table serialises")
    }

    /// The force (N) through window `w`.
    pub fn simulate(
        &self,
        offset_mm: f64,
        activation: &StimulusActivation,
        w: &TraceWindow,
    ) -> std::result::Result<Vec<f64>, String> {
        match self {
            Model::TwoElement(m) => simulate_window(m, offset_mm, activation, w),
            Model::FourElement(m) => simulate_window(m, offset_mm, activation, w),
        }
    }

    /// The length (mm, before the offset) and force (N) through window `w` on its isotonic
    /// lever.
    pub fn lever(
        &self,
        offset_mm: f64,
        activation: &StimulusActivation,
        w: &TraceWindow,
    ) -> std::result::Result<(Vec<f64>, Vec<f64>), String> {
        match self {
            Model::TwoElement(m) => simulate_lever_window(m, offset_mm, activation, w),
            Model::FourElement(m) => simulate_lever_window(m, offset_mm, activation, w),
        }
    }
}

/// A characterized muscle: the model, the length offset (mm: muscle-tendon length = offset +
/// recorded length) and the activation from stimuli.
#[derive(Debug, Clone)]
pub struct Muscle {
    pub model: Model,
    pub length_offset_mm: f64,
    pub activation: StimulusActivation,
    /// How its recordings are simulated, in the fit and in predictions (the muscle file's
    /// `[integration]`; RK4 at [`STEP_S`] when absent).
    pub integrator: TraceIntegrator,
}

/// The `[model]` table of a muscle file of a model without history elements (the
/// two-element model's is [`FittedModel`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelTable<P> {
    pub kind: String,
    pub parameters: P,
}

/// Just the kind of a muscle file's model, read first to choose how to read the rest.
#[derive(Deserialize)]
struct KindOnly {
    model: KindOnlyModel,
}

#[derive(Deserialize)]
struct KindOnlyModel {
    kind: String,
}

/// The `[model] kind` of the model or muscle file `path`.
pub fn model_kind(path: &Path) -> Result<String> {
    let (k, _): (KindOnly, _) = crate::text::load_toml(path)?;
    Ok(k.model.kind)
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
    let bad = |problem: String| Error::Fitted {
        path: path.to_path_buf(),
        problem,
    };
    let l = crate::validate::load_fitted(path)?;
    if let Some(h) = l.history {
        // refused, not ignored: predicting without the element would be another model
        return Err(bad(format!(
            "a {} model: `predict` takes two_element and {} muscles (validate a plan with `--model` instead)",
            h.kind(),
            <FourElementMassless as TraceModel>::KIND
        )));
    }
    let activation = l.activation.ok_or_else(|| {
        bad("no [activation] table: a muscle file says how its stimulus becomes activation (`myolab characterize` writes one)".into())
    })?;
    let integrator = l.integration.unwrap_or(DEFAULT_INTEGRATOR);
    if !(integrator.step_s().is_finite() && integrator.step_s() > 0.0) {
        return Err(bad(format!(
            "[integration] step_s = {}: must be finite and positive",
            integrator.step_s()
        )));
    }
    Ok(Muscle {
        model: l.model,
        length_offset_mm: l.length_offset_mm,
        activation,
        integrator,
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
    let f = FittedFile {
        model: m.model.table(None),
        length_offset_mm: m.length_offset_mm,
        activation: Some(ActivationFile::from(&m.activation)),
        integration: Some(m.integrator),
        fit,
        characterize,
        recordings: None,
    };
    let body = crate::text::compact_floats(&toml::to_string(&f).expect("a muscle file serialises"));
    let mut s = String::new();
    for line in header.lines() {
        s.push_str("# ");
        s.push_str(line);
        s.push('\n');
    }
    s.push_str(&body);
    s
}

/// One recording predicted.
#[derive(Debug, Clone, Serialize)]
pub struct Predicted {
    pub file: String,
    pub kind: Kind,
    pub samples: usize,
    pub stimuli: usize,
    /// What the scores compare: `force_n` (force above rest), or on an isotonic lever
    /// `shortening_mm` (the length from the set length).
    pub compared: &'static str,
    /// Eq. 2 of Perreault et al. on what is compared (%).
    pub percent_rms: f64,
    /// RMSE over the recorded range of what is compared (%).
    pub nrmsd: f64,
    /// In the unit of what is compared: N, or mm.
    pub rmse: f64,
    /// The force's RMSE (N, above rest), whatever is compared.
    pub rmse_force_n: f64,
    pub baseline_n: f64,
    /// Absolute force on a lab's scale: RMS difference in % of F_max over the accuracy
    /// paper's window, that window, the scale, and the net work ([`crate::score`]).
    #[serde(flatten)]
    pub lab: Option<crate::score::LabScore>,
    /// Per sample: time (s), recorded length (mm), force above rest recorded and predicted
    /// (N), activation; on an isotonic lever also the predicted length (mm).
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
    #[serde(skip)]
    pub predicted_length_mm: Option<Vec<f64>>,
    /// Absolute force (N), recorded and predicted: the recording's force as read, and the
    /// model's (a model of force above rest given the recording's baseline back).
    #[serde(skip)]
    pub measured_force_n: Vec<f64>,
    #[serde(skip)]
    pub predicted_force_n: Vec<f64>,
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

/// The reader options a muscle file keeps (`[recordings]`: the column map, units, trial,
/// gear ratio and inversion its recordings were read with), `None` where it keeps none.
pub fn stored_reader(path: &Path) -> Result<Option<ColumnMap>> {
    #[derive(Deserialize)]
    struct Only {
        #[serde(default)]
        recordings: Option<ColumnMap>,
    }
    let (o, _): (Only, _) = crate::text::load_toml(path)?;
    Ok(o.recordings.filter(|m| !m.is_default()))
}

/// `text`, a muscle file, with the reader options `map` appended as its `[recordings]`
/// table (nothing appended for a map that changes nothing).
pub fn with_reader(mut text: String, map: &ColumnMap) -> String {
    if map.is_default() {
        return text;
    }
    #[derive(Serialize)]
    struct Wrap<'a> {
        recordings: &'a ColumnMap,
    }
    if !text.ends_with('\n') {
        text.push('\n');
    }
    text.push_str("\n# how the recordings were read: `predict` reads its recordings so unless told otherwise\n");
    text.push_str(&toml::to_string(&Wrap { recordings: map }).expect("a column map serialises"));
    text
}

/// The reader options for predicting with the muscle file `path`: those given (`given`,
/// from the command line), else those the file keeps; and a note saying which were used
/// where they differ.
pub fn reader_for(path: &Path, given: ColumnMap) -> Result<(ColumnMap, Option<String>)> {
    let stored = stored_reader(path)?;
    Ok(match stored {
        None => (given, None),
        Some(s) if given.is_default() => {
            let note = format!(
                "reading the recordings as {} was characterized: {}",
                path.display(),
                toml::to_string(&s)
                    .unwrap_or_default()
                    .trim()
                    .replace('\n', ", ")
            );
            (s, Some(note))
        }
        Some(s) if s != given => {
            let note = format!(
                "{} was characterized from recordings read otherwise ({}); these are read as the command line says",
                path.display(),
                toml::to_string(&s).unwrap_or_default().trim().replace('\n', ", ")
            );
            (given, Some(note))
        }
        Some(_) => (given, None),
    })
}

/// A muscle file of any kind `predict` takes: one `characterize` writes (two-element or
/// four-element, with its activation from stimuli), or a lab's van Soest-Hatze model.
#[derive(Debug, Clone)]
// one per run, never in bulk: the variants' sizes do not matter
#[allow(clippy::large_enum_variant)]
pub enum AnyMuscle {
    Characterized(Muscle),
    VanSoestHatze(crate::van_soest_hatze::Muscle),
}

impl AnyMuscle {
    /// Read the muscle file `path`, by its `[model] kind`.
    pub fn load(path: &Path) -> Result<Self> {
        if model_kind(path)? == crate::van_soest_hatze::KIND {
            Ok(Self::VanSoestHatze(crate::van_soest_hatze::load(path)?))
        } else {
            Ok(Self::Characterized(load_muscle(path)?))
        }
    }

    /// The kind, as in the file's `[model] kind`.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Characterized(m) => m.model.kind(),
            Self::VanSoestHatze(_) => crate::van_soest_hatze::KIND,
        }
    }

    /// The model's maximal isometric force (N), the default scale of `rmse_percent_fmax`.
    pub fn fmax_n(&self) -> f64 {
        match self {
            Self::Characterized(m) => m.model.fmax_n(),
            Self::VanSoestHatze(m) => m.model.params().fmax,
        }
    }

    /// Its name in figure legends.
    pub fn label(&self) -> &'static str {
        match self {
            Self::Characterized(m) => m.model.label(),
            Self::VanSoestHatze(_) => "van Soest-Hatze model",
        }
    }
}

/// [`predict`] for any muscle file; `fmax_n` (N) is the scale of `rmse_percent_fmax`, the
/// model's own F_max when `None`.
pub fn predict_any(m: &AnyMuscle, r: &MuscleRecording, fmax_n: Option<f64>) -> Result<Predicted> {
    let scale = fmax_n.unwrap_or_else(|| m.fmax_n());
    match m {
        AnyMuscle::Characterized(m) => predict_scaled(m, r, scale),
        AnyMuscle::VanSoestHatze(v) => {
            let sim = crate::van_soest_hatze::simulate(v, r)?;
            // above rest as every prediction is scored: the model's own mean over the rest
            let n = r.rest_samples.clamp(1, sim.fsee_n.len());
            let f0 = sim.fsee_n[..n].iter().sum::<f64>() / n as f64;
            let above: Vec<f64> = sim.fsee_n.iter().map(|f| f - f0).collect();
            let activation = sim
                .gamma
                .iter()
                .zip(&sim.lcerel)
                .map(|(&g, &l)| v.model.active_state(g, l))
                .collect();
            finish(r, above, None, activation, sim.fsee_n, scale)
        }
    }
}

/// Drive the muscle with the recording's own length and stimulus, and score the force; on an
/// isotonic lever, drive it with the stimulus against the lever and score its shortening
/// from the set length. `rmse_percent_fmax` is of the model's F_max.
pub fn predict(m: &Muscle, r: &MuscleRecording) -> Result<Predicted> {
    predict_scaled(m, r, m.model.fmax_n())
}

fn predict_scaled(m: &Muscle, r: &MuscleRecording, fmax_n: f64) -> Result<Predicted> {
    let w = r.window(m.integrator);
    let failed = |e: String| Error::input(&r.path, format!("prediction: {e}"));
    let (pred, predicted_length_mm) = match r.lever {
        None => (
            m.model
                .simulate(m.length_offset_mm, &m.activation, &w)
                .map_err(failed)?,
            None,
        ),
        Some(_) => {
            let (l, mut f) = m
                .model
                .lever(m.length_offset_mm, &m.activation, &w)
                .map_err(failed)?;
            // the force above the model's own rest, as the recording's is shown
            let n = r.rest_samples.clamp(1, f.len());
            let f0 = f[..n].iter().sum::<f64>() / n as f64;
            f.iter_mut().for_each(|v| *v -= f0);
            (f, Some(l))
        }
    };
    let t0 = r.time_s[0];
    let rel: Vec<f64> = r.stimuli_s.iter().map(|t| t - t0).collect();
    let act = m.activation.signal(&rel)?;
    let activation = r.time_s.iter().map(|t| act.value(t - t0)).collect();
    let absolute = pred.iter().map(|f| f + r.baseline_n).collect();
    finish(r, pred, predicted_length_mm, activation, absolute, fmax_n)
}

/// Score a prediction (force above rest `pred`, absolute `absolute`, on an isotonic lever
/// the predicted length) against the recording.
fn finish(
    r: &MuscleRecording,
    pred: Vec<f64>,
    predicted_length_mm: Option<Vec<f64>>,
    activation: Vec<f64>,
    absolute: Vec<f64>,
    fmax_n: f64,
) -> Result<Predicted> {
    let bad_score = |e: String| Error::input(&r.path, format!("score: {e}"));
    let measured = r.developed_n();
    let force = metrics::score(&measured, &pred).map_err(|e| bad_score(e.to_string()))?;
    let (s, compared) = match (&predicted_length_mm, r.lever) {
        (Some(l), Some(lever)) => {
            let from_set =
                |v: &[f64]| -> Vec<f64> { v.iter().map(|x| x - lever.set_length_mm).collect() };
            (
                metrics::score(&from_set(&r.length_mm), &from_set(l))
                    .map_err(|e| bad_score(e.to_string()))?,
                "shortening_mm",
            )
        }
        _ => (force, "force_n"),
    };
    let lab = crate::score::lab_score(
        &r.time_s,
        &r.length_mm,
        &r.force_n,
        &absolute,
        r.kind,
        &r.trains(),
        fmax_n,
    );
    Ok(Predicted {
        file: r.path.display().to_string(),
        kind: r.kind,
        samples: r.time_s.len(),
        stimuli: r.stimuli_s.len(),
        compared,
        percent_rms: s.percent_rms,
        nrmsd: s.nrmsd_percent,
        rmse: s.rmse,
        rmse_force_n: force.rmse,
        baseline_n: r.baseline_n,
        lab,
        time_s: r.time_s.clone(),
        length_mm: r.length_mm.clone(),
        measured_n: measured,
        predicted_n: pred,
        activation,
        predicted_length_mm,
        measured_force_n: r.force_n.clone(),
        predicted_force_n: absolute,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn pulses_without_recorded_ends_keep_a_regular_train_one_train() {
        let rec = |stimuli: Vec<f64>| MuscleRecording {
            path: "d.toml".into(),
            time_s: vec![0.0, 1.0],
            length_mm: vec![0.0; 2],
            force_n: vec![0.0; 2],
            stimuli_s: stimuli,
            stimulus_ends_s: vec![],
            baseline_n: 0.0,
            rest_samples: 1,
            kind: Kind::Tetanus,
            lever: None,
            warnings: vec![],
        };
        // a description's 100 Hz train, then another after a pause
        let mut t: Vec<f64> = (0..10).map(|k| 0.1 + 0.01 * k as f64).collect();
        t.extend((0..5).map(|k| 0.6 + 0.01 * k as f64));
        let trains = rec(t).trains();
        assert_eq!(trains.len(), 2, "{trains:?}");
        assert!(
            (trains[0].0 - 0.1).abs() < 1e-12 && (trains[0].1 - 0.195).abs() < 1e-9,
            "{trains:?}"
        );
        // a lone pulse: 1 ms
        assert_eq!(
            rec(vec![0.3]).pulses(),
            [(0.3, 0.3 + ASSUMED_PULSE_WIDTH_S)]
        );
    }

    #[test]
    fn a_description_says_what_a_recording_is_where_recognition_should_not_decide() {
        let dir = tempfile::tempdir().unwrap();
        let mut csv = String::from("time_s,length_mm,force_N,stimulus\n");
        for k in 0..400 {
            let stim = u8::from(k >= 100 && k < 300 && k % 10 == 0);
            csv.push_str(&format!(
                "{},{},{},{stim}\n",
                k as f64 * 1e-3,
                10.0,
                if k > 100 { 1.0 } else { 0.0 }
            ));
        }
        std::fs::write(dir.path().join("t.csv"), csv).unwrap();
        let desc = |kind: &str| {
            let p = dir.path().join("t.toml");
            std::fs::write(&p, format!("file = \"t.csv\"\nkind = \"{kind}\"\n")).unwrap();
            p
        };
        let plain = read(&dir.path().join("t.csv"), &ColumnMap::default()).unwrap();
        assert_eq!(plain.kind, Kind::Tetanus);
        let r = read(&desc("ramp"), &ColumnMap::default()).unwrap();
        assert_eq!(r.kind, Kind::Ramp);
        assert!(
            r.warnings.iter().any(|w| w.contains("taken as `ramp`")),
            "{:?}",
            r.warnings
        );
        assert_eq!(
            read(&desc("isometric"), &ColumnMap::default())
                .unwrap()
                .kind,
            Kind::Tetanus
        );
        let e = read(&desc("sprint"), &ColumnMap::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("t.toml:2") && e.contains("sprint"), "{e}");
        let e = read(&desc("isotonic"), &ColumnMap::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("no afterloaded lever"), "{e}");
    }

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
    fn an_afterloaded_isotonic_contraction_is_told_from_ramps_and_loops() {
        // 1 s at 1 kHz, stimulated from 0.1 to 0.5 s. On the lever: force rises to 4 N,
        // the muscle shortens 3 mm at that force and is returned at it as it relaxes
        // (0.2 to 0.8 s), then the force falls; noise 0.01 N and 1 µm
        let n = 1000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
        let noise = |k: usize, a: f64| a * ((k as f64 * 12.9898).sin() * 43758.5453).fract();
        let hump = |x: f64, a: f64, b: f64| {
            if x <= a || x >= b {
                0.0
            } else {
                (std::f64::consts::PI * (x - a) / (b - a)).sin()
            }
        };
        let lever_f: Vec<f64> = (0..n)
            .map(|k| {
                let x = t[k];
                let f = if x < 0.1 {
                    0.0
                } else if x < 0.2 {
                    4.0 * (x - 0.1) / 0.1
                } else if x < 0.8 {
                    4.0
                } else {
                    (4.0 * (1.0 - (x - 0.8) / 0.1)).max(0.0)
                };
                f + noise(k, 0.01)
            })
            .collect();
        let lever_l: Vec<f64> = (0..n)
            .map(|k| -3.0 * hump(t[k], 0.2, 0.8) + noise(k + 7, 0.001))
            .collect();
        let l = detect_isotonic(&lever_l, &lever_f, 100).expect("an isotonic contraction");
        assert!(l.set_length_mm.abs() < 1e-3, "{l:?}");
        assert!((l.threshold_n - 4.0).abs() < 0.01, "{l:?}");
        // the weight is the ratio of the noises (10 N/mm here, to within the estimates')
        assert!((3.0..30.0).contains(&l.weight_n_per_mm), "{l:?}");
        // a length-controlled shortening ramp in a tetanus: the force falls as it shortens
        let ramp_f: Vec<f64> = (0..n)
            .map(|k| {
                let x = t[k];
                let rise = (4.0 * (x - 0.1) / 0.05).clamp(0.0, 4.0);
                rise - 1.5 * hump(x, 0.2, 0.8) + noise(k, 0.01)
            })
            .collect();
        assert_eq!(detect_isotonic(&lever_l, &ramp_f, 100), None);
        // a stretch at the lever's force is not an afterloaded lever either: it only yields
        // to shortening
        let stretch: Vec<f64> = lever_l.iter().map(|x| -x).collect();
        assert_eq!(detect_isotonic(&stretch, &lever_f, 100), None);
        // an isotonic release from a tetanus (force above the clamp before the release):
        // the lever's model, which yields on the way up, does not describe it
        let release_f: Vec<f64> = lever_f
            .iter()
            .zip(&t)
            .map(|(f, &x)| if (0.15..0.2).contains(&x) { 6.0 } else { *f })
            .collect();
        assert_eq!(detect_isotonic(&lever_l, &release_f, 100), None);
        // a passive recording (no force) is none
        let flat = vec![0.0; n];
        assert_eq!(detect_isotonic(&lever_l, &flat, 100), None);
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

    /// Two trials of one CSV without a stimulus channel, a description for each.
    fn described(dir: &Path, stimulus: &str) -> PathBuf {
        let mut csv = String::from("Time (s),F1 (N),L1 (mm),F2 (N),L2 (mm)\n");
        for k in 0..200 {
            let t = k as f64 * 0.01;
            let f = if t >= 0.5 { 1.0 } else { 0.0 };
            csv.push_str(&format!("{t},{f},0,{},{}\n", 2.0 * f, 0.5 * t));
        }
        std::fs::write(dir.join("trials.csv"), csv).unwrap();
        let d = dir.join("sub");
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("two.toml");
        std::fs::write(
            &p,
            format!("file = \"../trials.csv\"\ntrial = \"2\"\n{stimulus}"),
        )
        .unwrap();
        p
    }

    #[test]
    fn a_description_selects_its_trial_and_gives_its_stimulus_train() {
        let dir = tempfile::tempdir().unwrap();
        let p = described(
            dir.path(),
            "[stimulus]\nstart_s = 0.5\nstop_s = 1.0\nrate_hz = 100.0\n",
        );
        let r = read(&p, &ColumnMap::default()).unwrap();
        assert_eq!(r.path, p);
        // trial 2's force, its own length (moving: a ramp), and the train's 50 stimuli
        assert_eq!(r.force_n[199], 2.0);
        assert_eq!(r.length_mm[100], 0.5);
        assert_eq!(r.stimuli_s.len(), 50);
        assert_eq!(r.stimuli_s[0], 0.5);
        assert!((r.stimuli_s[49] - 0.99).abs() < 1e-12);
        assert_eq!(r.kind, Kind::Ramp);
        // the rest before the first stimulus: 50 samples at 0 N
        assert_eq!((r.rest_samples, r.baseline_n), (50, 0.0));
        // and its length there: the mean of 0.5·t over t = 0 .. 0.49 s
        assert!(
            (r.rest_length_mm() - 0.1225).abs() < 1e-12,
            "{}",
            r.rest_length_mm()
        );
        assert!(r.warnings[0].contains("trials.csv"), "{:?}", r.warnings);
        // without a [stimulus] the recording is passive
        let p = described(dir.path(), "");
        assert_eq!(read(&p, &ColumnMap::default()).unwrap().kind, Kind::Passive);
    }

    #[test]
    fn bad_descriptions_are_refused_by_file_and_key() {
        let dir = tempfile::tempdir().unwrap();
        let err = |stimulus: &str| {
            let p = described(dir.path(), stimulus);
            read(&p, &ColumnMap::default()).unwrap_err().to_string()
        };
        let e = err("[stimulus]\nstart_s = 0.5\nstop_s = 0.4\nrate_hz = 100.0\n");
        assert!(e.contains("two.toml:5") && e.contains("stop_s"), "{e}");
        let e = err("[stimulus]\nstart_s = 0.5\nstop_s = 1.0\nrate_hz = 1e9\n");
        assert!(e.contains("rate_hz") && e.contains("1e6 stimuli"), "{e}");
        let e = err("[stimulus]\nstart_s = 0.5\nstop_s = 9.0\nrate_hz = 10.0\n");
        assert!(e.contains("outside the recording"), "{e}");
        let e = err("gain = 2\n");
        assert!(e.contains("two.toml:3") && e.contains("gain"), "{e}");
        // a selection on the command line as well is refused, not merged
        let p = described(dir.path(), "");
        let map = ColumnMap {
            trial: Some("1".into()),
            ..ColumnMap::default()
        };
        let e = read(&p, &map).unwrap_err().to_string();
        assert!(e.contains("not on the command line"), "{e}");
    }

    #[test]
    fn the_muscle_file_keeps_its_integration_and_predict_follows_it() {
        let dir = tempfile::tempdir().unwrap();
        let m = Muscle {
            model: TwoElement::new(myolab_core::model::presets::cat_soleus())
                .unwrap()
                .into(),
            length_offset_mm: 65.0,
            activation: StimulusActivation::new(
                StimulusDynamics::FirstOrder {
                    tau_act_s: 0.01,
                    tau_deact_s: 0.04,
                },
                0.003,
                0.004,
            )
            .unwrap(),
            integrator: integrator_named("sdirk2").unwrap(),
        };
        let p = dir.path().join("m.toml");
        let text = muscle_toml(&m, "test", None, None);
        assert!(
            text.contains("[integration]\nmethod = \"sdirk2\""),
            "{text}"
        );
        std::fs::write(&p, &text).unwrap();
        assert_eq!(
            load_muscle(&p).unwrap().integrator,
            TraceIntegrator::Sdirk2 { step_s: 1e-3 }
        );
        // a file without [integration] (written before it existed) is RK4 at 0.1 ms
        let mut old: toml::Table = toml::from_str(&text).unwrap();
        assert!(old.remove("integration").is_some());
        std::fs::write(&p, toml::to_string(&old).unwrap()).unwrap();
        assert_eq!(load_muscle(&p).unwrap().integrator, DEFAULT_INTEGRATOR);
        // refused by value
        std::fs::write(&p, text.replace("step_s = 0.001", "step_s = -1.0")).unwrap();
        let e = load_muscle(&p).unwrap_err().to_string();
        assert!(e.contains("[integration] step_s = -1"), "{e}");
        std::fs::write(&p, text.replace("\"sdirk2\"", "\"euler\"")).unwrap();
        assert!(load_muscle(&p).is_err());
        assert!(integrator_named("rodas3").is_none());
    }
}
