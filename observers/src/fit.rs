//! Weighted least squares for a model of a few parameters
//! (Levenberg–Marquardt), with the parameters' standard errors.

/// A converged fit.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted {
    /// The parameters at the minimum.
    pub params: Vec<f64>,
    /// Their standard errors: the square roots of the diagonal of
    /// `(JᵀWJ)⁻¹`, scaled by `chi2 / dof` (so that they follow the scatter
    /// of the data about the model; NaN without degrees of freedom).
    pub errors: Vec<f64>,
    /// `Σ ((y - f) / s)²` at the minimum.
    pub chi2: f64,
    /// Points minus parameters.
    pub dof: usize,
}

/// A model: its value at `x` for parameters `p` and the gradient with
/// respect to `p`, or `None` where `p` is outside its domain.
pub type Model<'a> = &'a dyn Fn(f64, &[f64]) -> Option<(f64, Vec<f64>)>;

/// Minimises `Σ ((y_i - f(x_i, p)) / s_i)²` from `start`. Steps that
/// leave the model's domain are refused like steps that raise the sum.
pub fn least_squares(
    x: &[f64],
    y: &[f64],
    s: &[f64],
    start: &[f64],
    model: Model<'_>,
) -> Result<Fitted, String> {
    let n = start.len();
    if x.len() < n {
        return Err(format!("{} points cannot fix {n} parameters", x.len()));
    }
    let Some(mut chi2) = sum_of_squares(x, y, s, start, model) else {
        return Err("the starting parameters are outside the model's domain".into());
    };
    let mut p = start.to_vec();
    let mut lambda = 1e-3;
    for _ in 0..500 {
        let (a, g) = normal_equations(x, y, s, &p, model)?;
        let mut damped = a.clone();
        for k in 0..n {
            damped[k][k] += lambda * a[k][k].max(1e-300);
        }
        let Some(step) = solve(&damped, &g) else {
            lambda *= 10.0;
            continue;
        };
        let trial: Vec<f64> = p.iter().zip(&step).map(|(a, b)| a + b).collect();
        match sum_of_squares(x, y, s, &trial, model) {
            Some(c) if c <= chi2 => {
                let done = chi2 - c <= 1e-14 * chi2.max(1e-300)
                    && step
                        .iter()
                        .zip(&p)
                        .all(|(d, v)| d.abs() <= 1e-10 * v.abs().max(1e-10));
                p = trial;
                chi2 = c;
                lambda = (lambda / 10.0).max(1e-12);
                if done || chi2 == 0.0 {
                    break;
                }
            }
            _ => {
                lambda *= 10.0;
                if lambda > 1e12 {
                    break; // no step lowers the sum: a minimum
                }
            }
        }
    }
    let (a, _) = normal_equations(x, y, s, &p, model)?;
    let dof = x.len() - n;
    let scale = if dof > 0 { chi2 / dof as f64 } else { f64::NAN };
    let errors = match invert(&a) {
        Some(inv) => (0..n).map(|k| (inv[k][k] * scale).sqrt()).collect(),
        None => vec![f64::NAN; n],
    };
    Ok(Fitted {
        params: p,
        errors,
        chi2,
        dof,
    })
}

fn sum_of_squares(x: &[f64], y: &[f64], s: &[f64], p: &[f64], model: Model<'_>) -> Option<f64> {
    let mut sum = 0.0;
    for i in 0..x.len() {
        let (f, _) = model(x[i], p)?;
        let r = (y[i] - f) / s[i];
        sum += r * r;
    }
    sum.is_finite().then_some(sum)
}

type Matrix = Vec<Vec<f64>>;

/// `JᵀWJ` and `JᵀW r` at `p`.
fn normal_equations(
    x: &[f64],
    y: &[f64],
    s: &[f64],
    p: &[f64],
    model: Model<'_>,
) -> Result<(Matrix, Vec<f64>), String> {
    let n = p.len();
    let (mut a, mut g) = (vec![vec![0.0; n]; n], vec![0.0; n]);
    for i in 0..x.len() {
        let (f, grad) = model(x[i], p).ok_or("the fit left the model's domain")?;
        let w = 1.0 / (s[i] * s[i]);
        for j in 0..n {
            g[j] += w * grad[j] * (y[i] - f);
            for k in 0..n {
                a[j][k] += w * grad[j] * grad[k];
            }
        }
    }
    Ok((a, g))
}

/// `a⁻¹ b` by Gaussian elimination with partial pivoting; `None` when `a`
/// is singular.
pub fn solve(a: &[Vec<f64>], b: &[f64]) -> Option<Vec<f64>> {
    let n = b.len();
    let mut m: Matrix = a
        .iter()
        .zip(b)
        .map(|(row, v)| [row.as_slice(), &[*v]].concat())
        .collect();
    for c in 0..n {
        let pivot = (c..n).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))?;
        if m[pivot][c].abs() < 1e-300 || !m[pivot][c].is_finite() {
            return None;
        }
        m.swap(c, pivot);
        let top = m[c].clone();
        for row in m.iter_mut().skip(c + 1) {
            let f = row[c] / top[c];
            for (v, t) in row.iter_mut().zip(&top).skip(c) {
                *v -= f * t;
            }
        }
    }
    let mut out = vec![0.0; n];
    for r in (0..n).rev() {
        let tail: f64 = (r + 1..n).map(|k| m[r][k] * out[k]).sum();
        out[r] = (m[r][n] - tail) / m[r][r];
    }
    Some(out)
}

fn invert(a: &[Vec<f64>]) -> Option<Matrix> {
    let n = a.len();
    let columns: Option<Vec<Vec<f64>>> = (0..n)
        .map(|c| solve(a, &(0..n).map(|r| f64::from(r == c)).collect::<Vec<_>>()))
        .collect();
    let columns = columns?;
    Some(
        (0..n)
            .map(|r| (0..n).map(|c| columns[c][r]).collect())
            .collect(),
    )
}

/// The weighted straight line `y = a x + b` through the points: `(a, b)`.
pub fn line(x: &[f64], y: &[f64], s: &[f64]) -> Option<(f64, f64)> {
    let (mut sw, mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..x.len() {
        let w = 1.0 / (s[i] * s[i]);
        sw += w;
        sx += w * x[i];
        sy += w * y[i];
        sxx += w * x[i] * x[i];
        sxy += w * x[i] * y[i];
    }
    let det = sw * sxx - sx * sx;
    (det.abs() > 1e-300).then(|| ((sw * sxy - sx * sy) / det, (sxx * sy - sx * sxy) / det))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_line_is_recovered_with_the_textbook_errors() {
        // y = 2x + 1 with residuals +-0.1 alternating: the least-squares
        // line and its errors by the closed formulas
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [1.1, 2.9, 5.1, 6.9];
        let s = [1.0; 4];
        let model = |x: f64, p: &[f64]| Some((p[0] * x + p[1], vec![x, 1.0]));
        let f = least_squares(&x, &y, &s, &[1.0, 0.0], &model).unwrap();
        let (a, b) = line(&x, &y, &s).unwrap();
        assert!((f.params[0] - a).abs() < 1e-12 && (f.params[1] - b).abs() < 1e-12);
        assert!((a - 1.96).abs() < 1e-12 && (b - 1.06).abs() < 1e-12);
        // residual variance chi2 / 2; var(a) = s² / Sxx with Sxx = 5
        let s2 = f.chi2 / 2.0;
        assert!((f.errors[0] - (s2 / 5.0).sqrt()).abs() < 1e-12);
        assert!((f.errors[1] - (s2 * 14.0 / 20.0).sqrt()).abs() < 1e-12);
        assert_eq!(f.dof, 2);
    }

    #[test]
    fn too_few_points_and_a_start_outside_the_domain_are_refused() {
        let model = |x: f64, p: &[f64]| (p[0] > 0.0).then(|| (p[0] * x, vec![x]));
        assert_eq!(
            least_squares(&[], &[], &[], &[1.0], &model).unwrap_err(),
            "0 points cannot fix 1 parameters"
        );
        assert_eq!(
            least_squares(&[1.0], &[1.0], &[1.0], &[-1.0], &model).unwrap_err(),
            "the starting parameters are outside the model's domain"
        );
    }
}
