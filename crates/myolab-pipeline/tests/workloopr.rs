//! Agreement with workloopR 1.1.4 on its own example files, to the tolerance of workloopR's own
//! tests (1e-4 relative; times to one sample at 10 kHz).
//!
//! The expected numbers are those of workloopR's test suite (`tests/testthat/
//! test-isometric-timing.R` and `test-analyze-workloop.R`), which computes them on the files
//! of its `inst/extdata`. Those files are workloopR's (GPL-3) and are not shipped with
//! myolab, so this test is ignored by default and needs them on the machine:
//!
//! ```text
//! MYOLAB_WORKLOOPR_EXTDATA="$(Rscript -e 'cat(system.file("extdata", package = "workloopR"))')" \
//!     cargo test --release -p myolab-pipeline --test workloopr -- --ignored
//! ```
//!
//! It fails, rather than passes vacuously, when the variable is missing.

use myolab_core::analysis::workloop::{time_correct, CycleDef};
use myolab_io::lever::{Corrections, WorkloopOptions};
use myolab_pipeline::analyze::{isometric, workloop};
use std::path::PathBuf;

fn extdata() -> PathBuf {
    let dir = std::env::var_os("MYOLAB_WORKLOOPR_EXTDATA").expect(
        "set MYOLAB_WORKLOOPR_EXTDATA to workloopR's inst/extdata folder (see this file's header)",
    );
    PathBuf::from(dir)
}

fn close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 1e-4 * want.abs(),
        "{what}: myolab {got}, workloopR {want} (relative {:.1e})",
        ((got - want) / want).abs()
    );
}

/// Times agree to one sample at 10 kHz.
fn same_sample(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 0.5e-4,
        "{what}: myolab {got} s, workloopR {want} s"
    );
}

#[test]
#[ignore = "needs workloopR's example files: MYOLAB_WORKLOOPR_EXTDATA (see the file's header)"]
fn isometric_timing_equals_workloopr_on_its_twitch_and_tetanus() {
    let dir = extdata();
    // isometric_timing(tetanus_example): rising 10 and 90 %, no relaxing points
    let b = isometric(
        &[dir.join("tetanus.ddf")],
        Corrections::default(),
        &[10.0, 90.0],
        None,
    )
    .unwrap();
    let r = &b.results[0];
    same_sample("tetanus stimulus", r.stimulus_time_s, 0.1002);
    close("tetanus stimulus force", r.stimulus_force_mn, 141.0045);
    same_sample("tetanus peak", r.peak_time_s, 0.1364);
    close("tetanus peak force", r.peak_force_mn, 2626.289);
    assert!(r.relaxing.is_empty(), "a tetanus has no relaxing points");
    for (p, (t, f)) in r
        .rising
        .iter()
        .zip([(0.1097, 395.9985), (0.1282, 2383.387)])
    {
        same_sample(&format!("tetanus rising {}", p.percent), p.time_s, t);
        close(
            &format!("tetanus rising {} force", p.percent),
            p.force_mn,
            f,
        );
    }
    // isometric_timing(twitch_example, 43, 34)
    let b = isometric(
        &[dir.join("twitch.ddf")],
        Corrections::default(),
        &[43.0],
        Some(&[34.0]),
    )
    .unwrap();
    let r = &b.results[0];
    same_sample("twitch stimulus", r.stimulus_time_s, 0.1002);
    close("twitch stimulus force", r.stimulus_force_mn, 224.067);
    same_sample("twitch peak", r.peak_time_s, 0.1141);
    close("twitch peak force", r.peak_force_mn, 412.4495);
    same_sample("twitch rising 43", r.rising[0].time_s, 0.1066);
    close("twitch rising 43 force", r.rising[0].force_mn, 307.1295);
    same_sample("twitch relaxing 34", r.relaxing[0].time_s, 0.1375);
    close("twitch relaxing 34 force", r.relaxing[0].force_mn, 288.4205);
}

#[test]
#[ignore = "needs workloopR's example files: MYOLAB_WORKLOOPR_EXTDATA (see the file's header)"]
fn work_and_power_equal_workloopr_on_its_work_loops() {
    let dir = extdata();
    // select_cycles(workloop_example, "lo", 2:4) with cycle_frequency 28, then
    // analyze_workloop(simplify = TRUE)
    let opts = WorkloopOptions {
        cycles: CycleDef::Lo,
        keep: vec![2, 3, 4],
        cycle_frequency_hz: Some(28.0),
        ..WorkloopOptions::default()
    };
    let w = workloop(
        &[dir.join("workloop.ddf")],
        Corrections::default(),
        &opts,
        false,
    )
    .unwrap();
    let cycles = &w.batch.results[0].cycles;
    assert_eq!(cycles.len(), 3);
    let work = [0.002263076, 0.002708145, 0.003007098];
    let power = [0.06903262, 0.08220278, 0.09085517];
    for (k, c) in cycles.iter().enumerate() {
        close(
            &format!("workloop.ddf cycle {} work", c.cycle),
            c.work_j,
            work[k],
        );
        close(
            &format!("workloop.ddf cycle {} power", c.cycle),
            c.net_power_w,
            power[k],
        );
    }
    // read_analyze_wl_dir(wl_duration_trials, cycle_def = "p2p", keep_cycles = 2:4), then
    // summarize_wl_trials: the mean work and power per file, sorted by file name
    let opts = WorkloopOptions {
        cycles: CycleDef::PeakToPeak,
        keep: vec![2, 3, 4],
        ..WorkloopOptions::default()
    };
    // the folder also holds ddfmtimes.csv (the files' original times); workloopR reads *.ddf
    let files: Vec<PathBuf> = myolab_pipeline::analyze::expand(&[dir.join("wl_duration_trials")])
        .unwrap()
        .into_iter()
        .filter(|f| f.extension().is_some_and(|e| e == "ddf"))
        .collect();
    let w = workloop(&files, Corrections::default(), &opts, false).unwrap();
    let names: Vec<&str> = w.summary.iter().map(|s| s.file.as_str()).collect();
    assert_eq!(
        names,
        [
            "01_4pulse.ddf",
            "02_2pulse.ddf",
            "03_6pulse.ddf",
            "04_4pulse.ddf"
        ]
    );
    let mean_work = [0.0028362363, 0.0009686570, -0.0001310863, 0.0024082708];
    let mean_power = [0.078967198, 0.026247519, -0.004017894, 0.066959552];
    for (k, s) in w.summary.iter().enumerate() {
        close(
            &format!("{} mean work", s.file),
            s.mean_work_j,
            mean_work[k],
        );
        close(
            &format!("{} mean power", s.file),
            s.mean_power_w,
            mean_power[k],
        );
    }
    // time_correct with the modification times standardised to 1:4, as workloopR's test does
    let times = [1.0, 2.0, 3.0, 4.0];
    let work: Vec<f64> = w.summary.iter().map(|s| s.mean_work_j).collect();
    let power: Vec<f64> = w.summary.iter().map(|s| s.mean_power_w).collect();
    for (k, (a, b)) in time_correct(&work, &times)
        .iter()
        .zip(time_correct(&power, &times))
        .enumerate()
    {
        close(
            &format!("time-corrected work {k}"),
            *a,
            [0.002836236, 0.001111312, 0.000154224, 0.002836236][k],
        );
        close(
            &format!("time-corrected power {k}"),
            b,
            [0.078967198, 0.030250068, 0.003987203, 0.078967198][k],
        );
    }
}
