//! `characterize --model van_soest_hatze`: the lab's model ([`crate::van_soest_hatze`])
//! fitted to a muscle's own recordings, its estimated parameters (the ten Reuvers &
//! Kistemaker estimate: `fmax`, `lce_opt`, `lsee0`, `ksee`, `lpee0`, `kpee`, `a`, `b`,
//! `tact`, `tdeact`) free, the shape constants fixed at theirs.
//!
//! Each recording is compared on its **absolute** force, as the accuracy paper scores it,
//! from 0.1 s before its first pulse train to the end of its accuracy window
//! ([`crate::score::window`]); it is simulated from 0.2 s before that train (at rest, in
//! force equilibrium at that sample's length: the recordings hold their length before they
//! are stimulated). Stages, each a Levenberg-Marquardt fit of what its recordings determine,
//! the next starting from the last:
//! 1. `isometric`: `fmax`, `lce_opt`, `lsee0`, `tact`, `tdeact` from the isometric trials;
//! 2. `series_elasticity`: `ksee`, `lsee0` from the quick releases;
//! 3. `passive`: `lpee0`, `kpee` from the resting forces at the recordings' resting lengths
//!    (the model at rest, no simulation), started again from the data with the fitted SEE;
//! 4. `force_velocity`: `a`, `b` from the ramps (step-ramps, isovelocity);
//! 5. `joint`: all but the PEE's two from every recording and the resting forces (the PEE
//!    stays as the passive stage left it: freed in the joint fit it trades its slack length
//!    against its stiffness along a valley without a bottom on rat 1's recordings).
//!
//! Each resting force (the mean of a recording's samples before its first stimulus) is one
//! residual, weighted by the square root of the samples it is the mean of.
//!
//! Starts from the data, not from another muscle's values: `fmax` 1.1 times the largest
//! force developed in a stimulated recording; the SEE stiffness from each quick release's force
//! step over its length step (`k = ΔF/ΔL = 2·√(ksee·F)` at the mean force `F`: the CE barely
//! moves within the step); `lce_opt` from the width of the isometric trials' peak force
//! against their length (a parabola of half-width `w·lce_opt`), else 0.3 of the length of the
//! largest force (an assumed fibre-to-muscle-tendon ratio); `lsee0` so that the CE is at its
//! optimum at that length; `a = 0.41·fmax` and `b = 5.2·lce_opt` per s (van Soest & Bobbert's
//! normalised values, 1993); `tact = tdeact = 40 ms`; the PEE from the line
//! `√F = √kpee·(l_CE − lpee0)` through the larger resting forces against the CE lengths at
//! rest (where the resting force rises with length; else slack to `1.2·lce_opt`, 2 % of
//! `fmax` at `1.5·lce_opt`). Every stage
//! keeps each parameter within a decade of its start (lengths: a factor of 3, `kpee`: 100),
//! and a value
//! that ends on such a bound is a problem. Given values (`--given NAME=VALUE`) replace starts
//! and are not fitted.

use crate::error::{Error, Result};
use crate::muscle::{Kind, MuscleRecording};
use myolab_core::model::van_soest_hatze::{Tolerance, VanSoestHatze, VanSoestHatzeParams};
use myolab_fit::{levenberg_marquardt, Bound, Fit, Options as LmOptions, Residuals};
use serde::Serialize;

/// The parameters characterize estimates, in this order (the core's one table).
pub const ESTIMATED: [&str; 10] = VanSoestHatzeParams::ESTIMATED;

fn get(p: &VanSoestHatzeParams, name: &str) -> f64 {
    p.estimated(name)
        .unwrap_or_else(|| unreachable!("not an estimated parameter: {name}"))
}

fn set(p: &mut VanSoestHatzeParams, name: &str, v: f64) {
    *p.estimated_mut(name)
        .unwrap_or_else(|| unreachable!("not an estimated parameter: {name}")) = v;
}

/// One recording as the fit sees it: SI lengths, the simulated span, the compared samples.
struct Piece {
    time_s: Vec<f64>,
    lmtc_m: Vec<f64>,
    force_n: Vec<f64>,
    trains: Vec<(f64, f64)>,
    /// Indices (into the span) of the compared samples.
    compared: std::ops::Range<usize>,
}

fn piece(r: &MuscleRecording, offset_mm: f64) -> Option<Piece> {
    let trains = r.trains();
    let first = trains.first()?.0;
    let (t0, t1) = (r.time_s[0], r.time_s[r.time_s.len() - 1]);
    let w = crate::score::window(r.kind, &trains, t0, t1);
    let start = r.time_s.partition_point(|&t| t < first - 0.2);
    let end = r.time_s.partition_point(|&t| t <= w[1]);
    let from = r.time_s.partition_point(|&t| t < first - 0.1).max(start);
    (end > from + 1).then(|| Piece {
        time_s: r.time_s[start..end].to_vec(),
        lmtc_m: r.length_mm[start..end]
            .iter()
            .map(|l| (l + offset_mm) * 1e-3)
            .collect(),
        force_n: r.force_n[start..end].to_vec(),
        trains,
        compared: from - start..end - start,
    })
}

/// The least-squares problem of one stage: `free` of [`ESTIMATED`] over `pieces`, or, for
/// the passive stage, the resting forces `rest` (MTC length m, force N).
struct Problem<'a> {
    base: VanSoestHatzeParams,
    free: Vec<&'static str>,
    pieces: Vec<&'a Piece>,
    rest: Vec<(f64, f64, f64)>,
    tolerance: Tolerance,
}

impl Problem<'_> {
    fn params(&self, x: &[f64]) -> VanSoestHatzeParams {
        let mut p = self.base;
        for (n, v) in self.free.iter().zip(x) {
            set(&mut p, n, *v);
        }
        p
    }
}

impl Residuals for Problem<'_> {
    fn n_residuals(&self) -> usize {
        self.rest.len() + self.pieces.iter().map(|p| p.compared.len()).sum::<usize>()
    }

    fn residuals(&self, x: &[f64], r: &mut [f64]) -> std::result::Result<(), String> {
        let m = VanSoestHatze::new(self.params(x)).map_err(|e| e.to_string())?;
        let mut k = 0;
        for &(l, f, w) in &self.rest {
            let lc = m
                .equilibrium(l, m.params().gamma_0)
                .map_err(|e| e.to_string())?;
            r[k] = w * (m.output_force(l, lc) - f);
            k += 1;
        }
        for p in &self.pieces {
            let s = m
                .simulate(&p.time_s, &p.lmtc_m, &p.trains, self.tolerance)
                .map_err(|e| e.to_string())?;
            for i in p.compared.clone() {
                r[k] = s.fsee_n[i] - p.force_n[i];
                k += 1;
            }
        }
        Ok(())
    }
}

/// How far a stage may take a parameter from its start from the data (a factor either way):
/// 3 for the lengths, 100 for `kpee` (its start from a slack length estimated to a few
/// tenths of a millimetre moves it by the square of that error), 10 for the rest.
fn bound_factor(name: &str) -> f64 {
    match name {
        "lce_opt" | "lsee0" | "lpee0" => 3.0,
        "kpee" => 100.0,
        _ => 10.0,
    }
}

/// One stage's result, for the report.
#[derive(Debug, Clone, Serialize)]
pub struct StageReport {
    pub name: &'static str,
    pub recordings: usize,
    pub parameters: Vec<&'static str>,
    pub rmse_n: f64,
    pub iterations: usize,
    pub converged: bool,
    pub reason: &'static str,
}

/// What `characterize --model van_soest_hatze` returns.
#[derive(Debug, Clone, Serialize)]
pub struct Characterization {
    /// The estimates (all parameters, SI, the authors' names).
    pub parameters: VanSoestHatzeParams,
    /// Standard errors of the free parameters of the joint fit, by name.
    pub std_errors: Vec<(&'static str, f64)>,
    /// The starting values from the data, by name.
    pub start: Vec<(&'static str, f64)>,
    pub given: Vec<(String, f64)>,
    pub stages: Vec<StageReport>,
    /// Problems that make the fit untrustworthy (empty when none).
    pub problems: Vec<String>,
    /// Parameters the recordings cannot determine, and why (not problems of the fit: the
    /// element they belong to exerts no force the recordings show).
    pub undetermined: Vec<String>,
    /// Per recording: file, kind, RMS difference over its compared span (% of the fitted
    /// fmax).
    pub recordings: Vec<(String, Kind, f64)>,
}

/// Starting values from the recordings ([the module's rules](self)).
fn start_from_data(recs: &[MuscleRecording], offset_mm: f64) -> VanSoestHatzeParams {
    let mut p = VanSoestHatzeParams::RAT1_IMPROVED; // the shape constants only: every
                                                    // estimated value is set below
    let iso: Vec<&MuscleRecording> = recs.iter().filter(|r| r.kind.is_isometric()).collect();
    let developed =
        |r: &MuscleRecording| r.force_n.iter().fold(f64::MIN, |m, &f| m.max(f)) - r.baseline_n;
    // over every stimulated recording (the isometric trials among them)
    let peak = recs
        .iter()
        .filter(|r| !r.stimuli_s.is_empty())
        .map(developed)
        .fold(0.0_f64, f64::max);
    p.fmax = 1.1 * peak.max(1e-3);
    // SEE stiffness from the quick releases' force steps: the largest change of length within
    // 2 ms under stimulation (50 ms after the first stimulus, before the last), the force's
    // drop to its lowest within 3 ms after that step, against the length's change over it
    let mut ks = Vec::new();
    for r in recs.iter().filter(|r| r.kind == Kind::QuickRelease) {
        let n = r.time_s.len();
        let (Some(&first), Some(&last)) = (r.stimuli_s.first(), r.stimuli_s.last()) else {
            continue;
        };
        let at = |t: f64| r.time_s.partition_point(|&x| x < t).min(n - 1);
        let l = crate::muscle::median5(&r.length_mm);
        let mut best = (0.0, 0usize);
        for k in at(first + 0.05)..at(last) {
            let j = at(r.time_s[k] + 0.002);
            let d = (l[j] - l[k]).abs();
            if d > best.0 {
                best = (d, k);
            }
        }
        let (_, i) = best;
        if i < 2 {
            continue;
        }
        let before = i - 2;
        let after = at(r.time_s[i] + 0.004);
        let end = at(r.time_s[i] + 0.005);
        let dl_mm = l[after] - l[before];
        let f_low = r.force_n[i..=end]
            .iter()
            .fold(f64::INFINITY, |m, &f| m.min(f));
        let df = f_low - r.force_n[before];
        let f_mean = r.force_n[before] + 0.5 * df;
        // a release (or stretch) whose force moved with it, at a force worth the name
        if dl_mm.abs() > 0.0 && df / dl_mm > 0.0 && f_mean > 0.1 * r.force_n[before].max(0.0) {
            let k = df / (dl_mm * 1e-3);
            ks.push(k * k / (4.0 * f_mean));
        }
    }
    ks.sort_by(f64::total_cmp);
    // without quick releases: a tendon that stretches 4 % of 2·lce_opt at fmax (assumed)
    let ksee_guess = ks.get(ks.len() / 2).copied();
    // the isometric trials' peak developed force against their length: the longest train per
    // length
    let mut by_length: Vec<(f64, f64)> = iso
        .iter()
        .map(|r| ((r.rest_length_mm() + offset_mm) * 1e-3, developed(r)))
        .collect();
    by_length.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut tops: Vec<(f64, f64)> = Vec::new();
    for (l, f) in by_length {
        match tops.last_mut() {
            Some(t) if (l - t.0).abs() < 2e-4 => t.1 = t.1.max(f),
            _ => tops.push((l, f)),
        }
    }
    let l_best = tops
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|t| t.0)
        .or_else(|| {
            recs.first()
                .map(|r| (r.rest_length_mm() + offset_mm) * 1e-3)
        })
        .unwrap_or(0.04);
    let width = (tops.len() >= 3)
        .then(|| parabola(&tops))
        .flatten()
        .filter(|&(_, c2, fp)| c2 < 0.0 && fp > 0.0)
        .map(|(_, c2, fp)| (-fp / c2).sqrt());
    p.lce_opt = match width {
        Some(w) if w / p.w > 0.05 * l_best && w / p.w < 0.8 * l_best => w / p.w,
        _ => 0.3 * l_best,
    };
    p.ksee = ksee_guess.unwrap_or(p.fmax / (0.04 * 2.0 * p.lce_opt).powi(2));
    p.lsee0 = (l_best - p.lce_opt - (p.fmax / p.ksee).sqrt()).max(0.1 * l_best);
    p.a = 0.41 * p.fmax;
    p.b = 5.2 * p.lce_opt;
    p.tact = 0.04;
    p.tdeact = 0.04;
    let rest = resting(recs, offset_mm);
    pee_start(&mut p, &rest);
    p
}

/// Each recording's resting length (MTC, m), resting force (N) and the weight of that force
/// as a residual: the square root of the samples it is the mean of, so that it counts as
/// those samples would.
fn resting(recs: &[MuscleRecording], offset_mm: f64) -> Vec<(f64, f64, f64)> {
    recs.iter()
        .map(|r| {
            (
                (r.rest_length_mm() + offset_mm) * 1e-3,
                r.baseline_n,
                (r.rest_samples.max(1) as f64).sqrt(),
            )
        })
        .collect()
}

/// The PEE's start from the resting forces against the CE lengths at rest (the SEE barely
/// stretched, at `p`'s `lsee0` and `ksee`): the line `√F = √kpee·(l − lpee0)` through the
/// points with a tenth or more of the largest resting force; where the resting force does not
/// rise with length, slack up to 1.2·lce_opt and 2 % of fmax at 1.5·lce_opt.
fn pee_start(p: &mut VanSoestHatzeParams, rest: &[(f64, f64, f64)]) {
    let mut ce: Vec<(f64, f64)> = rest
        .iter()
        .map(|&(l, f, _)| {
            let f = f.max(0.0);
            (l - p.lsee0 - (f / p.ksee).sqrt(), f)
        })
        .collect();
    ce.sort_by(|a, b| a.0.total_cmp(&b.0));
    let rises = match (ce.first(), ce.last()) {
        (Some(s), Some(l)) => l.1 > s.1 + 0.002 * p.fmax && l.0 > s.0 + 0.01 * p.lce_opt,
        _ => false,
    };
    // √F = √kpee·(l − lpee0) is a line: fitted through the rest points that carry a tenth or
    // more of the largest resting force
    let top = ce.iter().fold(0.0_f64, |m, c| m.max(c.1));
    let pts: Vec<(f64, f64)> = ce
        .iter()
        .filter(|c| c.1 >= 0.1 * top)
        .map(|c| (c.0, c.1.sqrt()))
        .collect();
    let line = (pts.len() >= 2).then(|| {
        let n = pts.len() as f64;
        let (mx, my) = (
            pts.iter().map(|p| p.0).sum::<f64>() / n,
            pts.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let slope = sxy / sxx;
        (slope, mx - my / slope)
    });
    if let (true, Some((slope, l0))) = (rises, line.filter(|l| l.0 > 0.0 && l.0.is_finite())) {
        p.lpee0 = l0.min(ce[ce.len() - 1].0 - 0.01 * p.lce_opt);
        p.kpee = slope * slope;
    } else {
        p.lpee0 = 1.2 * p.lce_opt;
        p.kpee = 0.02 * p.fmax / (0.3 * p.lce_opt).powi(2);
    }
}

/// Least-squares parabola `c0 + c1·x + c2·x²` through `pts`; returns (vertex x, c2, value at
/// the vertex).
fn parabola(pts: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let xm = pts.iter().map(|p| p.0).sum::<f64>() / pts.len() as f64;
    let mut a = vec![vec![0.0; 3]; 3];
    let mut b = vec![0.0; 3];
    for &(x, y) in pts {
        let u = [1.0, x - xm, (x - xm) * (x - xm)];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += u[i] * u[j];
            }
            b[i] += u[i] * y;
        }
    }
    let c = myolab_fit::solve(a, b)?;
    if c[2] == 0.0 {
        return None;
    }
    let v = -c[1] / (2.0 * c[2]);
    Some((xm + v, c[2], c[0] + c[1] * v + c[2] * v * v))
}

/// Fit the lab's model to `recs`. `given`: values that replace starts and stay fixed;
/// `progress`: told each stage as it starts and ends.
pub fn characterize(
    recs: &[MuscleRecording],
    given: &[(String, f64)],
    offset_mm: f64,
    progress: Option<fn(&str)>,
) -> Result<Characterization> {
    let tell = |s: String| {
        if let Some(p) = progress {
            p(&s);
        }
    };
    for (k, v) in given {
        if !ESTIMATED.contains(&k.as_str()) {
            return Err(Error::Config(crate::ConfigError::new(
                "",
                "given",
                format!(
                    "`{k}` is not a parameter characterize estimates for van_soest_hatze (one of {})",
                    ESTIMATED.join(", ")
                ),
            )));
        }
        if !(v.is_finite() && *v > 0.0) {
            return Err(Error::Config(crate::ConfigError::new(
                "",
                "given",
                format!("{k} = {v}: must be finite and > 0"),
            )));
        }
    }
    let mut p = start_from_data(recs, offset_mm);
    for (k, v) in given {
        set(
            &mut p,
            ESTIMATED
                .iter()
                .find(|n| **n == k.as_str())
                .expect("checked"),
            *v,
        );
    }
    let mut start: Vec<(&'static str, f64)> = ESTIMATED.iter().map(|n| (*n, get(&p, n))).collect();
    VanSoestHatze::new(p)
        .map_err(|e| Error::Characterize(format!("the start from the data: {e}")))?;
    let pieces: Vec<(usize, Piece)> = recs
        .iter()
        .enumerate()
        .filter_map(|(i, r)| piece(r, offset_mm).map(|pc| (i, pc)))
        .collect();
    let rest = resting(recs, offset_mm);
    let tolerance = Tolerance {
        rtol: 1e-8,
        ..Tolerance::default()
    };
    let is_given = |n: &str| given.iter().any(|(k, _)| k == n);
    let of_kind = |f: &dyn Fn(Kind) -> bool| -> Vec<&Piece> {
        pieces
            .iter()
            .filter(|(i, _)| f(recs[*i].kind))
            .map(|(_, pc)| pc)
            .collect()
    };
    let stages: Vec<(&'static str, Vec<&'static str>, Vec<&Piece>, bool)> = vec![
        (
            "isometric",
            vec!["fmax", "lce_opt", "lsee0", "tact", "tdeact"],
            of_kind(&|k| k.is_isometric()),
            false,
        ),
        (
            "series_elasticity",
            vec!["ksee", "lsee0"],
            of_kind(&|k| k == Kind::QuickRelease),
            false,
        ),
        ("passive", vec!["lpee0", "kpee"], vec![], true),
        (
            "force_velocity",
            vec!["a", "b"],
            of_kind(&|k| k == Kind::Ramp),
            false,
        ),
        (
            "joint",
            ESTIMATED
                .iter()
                .copied()
                .filter(|n| *n != "lpee0" && *n != "kpee")
                .collect(),
            pieces.iter().map(|(_, pc)| pc).collect(),
            true,
        ),
    ];
    let mut reports = Vec::new();
    let mut last: Option<Fit> = None;
    let mut last_free = Vec::new();
    for (name, free, stage_pieces, with_rest) in stages {
        let free: Vec<&'static str> = free.into_iter().filter(|n| !is_given(n)).collect();
        if free.is_empty() || (stage_pieces.is_empty() && !with_rest) {
            continue;
        }
        let problem = Problem {
            base: p,
            free: free.clone(),
            pieces: stage_pieces,
            rest: if with_rest { rest.clone() } else { Vec::new() },
            tolerance,
        };
        if problem.n_residuals() < free.len() {
            continue;
        }
        if name == "passive" {
            // the PEE's start again, now that the SEE's slack length is fitted: the CE lengths
            // at rest depend on it
            let mut q = p;
            pee_start(&mut q, &rest);
            for n in ["lpee0", "kpee"] {
                if !is_given(n) {
                    set(&mut p, n, get(&q, n));
                    start.iter_mut().find(|s| s.0 == n).expect("named").1 = get(&q, n);
                }
            }
        }
        let problem = Problem { base: p, ..problem };
        tell(format!(
            "stage {name}: {} recording(s){}, {} free parameter(s)…",
            problem.pieces.len(),
            if with_rest {
                format!(" and {} resting forces", problem.rest.len())
            } else {
                String::new()
            },
            free.len()
        ));
        let clock = std::time::Instant::now();
        // within a decade of the start from the data (lengths: a factor of 3), so that a stage
        // the data barely determine cannot run away to 1e149 or 1e-272
        let bounds: Vec<Bound> = free
            .iter()
            .map(|n| {
                let s0 = start.iter().find(|s| s.0 == *n).expect("named").1;
                let f = bound_factor(n);
                Bound::Interval(s0 / f, s0 * f)
            })
            .collect();
        let x0: Vec<f64> = free
            .iter()
            .zip(&bounds)
            .map(|(n, b)| match *b {
                Bound::Interval(lo, hi) => {
                    get(&p, n).clamp(lo + 1e-6 * (hi - lo), hi - 1e-6 * (hi - lo))
                }
                _ => get(&p, n),
            })
            .collect();
        let fit = levenberg_marquardt(
            &problem,
            &x0,
            &bounds,
            LmOptions {
                max_iterations: 100,
                fd_step: 1e-5,
                ..LmOptions::default()
            }
            .on_all_threads(),
        )
        .map_err(|e| Error::Characterize(format!("stage {name}: {e}")))?;
        p = problem.params(&fit.params);
        tell(format!(
            "stage {name}: RMSE {:.4} N after {} iteration(s) ({}), {:.1} s",
            fit.rmse,
            fit.iterations,
            fit.reason,
            clock.elapsed().as_secs_f64()
        ));
        reports.push(StageReport {
            name,
            recordings: problem.pieces.len(),
            parameters: free.clone(),
            rmse_n: fit.rmse,
            iterations: fit.iterations,
            converged: fit.converged,
            reason: fit.reason,
        });
        last_free = free;
        last = Some(fit);
    }
    let fit = last.ok_or_else(|| {
        Error::Characterize("no recording determines any parameter of van_soest_hatze".into())
    })?;
    let mut problems = Vec::new();
    let mut undetermined = Vec::new();
    // a PEE slack at every resting length recorded exerts no force the recordings could show:
    // its two values are not determined, and said so (not a fault of the fit)
    let longest_ce = rest
        .iter()
        .filter_map(|&(l, _, _)| {
            let m = VanSoestHatze::new(p).ok()?;
            Some(m.equilibrium(l, p.gamma_0).ok()? * p.lce_opt)
        })
        .fold(0.0_f64, f64::max);
    let pee_slack = longest_ce <= p.lpee0;
    if pee_slack {
        let (lo, hi) = rest
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
                (a.min(r.1), b.max(r.1))
            });
        undetermined.push(format!(
            "lpee0, kpee: the PEE ends slack at every resting length recorded (CE at most {:.2} mm, lpee0 {:.2} mm): the passive stage carries the resting forces ({lo:.3}-{hi:.3} N) by the CE's resting active state (q0) instead, so neither is determined",
            longest_ce * 1e3,
            p.lpee0 * 1e3
        ));
    }
    let skip = |n: &str| pee_slack && (n == "lpee0" || n == "kpee");
    if !fit.converged {
        problems.push(format!("the joint fit did not converge ({})", fit.reason));
    }
    for (n, se) in last_free.iter().zip(&fit.std_errors) {
        if skip(n) {
            continue;
        }
        let v = get(&p, n);
        if !se.is_finite() {
            problems.push(format!(
                "`{n}` is not determined by the recordings (no standard error)"
            ));
        } else if *se > v.abs() {
            problems.push(format!(
                "`{n}`: standard error {se:.3e} exceeds the value {v:.3e}"
            ));
        }
        let s = start.iter().find(|s| s.0 == *n).expect("named").1;
        if ((v - s) / s).abs() < 1e-6 {
            problems.push(format!(
                "`{n}` stayed at its start ({s:.4e}): the fit did not move it"
            ));
        }
        let f = bound_factor(n);
        if (v / (s / f) - 1.0).abs() < 1e-3 || (v / (s * f) - 1.0).abs() < 1e-3 {
            problems.push(format!(
                "`{n}` = {v:.4e} ended on its bound ({f}× from the start {s:.4e}): the start or the model is wrong for these recordings"
            ));
        }
    }
    // each recording's RMS over its compared span, with the final parameters
    let m = VanSoestHatze::new(p).map_err(|e| Error::Characterize(e.to_string()))?;
    let mut per = Vec::new();
    for (i, pc) in &pieces {
        let s = m
            .simulate(&pc.time_s, &pc.lmtc_m, &pc.trains, tolerance)
            .map_err(|e| Error::input(&recs[*i].path, format!("simulation: {e}")))?;
        let n = pc.compared.len() as f64;
        let ss: f64 = pc
            .compared
            .clone()
            .map(|k| (s.fsee_n[k] - pc.force_n[k]).powi(2))
            .sum();
        per.push((
            recs[*i].path.display().to_string(),
            recs[*i].kind,
            (ss / n).sqrt() / p.fmax * 100.0,
        ));
    }
    Ok(Characterization {
        parameters: p,
        std_errors: last_free
            .iter()
            .copied()
            .zip(fit.std_errors.iter().copied())
            .collect(),
        start,
        given: given.to_vec(),
        stages: reports,
        problems,
        undetermined,
        recordings: per,
    })
}

/// The muscle file of a characterization: `[model]` with its parameters, then the report as
/// `[characterize]`.
pub fn muscle_file_text(c: &Characterization, header: &str) -> String {
    #[derive(Serialize)]
    struct Model<'a> {
        kind: &'static str,
        parameters: &'a VanSoestHatzeParams,
    }
    #[derive(Serialize)]
    struct Report<'a> {
        std_errors: toml::Table,
        start: toml::Table,
        given: toml::Table,
        stages: &'a [StageReport],
        problems: &'a [String],
        undetermined: &'a [String],
        recordings: Vec<toml::Table>,
    }
    #[derive(Serialize)]
    struct File<'a> {
        model: Model<'a>,
        characterize: Report<'a>,
    }
    let table = |v: &[(&str, f64)]| -> toml::Table {
        v.iter()
            .map(|(k, x)| (k.to_string(), toml::Value::Float(*x)))
            .collect()
    };
    let f = File {
        model: Model {
            kind: crate::van_soest_hatze::KIND,
            parameters: &c.parameters,
        },
        characterize: Report {
            std_errors: table(&c.std_errors),
            start: table(&c.start),
            given: c
                .given
                .iter()
                .map(|(k, x)| (k.clone(), toml::Value::Float(*x)))
                .collect(),
            stages: &c.stages,
            problems: &c.problems,
            undetermined: &c.undetermined,
            recordings: c
                .recordings
                .iter()
                .map(|(f, k, e)| {
                    let mut t = toml::Table::new();
                    t.insert("file".into(), f.clone().into());
                    t.insert("kind".into(), k.as_str().into());
                    t.insert("rmse_percent_fmax".into(), (*e).into());
                    t
                })
                .collect(),
        },
    };
    let mut s: String = header.lines().map(|l| format!("# {l}\n")).collect();
    s.push_str(&crate::text::compact_floats(
        &toml::to_string(&f).expect("a muscle file serialises"),
    ));
    s
}
