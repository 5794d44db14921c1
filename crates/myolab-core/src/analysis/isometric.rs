//! Twitch and tetanus kinetics (workloopR's `isometric_timing`; Ahn & Full 2002,
//! J Exp Biol 205:379).

use super::AnalysisError;

/// A set point: `percent` of the force rise from the stimulus to the peak, its time and the
/// force of that sample.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SetPoint {
    pub percent: f64,
    pub time_s: f64,
    pub force_mn: f64,
}

/// The timing of one isometric contraction.
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    pub stimulus: usize,
    pub peak: usize,
    pub rising: Vec<SetPoint>,
    pub relaxing: Vec<SetPoint>,
}

/// `isometric_timing`: the stimulus sample is the first maximum of the stimulus channel, the
/// peak the first maximum of force; each set point `p` (percent, in (0, 100)) has the force
/// `F_stim + p/100·(F_peak − F_stim)`; its rising time is that of the first sample whose
/// force exceeds it, its relaxing time that of the last. (Both searches run over the whole
/// record, as workloopR's do.) A set point no sample exceeds is an error.
pub fn timing(
    time_s: &[f64],
    force: &[f64],
    stimulus: &[f64],
    rising: &[f64],
    relaxing: &[f64],
) -> Result<Timing, AnalysisError> {
    if force.is_empty() || force.len() != time_s.len() || stimulus.len() != force.len() {
        return Err(AnalysisError::input(
            "recording",
            "time, force and stimulus differ in length or are empty",
        ));
    }
    for &p in rising.iter().chain(relaxing) {
        if !(p > 0.0 && p < 100.0) {
            return Err(AnalysisError::input(
                "set point",
                format!("{p} %: set points lie strictly between 0 and 100"),
            ));
        }
    }
    let first_max = |v: &[f64]| {
        let mut best = 0;
        for i in 1..v.len() {
            if v[i] > v[best] {
                best = i;
            }
        }
        best
    };
    let stim = first_max(stimulus);
    if !(stimulus[stim] > 0.0) {
        return Err(AnalysisError::input(
            "stimulus",
            "the stimulus channel never rises above 0",
        ));
    }
    let peak = first_max(force);
    let (fs, fp) = (force[stim], force[peak]);
    let level = |p: f64| fs + p / 100.0 * (fp - fs);
    let point = |p: f64, i: Option<usize>, phase: &str| {
        i.map(|i| SetPoint {
            percent: p,
            time_s: time_s[i],
            force_mn: force[i],
        })
        .ok_or_else(|| {
            AnalysisError::input(
                "set point",
                format!("no sample exceeds the {phase} {p} % force {}", level(p)),
            )
        })
    };
    let rising = rising
        .iter()
        .map(|&p| point(p, force.iter().position(|&f| f > level(p)), "rising"))
        .collect::<Result<_, _>>()?;
    let relaxing = relaxing
        .iter()
        .map(|&p| point(p, force.iter().rposition(|&f| f > level(p)), "relaxing"))
        .collect::<Result<_, _>>()?;
    Ok(Timing {
        stimulus: stim,
        peak,
        rising,
        relaxing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_triangle_twitch_has_hand_computed_set_points() {
        // force 10 until sample 10 (the stimulus), rising by 10 per sample to 110 at sample
        // 20, falling by 5 per sample back to 10 at sample 40
        let n = 50;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.001).collect();
        let f: Vec<f64> = (0..n)
            .map(|i| match i {
                0..=10 => 10.0,
                11..=20 => 10.0 + 10.0 * (i - 10) as f64,
                21..=40 => 110.0 - 5.0 * (i - 20) as f64,
                _ => 10.0,
            })
            .collect();
        let mut s = vec![0.0; n];
        s[10] = 1.0;
        s[11] = 1.0;
        let r = timing(&t, &f, &s, &[10.0, 90.0], &[90.0, 50.0]).unwrap();
        assert_eq!((r.stimulus, r.peak), (10, 20));
        // 10 %: force 20; first sample above is 12 (30). 90 %: 100; first above is 20 (110)
        assert_eq!(r.rising[0].time_s, t[12]);
        assert_eq!(
            r.rising[1],
            SetPoint {
                percent: 90.0,
                time_s: t[20],
                force_mn: 110.0
            }
        );
        // relaxing 90 %: last sample above 100 is 21 (105); 50 %: above 60, sample 29 (65)
        assert_eq!(r.relaxing[0].time_s, t[21]);
        assert_eq!(r.relaxing[1].force_mn, 65.0);
        assert!(timing(&t, &f, &s, &[0.0], &[]).is_err());
        assert!(timing(&t, &f, &vec![0.0; n], &[10.0], &[]).is_err());
    }
}
