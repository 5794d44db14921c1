//! The cat-soleus error study of Perreault, Heckman & Sandercock on a virtual muscle that is
//! not a Hill model ([`Huxley`]): estimate the two-element Hill model from the virtual
//! muscle's standard experiments, invert activation from each stimulation pattern's
//! isometric trial, predict every movement trial, score percent-RMS error; and screen
//! naturally activated trials against constant-rate references.
//!
//! Everything here is simulated; `docs/studies.md` sets the numbers beside the paper's.
#![allow(clippy::needless_range_loop)] // indices run over parallel tables

use crate::{Runner, StudyError, Task};
use myolab_core::activation::ActivationSignal;
use myolab_core::metrics::percent_rms;
use myolab_core::model::huxley::{Huxley, HuxleyParams, Pool};
use myolab_core::model::{presets, TwoElement, TwoElementParams};
use myolab_core::signal::length::BandLimitedNoise;
use myolab_core::signal::smooth::savitzky_golay;
use myolab_core::signal::{LengthProgram, SpikeTrain};
use myolab_fit::hill::{
    force_at_samples, FreeParameter, HillFit, SteadyWindow, TraceActivation, TraceIntegrator,
    TraceWindow,
};
use myolab_fit::nnls::nnls;
use myolab_fit::{Bound, Options};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// Operating point: 8 mm below the 65 mm muscle-tendon length taken as the physiological
/// maximum (as in the engine's cat examples).
pub const OPERATING_MM: f64 = 57.0;
/// Output rate of the virtual recordings (Hz).
pub const RATE_HZ: f64 = 1000.0;
/// Trial timing (s): stimulation from 0, perturbation and scoring window. `PERTURB_S` is
/// the perturbation at [`BASE_BANDWIDTH_HZ`]; replayed at another bandwidth it lasts
/// `PERTURB_S·BASE_BANDWIDTH_HZ/bandwidth` ([`Perturbation::duration_s`]) and its trial
/// as much longer or shorter as that. `TRIAL_S` is the 5 Hz trials' length.
pub const TRIAL_S: f64 = 4.0;
pub const PERTURB_START_S: f64 = 1.5;
pub const PERTURB_S: f64 = 2.0;
/// The bandwidth every perturbation sequence is generated at; other bandwidths replay it.
pub const BASE_BANDWIDTH_HZ: f64 = 5.0;
/// Electrical stimulation trains and the isometric trials they are inverted from cover the
/// longest trial (the 2.5 Hz replay); a trial uses the part within its duration, so a
/// pattern is the same train in every trial.
fn stimulation_s() -> f64 {
    PERTURBATIONS
        .iter()
        .map(Perturbation::trial_s)
        .fold(TRIAL_S, f64::max)
}
/// Measurement noise of the virtual force recordings (N, SD).
pub const NOISE_N: f64 = 0.05;
/// Savitzky-Golay window of the inversion (s).
pub const SMOOTHING_S: f64 = 0.02;

pub const RATES_HZ: [f64; 4] = [10.0, 20.0, 30.0, 100.0];

/// A perturbation: bandwidth (Hz) and peak amplitude (mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Perturbation {
    pub bandwidth_hz: f64,
    pub peak_mm: f64,
}

pub const PERTURBATIONS: [Perturbation; 4] = [
    Perturbation {
        bandwidth_hz: 5.0,
        peak_mm: 1.0,
    },
    Perturbation {
        bandwidth_hz: 5.0,
        peak_mm: 8.0,
    },
    Perturbation {
        bandwidth_hz: 2.5,
        peak_mm: 4.0,
    },
    Perturbation {
        bandwidth_hz: 10.0,
        peak_mm: 4.0,
    },
];

impl Perturbation {
    pub fn key(&self) -> String {
        format!("{}hz-{}mm", self.bandwidth_hz, self.peak_mm)
    }
    /// The paper varied bandwidth "by changing the output rate of the displacement
    /// sequence" (so that "muscle velocity was proportional to the product of the bandwidth
    /// and amplitude"): one random sequence (seed) generated at [`BASE_BANDWIDTH_HZ`] over
    /// [`PERTURB_S`], replayed at this bandwidth ([`BandLimitedNoise::replayed_at`]).
    /// Returns the program and its RMS velocity (mm/s).
    pub fn program(&self, seed: u64) -> Result<(LengthProgram, f64), String> {
        let n = BandLimitedNoise::new(
            OPERATING_MM,
            self.peak_mm,
            BASE_BANDWIDTH_HZ,
            PERTURB_S,
            seed,
            PERTURB_START_S,
        )
        .and_then(|n| n.replayed_at(self.bandwidth_hz))
        .map_err(|e| e.to_string())?;
        let v = n.rms_velocity_mm_s();
        Ok((LengthProgram::BandLimited(n), v))
    }

    /// How long the perturbation lasts (s).
    pub fn duration_s(&self) -> f64 {
        PERTURB_S * BASE_BANDWIDTH_HZ / self.bandwidth_hz
    }

    /// Its trial's duration (s): half a second after the perturbation ends, as at 5 Hz.
    pub fn trial_s(&self) -> f64 {
        PERTURB_START_S + self.duration_s() + (TRIAL_S - PERTURB_START_S - PERTURB_S)
    }
}

/// How the muscle is stimulated in a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Stimulation {
    /// Nerve stimulation of every fibre: constant or random intervals (gamma, CV 0.3).
    Electrical { rate_hz: f64, random: bool },
    /// A pool of motor units recruited by a drive level (0-1), optionally drifting to
    /// `drift_to` during the perturbation (the trials screening must reject).
    Natural { drive: f64, drift_to: Option<f64> },
}

impl Stimulation {
    pub fn key(&self) -> String {
        match self {
            Stimulation::Electrical { rate_hz, random } => {
                format!("{}{}hz", if *random { "rand" } else { "const" }, rate_hz)
            }
            Stimulation::Natural {
                drive,
                drift_to: None,
            } => format!("natural{drive}"),
            Stimulation::Natural {
                drive,
                drift_to: Some(d),
            } => format!("natural{drive}to{d}"),
        }
    }
}

/// The motor-unit pool of natural activation: 10 units, recruitment thresholds 0-0.9 of the
/// drive, sizes growing with threshold (Henneman's size principle: weights ∝ 1.3^i,
/// normalised), firing 10 Hz at recruitment rising linearly to 30 Hz at full drive, with
/// gamma intervals (CV 0.15) and random phases: asynchronous.
pub const POOL_UNITS: usize = 10;

pub fn pool_weights() -> Vec<f64> {
    let w: Vec<f64> = (0..POOL_UNITS).map(|i| 1.3f64.powi(i as i32)).collect();
    let s: f64 = w.iter().sum();
    w.iter().map(|x| x / s).collect()
}

fn threshold(i: usize) -> f64 {
    0.9 * i as f64 / (POOL_UNITS - 1) as f64
}

/// A unit's firing rate at drive `d` (0 if not recruited).
pub fn unit_rate(i: usize, d: f64) -> f64 {
    let th = threshold(i);
    if d <= th {
        0.0
    } else {
        10.0 + 20.0 * ((d - th) / (1.0 - th)).min(1.0)
    }
}

fn drive_at(drive: f64, drift_to: Option<f64>, t: f64) -> f64 {
    match drift_to {
        None => drive,
        Some(d2) => {
            let u = ((t - PERTURB_START_S) / PERTURB_S).clamp(0.0, 1.0);
            drive + (d2 - drive) * u
        }
    }
}

/// The stimulated pool of a trial (seeded).
pub fn pool(stim: &Stimulation, seed: u64) -> Result<Pool, String> {
    match stim {
        Stimulation::Electrical { rate_hz, random } => {
            let s = if *random {
                SpikeTrain::random_interval(*rate_hz, 0.3, 0.0, stimulation_s(), seed)
            } else {
                SpikeTrain::constant_rate(*rate_hz, 0.0, stimulation_s())
            }
            .map_err(|e| e.to_string())?;
            Ok(Pool::single(s.times_s().to_vec()))
        }
        Stimulation::Natural { drive, drift_to } => {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let w = pool_weights();
            let mut units = Vec::new();
            for i in 0..POOL_UNITS {
                let mut t = rng.gen_range(0.0..0.1); // random phase: asynchronous
                let mut spikes = Vec::new();
                while t < TRIAL_S {
                    let r = unit_rate(i, drive_at(*drive, *drift_to, t));
                    if r > 0.0 {
                        spikes.push(t);
                        let cv: f64 = 0.15;
                        let shape = 1.0 / (cv * cv);
                        let g = rand_distr::Gamma::new(shape, 1.0 / (r * shape))
                            .map_err(|e| e.to_string())?;
                        t += g.sample(&mut rng);
                    } else {
                        t += 0.01; // not recruited: wait for the drive
                    }
                }
                units.push((w[i], spikes));
            }
            Ok(Pool { units })
        }
    }
}

/// One virtual recording: a stimulation under a length condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Length {
    Isometric(f64),
    Perturbed(Perturbation),
    /// Ramp (start, end, speed mm/s, start time).
    Ramp(f64, f64, f64, f64),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    pub name: String,
    pub stimulation: Option<Stimulation>,
    pub length: Length,
    pub duration_s: f64,
}

/// A recorded trace: time, muscle-tendon length and force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recorded {
    pub length_mm: Vec<f64>,
    pub force_n: Vec<f64>,
}

struct SimTask<'a> {
    trial: &'a Trial,
    muscle: &'a HuxleyParams,
    perturbation_seed: u64,
    base_seed: u64,
}

impl Task for SimTask<'_> {
    type Output = Recorded;
    fn key(&self) -> String {
        format!("perreault/recording/{}", self.trial.name)
    }
    fn fingerprint(&self) -> String {
        format!(
            "v2|{}|{}|{}",
            serde_json::to_string(self.trial).expect("serialises"),
            serde_json::to_string(self.muscle).expect("serialises"),
            self.perturbation_seed
        )
    }
    fn spec(&self) -> Option<String> {
        Some(serde_json::to_string(self.trial).expect("trials serialise"))
    }
    fn run(&self, seed: u64) -> Result<Recorded, String> {
        let m = Huxley::new(*self.muscle).map_err(|e| e.to_string())?;
        let prog = match &self.trial.length {
            Length::Isometric(l) => LengthProgram::constant(*l).map_err(|e| e.to_string())?,
            Length::Perturbed(p) => p.program(self.perturbation_seed)?.0,
            Length::Ramp(a, b, v, t0) => {
                LengthProgram::ramp(*a, *b, *v, *t0).map_err(|e| e.to_string())?
            }
        };
        // a stimulation pattern is the same spike train in its isometric and its movement
        // trials (the paper applied each pattern in both): its seed is the pattern's
        let pool = match &self.trial.stimulation {
            Some(s) => pool(
                s,
                crate::task_seed(
                    self.base_seed,
                    &format!("perreault/stimulation/{}", s.key()),
                ),
            )?,
            None => Pool { units: vec![] },
        };
        let tr = m
            .simulate(&prog, &pool, self.trial.duration_s, RATE_HZ)
            .map_err(|e| e.to_string())?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x006e_6f69_7365);
        let noise = Normal::new(0.0, NOISE_N).map_err(|e| e.to_string())?;
        Ok(Recorded {
            length_mm: tr.column("length_mm").expect("length").to_vec(),
            force_n: tr
                .column("force_N")
                .expect("force")
                .iter()
                .map(|f| f + noise.sample(&mut rng))
                .collect(),
        })
    }
}

fn electrical_patterns() -> Vec<Stimulation> {
    let mut v = Vec::new();
    for random in [false, true] {
        for &r in &RATES_HZ {
            v.push(Stimulation::Electrical { rate_hz: r, random });
        }
    }
    v
}

/// Natural-activation trials: five drive levels under the 5 Hz perturbations, plus four
/// trials whose drive drifts by +0.3 during the perturbation.
pub fn natural_trials() -> Vec<(Stimulation, Perturbation)> {
    let mut v = Vec::new();
    for p in [PERTURBATIONS[0], PERTURBATIONS[1]] {
        for d in [0.3, 0.45, 0.6, 0.75, 0.9] {
            v.push((
                Stimulation::Natural {
                    drive: d,
                    drift_to: None,
                },
                p,
            ));
        }
        for d in [0.3, 0.5] {
            v.push((
                Stimulation::Natural {
                    drive: d,
                    drift_to: Some(d + 0.3),
                },
                p,
            ));
        }
    }
    v
}

/// Every virtual recording of the study.
pub fn trials() -> Vec<Trial> {
    let mut t = Vec::new();
    // standard experiments for the Hill parameters
    for l in [49.0, 53.0, 57.0, 61.0, 65.0, 69.0] {
        t.push(Trial {
            name: format!("tetanus-{l}mm"),
            stimulation: Some(Stimulation::Electrical {
                rate_hz: 100.0,
                random: false,
            }),
            length: Length::Isometric(l),
            duration_s: 1.2,
        });
    }
    t.push(Trial {
        name: "passive-stretch".into(),
        stimulation: None,
        length: Length::Ramp(45.0, 80.0, 3.5, 0.5),
        duration_s: 10.5,
    });
    for step in [0.5, 1.0] {
        t.push(Trial {
            name: format!("release-{step}mm"),
            stimulation: Some(Stimulation::Electrical {
                rate_hz: 100.0,
                random: false,
            }),
            length: Length::Ramp(OPERATING_MM, OPERATING_MM - step, step / 0.002, 0.8),
            duration_s: 0.95,
        });
    }
    for v in [10.0, 30.0, 60.0, 100.0] {
        t.push(Trial {
            name: format!("ramp-{v}mm-per-s"),
            stimulation: Some(Stimulation::Electrical {
                rate_hz: 100.0,
                random: false,
            }),
            length: Length::Ramp(OPERATING_MM + 5.0, OPERATING_MM - 5.0, v, 0.8),
            duration_s: 0.8 + 10.0 / v + 0.05,
        });
    }
    // the paper's protocols
    for s in electrical_patterns() {
        t.push(Trial {
            name: format!("{}-iso", s.key()),
            stimulation: Some(s.clone()),
            length: Length::Isometric(OPERATING_MM),
            // the activation inverted from it drives every movement trial of the pattern,
            // the longest (the 2.5 Hz replay) included
            duration_s: stimulation_s(),
        });
        for p in PERTURBATIONS {
            t.push(Trial {
                name: format!("{}-{}", s.key(), p.key()),
                stimulation: Some(s.clone()),
                length: Length::Perturbed(p),
                duration_s: p.trial_s(),
            });
        }
    }
    // natural trials are perturbed at the base bandwidth only: their pools cover TRIAL_S
    for (s, p) in natural_trials() {
        debug_assert_eq!(p.trial_s(), TRIAL_S);
        t.push(Trial {
            name: format!("{}-{}", s.key(), p.key()),
            stimulation: Some(s),
            length: Length::Perturbed(p),
            duration_s: p.trial_s(),
        });
    }
    t
}

/// The fitted Hill model and its estimates.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Estimated {
    pub params: TwoElementParams,
    /// (parameter, value, standard error) per fitted parameter, in fitting order.
    pub estimates: Vec<(String, f64, f64)>,
}

fn get<'a>(trials: &[Trial], rec: &'a [Recorded], name: &str) -> (&'a Recorded, f64) {
    let i = trials
        .iter()
        .position(|t| t.name == name)
        .expect("known trial");
    (&rec[i], trials[i].duration_s)
}

fn times(n: usize) -> Vec<f64> {
    (0..n).map(|i| i as f64 / RATE_HZ).collect()
}

/// Estimate the two-element model from the standard experiments, in the usual order:
/// passive (the slow stretch without stimulation), force-length (tetanic plateaus at six
/// lengths), series elasticity (quick releases during a tetanus), force-velocity (shortening
/// ramps during a tetanus). Muscle-tendon lengths are absolute here (offset 0); the
/// geometry (l_opt, tendon slack, pennation) is the preset's, which the virtual muscle
/// shares; the eccentric force-velocity branch is not fitted (the preset's).
pub fn estimate(trials: &[Trial], rec: &[Recorded]) -> Result<Estimated, String> {
    let mut p = presets::cat_soleus();
    p.pe_scale = 0.02;
    let mut estimates = Vec::new();
    let steady = |name: &str, from: f64, to: f64, act: f64, v: f64| {
        let (r, _) = get(trials, rec, name);
        let t = times(r.force_n.len());
        let k: Vec<usize> = (0..t.len())
            .filter(|&i| t[i] >= from && t[i] <= to)
            .step_by(5)
            .collect();
        SteadyWindow {
            name: name.into(),
            activation: act,
            lengths_mm: k.iter().map(|&i| r.length_mm[i]).collect(),
            velocities_mm_per_s: vec![v; k.len()],
            forces_n: k.iter().map(|&i| r.force_n[i]).collect(),
            weight: 1.0,
        }
    };
    let trace = |name: &str, from: f64, to: f64| {
        let (r, _) = get(trials, rec, name);
        let t = times(r.force_n.len());
        let k: Vec<usize> = (0..t.len())
            .filter(|&i| t[i] >= from && t[i] <= to)
            .collect();
        TraceWindow {
            name: name.into(),
            activation: TraceActivation::Constant(1.0),
            times_s: k.iter().map(|&i| t[i]).collect(),
            lengths_mm: k.iter().map(|&i| r.length_mm[i]).collect(),
            forces_n: k.iter().map(|&i| r.force_n[i]).collect(),
            weight: 1.0,
            integrator: TraceIntegrator::Rk4 { step_s: 1e-4 },
            rest_samples: 0,
            boundary: myolab_fit::hill::TraceBoundary::Length,
        }
    };
    let free = |name: &str, bound: Bound, initial: f64| FreeParameter {
        name: name.into(),
        bound,
        initial,
    };
    let stages: Vec<(Vec<FreeParameter>, Vec<SteadyWindow>, Vec<TraceWindow>)> = vec![
        (
            vec![
                free("pe_scale", Bound::Positive, 0.02),
                free("pe_shape", Bound::Positive, 5.0),
            ],
            vec![steady("passive-stretch", 0.6, 10.5, 0.0, 3.5)],
            vec![],
        ),
        (
            vec![
                free("f_max_n", Bound::Positive, 25.0),
                free("fl_omega", Bound::Interval(0.3, 3.0), 1.26),
            ],
            [49.0, 53.0, 57.0, 61.0, 65.0, 69.0]
                .iter()
                .map(|l| steady(&format!("tetanus-{l}mm"), 0.8, 1.2, 1.0, 0.0))
                .collect(),
            vec![],
        ),
        (
            vec![free(
                "tendon_strain_at_fmax",
                Bound::Interval(0.005, 0.2),
                0.046,
            )],
            vec![],
            // the force drop during the release and 3 ms after it: the series compliance
            // (the later recovery is the CE's, and a Huxley muscle recovers faster than a
            // Hill model can)
            vec![
                trace("release-0.5mm", 0.78, 0.805),
                trace("release-1mm", 0.78, 0.805),
            ],
        ),
        (
            vec![
                free("v_max_lopt_per_s", Bound::Interval(0.5, 20.0), 4.65),
                free("fv_curvature", Bound::Interval(0.02, 2.0), p.fv_curvature),
            ],
            vec![],
            [10.0, 30.0, 60.0, 100.0]
                .iter()
                .map(|v| trace(&format!("ramp-{v}mm-per-s"), 0.75, 10.0))
                .collect(),
        ),
    ];
    for (free, steady, trace) in stages {
        let problem = HillFit {
            base: p,
            length_offset_mm: 0.0,
            stimulus_activation: None,
            history: None,
            free,
            steady,
            trace,
        };
        let r = problem.run(Options::default()).map_err(|e| e.to_string())?;
        for (k, f) in problem.free.iter().enumerate() {
            estimates.push((f.name.clone(), r.fit.params[k], r.fit.std_errors[k]));
        }
        p = r.params;
    }
    Ok(Estimated {
        params: p,
        estimates,
    })
}

/// The activation inverted from an isometric force record (Perreault et al. II.E).
pub fn invert(m: &TwoElement, r: &Recorded) -> Result<ActivationSignal, String> {
    let t = times(r.force_n.len());
    let f = savitzky_golay(&t, &r.force_n, SMOOTHING_S, 2).map_err(|e| e.to_string())?;
    let a: Vec<f64> = (0..t.len())
        .map(|k| {
            m.invert_activation(r.length_mm[k], 0.0, f.values[k], f.derivatives[k], 2.0)
                .activation
        })
        .collect();
    ActivationSignal::prescribed(t, a).map_err(|e| e.to_string())
}

/// The samples of a trial's scoring window: its perturbation.
fn window_idx(n: usize, p: Perturbation) -> Vec<usize> {
    let t = times(n);
    let end = PERTURB_START_S + p.duration_s();
    (0..n)
        .filter(|&k| t[k] >= PERTURB_START_S && t[k] <= end)
        .collect()
}

/// One scored movement trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scored {
    pub trial: String,
    pub stimulation: Stimulation,
    pub perturbation: Perturbation,
    pub rms_velocity_mm_per_s: f64,
    pub percent_rms: f64,
    /// Mean force before the perturbation (N), the paper's force level.
    pub force_level_n: f64,
}

/// The screening of one natural trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Screening {
    pub trial: String,
    pub drifting: bool,
    pub percent_rms: f64,
    pub accepted: bool,
    /// Share of the fitted force per reference (10, 20, 30 Hz) and the pool's true share.
    pub estimated_share: Vec<f64>,
    pub true_share: Vec<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PerreaultResults {
    pub virtual_muscle: HuxleyParams,
    pub estimated: Estimated,
    pub electrical: Vec<Scored>,
    pub natural: Vec<Scored>,
    pub screening: Vec<Screening>,
    pub threshold_percent: f64,
    /// Run statistics, kept out of `results.json` (see [`crate::bluemel::StudyResults`]).
    #[serde(skip)]
    pub tasks_run: usize,
    #[serde(skip)]
    pub tasks_loaded: usize,
    #[serde(skip)]
    pub warnings: Vec<String>,
}

/// The pool's true share of force per reference rate: each recruited unit's weight times
/// its steady activation, binned to the nearest of 10, 20, 30 Hz.
pub fn true_share(m: &Huxley, drive: f64) -> Vec<f64> {
    let w = pool_weights();
    let mut share = [0.0; 3];
    for i in 0..POOL_UNITS {
        let r = unit_rate(i, drive);
        if r == 0.0 {
            continue;
        }
        // the unit's activation at the mean calcium of its train, r·τ_c (each spike adds
        // 1): an approximation of its time-averaged activation, good enough to bin force
        let a = m.activation_of_calcium(r * m.params().calcium_tau_s);
        let bin = ((r / 10.0).round() as usize).clamp(1, 3) - 1;
        share[bin] += w[i] * a;
    }
    let s: f64 = share.iter().sum();
    share.iter().map(|x| x / s.max(1e-300)).collect()
}

/// What every remote worker of the study needs besides a trial (the task's spec).
#[derive(Serialize, Deserialize)]
struct Context {
    muscle: HuxleyParams,
    perturbation_seed: u64,
    base_seed: u64,
}

/// The worker's side of a remote run ([`crate::run_specs`]): `context` holds the virtual
/// muscle and the seeds, each spec is a [`Trial`].
pub fn run_specs(
    context: &str,
    specs: &[(String, u64)],
) -> Result<Vec<(String, String)>, StudyError> {
    let ctx: Context = crate::decode_context(context)?;
    specs
        .iter()
        .map(|(text, seed)| {
            let trial: Trial = serde_json::from_str(text).map_err(|e| crate::bad_spec(text, e))?;
            let task = SimTask {
                trial: &trial,
                muscle: &ctx.muscle,
                perturbation_seed: ctx.perturbation_seed,
                base_seed: ctx.base_seed,
            };
            crate::run_rebuilt(&task, *seed)
        })
        .collect()
}

/// Run the study.
pub fn run(
    muscle: &HuxleyParams,
    perturbation_seed: u64,
    runner: &Runner,
    threshold: f64,
) -> Result<PerreaultResults, StudyError> {
    let runner = &runner.in_study("perreault", || {
        serde_json::to_string(&Context {
            muscle: *muscle,
            perturbation_seed,
            base_seed: runner.base_seed,
        })
        .expect("contexts serialise")
    });
    let trials = trials();
    let tasks: Vec<SimTask> = trials
        .iter()
        .map(|trial| SimTask {
            trial,
            muscle,
            perturbation_seed,
            base_seed: runner.base_seed,
        })
        .collect();
    let (rec, stats) = runner.run(&tasks)?;
    let fail = |key: &str, message: String| StudyError::Task {
        key: key.into(),
        message,
    };
    let estimated = estimate(&trials, &rec).map_err(|e| fail("perreault/estimate", e))?;
    let hill =
        TwoElement::new(estimated.params).map_err(|e| fail("perreault/estimate", e.to_string()))?;
    let hux = Huxley::new(*muscle).map_err(|e| fail("perreault/muscle", e.to_string()))?;
    let mut electrical = Vec::new();
    for s in electrical_patterns() {
        let (iso, _) = get(&trials, &rec, &format!("{}-iso", s.key()));
        let act = invert(&hill, iso).map_err(|e| fail(&s.key(), e))?;
        for p in PERTURBATIONS {
            let name = format!("{}-{}", s.key(), p.key());
            let (r, _) = get(&trials, &rec, &name);
            electrical.push(
                score(&hill, r, &act, &name, s.clone(), p, perturbation_seed)
                    .map_err(|e| fail(&name, e))?,
            );
        }
    }
    let mut natural = Vec::new();
    let mut screening = Vec::new();
    for (s, p) in natural_trials() {
        let name = format!("{}-{}", s.key(), p.key());
        let (r, _) = get(&trials, &rec, &name);
        // constant activation matching the force before the perturbation
        let idx: Vec<usize> = times(r.force_n.len())
            .iter()
            .enumerate()
            .filter(|(_, &t)| (1.0..1.5).contains(&t))
            .map(|(k, _)| k)
            .collect();
        let f0 = idx.iter().map(|&k| r.force_n[k]).sum::<f64>() / idx.len() as f64;
        let a = hill
            .invert_activation(OPERATING_MM, 0.0, f0, 0.0, 2.0)
            .activation;
        let act = ActivationSignal::prescribed(vec![0.0, TRIAL_S], vec![a, a])
            .map_err(|e| fail(&name, e.to_string()))?;
        natural.push(
            score(&hill, r, &act, &name, s.clone(), p, perturbation_seed)
                .map_err(|e| fail(&name, e))?,
        );
        // screening against constant 10, 20, 30 Hz under the same perturbation
        let w = window_idx(r.force_n.len(), p);
        let refs: Vec<Vec<f64>> = [10.0, 20.0, 30.0]
            .iter()
            .map(|rate| {
                let (x, _) = get(&trials, &rec, &format!("const{rate}hz-{}", p.key()));
                w.iter().map(|&k| x.force_n[k]).collect()
            })
            .collect();
        let b: Vec<f64> = w.iter().map(|&k| r.force_n[k]).collect();
        let sol = nnls(&refs, &b).map_err(|e| fail(&name, e.to_string()))?;
        let fitted: Vec<f64> = (0..b.len())
            .map(|i| (0..3).map(|j| sol.x[j] * refs[j][i]).sum())
            .collect();
        let e = percent_rms(&b, &fitted).map_err(|e| fail(&name, e.to_string()))?;
        let means: Vec<f64> = (0..3)
            .map(|j| sol.x[j] * refs[j].iter().sum::<f64>() / b.len() as f64)
            .collect();
        let tot: f64 = means.iter().sum();
        let (drive, drifting) = match &s {
            Stimulation::Natural { drive, drift_to } => (*drive, drift_to.is_some()),
            _ => unreachable!("natural trials"),
        };
        screening.push(Screening {
            trial: name,
            drifting,
            percent_rms: e,
            accepted: e <= threshold,
            estimated_share: means.iter().map(|m| m / tot.max(1e-300)).collect(),
            true_share: true_share(&hux, drive),
        });
    }
    Ok(PerreaultResults {
        virtual_muscle: *muscle,
        estimated,
        electrical,
        natural,
        screening,
        threshold_percent: threshold,
        tasks_run: stats.ran,
        tasks_loaded: stats.loaded,
        warnings: stats.warnings,
    })
}

fn score(
    hill: &TwoElement,
    r: &Recorded,
    act: &ActivationSignal,
    name: &str,
    stimulation: Stimulation,
    p: Perturbation,
    seed: u64,
) -> Result<Scored, String> {
    let t = times(r.force_n.len());
    let smooth = savitzky_golay(&t, &r.length_mm, SMOOTHING_S, 2).map_err(|e| e.to_string())?;
    let pred = force_at_samples(hill, &t, &smooth.values, act, 1e-4)?;
    let w = window_idx(t.len(), p);
    let meas: Vec<f64> = w.iter().map(|&k| r.force_n[k]).collect();
    let model: Vec<f64> = w.iter().map(|&k| pred[k]).collect();
    let pre: Vec<f64> = (0..t.len())
        .filter(|&k| (1.0..1.5).contains(&t[k]))
        .map(|k| r.force_n[k])
        .collect();
    Ok(Scored {
        trial: name.into(),
        stimulation,
        perturbation: p,
        rms_velocity_mm_per_s: p.program(seed)?.1,
        percent_rms: percent_rms(&meas, &model).map_err(|e| e.to_string())?,
        force_level_n: pre.iter().sum::<f64>() / pre.len() as f64,
    })
}

/// Least-squares line `y = a + b·x` and its R².
pub fn linear_fit(x: &[f64], y: &[f64]) -> (f64, f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    let b = sxy / sxx;
    (
        my - b * mx,
        b,
        if syy > 0.0 {
            sxy * sxy / (sxx * syy)
        } else {
            1.0
        },
    )
}
