//! The kinematic model of granular drainage fitted to a velocity field: how
//! fast the flow above an orifice spreads with height.

use discflow_core::outputs::Axis;
use discflow_core::{
    Analysis, FieldError, FitFigure, PluginInfo, PluginKind, inventory, serde_json,
};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::fit::{Fitted, least_squares};

/// The kinematic model (Nedderman and Tüzün 1979) says that the downward
/// velocity `v` above an orifice obeys a diffusion equation in the height
/// `z`, `∂v/∂z = b ∂²v/∂x²`: each row's profile `v(x)` is a Gaussian whose
/// variance grows linearly, `σ²(z) = σ₀² + 2 b z` (`σ₀²` from the orifice's
/// width). `b`, a length, says how fast the flow spreads: `a / (4 √3)` for
/// the void model on a triangular lattice of spacing `a`.
///
/// For each point of the study, from its [`crate::Fields`] result: every
/// row of bins whose centre lies `heights[0] <= z <= heights[1]` above
/// `floor` gets the Gaussian `-vy = A exp(-(x - μ)² / (2 σ²))` fitted by
/// weighted least squares (each bin weighted by its standard error across
/// replicas, so a point needs two replicas or more; bins without a value
/// are left out), then `σ²` against `z` gets the straight line, weighted
/// by the errors of `σ²`. Both fits report χ² and degrees of freedom: the
/// rows' χ² test the Gaussian shape, the line's the linear growth. Errors
/// are scaled by the reduced χ², as in [`crate::BeverlooFit`].
///
/// Figure `kinematic` (σ² against z and the line, one curve a point).
///
/// ```toml
/// [[analyses]]
/// type = "KinematicFit"
/// heights = [5.0, 40.0]   # the rows fitted, as heights above the floor
/// floor = 0.0             # optional: the orifice's height
/// observer = "Fields"     # optional: the observer's key
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KinematicFit {
    /// The lowest and highest heights above `floor` of the rows fitted.
    pub heights: [f64; 2],
    /// The height of the orifice, from which `z` is measured.
    #[serde(default)]
    pub floor: f64,
    /// The key of the `Fields` observer in the results.
    #[serde(default = "fields_key")]
    pub observer: String,
}

fn fields_key() -> String {
    "Fields".into()
}

/// One row's profile: centres, `-vy` and its errors.
struct Row {
    z: f64,
    x: Vec<f64>,
    v: Vec<f64>,
    s: Vec<f64>,
}

/// `A exp(-(x - μ)² / (2 σ²))` and its gradient in `(A, μ, σ²)`.
fn gaussian(x: f64, p: &[f64]) -> Option<(f64, Vec<f64>)> {
    let (a, mu, s2) = (p[0], p[1], p[2]);
    if !(a > 0.0 && s2 > 0.0) {
        return None;
    }
    let d = x - mu;
    let e = (-d * d / (2.0 * s2)).exp();
    let f = a * e;
    Some((f, vec![e, f * d / s2, f * d * d / (2.0 * s2 * s2)]))
}

/// Fits the Gaussian to one row, started from its moments.
fn fit_row(row: &Row) -> Result<Fitted, String> {
    let weight: f64 = row.v.iter().map(|v| v.max(0.0)).sum();
    if weight <= 0.0 {
        return Err("no downward flow".into());
    }
    let mu = row
        .x
        .iter()
        .zip(&row.v)
        .map(|(x, v)| x * v.max(0.0))
        .sum::<f64>()
        / weight;
    let s2 = row
        .x
        .iter()
        .zip(&row.v)
        .map(|(x, v)| (x - mu).powi(2) * v.max(0.0))
        .sum::<f64>()
        / weight;
    let a = row.v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let spacing = row
        .x
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let start = [a, mu, s2.max(spacing * spacing)];
    least_squares(&row.x, &row.v, &row.s, &start, &gaussian)
}

impl KinematicFit {
    /// The rows of one point's `Fields` result within the heights.
    fn rows(&self, fields: &Value) -> Result<Vec<Row>, String> {
        let grid = &fields["grid"];
        let number = |k: &str| {
            grid[k]
                .as_f64()
                .ok_or_else(|| format!("the Fields result has no grid.{k}"))
        };
        let (x0, y0, bin) = (number("x0")?, number("y0")?, number("bin")?);
        let (nx, ny) = (number("nx")? as usize, number("ny")? as usize);
        let column = |pointer: &str| -> Result<Vec<Option<f64>>, String> {
            let values = fields
                .pointer(pointer)
                .and_then(Value::as_array)
                .ok_or_else(|| format!("the Fields result has no {pointer}"))?;
            Ok(values.iter().map(Value::as_f64).collect())
        };
        let (vy, se) = (column("/vy")?, column("/stderr/vy")?);
        if vy.len() != nx * ny || se.len() != nx * ny {
            return Err("the Fields result's vy does not match its grid".into());
        }
        let mut rows = Vec::new();
        for iy in 0..ny {
            let z = y0 + (iy as f64 + 0.5) * bin - self.floor;
            if !(self.heights[0] <= z && z <= self.heights[1]) {
                continue;
            }
            let mut row = Row {
                z,
                x: Vec::new(),
                v: Vec::new(),
                s: Vec::new(),
            };
            for ix in 0..nx {
                let k = iy * nx + ix;
                if let (Some(v), Some(s)) = (vy[k], se[k])
                    && s > 0.0
                {
                    row.x.push(x0 + (ix as f64 + 0.5) * bin);
                    row.v.push(-v);
                    row.s.push(s);
                }
            }
            rows.push(row);
        }
        Ok(rows)
    }

    /// The fits of one point: each row's Gaussian, and the line of σ².
    fn entry(&self, point: &Value, index: usize, label: String) -> Value {
        let mut entry = json!({ "label": label, "point": index });
        let Some(fields) = point.pointer(&format!("/observers/{}", self.observer)) else {
            entry["error"] = json!(format!("no results of observer {}", self.observer));
            return entry;
        };
        let rows = match self.rows(fields) {
            Ok(r) => r,
            Err(e) => {
                entry["error"] = json!(e);
                return entry;
            }
        };
        let mut fitted = Vec::new();
        let (mut z, mut s2, mut s2_err) = (Vec::new(), Vec::new(), Vec::new());
        for row in &rows {
            if row.x.len() < 4 {
                fitted.push(json!({ "z": row.z, "error": format!("{} bins with values and errors (a point needs two replicas or more)", row.x.len()) }));
                continue;
            }
            match fit_row(row) {
                Ok(f) if f.errors[2].is_finite() && f.errors[2] > 0.0 => {
                    z.push(row.z);
                    s2.push(f.params[2]);
                    s2_err.push(f.errors[2]);
                    fitted.push(json!({
                        "z": row.z, "A": f.params[0], "mu": f.params[1],
                        "sigma2": f.params[2], "sigma2_stderr": f.errors[2],
                        "chi2": f.chi2, "dof": f.dof,
                    }));
                }
                Ok(_) => {
                    fitted.push(json!({ "z": row.z, "error": "the Gaussian's width has no error" }))
                }
                Err(e) => fitted.push(json!({ "z": row.z, "error": e })),
            }
        }
        entry["rows"] = json!(fitted);
        entry["z"] = json!(z);
        entry["sigma2"] = json!(s2);
        entry["sigma2_stderr"] = json!(s2_err);
        let straight = |z: f64, p: &[f64]| Some((p[0] + 2.0 * p[1] * z, vec![1.0, 2.0 * z]));
        match least_squares(&z, &s2, &s2_err, &[0.0, 0.1], &straight) {
            Ok(f) => {
                let (lo, hi) = (self.heights[0].min(0.0), self.heights[1]);
                let curve_z: Vec<f64> = (0..=50)
                    .map(|i| lo + (hi - lo) * f64::from(i) / 50.0)
                    .collect();
                let curve_s2: Vec<f64> = curve_z
                    .iter()
                    .map(|z| f.params[0] + 2.0 * f.params[1] * z)
                    .collect();
                let (row_chi2, row_dof) = fitted.iter().fold((0.0, 0u64), |(c, d), r| {
                    (
                        c + r["chi2"].as_f64().unwrap_or(0.0),
                        d + r["dof"].as_u64().unwrap_or(0),
                    )
                });
                for (k, v) in [
                    ("b", json!(f.params[1])),
                    ("b_stderr", json!(f.errors[1])),
                    ("sigma2_0", json!(f.params[0])),
                    ("sigma2_0_stderr", json!(f.errors[0])),
                    ("chi2", json!(f.chi2)),
                    ("dof", json!(f.dof)),
                    ("rows_chi2", json!(row_chi2)),
                    ("rows_dof", json!(row_dof)),
                    ("curve_z", json!(curve_z)),
                    ("curve_sigma2", json!(curve_s2)),
                ] {
                    entry[k] = v;
                }
            }
            Err(e) => entry["error"] = json!(format!("no line through σ²(z): {e}")),
        }
        entry
    }
}

#[typetag::serde]
impl Analysis for KinematicFit {
    fn validate(&self, _swept: &[String]) -> Result<(), FieldError> {
        let [lo, hi] = self.heights;
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
            return Err(FieldError::new(
                "heights",
                format!(
                    "expected [lowest, highest] heights above the floor, 0 <= lowest < highest, got [{lo}, {hi}]"
                ),
            ));
        }
        discflow_core::error::finite("floor", self.floor)
    }

    fn analyse(&self, points: &[Value], swept: &[String]) -> Result<Value, String> {
        let fits: Vec<Value> = points
            .iter()
            .enumerate()
            .map(|(k, p)| {
                let label = swept
                    .iter()
                    .map(|s| {
                        let v = p.pointer(&format!("/params/{}", s.replace('/', "~1")));
                        format!("{s} = {}", v.map_or("?".into(), Value::to_string))
                    })
                    .collect::<Vec<_>>()
                    .join(", ");
                self.entry(p, k, label)
            })
            .collect();
        Ok(json!({ "heights": self.heights, "floor": self.floor, "fits": fits }))
    }

    fn describe(&self, result: &Value) -> Vec<String> {
        let fits = result["fits"].as_array().map_or(&[][..], Vec::as_slice);
        fits.iter()
            .map(|f| {
                let label = f["label"].as_str().filter(|l| !l.is_empty()).unwrap_or("the study");
                if let Some(e) = f["error"].as_str() {
                    return format!("{label}: no kinematic fit: {e}");
                }
                let n = |k: &str| f[k].as_f64().unwrap_or(f64::NAN);
                format!(
                    "{label}: b = {:.4} ± {:.4} d (σ² = σ₀² + 2 b z, σ₀² = {:.2} ± {:.2}; line χ² = {:.1} for {} degrees of freedom; the rows' Gaussians χ² = {:.0} for {})",
                    n("b"),
                    n("b_stderr"),
                    n("sigma2_0"),
                    n("sigma2_0_stderr"),
                    n("chi2"),
                    f["dof"],
                    n("rows_chi2"),
                    f["rows_dof"],
                )
            })
            .collect()
    }

    fn figures(&self) -> Vec<FitFigure> {
        vec![FitFigure {
            stem: "kinematic".into(),
            title: "kinematic model: σ²(z) = σ₀² + 2 b z".into(),
            x: Axis::linear("height above the orifice z"),
            y: Axis::linear("variance of the velocity profile σ²"),
            groups: "/fits".into(),
            label: "/label".into(),
            data: ("/z".into(), "/sigma2".into(), "/sigma2_stderr".into()),
            curve: ("/curve_z".into(), "/curve_sigma2".into()),
        }]
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Analysis,
        name: "KinematicFit",
        summary: "fits the kinematic model to a Fields velocity map: a Gaussian profile per row, its variance linear in height, σ² = σ₀² + 2 b z; b with errors and χ², one fit per point",
        example: "type = \"KinematicFit\"\nheights = [5.0, 40.0]   # rows fitted, above the floor\nfloor = 0.0   # optional\nobserver = \"Fields\"   # optional",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point whose Fields result is the kinematic profile `-vy = q /
    /// sqrt(2π σ²) exp(-x²/(2σ²))`, `σ² = s0 + 2 b z`, on bins of side 1
    /// from x = -20 to 20 and y = 0 to 30, with `noise(k)` added to bin k
    /// and errors `se`.
    fn point(b: f64, s0: f64, se: f64, noise: &dyn Fn(usize) -> f64) -> Value {
        let (nx, ny) = (40usize, 30usize);
        let mut vy = Vec::new();
        for iy in 0..ny {
            for ix in 0..nx {
                let (x, z) = (-20.0 + ix as f64 + 0.5, iy as f64 + 0.5);
                let s2 = s0 + 2.0 * b * z;
                let v = (-x * x / (2.0 * s2)).exp() / (2.0 * std::f64::consts::PI * s2).sqrt();
                vy.push(-(v + noise(iy * nx + ix)));
            }
        }
        json!({
            "params": { "run.seed": 1 },
            "observers": { "Fields": {
                "grid": { "x0": -20.0, "y0": 0.0, "bin": 1.0, "nx": nx, "ny": ny },
                "vy": vy,
                "stderr": { "vy": vec![se; nx * ny] },
            }},
        })
    }

    fn fit(text: &str, points: &[Value]) -> Value {
        let a: KinematicFit = discflow_core::toml::from_str(text).unwrap();
        a.validate(&[]).unwrap();
        a.analyse(points, &[]).unwrap()
    }

    #[test]
    fn the_exact_profile_gives_back_b_and_the_orifice_s_width() {
        let r = fit("heights = [2.0, 25.0]", &[point(0.15, 1.0, 1e-6, &|_| 0.0)]);
        let f = &r["fits"][0];
        assert!((f["b"].as_f64().unwrap() - 0.15).abs() < 1e-6, "{f}");
        assert!((f["sigma2_0"].as_f64().unwrap() - 1.0).abs() < 1e-4, "{f}");
        // rows from z = 2.5 to 24.5
        assert_eq!(f["z"].as_array().unwrap().len(), 23);
        // the exact Gaussians: each row fits to round-off (the line's χ²
        // is then round-off over round-off, and says nothing)
        assert!(f["rows_chi2"].as_f64().unwrap() < 1e-12, "{f}");
    }

    #[test]
    fn noisy_profiles_give_b_within_its_error() {
        // a fixed pseudo-random noise of standard deviation 1e-3
        let noise = |k: usize| {
            let h = (k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
            ((h >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2e-3 * 3f64.sqrt()
        };
        let r = fit("heights = [2.0, 29.0]", &[point(0.2, 0.5, 1e-3, &noise)]);
        let f = &r["fits"][0];
        let (b, e) = (f["b"].as_f64().unwrap(), f["b_stderr"].as_f64().unwrap());
        assert!(e > 0.0 && e < 0.05, "{f}");
        assert!((b - 0.2).abs() < 3.0 * e, "b = {b} ± {e}");
        // the rows' χ² follow the noise: about one a degree of freedom
        let per = f["rows_chi2"].as_f64().unwrap() / f["rows_dof"].as_f64().unwrap();
        assert!((0.8..1.2).contains(&per), "{per}");
    }

    #[test]
    fn a_point_without_errors_or_fields_says_so() {
        let mut p = point(0.15, 1.0, 1e-6, &|_| 0.0);
        p["observers"]["Fields"]["stderr"]["vy"] = json!(vec![Value::Null; 1200]);
        let r = fit("heights = [2.0, 25.0]", &[p, json!({ "params": {} })]);
        let rows = r["fits"][0]["rows"].as_array().unwrap();
        assert!(
            rows[0]["error"]
                .as_str()
                .unwrap()
                .contains("two replicas or more")
        );
        assert!(r["fits"][0]["error"].as_str().unwrap().contains("no line"));
        assert_eq!(r["fits"][1]["error"], "no results of observer Fields");
    }

    #[test]
    fn its_heights_are_checked() {
        let a: KinematicFit = discflow_core::toml::from_str("heights = [5.0, 2.0]").unwrap();
        let e = a.validate(&[]).unwrap_err();
        assert_eq!(e.field, "heights");
        assert!(e.message.contains("0 <= lowest < highest"), "{}", e.message);
    }
}
