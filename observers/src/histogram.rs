//! Integer histograms and their complementary cumulative distributions.

use serde::{Deserialize, Serialize};

/// Values below this are kept one by one by [`Histogram::thinned`].
pub const EXACT_BELOW: u64 = 100;
/// Log bins per decade of [`Histogram::thinned`] from [`EXACT_BELOW`] up.
pub const BINS_PER_DECADE: f64 = 100.0;

/// Counts of non-negative integer values, stored sparsely (only values seen),
/// in increasing order of value.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Values seen, increasing.
    pub value: Vec<u64>,
    /// How often each was seen.
    pub count: Vec<u64>,
}

/// `P(X >= x)` at each distinct value `x` of a histogram.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Ccdf {
    /// Values, increasing.
    pub x: Vec<u64>,
    /// Fraction of the samples that are `>= x`.
    pub p: Vec<f64>,
}

/// A band about a point's pooled [`Ccdf`] from the spread of its
/// replicas' own: at each `x`, the pooled `P(X >= x)` ± 1.96 standard
/// errors of the replicas' `P_r(X >= x)`, clamped to [0, 1]. With one
/// replica the band is the line itself.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CcdfBand {
    /// Lower edge, at the pooled CCDF's `x`.
    pub lower: Vec<f64>,
    /// Upper edge.
    pub upper: Vec<f64>,
}

impl CcdfBand {
    /// The band about `pooled` from the replicas' histograms.
    pub fn across(pooled: &Ccdf, replicas: &[&Histogram]) -> Self {
        let each: Vec<Vec<f64>> = replicas.iter().map(|h| h.ccdf_at(&pooled.x)).collect();
        let (lower, upper) = pooled
            .p
            .iter()
            .enumerate()
            .map(|(k, &p)| {
                let at: Vec<f64> = each.iter().map(|c| c[k]).collect();
                let se = crate::stats::mean_stderr(&at).1.unwrap_or(0.0);
                ((p - 1.96 * se).max(0.0), (p + 1.96 * se).min(1.0))
            })
            .unzip();
        CcdfBand { lower, upper }
    }

    /// The band of a single replica: its line.
    pub fn line(ccdf: &Ccdf) -> Self {
        CcdfBand {
            lower: ccdf.p.clone(),
            upper: ccdf.p.clone(),
        }
    }
}

/// A point's distribution over its replicas, as its summary holds it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Pooled {
    /// The sum of the replicas' histograms, [thinned](Histogram::thinned).
    pub histogram: Histogram,
    /// Its `P(X >= x)`, exact at each of its values.
    pub ccdf: Ccdf,
    /// The band from the replicas' spread (one replica: the line).
    pub band: CcdfBand,
}

impl Pooled {
    /// Pools the replicas' histograms (thinned or not: the result is the
    /// same).
    pub fn of(replicas: &[&Histogram]) -> Self {
        let histogram = Histogram::merge(replicas.iter().copied()).thinned();
        let ccdf = histogram.ccdf();
        let band = CcdfBand::across(&ccdf, replicas);
        Pooled {
            histogram,
            ccdf,
            band,
        }
    }
}

impl Histogram {
    /// The same counts with the values from [`EXACT_BELOW`] up gathered
    /// into log bins of fixed edges ([`BINS_PER_DECADE`] a decade), each
    /// bin named by the smallest value seen in it. A long tail, such as a
    /// standing arch's `|n_hit|` reaching 10⁵ with one distinct value
    /// each, then takes a few hundred entries instead of one per value.
    ///
    /// Nothing the CCDFs need is lost: `P(X >= v)` at every kept value `v`
    /// is the exact one, and thinning commutes with [`Histogram::merge`]
    /// (the edges are the same for every histogram), so thinned replicas
    /// pool to the thinned pool of the full ones, and a replica's
    /// `P_r(X >= v)` at a pooled value is exact too.
    pub fn thinned(&self) -> Histogram {
        fn bin(v: u64) -> u64 {
            if v < EXACT_BELOW {
                v
            } else {
                EXACT_BELOW + (BINS_PER_DECADE * (v as f64).log10()) as u64
            }
        }
        let mut out = Histogram::default();
        let mut last_bin = None;
        for (&v, &c) in self.value.iter().zip(&self.count) {
            match out.count.last_mut() {
                Some(total) if last_bin == Some(bin(v)) => *total += c,
                _ => {
                    out.value.push(v);
                    out.count.push(c);
                    last_bin = Some(bin(v));
                }
            }
        }
        out
    }

    /// `P(X >= x)` at each `x` of `at` (increasing); 0 everywhere for an
    /// empty histogram.
    pub fn ccdf_at(&self, at: &[u64]) -> Vec<f64> {
        let total = self.total();
        if total == 0 {
            return vec![0.0; at.len()];
        }
        // samples below x, found by walking both in increasing order
        let (mut below, mut k) = (0u64, 0);
        at.iter()
            .map(|&x| {
                while k < self.value.len() && self.value[k] < x {
                    below += self.count[k];
                    k += 1;
                }
                (total - below) as f64 / total as f64
            })
            .collect()
    }

    /// From dense counts: `dense[v]` samples of value `v`.
    pub fn from_dense(dense: &[u64]) -> Self {
        let mut h = Histogram::default();
        for (v, &c) in dense.iter().enumerate() {
            if c > 0 {
                h.value.push(v as u64);
                h.count.push(c);
            }
        }
        h
    }

    /// From a list of samples.
    pub fn from_samples(samples: &[u64]) -> Self {
        let mut sorted = samples.to_vec();
        sorted.sort_unstable();
        let mut h = Histogram::default();
        for v in sorted {
            if h.value.last() == Some(&v) {
                *h.count.last_mut().expect("parallel vectors") += 1;
            } else {
                h.value.push(v);
                h.count.push(1);
            }
        }
        h
    }

    /// Number of samples.
    pub fn total(&self) -> u64 {
        self.count.iter().sum()
    }

    /// The sum of several histograms.
    pub fn merge<'a>(all: impl IntoIterator<Item = &'a Histogram>) -> Histogram {
        let mut map = std::collections::BTreeMap::new();
        for h in all {
            for (v, c) in h.value.iter().zip(&h.count) {
                *map.entry(*v).or_insert(0u64) += c;
            }
        }
        Histogram {
            value: map.keys().copied().collect(),
            count: map.values().copied().collect(),
        }
    }

    /// The complementary cumulative distribution `P(X >= x)`.
    pub fn ccdf(&self) -> Ccdf {
        let total = self.total();
        if total == 0 {
            return Ccdf::default();
        }
        let mut above = total;
        let mut out = Ccdf {
            x: Vec::with_capacity(self.value.len()),
            p: Vec::with_capacity(self.value.len()),
        };
        for (v, c) in self.value.iter().zip(&self.count) {
            out.x.push(*v);
            out.p.push(above as f64 / total as f64);
            above -= c;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ccdf_of_a_hand_made_list() {
        // samples 1,1,2,5: P(>=1)=1, P(>=2)=0.5, P(>=5)=0.25
        let h = Histogram::from_samples(&[5, 1, 2, 1]);
        assert_eq!(
            h,
            Histogram {
                value: vec![1, 2, 5],
                count: vec![2, 1, 1]
            }
        );
        assert_eq!(
            h.ccdf(),
            Ccdf {
                x: vec![1, 2, 5],
                p: vec![1.0, 0.5, 0.25]
            }
        );
        assert_eq!(Histogram::from_dense(&[0, 2, 1, 0, 0, 1]), h);
        let twice = Histogram::merge([&h, &Histogram::from_samples(&[2, 7])]);
        assert_eq!(
            twice,
            Histogram {
                value: vec![1, 2, 5, 7],
                count: vec![2, 2, 1, 1]
            }
        );
        assert_eq!(Histogram::default().ccdf(), Ccdf::default());
    }

    #[test]
    fn band_from_the_replicas_spread() {
        // replica a: 1, 3 (P(>=2) = 1/2); replica b: 1, 1 (P(>=2) = 0)
        let a = Histogram::from_samples(&[1, 3]);
        let b = Histogram::from_samples(&[1, 1]);
        assert_eq!(a.ccdf_at(&[0, 1, 2, 3, 4]), vec![1.0, 1.0, 0.5, 0.5, 0.0]);
        let pooled = Histogram::merge([&a, &b]).ccdf();
        assert_eq!(pooled.x, vec![1, 3]);
        let band = CcdfBand::across(&pooled, &[&a, &b]);
        // at x = 1 both replicas say 1: no width; at x = 3, 1/2 and 0:
        // stderr 1/4, pooled 1/4, so [0, 1/4 + 1.96/4]
        assert_eq!((band.lower[0], band.upper[0]), (1.0, 1.0));
        assert_eq!(band.lower[1], 0.0);
        assert!((band.upper[1] - (0.25 + 1.96 * 0.25)).abs() < 1e-15);
        assert_eq!(CcdfBand::line(&pooled).upper, pooled.p);
        assert_eq!(Pooled::of(&[&a]).band, CcdfBand::line(&a.ccdf()));
    }

    #[test]
    fn thinning_keeps_the_ccdf_at_the_values_it_keeps() {
        // a long tail, one sample of each value up to 10^5 (as a standing
        // arch gives), over small values seen often
        let mut dense = vec![1000u64; EXACT_BELOW as usize];
        dense.resize(100_001, 1);
        let full = Histogram::from_dense(&dense);
        let thin = full.thinned();
        assert_eq!(thin.total(), full.total());
        assert_eq!(
            &thin.value[..EXACT_BELOW as usize],
            &full.value[..EXACT_BELOW as usize]
        );
        // 3 decades from 100 to 10^5, 100 bins each, and 10^5 itself
        assert_eq!(thin.value.len(), EXACT_BELOW as usize + 301);
        assert_eq!(full.ccdf_at(&thin.value), thin.ccdf().p);
        assert_eq!(thin.ccdf_at(&thin.value), thin.ccdf().p);
        // bins are 2.3% wide at every scale (near 100, up to one integer more)
        for w in thin.value[EXACT_BELOW as usize..].windows(2) {
            let ratio = w[1] as f64 / w[0] as f64;
            assert!(ratio > 1.0 && ratio <= 1.03, "{w:?}");
        }
    }

    #[test]
    fn thinning_commutes_with_merging() {
        let a = Histogram::from_samples(&[3, 150, 151, 152, 9_000, 9_001, 70_000]);
        let b = Histogram::from_samples(&[149, 153, 9_002, 9_200, 70_001]);
        let full = Pooled::of(&[&a, &b]);
        let thin = Pooled::of(&[&a.thinned(), &b.thinned()]);
        assert_eq!(full, thin);
        // edges at 10^2.17 = 147.9, 10^2.18 = 151.4, ..., 10^3.96 = 9120
        assert_eq!(
            full.histogram.value,
            vec![3, 149, 152, 9_000, 9_200, 70_000]
        );
        assert_eq!(full.histogram.count, vec![1, 3, 2, 3, 1, 2]);
    }
}
