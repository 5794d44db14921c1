//! The stick-insect study of Blümel et al. (2012): fit the low-pass activation to every
//! recording of every muscle, then simulate every recording under four parameter
//! configurations (muscle-specific or across-muscle mean activation, Hill parameters and
//! F_max) and score each simulation by NRMSD.
//!
//! The lab's recordings are not public, so the default study runs on a **virtual
//! population** ([`virtual_population`]), documented in `docs/studies.md`: nine muscles A-I
//! with Table 1's `k1`, `k2`, `curv_ω`, the unprinted parameters drawn around the engine's
//! defaults with the paper's reported spread, and "recordings" simulated from a *richer*
//! truth than the model being fitted (mass-damper mechanics, a slow-fibre activation
//! component, facilitation early in trains, isotonic activation decaying faster, measurement
//! noise). Nothing about it is measured data.
#![allow(clippy::needless_range_loop)] // indices run over parallel tables (muscles, conditions, configurations)

use crate::{Runner, StudyError, Task};
use myolab_core::activation::{ActivationDynamics, ActivationSignal, LowPass};
use myolab_core::boundary::{Boundary, ServoLever};
use myolab_core::integrate::Sdirk2;
use myolab_core::metrics::nrmsd;
use myolab_core::model::presets::{stick_insect, BLUEMEL_TABLE1, STICK_INSECT_SET_LENGTH_MM};
use myolab_core::model::{FourElement, FourElementParams, MassReading};
use myolab_core::signal::Excitation;
use myolab_core::simulate::{simulate, Protocol};
use myolab_fit::activation::{LowPassFit, Observable};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, LogNormal, Normal};
use serde::{Deserialize, Serialize};

/// Output rate of recordings and simulations (Hz); the filter step is 1 ms (eq. 4).
pub const RATE_HZ: f64 = 1000.0;
/// Counterforce of the isotonic contractions (mN).
pub const COUNTERFORCE_MN: f64 = 40.0;

/// One stimulation-and-contraction condition of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Condition {
    /// Isometric, a constant-frequency train of 1 s (Hz).
    Fixed(u32),
    /// Isometric, physiological pattern 1-3.
    IsometricPattern(u8),
    /// Isotonic against 40 mN, physiological pattern 1-3.
    IsotonicPattern(u8),
}

/// The paper's ten conditions, in its order.
pub const CONDITIONS: [Condition; 10] = [
    Condition::Fixed(40),
    Condition::Fixed(60),
    Condition::Fixed(80),
    Condition::Fixed(100),
    Condition::IsometricPattern(1),
    Condition::IsometricPattern(2),
    Condition::IsometricPattern(3),
    Condition::IsotonicPattern(1),
    Condition::IsotonicPattern(2),
    Condition::IsotonicPattern(3),
];

impl Condition {
    pub fn key(self) -> String {
        match self {
            Condition::Fixed(f) => format!("iso-{f}hz"),
            Condition::IsometricPattern(p) => format!("iso-p{p}"),
            Condition::IsotonicPattern(p) => format!("tonic-p{p}"),
        }
    }
    pub fn is_isotonic(self) -> bool {
        matches!(self, Condition::IsotonicPattern(_))
    }
    pub fn observable(self) -> Observable {
        if self.is_isotonic() {
            Observable::Length
        } else {
            Observable::Force
        }
    }
    /// Recording length (s): the stimulation plus 0.5 s of relaxation.
    pub fn duration_s(self, patterns: &Patterns) -> f64 {
        let last = self.spikes(patterns).last().copied().unwrap_or(0.0);
        (last + 0.5).max(1.0)
    }
    pub fn spikes(self, patterns: &Patterns) -> Vec<f64> {
        match self {
            Condition::Fixed(f) => {
                let n = f as usize; // 1 s
                (0..n).map(|k| 0.1 + k as f64 / f as f64).collect()
            }
            Condition::IsometricPattern(p) | Condition::IsotonicPattern(p) => {
                patterns.0[(p - 1) as usize].clone()
            }
        }
    }
}

/// The three physiological patterns (spike times, s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Patterns(pub [Vec<f64>; 3]);

/// Mean ± SD of the instantaneous burst frequency of patterns 1-3 (Hz), section 4.
pub const PATTERN_RATES_HZ: [(f64, f64); 3] = [(76.0, 53.0), (187.0, 69.0), (128.0, 76.0)];

impl Patterns {
    /// Synthetic sideways-stepping bursts: pattern `p` has `p` bursts (one per step) of
    /// 0.3 s, 0.6 s apart from 0.1 s, with instantaneous rates drawn log-normally with the
    /// paper's mean and SD (clamped to 20-400 Hz). The same patterns are applied to every
    /// muscle, as in the paper (all three were recorded from one animal).
    pub fn synthetic(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7061_7474_6572_6e73);
        let make = |p: usize, rng: &mut ChaCha8Rng| {
            let (m, sd) = PATTERN_RATES_HZ[p];
            let s2 = (1.0 + (sd / m).powi(2)).ln();
            let ln = LogNormal::new(m.ln() - 0.5 * s2, s2.sqrt()).expect("valid");
            let mut t = Vec::new();
            for burst in 0..=p {
                let (start, end) = (0.1 + 0.6 * burst as f64, 0.4 + 0.6 * burst as f64);
                let mut x = start;
                while x < end {
                    t.push((x * 1e4).round() / 1e4);
                    let rate: f64 = ln.sample(rng);
                    x += 1.0 / rate.clamp(20.0, 400.0);
                }
            }
            t
        };
        Self([make(0, &mut rng), make(1, &mut rng), make(2, &mut rng)])
    }

    /// Mean ± SD of each pattern's instantaneous rate (Hz), within bursts.
    pub fn rate_stats(&self) -> [(f64, f64); 3] {
        let st = |t: &[f64]| {
            let r: Vec<f64> = t
                .windows(2)
                .map(|w| w[1] - w[0])
                .filter(|&d| d < 0.1) // within a burst
                .map(|d| 1.0 / d)
                .collect();
            let m = r.iter().sum::<f64>() / r.len() as f64;
            let v = r.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (r.len() - 1) as f64;
            (m, v.sqrt())
        };
        [st(&self.0[0]), st(&self.0[1]), st(&self.0[2])]
    }
}

/// The truth behind a virtual muscle's recordings, beyond its model parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HiddenPhysiology {
    /// Fast-fibre low-pass filter in isometric and in isotonic contractions (per 1 ms).
    pub filter_isometric: f64,
    pub filter_isotonic: f64,
    pub scaling: f64,
    /// Slow fibres: a second low-pass with a slow filter, weighted relative to the fast one.
    pub slow_filter: f64,
    pub slow_weight: f64,
    /// Facilitation: the k-th spike of a train (k from 0) has amplitude
    /// `1 − depth·exp(−k/3)`; a train restarts after a 100 ms gap.
    pub facilitation_depth: f64,
    /// Measurement noise, SD as a fraction of the recording's range.
    pub noise: f64,
}

/// A virtual muscle: its model parameters and its hidden physiology.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VirtualMuscle {
    pub name: char,
    pub params: FourElementParams,
    pub hidden: HiddenPhysiology,
    /// How the truth's D-line mass reads its units (docs/models.md §5.2); left out of the
    /// serialised form (and so of stored work's fingerprints) when physical, the default.
    #[serde(default, skip_serializing_if = "MassReading::is_physical")]
    pub mass_reading: MassReading,
}

/// Nine muscles A-I. Table 1 gives `k1`, `k2`, `curv_ω`; the rest are drawn (seeded by
/// `seed` and the muscle's name) around the stick-insect defaults:
/// - `f_max_mn` log-uniform on 100-400 mN (the paper: about fourfold across muscles);
/// - the other mechanical parameters × log-normal factors with 15 % SD;
/// - `scaling` normal, mean 4.91, SD 20 % (the paper: about 40 % across-muscle variation);
/// - `filter_isometric` uniform 0.985-0.994 (the paper's fits: 0.984-0.994, about 1 %), and
///   `filter_isotonic` 0.006-0.014 lower (the paper: 0.99 vs 0.98);
/// - slow fibres: filter 0.997-0.999 (τ 0.3-1 s), weight 0.15-0.35;
///   facilitation depth 0.2-0.5; noise 1 % of range.
///
/// A muscle that cannot lift the 40 mN counterforce in every pattern is redrawn (the
/// paper excluded its one such muscle).
pub fn virtual_population(seed: u64, patterns: &Patterns) -> Vec<VirtualMuscle> {
    virtual_population_with(seed, patterns, MassReading::Physical)
}

/// [`virtual_population`] with the truth's D-line mass read as `reading`.
pub fn virtual_population_with(
    seed: u64,
    patterns: &Patterns,
    reading: MassReading,
) -> Vec<VirtualMuscle> {
    BLUEMEL_TABLE1
        .iter()
        .map(|&(name, ..)| {
            for attempt in 0u64..50 {
                let mut m = draw_muscle(name, seed, attempt);
                m.mass_reading = reading;
                if lifts_in_every_pattern(&m, patterns) {
                    return m;
                }
            }
            panic!("muscle {name}: no draw of 50 lifts 40 mN");
        })
        .collect()
}

fn draw_muscle(name: char, seed: u64, attempt: u64) -> VirtualMuscle {
    let key = format!("bluemel/population/{name}/{attempt}");
    let mut rng = ChaCha8Rng::seed_from_u64(crate::task_seed(seed, &key));
    let mut p = stick_insect(name).expect("A-I exist");
    let f = |rng: &mut ChaCha8Rng| LogNormal::new(0.0, 0.15).expect("valid").sample(rng);
    p.f_max_mn = 100.0 * 4f64.powf(rng.gen::<f64>());
    p.k3_per_mm2 *= f(&mut rng);
    p.gompertz_a *= f(&mut rng);
    p.gompertz_b *= f(&mut rng);
    p.c_pos *= f(&mut rng);
    p.c_neg = -1.0 - (-1.0 - p.c_neg) * f(&mut rng); // stays < −1
    p.v_max_scale_mm_per_s *= f(&mut rng);
    p.v_max_neg_mm_per_s *= f(&mut rng);
    p.damping_shortening_s_per_mm *= f(&mut rng);
    p.damping_lengthening_s_per_mm *= f(&mut rng);
    let scaling: f64 = Normal::new(4.91, 0.2 * 4.91)
        .expect("valid")
        .sample(&mut rng);
    let scaling = scaling.max(1.5);
    let filter_isometric = rng.gen_range(0.985..0.994);
    let hidden = HiddenPhysiology {
        filter_isometric,
        filter_isotonic: filter_isometric - rng.gen_range(0.006..0.014),
        scaling,
        slow_filter: rng.gen_range(0.997..0.999),
        slow_weight: rng.gen_range(0.15..0.35),
        facilitation_depth: rng.gen_range(0.2..0.5),
        noise: 0.01,
    };
    VirtualMuscle {
        name,
        params: p,
        hidden,
        mass_reading: MassReading::Physical,
    }
}

fn lifts_in_every_pattern(m: &VirtualMuscle, patterns: &Patterns) -> bool {
    (1..=3).all(|p| {
        let c = Condition::IsotonicPattern(p);
        match truth_trace(m, c, patterns) {
            Ok(x) => {
                let (lo, hi) = range(&x);
                hi - lo > 0.02 // mm of shortening
            }
            Err(_) => false,
        }
    })
}

fn range(x: &[f64]) -> (f64, f64) {
    x.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

/// Unit pulses of 1 ms (amplitude per pulse given), on the 1 ms grid.
fn pulses(spikes: &[f64], amplitude: impl Fn(usize) -> f64) -> Excitation {
    let mut steps: Vec<(f64, f64)> = vec![(0.0, 0.0)];
    for (k, &t) in spikes.iter().enumerate() {
        let s = (t * 1e3).round() / 1e3;
        let a = amplitude(k);
        match steps.last_mut() {
            Some(last) if (last.0 - s).abs() < 1e-12 => last.1 = a,
            Some(last) if last.0 > s => continue, // two spikes in one ms: keep the first
            _ => steps.push((s, a)),
        }
        steps.push((s + 1e-3, 0.0));
    }
    Excitation::steps(&steps).expect("increasing steps")
}

/// The excitation the fitted model sees: unit pulses, as in the paper.
pub fn unit_excitation(spikes: &[f64]) -> Excitation {
    pulses(spikes, |_| 1.0)
}

/// The truth's trace (noise-free): force (mN) for isometric conditions, length (mm) for
/// isotonic ones, at 1 kHz from 0 to the condition's duration.
pub fn truth_trace(
    m: &VirtualMuscle,
    c: Condition,
    patterns: &Patterns,
) -> Result<Vec<f64>, String> {
    let spikes = c.spikes(patterns);
    let h = m.hidden;
    // facilitation: spike index within its train (a gap of 100 ms starts a new train)
    let mut index = vec![0usize; spikes.len()];
    for k in 1..spikes.len() {
        index[k] = if spikes[k] - spikes[k - 1] > 0.1 {
            0
        } else {
            index[k - 1] + 1
        };
    }
    let u = pulses(&spikes, |k| {
        1.0 - h.facilitation_depth * (-(index[k] as f64) / 3.0).exp()
    });
    let fast = if c.is_isotonic() {
        h.filter_isotonic
    } else {
        h.filter_isometric
    };
    let dur = c.duration_s(patterns);
    let a_fast = LowPass::from_filter(fast, 1e-3, h.scaling)
        .map_err(|e| e.to_string())?
        .respond(&u, 0.0);
    let a_slow = LowPass::from_filter(h.slow_filter, 1e-3, h.scaling * h.slow_weight)
        .map_err(|e| e.to_string())?
        .respond(&u, 0.0);
    // the sum of two exact responses, sampled at 0.1 ms (the integrator's scale)
    let n = (dur * 1e4).round() as usize + 1;
    let ts: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
    let act = ActivationSignal::prescribed(
        ts.clone(),
        ts.iter()
            .map(|&t| a_fast.value(t) + a_slow.value(t))
            .collect(),
    )
    .map_err(|e| e.to_string())?;
    let model = FourElement::new(m.params)
        .map_err(|e| e.to_string())?
        .with_mass_reading(m.mass_reading);
    let b = boundary(c)?;
    let sim = simulate(
        &model,
        &mut Sdirk2::new(1e-3, 1e-10).map_err(|e| e.to_string())?,
        &Protocol {
            activation: &act,
            excitation: None,
            boundary: &b,
            duration_s: dur,
            output_rate_hz: RATE_HZ,
        },
    )
    .map_err(|e| e.to_string())?;
    let col = if c.is_isotonic() {
        "length_mm"
    } else {
        "force_mN"
    };
    Ok(sim.trace.column(col).expect("column").to_vec())
}

fn boundary(c: Condition) -> Result<Boundary, String> {
    if c.is_isotonic() {
        Ok(Boundary::Isotonic(
            ServoLever::new(STICK_INSECT_SET_LENGTH_MM, COUNTERFORCE_MN)
                .map_err(|e| e.to_string())?,
        ))
    } else {
        Boundary::isometric(STICK_INSECT_SET_LENGTH_MM).map_err(|e| e.to_string())
    }
}

/// A virtual recording: the truth plus measurement noise (seeded).
pub fn virtual_recording(
    m: &VirtualMuscle,
    c: Condition,
    patterns: &Patterns,
    seed: u64,
) -> Result<Vec<f64>, String> {
    let x = truth_trace(m, c, patterns)?;
    let (lo, hi) = range(&x);
    let noise =
        Normal::new(0.0, m.hidden.noise * (hi - lo).max(1e-12)).map_err(|e| e.to_string())?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Ok(x.iter().map(|v| v + noise.sample(&mut rng)).collect())
}

/// The model simulated for scoring and fitting: the massless four-element model with RK4.
pub const MODEL_STEP_S: f64 = 1e-3;

/// The fitted model's trace for one parameter set.
pub fn model_trace(
    params: &FourElementParams,
    c: Condition,
    spikes: &[f64],
    filter: f64,
    scaling: f64,
    samples: usize,
) -> Result<Vec<f64>, String> {
    let model = FourElement::new(*params)
        .map_err(|e| e.to_string())?
        .massless();
    let u = unit_excitation(spikes);
    let b = boundary(c)?;
    let placeholder = vec![0.0; samples];
    LowPassFit {
        model: &model,
        excitation: &u,
        boundary: &b,
        recorded: &placeholder,
        observable: c.observable(),
        output_rate_hz: RATE_HZ,
        filter_dt_s: 1e-3,
        step_s: MODEL_STEP_S,
    }
    .simulate(filter, scaling)
}

/// Where a study's recordings come from.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Source {
    /// The virtual population, recordings generated on demand (deterministic per key).
    Virtual { muscles: Vec<VirtualMuscle> },
    /// Recordings supplied by the user: per muscle, its model parameters and, per
    /// condition, one trace (force in mN or length in mm at 1 kHz from 0) and its spike
    /// times.
    Recorded {
        muscles: Vec<(char, FourElementParams)>,
        traces: Vec<Vec<Vec<f64>>>,
        spikes: Vec<Vec<Vec<f64>>>,
    },
}

/// The design of one study run. Serialisable: it is the context a remote worker rebuilds the
/// study's tasks from (the user's recordings travel in it, so workers read no file).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Design {
    pub base_seed: u64,
    pub patterns: Patterns,
    pub source: Source,
}

impl Design {
    pub fn muscle_names(&self) -> Vec<char> {
        match &self.source {
            Source::Virtual { muscles } => muscles.iter().map(|m| m.name).collect(),
            Source::Recorded { muscles, .. } => muscles.iter().map(|m| m.0).collect(),
        }
    }
    pub fn params(&self, i: usize) -> FourElementParams {
        match &self.source {
            Source::Virtual { muscles } => muscles[i].params,
            Source::Recorded { muscles, .. } => muscles[i].1,
        }
    }
    /// The stimulation of muscle `i` under condition `j`.
    pub fn spikes(&self, i: usize, j: usize) -> Vec<f64> {
        match &self.source {
            Source::Virtual { .. } => CONDITIONS[j].spikes(&self.patterns),
            Source::Recorded { spikes, .. } => spikes[i][j].clone(),
        }
    }

    /// The recording of muscle `i` under condition `j`.
    pub fn recording(&self, i: usize, j: usize) -> Result<Vec<f64>, String> {
        match &self.source {
            Source::Virtual { muscles } => {
                let key = format!(
                    "bluemel/recording/{}/{}",
                    muscles[i].name,
                    CONDITIONS[j].key()
                );
                virtual_recording(
                    &muscles[i],
                    CONDITIONS[j],
                    &self.patterns,
                    crate::task_seed(self.base_seed, &key),
                )
            }
            Source::Recorded { traces, .. } => Ok(traces[i][j].clone()),
        }
    }
    fn fingerprint(&self, i: usize) -> String {
        let what = match &self.source {
            Source::Virtual { muscles } => serde_json::to_string(&muscles[i]).expect("serialises"),
            Source::Recorded {
                muscles,
                traces,
                spikes,
            } => {
                // a digest of the data: changed recordings are not mistaken for stored work
                let bytes: Vec<u8> = traces[i]
                    .iter()
                    .flatten()
                    .chain(spikes[i].iter().flatten())
                    .flat_map(|v| v.to_le_bytes())
                    .collect();
                let h = crate::fnv1a(&bytes);
                format!(
                    "{}|{h:016x}",
                    serde_json::to_string(&muscles[i].1).expect("serialises")
                )
            }
        };
        format!(
            "v1|{what}|{}",
            serde_json::to_string(&self.patterns).expect("serialises")
        )
    }
}

/// A fitted activation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActivationFit {
    pub filter: f64,
    pub scaling: f64,
    pub converged: bool,
    pub iterations: usize,
    /// NRMSD (%) of the fitted model on this recording.
    pub nrmsd: f64,
}

struct FitTask<'a> {
    design: &'a Design,
    muscle: usize,
    condition: usize,
}

impl Task for FitTask<'_> {
    type Output = ActivationFit;
    fn key(&self) -> String {
        format!(
            "fit/{}/{}",
            self.design.muscle_names()[self.muscle],
            CONDITIONS[self.condition].key()
        )
    }
    fn fingerprint(&self) -> String {
        self.design.fingerprint(self.muscle)
    }
    fn spec(&self) -> Option<String> {
        Some(
            Spec::Fit {
                muscle: self.muscle,
                condition: self.condition,
            }
            .to_json(),
        )
    }
    fn run(&self, _seed: u64) -> Result<ActivationFit, String> {
        let c = CONDITIONS[self.condition];
        let rec = self.design.recording(self.muscle, self.condition)?;
        let model = FourElement::new(self.design.params(self.muscle))
            .map_err(|e| e.to_string())?
            .massless();
        let u = unit_excitation(&self.design.spikes(self.muscle, self.condition));
        let b = boundary(c)?;
        let problem = LowPassFit {
            model: &model,
            excitation: &u,
            boundary: &b,
            recorded: &rec,
            observable: c.observable(),
            output_rate_hz: RATE_HZ,
            filter_dt_s: 1e-3,
            step_s: MODEL_STEP_S,
        };
        let start_filter = if c.is_isotonic() { 0.98 } else { 0.99 };
        let fit = problem
            .fit_from(start_filter, 4.91)
            .map_err(|e| e.to_string())?;
        let sim = problem.simulate(fit.params[0], fit.params[1])?;
        Ok(ActivationFit {
            filter: fit.params[0],
            scaling: fit.params[1],
            converged: fit.converged,
            iterations: fit.iterations,
            nrmsd: nrmsd(&rec, &sim).map_err(|e| e.to_string())?,
        })
    }
}

/// The four configurations of the paper's Fig. 3.
pub const CONFIGURATIONS: [(&str, &str); 4] = [
    ("a", "all muscle-specific"),
    ("b", "all across-muscle means"),
    (
        "c",
        "mean activation and Hill parameters, muscle-specific F_max",
    ),
    (
        "d",
        "muscle-specific activation and Hill parameters, mean F_max",
    ),
];

/// Activation values used in simulations: per contraction type.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActivationValues {
    pub filter_isometric: f64,
    pub scaling_isometric: f64,
    pub filter_isotonic: f64,
    pub scaling_isotonic: f64,
}

/// A muscle's values (section 3.4): isometric = mean of the fixed-frequency and
/// physiological isometric fits; isotonic = mean of the isotonic fits.
pub fn muscle_activation(fits: &[ActivationFit]) -> ActivationValues {
    let mean = |f: &dyn Fn(&ActivationFit) -> f64, iso: bool| {
        let v: Vec<f64> = CONDITIONS
            .iter()
            .zip(fits)
            .filter(|(c, _)| c.is_isotonic() != iso)
            .map(|(_, x)| f(x))
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    ActivationValues {
        filter_isometric: mean(&|x| x.filter, true),
        scaling_isometric: mean(&|x| x.scaling, true),
        filter_isotonic: mean(&|x| x.filter, false),
        scaling_isotonic: mean(&|x| x.scaling, false),
    }
}

/// Across-muscle means of every mechanical and Hill parameter.
pub fn mean_params(p: &[FourElementParams]) -> FourElementParams {
    let n = p.len() as f64;
    let m = |f: fn(&FourElementParams) -> f64| p.iter().map(f).sum::<f64>() / n;
    FourElementParams {
        f_max_mn: m(|x| x.f_max_mn),
        k1_un: m(|x| x.k1_un),
        k2_per_mm: m(|x| x.k2_per_mm),
        curv_omega: m(|x| x.curv_omega),
        k3_per_mm2: m(|x| x.k3_per_mm2),
        gompertz_a: m(|x| x.gompertz_a),
        gompertz_b: m(|x| x.gompertz_b),
        c_pos: m(|x| x.c_pos),
        c_neg: m(|x| x.c_neg),
        v_max_scale_mm_per_s: m(|x| x.v_max_scale_mm_per_s),
        v_max_neg_mm_per_s: m(|x| x.v_max_neg_mm_per_s),
        damping_shortening_s_per_mm: m(|x| x.damping_shortening_s_per_mm),
        damping_lengthening_s_per_mm: m(|x| x.damping_lengthening_s_per_mm),
        mass_mg: m(|x| x.mass_mg),
    }
}

struct ScoreTask<'a> {
    design: &'a Design,
    config: usize,
    muscle: usize,
    condition: usize,
    params: FourElementParams,
    activation: ActivationValues,
}

impl Task for ScoreTask<'_> {
    type Output = f64;
    fn key(&self) -> String {
        format!(
            "score/{}/{}/{}",
            CONFIGURATIONS[self.config].0,
            self.design.muscle_names()[self.muscle],
            CONDITIONS[self.condition].key()
        )
    }
    fn fingerprint(&self) -> String {
        format!(
            "{}|{}|{}",
            self.design.fingerprint(self.muscle),
            serde_json::to_string(&self.params).expect("serialises"),
            serde_json::to_string(&self.activation).expect("serialises")
        )
    }
    fn spec(&self) -> Option<String> {
        Some(
            Spec::Score {
                config: self.config,
                muscle: self.muscle,
                condition: self.condition,
                params: self.params,
                activation: self.activation,
            }
            .to_json(),
        )
    }
    fn run(&self, _seed: u64) -> Result<f64, String> {
        let c = CONDITIONS[self.condition];
        let rec = self.design.recording(self.muscle, self.condition)?;
        let a = self.activation;
        let (f, s) = if c.is_isotonic() {
            (a.filter_isotonic, a.scaling_isotonic)
        } else {
            (a.filter_isometric, a.scaling_isometric)
        };
        let spikes = self.design.spikes(self.muscle, self.condition);
        let sim = model_trace(&self.params, c, &spikes, f, s, rec.len())?;
        nrmsd(&rec, &sim).map_err(|e| e.to_string())
    }
}

/// A task as a remote worker receives it; the [`Design`] is the shared context.
#[derive(Serialize, Deserialize)]
enum Spec {
    Fit {
        muscle: usize,
        condition: usize,
    },
    Score {
        config: usize,
        muscle: usize,
        condition: usize,
        params: FourElementParams,
        activation: ActivationValues,
    },
}

impl Spec {
    fn to_json(&self) -> String {
        serde_json::to_string(self).expect("specs serialise")
    }
}

/// The worker's side of a remote run ([`crate::run_specs`]): `context` is the [`Design`]'s
/// JSON, each spec one fit or score task.
pub fn run_specs(
    context: &str,
    specs: &[(String, u64)],
) -> Result<Vec<(String, String)>, StudyError> {
    let design: Design = crate::decode_context(context)?;
    let nm = design.muscle_names().len();
    let check = |spec: &str, muscle: usize, condition: usize| {
        if muscle >= nm || condition >= CONDITIONS.len() {
            Err(crate::bad_spec(
                spec,
                format!(
                    "muscle {muscle} or condition {condition} is not in the design ({nm} muscles, {} conditions)",
                    CONDITIONS.len()
                ),
            ))
        } else {
            Ok(())
        }
    };
    specs
        .iter()
        .map(|(text, seed)| {
            let spec: Spec = serde_json::from_str(text).map_err(|e| crate::bad_spec(text, e))?;
            match spec {
                Spec::Fit { muscle, condition } => {
                    check(text, muscle, condition)?;
                    let task = FitTask {
                        design: &design,
                        muscle,
                        condition,
                    };
                    crate::run_rebuilt(&task, *seed)
                }
                Spec::Score {
                    config,
                    muscle,
                    condition,
                    params,
                    activation,
                } => {
                    check(text, muscle, condition)?;
                    if config >= CONFIGURATIONS.len() {
                        return Err(crate::bad_spec(
                            text,
                            format!("configuration {config} of {}", CONFIGURATIONS.len()),
                        ));
                    }
                    let task = ScoreTask {
                        design: &design,
                        config,
                        muscle,
                        condition,
                        params,
                        activation,
                    };
                    crate::run_rebuilt(&task, *seed)
                }
            }
        })
        .collect()
}

/// Everything the study computes.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyResults {
    pub muscles: Vec<char>,
    pub conditions: Vec<String>,
    /// `fits[muscle][condition]`
    pub fits: Vec<Vec<ActivationFit>>,
    pub activation: Vec<ActivationValues>,
    pub mean_activation: ActivationValues,
    pub params: Vec<FourElementParams>,
    pub mean_params: FourElementParams,
    /// `nrmsd[config][muscle][condition]` (%)
    pub nrmsd: Vec<Vec<Vec<f64>>>,
    /// Run statistics: not part of the results (a resumed run's results are byte-identical
    /// to an uninterrupted one's); the CLI writes them to `run.json`.
    #[serde(skip)]
    pub tasks_run: usize,
    #[serde(skip)]
    pub tasks_loaded: usize,
    #[serde(skip)]
    pub warnings: Vec<String>,
}

/// The parameters and activation a configuration gives muscle `i`.
pub fn configuration(
    config: usize,
    own: &FourElementParams,
    own_act: &ActivationValues,
    mean: &FourElementParams,
    mean_act: &ActivationValues,
) -> (FourElementParams, ActivationValues) {
    match config {
        0 => (*own, *own_act),
        1 => (*mean, *mean_act),
        2 => (
            FourElementParams {
                f_max_mn: own.f_max_mn,
                ..*mean
            },
            *mean_act,
        ),
        3 => (
            FourElementParams {
                f_max_mn: mean.f_max_mn,
                ..*own
            },
            *own_act,
        ),
        _ => unreachable!("four configurations"),
    }
}

/// Run the study: activation fits (stage 1), then the 4 × muscles × 10 scored simulations
/// (stage 2), both through `runner` (parallel, seeded, resumable).
pub fn run(design: &Design, runner: &Runner) -> Result<StudyResults, StudyError> {
    let runner = &runner.in_study("bluemel", || {
        serde_json::to_string(design).expect("designs serialise")
    });
    let names = design.muscle_names();
    let (nm, nc) = (names.len(), CONDITIONS.len());
    let fit_tasks: Vec<FitTask> = (0..nm)
        .flat_map(|m| (0..nc).map(move |c| (m, c)))
        .map(|(muscle, condition)| FitTask {
            design,
            muscle,
            condition,
        })
        .collect();
    let (fit_out, s1) = runner.run(&fit_tasks)?;
    let fits: Vec<Vec<ActivationFit>> = fit_out.chunks(nc).map(|c| c.to_vec()).collect();
    let activation: Vec<ActivationValues> = fits.iter().map(|f| muscle_activation(f)).collect();
    let mean_activation = {
        let n = nm as f64;
        let m = |f: fn(&ActivationValues) -> f64| activation.iter().map(f).sum::<f64>() / n;
        ActivationValues {
            filter_isometric: m(|a| a.filter_isometric),
            scaling_isometric: m(|a| a.scaling_isometric),
            filter_isotonic: m(|a| a.filter_isotonic),
            scaling_isotonic: m(|a| a.scaling_isotonic),
        }
    };
    let params: Vec<FourElementParams> = (0..nm).map(|i| design.params(i)).collect();
    let mean = mean_params(&params);
    let mut score_tasks = Vec::new();
    for config in 0..4 {
        for muscle in 0..nm {
            let (p, a) = configuration(
                config,
                &params[muscle],
                &activation[muscle],
                &mean,
                &mean_activation,
            );
            for condition in 0..nc {
                score_tasks.push(ScoreTask {
                    design,
                    config,
                    muscle,
                    condition,
                    params: p,
                    activation: a,
                });
            }
        }
    }
    let (scores, s2) = runner.run(&score_tasks)?;
    let nrmsd: Vec<Vec<Vec<f64>>> = scores
        .chunks(nm * nc)
        .map(|cfg| cfg.chunks(nc).map(|m| m.to_vec()).collect())
        .collect();
    Ok(StudyResults {
        muscles: names,
        conditions: CONDITIONS.iter().map(|c| c.key()).collect(),
        fits,
        activation,
        mean_activation,
        params,
        mean_params: mean,
        nrmsd,
        tasks_run: s1.ran + s2.ran,
        tasks_loaded: s1.loaded + s2.loaded,
        warnings: s1.warnings.into_iter().chain(s2.warnings).collect(),
    })
}

/// Mean, SD (n − 1) and SEM of a group of NRMSD values (every group has ≥ 3 values).
pub type Group = myolab_stats::Summary;

fn group(x: &[f64]) -> Group {
    myolab_stats::describe(x).unwrap_or(Group {
        n: x.len(),
        mean: f64::NAN,
        sd: f64::NAN,
        sem: f64::NAN,
    })
}

/// Per configuration: NRMSD over all, isometric and isotonic simulations.
#[derive(Debug, Clone, Serialize)]
pub struct ConfigSummary {
    pub config: String,
    pub description: String,
    pub both: Group,
    pub isometric: Group,
    pub isotonic: Group,
}

/// The study's statistics (sections 3.3-3.6 of the paper), each with its p-value.
#[derive(Debug, Clone, Serialize)]
pub struct StudyStats {
    pub configurations: Vec<ConfigSummary>,
    /// Does `filter` (and `scaling`) depend on the stimulation frequency? Repeated-measures
    /// ANOVA, muscles × 40/60/80/100 Hz.
    pub filter_vs_frequency: myolab_stats::RmAnova,
    pub scaling_vs_frequency: myolab_stats::RmAnova,
    /// Paired t: fixed-frequency vs physiological isometric filter (per-muscle means).
    pub filter_fixed_vs_physiological: myolab_stats::TTest,
    /// Paired t: physiological isometric vs isotonic filter (per-muscle means).
    pub filter_isometric_vs_isotonic: myolab_stats::TTest,
    /// Repeated-measures ANOVA across the four configurations; subjects are the
    /// simulations (muscle × condition), all, isometric only, isotonic only.
    pub configs_both: myolab_stats::RmAnova,
    pub configs_isometric: myolab_stats::RmAnova,
    pub configs_isotonic: myolab_stats::RmAnova,
    /// Paired t-tests between configurations over all simulations ("a-b", …).
    pub config_pairs: Vec<(String, myolab_stats::TTest)>,
    /// Welch's t-test, isometric vs isotonic NRMSD of the muscle-specific configuration.
    pub isometric_vs_isotonic: myolab_stats::TTest,
}

pub fn statistics(r: &StudyResults) -> Result<StudyStats, myolab_stats::StatsError> {
    use myolab_stats::{paired_t, rm_anova, welch_t};
    let nm = r.muscles.len();
    let iso: Vec<usize> = (0..CONDITIONS.len())
        .filter(|&j| !CONDITIONS[j].is_isotonic())
        .collect();
    let tonic: Vec<usize> = (0..CONDITIONS.len())
        .filter(|&j| CONDITIONS[j].is_isotonic())
        .collect();
    let pick = |cfg: usize, cols: &[usize]| -> Vec<f64> {
        (0..nm)
            .flat_map(|m| cols.iter().map(move |&j| (m, j)))
            .map(|(m, j)| r.nrmsd[cfg][m][j])
            .collect()
    };
    let all: Vec<usize> = (0..CONDITIONS.len()).collect();
    let configurations = (0..4)
        .map(|c| ConfigSummary {
            config: CONFIGURATIONS[c].0.into(),
            description: CONFIGURATIONS[c].1.into(),
            both: group(&pick(c, &all)),
            isometric: group(&pick(c, &iso)),
            isotonic: group(&pick(c, &tonic)),
        })
        .collect();
    let by_subject = |cols: &[usize]| -> Vec<Vec<f64>> {
        let per: Vec<Vec<f64>> = (0..4).map(|c| pick(c, cols)).collect();
        (0..per[0].len())
            .map(|i| (0..4).map(|c| per[c][i]).collect())
            .collect()
    };
    let freq = |f: fn(&ActivationFit) -> f64| -> Vec<Vec<f64>> {
        (0..nm)
            .map(|m| (0..4).map(|j| f(&r.fits[m][j])).collect())
            .collect()
    };
    let mean_of = |m: usize, cols: std::ops::Range<usize>| {
        let n = cols.len() as f64;
        cols.map(|j| r.fits[m][j].filter).sum::<f64>() / n
    };
    let fixed: Vec<f64> = (0..nm).map(|m| mean_of(m, 0..4)).collect();
    let phys: Vec<f64> = (0..nm).map(|m| mean_of(m, 4..7)).collect();
    let isot: Vec<f64> = (0..nm).map(|m| mean_of(m, 7..10)).collect();
    let mut config_pairs = Vec::new();
    for a in 0..4 {
        for b in a + 1..4 {
            config_pairs.push((
                format!("{}-{}", CONFIGURATIONS[a].0, CONFIGURATIONS[b].0),
                paired_t(&pick(a, &all), &pick(b, &all))?,
            ));
        }
    }
    Ok(StudyStats {
        configurations,
        filter_vs_frequency: rm_anova(&freq(|f| f.filter))?,
        scaling_vs_frequency: rm_anova(&freq(|f| f.scaling))?,
        filter_fixed_vs_physiological: paired_t(&fixed, &phys)?,
        filter_isometric_vs_isotonic: paired_t(&phys, &isot)?,
        configs_both: rm_anova(&by_subject(&all))?,
        configs_isometric: rm_anova(&by_subject(&iso))?,
        configs_isotonic: rm_anova(&by_subject(&tonic))?,
        config_pairs,
        isometric_vs_isotonic: welch_t(&pick(0, &iso), &pick(0, &tonic))?,
    })
}

/// Table 2 of the paper for one configuration: per muscle, mean ± SD NRMSD over all
/// conditions, the isometric ones and the isotonic ones.
pub fn table2(r: &StudyResults, config: usize) -> Vec<(char, Group, Group, Group)> {
    r.muscles
        .iter()
        .enumerate()
        .map(|(m, &name)| {
            let row = &r.nrmsd[config][m];
            let sel = |iso: bool| -> Vec<f64> {
                CONDITIONS
                    .iter()
                    .zip(row)
                    .filter(|(c, _)| c.is_isotonic() != iso)
                    .map(|(_, &v)| v)
                    .collect()
            };
            (name, group(row), group(&sel(true)), group(&sel(false)))
        })
        .collect()
}
