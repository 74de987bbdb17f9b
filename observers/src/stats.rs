//! Small statistics helpers shared by observers and the ensemble runner.

/// Mean and standard error of the mean of `values`.
///
/// The standard error is `s / sqrt(n)` with the sample standard deviation
/// `s` (n − 1 in the denominator); `None` when `n < 2`. The mean is `None`
/// when there are no values.
pub fn mean_stderr(values: &[f64]) -> (Option<f64>, Option<f64>) {
    let n = values.len();
    if n == 0 {
        return (None, None);
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (Some(mean), None);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    (Some(mean), Some((var / n as f64).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed() {
        // mean 2.5, sample variance 5/3, stderr sqrt(5/12)
        let (m, e) = mean_stderr(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, Some(2.5));
        assert!((e.unwrap() - (5.0f64 / 12.0).sqrt()).abs() < 1e-15);
        assert_eq!(mean_stderr(&[7.0]), (Some(7.0), None));
        assert_eq!(mean_stderr(&[]), (None, None));
    }
}
