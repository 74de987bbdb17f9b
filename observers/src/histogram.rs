//! Integer histograms and their complementary cumulative distributions.

use serde::{Deserialize, Serialize};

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

impl Histogram {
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
}
