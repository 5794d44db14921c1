//! Peaks as `pracma::findpeaks(x, nups, ndowns = nups)` finds them (the version workloopR
//! 1.1.4 was written against): the sign string of `diff(x)` (`+`, `-`, `0`) is searched
//! left to right for non-overlapping matches of `[+]{nups,}[-]{ndowns,}`. A match is a run
//! of at least `nups` rises followed at once by a run of at least `ndowns` falls (a flat
//! step, `0`, breaks it); the peak is the first maximum of `x` over the match.

/// One peak: its value and the indices (0-based) of the peak, of the start of the rise
/// (the trough before) and of the end of the fall (pracma's columns 1-4, less one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    pub value: f64,
    pub peak: usize,
    pub start: usize,
    pub end: usize,
}

/// See the module documentation. `nups` and `ndowns` of 0 are taken as 1 would not be:
/// pracma's pattern `{0,}` matches runs of length zero; myolab asks for at least one.
pub fn findpeaks(x: &[f64], nups: usize, ndowns: usize) -> Vec<Peak> {
    let (nups, ndowns) = (nups.max(1), ndowns.max(1));
    // runs of equal signs of diff(x): (sign, start index in the diff, length)
    let mut runs: Vec<(i8, usize, usize)> = Vec::new();
    for i in 0..x.len().saturating_sub(1) {
        let d = x[i + 1] - x[i];
        let s = if d > 0.0 {
            1
        } else if d < 0.0 {
            -1
        } else {
            0
        };
        match runs.last_mut() {
            Some(r) if r.0 == s => r.2 += 1,
            _ => runs.push((s, i, 1)),
        }
    }
    let mut out = Vec::new();
    let mut k = 0;
    while k + 1 < runs.len() {
        let (up, down) = (runs[k], runs[k + 1]);
        if up.0 == 1 && up.2 >= nups && down.0 == -1 && down.2 >= ndowns {
            let start = up.1;
            let end = down.1 + down.2; // the point after the last fall
            let mut peak = start;
            for i in start..=end {
                if x[i] > x[peak] {
                    peak = i;
                }
            }
            out.push(Peak {
                value: x[peak],
                peak,
                start,
                end,
            });
            k += 2;
        } else {
            k += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_need_enough_rises_and_falls() {
        //       0    1    2    3    4    5    6    7    8    9
        let x = [0.0, 1.0, 2.0, 3.0, 2.0, 1.0, 0.0, 1.0, 0.0, 0.0];
        let p = findpeaks(&x, 2, 2);
        assert_eq!(
            p,
            vec![Peak {
                value: 3.0,
                peak: 3,
                start: 0,
                end: 6
            }]
        );
        // one rise suffices at nups = 1: the second, small peak appears
        let p = findpeaks(&x, 1, 1);
        assert_eq!(p.len(), 2);
        assert_eq!((p[1].peak, p[1].start, p[1].end), (7, 6, 8));
        // a flat step between rise and fall breaks the pattern (pracma's '0')
        let flat = [0.0, 1.0, 2.0, 2.0, 1.0, 0.0];
        assert!(findpeaks(&flat, 1, 1).is_empty());
        assert!(findpeaks(&[], 1, 1).is_empty());
    }

    #[test]
    fn a_sampled_sine_has_one_peak_per_cycle_at_its_crest() {
        let fs = 1000.0;
        let f = 10.0;
        let x: Vec<f64> = (0..1000)
            .map(|i| (2.0 * std::f64::consts::PI * f * i as f64 / fs).sin())
            .collect();
        let q = (0.25 * fs / f) as usize - 1;
        let p = findpeaks(&x, q, q);
        assert_eq!(p.len(), 10);
        for (c, pk) in p.iter().enumerate() {
            assert_eq!(pk.peak, 25 + 100 * c);
        }
    }
}
