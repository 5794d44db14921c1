use myolab_core::model::degroote::*;
use myolab_core::model::opensim_common::OpenSimMuscle;
use std::time::Instant;
fn main() {
    let m = DeGroote::new(DeGrooteParams::default()).unwrap();
    let n = 1_000_000;
    let t = Instant::now();
    let mut s = 0.0;
    for k in 0..n {
        let x = k as f64 / n as f64;
        s += m.derivative(&[0.5, 0.3 + 0.4 * x], 0.6, 0.3, 0.05)[1];
    }
    println!(
        "degroote derivative {:.1} ns {s}",
        t.elapsed().as_secs_f64() / n as f64 * 1e9
    );
}
