//! The Kaplan–Meier survival curve of durations some of which are censored
//! (the stretch was still going when the window ended), with pointwise
//! confidence bands.

use serde::{Deserialize, Serialize};

/// `S(t)`, the probability that a duration exceeds `t`, as a step function:
/// `s[k]` holds from `t[k]` until `t[k + 1]`, starting at `t[0] = 0`,
/// `s[0] = 1`. The bands are the 95% log–log (Kalbfleisch–Prentice)
/// interval from Greenwood's variance; where no variance is defined (after
/// the last event, or at `S = 1`) they equal the estimate.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Survival {
    /// Times at which the curve steps (0 first).
    pub t: Vec<f64>,
    /// The estimate after each step.
    pub s: Vec<f64>,
    /// Lower band.
    pub lower: Vec<f64>,
    /// Upper band.
    pub upper: Vec<f64>,
    /// Durations that ended (events).
    pub events: u64,
    /// Durations still going when observed last (censored).
    pub censored: u64,
}

/// The normal quantile of a two-sided 95% interval.
const Z95: f64 = 1.959_963_984_540_054;

impl Survival {
    /// The curve of `ended` (durations that ended) and `open` (durations
    /// known only to exceed their value). At a time where both occur, the
    /// events come first: a censored stretch of length `t` was still at
    /// risk at `t`.
    pub fn kaplan_meier(ended: &[f64], open: &[f64]) -> Survival {
        let mut all: Vec<(f64, bool)> = ended
            .iter()
            .map(|&t| (t, true))
            .chain(open.iter().map(|&t| (t, false)))
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
        let mut out = Survival {
            t: vec![0.0],
            s: vec![1.0],
            lower: vec![1.0],
            upper: vec![1.0],
            events: ended.len() as u64,
            censored: open.len() as u64,
        };
        let (mut at_risk, mut s, mut greenwood) = (all.len() as f64, 1.0, 0.0);
        let mut k = 0;
        while k < all.len() {
            let t = all[k].0;
            let (mut d, mut c) = (0.0, 0.0);
            while k < all.len() && all[k].0 == t {
                if all[k].1 {
                    d += 1.0;
                } else {
                    c += 1.0;
                }
                k += 1;
            }
            if d > 0.0 {
                s *= 1.0 - d / at_risk;
                if at_risk > d {
                    greenwood += d / (at_risk * (at_risk - d));
                }
                let (lo, hi) = band(s, greenwood);
                out.t.push(t);
                out.s.push(s);
                out.lower.push(lo);
                out.upper.push(hi);
            }
            at_risk -= d + c;
        }
        out
    }

    /// The estimate at `t`.
    pub fn at(&self, t: f64) -> f64 {
        let k = self.t.partition_point(|x| *x <= t);
        self.s[k.saturating_sub(1)]
    }
}

/// The log–log band around `s` with Greenwood sum `g`.
fn band(s: f64, g: f64) -> (f64, f64) {
    if s <= 0.0 || s >= 1.0 || g <= 0.0 {
        return (s, s);
    }
    let ln = s.ln();
    let half = Z95 * g.sqrt() / ln.abs();
    // S^exp(+h) is the lower bound: S < 1, so a larger power is smaller
    (s.powf(half.exp()), s.powf((-half).exp()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kaplan_meier_against_a_hand_computation_with_censoring() {
        // durations 2, 3+, 3, 5, 7+, 8 (+: censored). At risk and events:
        // t=2: n=6, d=1 -> S = 5/6
        // t=3: n=5, d=1 (the censored 3 is still at risk) -> S = 5/6 * 4/5 = 2/3
        // t=5: n=3, d=1 -> S = 2/3 * 2/3 = 4/9
        // t=8: n=1, d=1 -> S = 0
        let s = Survival::kaplan_meier(&[2.0, 3.0, 5.0, 8.0], &[3.0, 7.0]);
        assert_eq!(s.t, [0.0, 2.0, 3.0, 5.0, 8.0]);
        let want = [1.0, 5.0 / 6.0, 2.0 / 3.0, 4.0 / 9.0, 0.0];
        for (a, b) in s.s.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{:?}", s.s);
        }
        assert_eq!((s.events, s.censored), (4, 2));
        assert!((s.at(4.0) - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(s.at(1.0), 1.0);
        // Greenwood at t = 3: 1/(6*5) + 1/(5*4) = 1/12; the log-log band
        let g: f64 = 1.0 / 12.0;
        let s3: f64 = 2.0 / 3.0;
        let h = Z95 * g.sqrt() / s3.ln().abs();
        assert!((s.lower[2] - s3.powf(h.exp())).abs() < 1e-15);
        assert!((s.upper[2] - s3.powf((-h).exp())).abs() < 1e-15);
        assert!(s.lower[2] < s3 && s3 < s.upper[2]);
        // with no censoring it is the empirical survival function
        let e = Survival::kaplan_meier(&[1.0, 2.0, 2.0, 4.0], &[]);
        assert_eq!(e.s, [1.0, 0.75, 0.25, 0.0]);
    }

    #[test]
    fn only_censored_durations_leave_the_curve_at_one() {
        let s = Survival::kaplan_meier(&[], &[5.0, 9.0]);
        assert_eq!((s.t.clone(), s.s.clone()), (vec![0.0], vec![1.0]));
        assert_eq!(s.censored, 2);
    }
}
