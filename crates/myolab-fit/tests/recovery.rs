//! Fitters recover known parameters from noisy data, for several seeds, with honest errors.
#![allow(clippy::needless_range_loop)] // index loops over parallel arrays read more plainly here

use myolab_core::boundary::Boundary;
use myolab_core::model::presets::{stick_insect, STICK_INSECT_SET_LENGTH_MM};
use myolab_core::model::FourElement;
use myolab_core::signal::{Excitation, SpikeTrain};
use myolab_fit::activation::{LowPassFit, Observable};
use myolab_fit::{levenberg_marquardt, Bound, Options, Residuals};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// `y = a·exp(−b·t) + c` sampled at 200 points with additive Gaussian noise of 1 % of the
/// peak (constant variance: the case ordinary least-squares standard errors are valid for).
struct Decay {
    t: Vec<f64>,
    y: Vec<f64>,
}

impl Residuals for Decay {
    fn n_residuals(&self) -> usize {
        self.t.len()
    }
    fn residuals(&self, p: &[f64], r: &mut [f64]) -> Result<(), String> {
        for i in 0..self.t.len() {
            r[i] = p[0] * (-p[1] * self.t[i]).exp() + p[2] - self.y[i];
        }
        Ok(())
    }
}

#[test]
fn exponential_parameters_are_recovered_within_their_standard_errors() {
    let truth = [5.0, 3.0, 0.5];
    let mut within_2se = 0;
    let seeds = 20;
    for seed in 0..seeds {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, 0.01 * (truth[0] + truth[2])).unwrap();
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
        let y = t
            .iter()
            .map(|&t| truth[0] * (-truth[1] * t).exp() + truth[2] + noise.sample(&mut rng))
            .collect();
        let f = levenberg_marquardt(
            &Decay { t, y },
            &[1.0, 1.0, 0.0],
            &[Bound::Positive, Bound::Positive, Bound::Free],
            Options::default(),
        )
        .unwrap();
        assert!(f.converged, "seed {seed}: {}", f.reason);
        for k in 0..3 {
            assert!(
                (f.params[k] - truth[k]).abs() < 5.0 * f.std_errors[k],
                "seed {seed} p{k}: {} ± {}",
                f.params[k],
                f.std_errors[k]
            );
        }
        within_2se += (0..3)
            .filter(|&k| (f.params[k] - truth[k]).abs() < 2.0 * f.std_errors[k])
            .count();
        // a and c trade off against b: the correlations say so
        assert!(f.correlation[1][2] > 0.3 && f.correlation[0][0] == 1.0);
    }
    // ±2 SE is a 95 % interval: of 60 parameter estimates, expect about 57; 50 or fewer
    // would mean the standard errors are too small (binomial p < 0.001)
    eprintln!("{within_2se} of {} estimates within 2 SE", 3 * seeds);
    assert!(within_2se > 50, "{within_2se} of {} within 2 SE", 3 * seeds);
}

#[test]
fn low_pass_activation_is_recovered_from_a_noisy_isometric_recording() {
    let model = FourElement::new(stick_insect('E').unwrap())
        .unwrap()
        .massless();
    let spikes = SpikeTrain::constant_rate(80.0, 0.1, 0.7).unwrap();
    let u = Excitation::from_spikes(&spikes, 1e-3, 1e-3).unwrap();
    let boundary = Boundary::isometric(STICK_INSECT_SET_LENGTH_MM).unwrap();
    let (filter, scaling) = (0.985, 4.2);
    fn make<'a>(
        model: &'a myolab_core::model::FourElementMassless,
        u: &'a Excitation,
        b: &'a Boundary,
        f: &'a [f64],
    ) -> LowPassFit<'a> {
        LowPassFit {
            model,
            excitation: u,
            boundary: b,
            recorded: f,
            observable: Observable::Force,
            output_rate_hz: 1000.0,
            filter_dt_s: 1e-3,
            step_s: 1e-4,
        }
    }
    let clean = make(&model, &u, &boundary, &[0.0; 1001])
        .simulate(filter, scaling)
        .unwrap();
    let peak = clean.iter().cloned().fold(0.0, f64::max);
    for seed in [1u64, 2, 3] {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, 0.01 * peak).unwrap();
        let recorded: Vec<f64> = clean.iter().map(|f| f + noise.sample(&mut rng)).collect();
        let fit = make(&model, &u, &boundary, &recorded).fit().unwrap();
        assert!(fit.converged, "seed {seed}: {}", fit.reason);
        let (fe, se) = (
            (fit.params[0] - filter).abs(),
            (fit.params[1] - scaling).abs() / scaling,
        );
        assert!(
            fe < 5e-4 && se < 0.01,
            "seed {seed}: filter {} (±{}), scaling {} (±{})",
            fit.params[0],
            fit.std_errors[0],
            fit.params[1],
            fit.std_errors[1]
        );
        assert!(
            fe < 5.0 * fit.std_errors[0]
                && (fit.params[1] - scaling).abs() < 5.0 * fit.std_errors[1]
        );
        // the residual is the noise: RMSE ≈ 1 % of peak
        assert!(
            (fit.rmse / (0.01 * peak) - 1.0).abs() < 0.15,
            "rmse {} vs noise {}",
            fit.rmse,
            0.01 * peak
        );
    }
}
