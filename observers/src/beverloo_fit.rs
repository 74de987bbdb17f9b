//! Beverloo's law for the discharge of a 2D hopper, fitted across a sweep
//! of the orifice width.

use discflow_core::outputs::Axis;
use discflow_core::{
    Analysis, FieldError, FitFigure, PluginInfo, PluginKind, inventory, serde_json,
};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::fit::{Fitted, least_squares, line};

/// Fits Beverloo's law for two dimensions, `J = C (w - k d)^β`, to the flow
/// rate `J` against the orifice width `w` of a sweep: `C`, `k` (the
/// "empty annulus", in disc diameters `d`) and, with `free_beta = true`,
/// `β` (fixed at 3/2 otherwise, the 2D exponent), each with its standard
/// error. One fit per curve of the sweep (the points that share every other
/// swept value). Weighted by the points' standard errors (unweighted when a
/// point has none: a single replica); the errors are scaled by the reduced
/// χ², so they follow the scatter of the points about the law. Points
/// whose replicas all clogged carry no flow rate and are left out.
///
/// ```toml
/// [[analyses]]
/// type = "BeverlooFit"
/// x = "boundaries.0.orifice"   # optional when only one path is swept
/// diameter = 1.0               # optional: d, the unit of k
/// free_beta = false            # optional: fit β too
/// beta = 1.5                   # optional: β when it is fixed
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeverlooFit {
    /// The swept path holding the orifice width.
    #[serde(default)]
    pub x: Option<String>,
    /// The disc diameter `d` that `k` is measured in.
    #[serde(default = "one")]
    pub diameter: f64,
    /// Whether `β` is fitted.
    #[serde(default)]
    pub free_beta: bool,
    /// `β` when it is fixed (and the start when it is fitted).
    #[serde(default = "three_halves")]
    pub beta: f64,
}

/// Which swept path `x` is, for messages.
const WIDTH: &str = "of the orifice width";

fn one() -> f64 {
    1.0
}

fn three_halves() -> f64 {
    1.5
}

/// The points of one curve: widths, flow rates and their errors.
#[derive(Debug, Default)]
struct Curve {
    label: String,
    params: serde_json::Map<String, Value>,
    w: Vec<f64>,
    j: Vec<f64>,
    err: Vec<f64>,
}

impl BeverlooFit {
    /// `C (w - k d)^β` and its gradient in `(C, k[, β])`.
    fn law(&self, w: f64, p: &[f64]) -> Option<(f64, Vec<f64>)> {
        let (c, k) = (p[0], p[1]);
        let beta = if self.free_beta { p[2] } else { self.beta };
        let gap = w - k * self.diameter;
        if !(gap > 0.0 && c > 0.0 && beta > 0.0) {
            return None;
        }
        let g = gap.powf(beta);
        let mut grad = vec![g, -c * beta * self.diameter * gap.powf(beta - 1.0)];
        if self.free_beta {
            grad.push(c * g * gap.ln());
        }
        Some((c * g, grad))
    }

    /// Fits one curve.
    fn fit(&self, curve: &Curve) -> Result<(Fitted, bool), String> {
        let weighted = curve.err.iter().all(|e| e.is_finite() && *e > 0.0);
        let s = if weighted {
            curve.err.clone()
        } else {
            vec![1.0; curve.w.len()]
        };
        // the start: J^(1/β) is a straight line in w, C^(1/β) (w - k d)
        let z: Vec<f64> = curve.j.iter().map(|j| j.powf(1.0 / self.beta)).collect();
        let zs: Vec<f64> = curve
            .j
            .iter()
            .zip(&s)
            .map(|(j, e)| e * j.powf(1.0 / self.beta - 1.0) / self.beta)
            .collect();
        let (a, b) = line(&curve.w, &z, &zs).ok_or("the widths do not vary")?;
        if a <= 0.0 {
            return Err("the flow rate does not grow with the width".into());
        }
        let w_min = curve.w.iter().copied().fold(f64::INFINITY, f64::min);
        let k = (-b / (a * self.diameter)).min((w_min - 1e-3 * w_min.abs()) / self.diameter);
        let mut start = vec![a.powf(self.beta), k];
        if self.free_beta {
            start.push(self.beta);
        }
        let law = |w: f64, p: &[f64]| self.law(w, p);
        least_squares(&curve.w, &curve.j, &s, &start, &law).map(|f| (f, weighted))
    }

    /// The sweep's points grouped into curves (one per combination of the
    /// `others` swept values), in order of first appearance; `x` is the
    /// swept width.
    fn curves(points: &[Value], x: &str, others: &[String]) -> Result<Vec<Curve>, String> {
        let mut curves: Vec<Curve> = Vec::new();
        for p in points {
            let params = p
                .get("params")
                .and_then(Value::as_object)
                .ok_or("a point without params")?;
            let w = params
                .get(x)
                .and_then(Value::as_f64)
                .ok_or_else(|| format!("a point without a number at {x}"))?;
            let rest: serde_json::Map<String, Value> = params
                .iter()
                .filter(|(k, _)| others.contains(k))
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect();
            let curve = match curves.iter_mut().position(|c| c.params == rest) {
                Some(k) => &mut curves[k],
                None => {
                    let label = rest
                        .iter()
                        .map(|(k, v)| format!("{k} = {v}"))
                        .collect::<Vec<_>>()
                        .join(", ");
                    curves.push(Curve {
                        label,
                        params: rest,
                        ..Curve::default()
                    });
                    curves.last_mut().ok_or("no curve")?
                }
            };
            let mean = p.pointer("/flow_rate/mean").and_then(Value::as_f64);
            if let Some(j) = mean.filter(|j| j.is_finite() && *j > 0.0) {
                curve.w.push(w);
                curve.j.push(j);
                let e = p.pointer("/flow_rate/stderr").and_then(Value::as_f64);
                curve.err.push(e.unwrap_or(f64::NAN));
            }
        }
        Ok(curves)
    }

    fn entry(&self, curve: &Curve) -> Value {
        let mut entry = json!({
            "label": curve.label,
            "params": curve.params,
            "w": curve.w,
            "J": curve.j,
            "J_stderr": curve.err.iter().map(|e| if e.is_finite() { *e } else { 0.0 }).collect::<Vec<_>>(),
        });
        match self.fit(curve) {
            Ok((f, weighted)) => {
                let beta = if self.free_beta {
                    f.params[2]
                } else {
                    self.beta
                };
                let beta_err = self.free_beta.then(|| f.errors[2]);
                let hi = curve.w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let lo = f.params[1] * self.diameter;
                let curve_w: Vec<f64> = (0..=100)
                    .map(|i| lo + (hi - lo) * f64::from(i) / 100.0)
                    .collect();
                let curve_j: Vec<f64> = curve_w
                    .iter()
                    .map(|w| self.law(*w, &f.params).map_or(0.0, |v| v.0))
                    .collect();
                let fields = json!({
                    "C": f.params[0], "C_stderr": f.errors[0],
                    "k": f.params[1], "k_stderr": f.errors[1],
                    "beta": beta, "beta_stderr": beta_err,
                    "chi2": f.chi2, "dof": f.dof, "weighted": weighted,
                    "curve_w": curve_w, "curve_J": curve_j,
                });
                merge(&mut entry, fields);
            }
            Err(e) => merge(&mut entry, json!({ "error": e })),
        }
        entry
    }
}

fn merge(into: &mut Value, from: Value) {
    if let (Value::Object(a), Value::Object(b)) = (into, from) {
        a.extend(b);
    }
}

#[typetag::serde]
impl Analysis for BeverlooFit {
    fn validate(&self, swept: &[String]) -> Result<(), FieldError> {
        if !(self.diameter.is_finite() && self.diameter > 0.0) {
            return Err(FieldError::new(
                "diameter",
                format!("expected a positive diameter, got {}", self.diameter),
            ));
        }
        if !(self.beta.is_finite() && self.beta > 0.0) {
            return Err(FieldError::new(
                "beta",
                format!("expected a positive exponent, got {}", self.beta),
            ));
        }
        crate::swept::check(self.x.as_deref(), swept, WIDTH)
    }

    fn analyse(&self, points: &[Value], swept: &[String]) -> Result<Value, String> {
        let x = crate::swept::path(self.x.as_deref(), swept, WIDTH)?;
        let others: Vec<String> = swept.iter().filter(|s| **s != x).cloned().collect();
        let fits: Vec<Value> = Self::curves(points, &x, &others)?
            .iter()
            .map(|c| self.entry(c))
            .collect();
        Ok(json!({
            "x": x,
            "diameter": self.diameter,
            "free_beta": self.free_beta,
            "fits": fits,
        }))
    }

    fn describe(&self, result: &Value) -> Vec<String> {
        let fits = result["fits"].as_array().map_or(&[][..], Vec::as_slice);
        fits.iter()
            .map(|f| {
                let label = f["label"]
                    .as_str()
                    .filter(|l| !l.is_empty())
                    .unwrap_or("the sweep");
                if let Some(e) = f["error"].as_str() {
                    return format!("{label}: no fit: {e}");
                }
                let pm = |name: &str| {
                    let (v, e) = (
                        f[name].as_f64().unwrap_or(f64::NAN),
                        f[format!("{name}_stderr")].as_f64(),
                    );
                    match e {
                        Some(e) => format!("{v:.4} ± {e:.4}"),
                        None => format!("{v} (fixed)"),
                    }
                };
                let quality = if f["weighted"] == true {
                    format!(
                        "χ² = {:.2} for {} degrees of freedom",
                        f["chi2"].as_f64().unwrap_or(f64::NAN),
                        f["dof"]
                    )
                } else {
                    "unweighted: a point has no error bar".to_string()
                };
                format!(
                    "{label}: C = {}, k = {} d, β = {} ({quality})",
                    pm("C"),
                    pm("k"),
                    pm("beta"),
                )
            })
            .collect()
    }

    fn figures(&self) -> Vec<FitFigure> {
        vec![FitFigure {
            stem: "beverloo".into(),
            title: "Beverloo fit J = C (w - k d)^β".into(),
            x: Axis::linear("orifice width w"),
            y: Axis::linear("J (per {time})"),
            groups: "/fits".into(),
            label: "/label".into(),
            data: ("/w".into(), "/J".into(), "/J_stderr".into()),
            curve: ("/curve_w".into(), "/curve_J".into()),
        }]
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Analysis,
        name: "BeverlooFit",
        summary: "fits J = C (w - k d)^β to the flow rate against the swept orifice width: C, k and β with errors, one fit per curve",
        example: "type = \"BeverlooFit\"\nx = \"boundaries.0.orifice\"   # optional with one swept path\ndiameter = 1.0   # optional\nfree_beta = false   # optional\nbeta = 1.5   # optional",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(c: f64, k: f64, beta: f64, noise: &[f64]) -> Vec<Value> {
        [4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0]
            .iter()
            .zip(noise)
            .map(|(w, n)| {
                let j = c * (w - k).powf(beta);
                json!({"params": {"boundaries.0.orifice": w}, "flow_rate": {"mean": j * (1.0 + n), "stderr": 0.02 * j}})
            })
            .collect()
    }

    fn fit(text: &str, points: &[Value]) -> Value {
        let a: Box<dyn Analysis> = discflow_core::toml::from_str(text).unwrap();
        a.validate(&["boundaries.0.orifice".into()]).unwrap();
        a.analyse(points, &["boundaries.0.orifice".into()]).unwrap()["fits"][0].clone()
    }

    #[test]
    fn exact_data_give_back_the_law_s_parameters() {
        let exact = points(0.8, 1.3, 1.5, &[0.0; 7]);
        let f = fit("type = \"BeverlooFit\"", &exact);
        assert!((f["C"].as_f64().unwrap() - 0.8).abs() < 1e-9, "{f}");
        assert!((f["k"].as_f64().unwrap() - 1.3).abs() < 1e-9, "{f}");
        let f = fit(
            "type = \"BeverlooFit\"\nfree_beta = true\nbeta = 1.2",
            &points(0.5, 0.9, 1.7, &[0.0; 7]),
        );
        for (name, want) in [("C", 0.5), ("k", 0.9), ("beta", 1.7)] {
            assert!(
                (f[name].as_f64().unwrap() - want).abs() < 1e-7,
                "{name}: {f}"
            );
        }
    }

    #[test]
    fn noisy_data_give_the_parameters_within_their_errors() {
        // 2% scatter, the stated error of each point
        let noise = [0.02, -0.015, 0.01, -0.02, 0.005, 0.018, -0.01];
        let f = fit(
            "type = \"BeverlooFit\"\nfree_beta = true",
            &points(0.8, 1.3, 1.5, &noise),
        );
        for (name, want) in [("C", 0.8), ("k", 1.3), ("beta", 1.5)] {
            let (v, e) = (
                f[name].as_f64().unwrap(),
                f[format!("{name}_stderr")].as_f64().unwrap(),
            );
            assert!(
                e > 0.0 && (v - want).abs() < 2.0 * e,
                "{name} = {v} ± {e}, want {want}: {f}"
            );
        }
        assert_eq!(f["dof"], 4);
        assert_eq!(f["weighted"], true);
    }

    #[test]
    fn points_are_grouped_into_curves_and_clogged_points_left_out() {
        let mut pts = Vec::new();
        for alpha in [0.3, 0.4] {
            for (w, j) in [(5.0, 0.1), (6.0, 0.2), (7.0, 0.3), (8.0, f64::NAN)] {
                pts.push(json!({"params": {"boundaries.0.orifice": w, "model.proposal.alpha": alpha, "run.measure": 3000},
                                 "flow_rate": {"mean": if j.is_nan() { Value::Null } else { json!(j) }, "stderr": 0.01}}));
            }
        }
        let a: Box<dyn Analysis> =
            discflow_core::toml::from_str("type = \"BeverlooFit\"\nx = \"boundaries.0.orifice\"")
                .unwrap();
        let swept = ["boundaries.0.orifice".into(), "model.proposal.alpha".into()];
        let r = a.analyse(&pts, &swept).unwrap();
        let fits = r["fits"].as_array().unwrap();
        assert_eq!(fits.len(), 2);
        assert_eq!(fits[1]["label"], "model.proposal.alpha = 0.4");
        assert_eq!(fits[0]["w"], json!([5.0, 6.0, 7.0]));
        assert!(fits[0]["C"].as_f64().unwrap() > 0.0);
    }

    #[test]
    fn its_fields_are_checked_against_the_sweep() {
        let a: Box<dyn Analysis> =
            discflow_core::toml::from_str("type = \"BeverlooFit\"\nx = \"boundaries.0.angle\"")
                .unwrap();
        let e = a.validate(&["boundaries.0.orifice".into()]).unwrap_err();
        assert_eq!(
            (e.field.as_str(), e.message.as_str()),
            (
                "x",
                "`boundaries.0.angle` is not swept; the sweep has `boundaries.0.orifice`"
            )
        );
        let a: Box<dyn Analysis> = discflow_core::toml::from_str("type = \"BeverlooFit\"").unwrap();
        let e = a.validate(&["a".into(), "b".into()]).unwrap_err();
        assert_eq!(
            e.message,
            "expected the swept path of the orifice width (the sweep has `a`, `b`)"
        );
        let a: Box<dyn Analysis> =
            discflow_core::toml::from_str("type = \"BeverlooFit\"\nbeta = 0").unwrap();
        assert_eq!(
            a.validate(&["a".into()]).unwrap_err().message,
            "expected a positive exponent, got 0"
        );
    }
}
