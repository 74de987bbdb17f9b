//! Where two points of a sweep differ: a [`crate::Fields`] map minus
//! another, bin by bin, with the difference in standard errors.

use discflow_core::outputs::MapFigure;
use discflow_core::{Analysis, FieldError, PluginInfo, PluginKind, inventory, serde_json};
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::fields::QUANTITIES;

/// For each curve of the sweep (the points that share every swept value but
/// `x`), the [`crate::Fields`] maps of the point at `x = at` minus those of
/// the point at `x = minus`, for each of `quantities`; and the same
/// difference in standard errors, `z = (a − b) / sqrt(se_a² + se_b²)`
/// (null where a bin lacks a value or an error: the errors come from the
/// spread across replicas, so each point needs two replicas or more). Maps
/// `field-difference-<quantity>-<k>` for curve `k` (blue below zero, red
/// above) and `field-difference-z-<quantity>-<k>`; their values as `.npy`.
///
/// ```toml
/// [[analyses]]
/// type = "FieldDifference"
/// x = "boundaries.1.height"   # optional when only one path is swept
/// at = 13.5
/// minus = 15.0
/// quantities = ["area_fraction", "vy"]   # optional: every field
/// observer = "Fields"          # optional: the observer's key
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldDifference {
    /// The swept path the two points differ in.
    #[serde(default)]
    pub x: Option<String>,
    /// Its value at the first point.
    pub at: f64,
    /// Its value at the point subtracted.
    pub minus: f64,
    /// The fields compared.
    #[serde(default = "every_quantity")]
    pub quantities: Vec<String>,
    /// The key of the `Fields` observer in the results.
    #[serde(default = "fields_key")]
    pub observer: String,
}

/// Which swept path `x` is, for messages.
const PATH: &str = "the two points differ in";

fn every_quantity() -> Vec<String> {
    QUANTITIES.iter().map(|(q, _)| q.to_string()).collect()
}

fn fields_key() -> String {
    "Fields".into()
}

/// Whether a swept value is `want`.
fn same(value: Option<f64>, want: f64) -> bool {
    value.is_some_and(|v| (v - want).abs() <= 1e-9 * want.abs().max(1.0))
}

impl FieldDifference {
    /// One map entry: `quantity` of point `a` minus that of point `b`.
    fn entry(
        &self,
        points: &[Value],
        (a, b): (usize, usize),
        quantity: &str,
        label: &str,
    ) -> Value {
        let fields = |k: usize| points[k].pointer(&format!("/observers/{}", self.observer));
        let (Some(fa), Some(fb)) = (fields(a), fields(b)) else {
            return json!({ "label": label, "quantity": quantity, "point": a, "minus_point": b,
                           "error": format!("no results of observer {} at both points", self.observer) });
        };
        if fa.get("grid") != fb.get("grid") {
            return json!({ "label": label, "quantity": quantity, "point": a, "minus_point": b,
                           "error": "the two points' fields are on different bins" });
        }
        let column = |f: &Value, pointer: String| -> Vec<Option<f64>> {
            f.pointer(&pointer)
                .and_then(Value::as_array)
                .map(|v| v.iter().map(Value::as_f64).collect())
                .unwrap_or_default()
        };
        let (va, vb) = (
            column(fa, format!("/{quantity}")),
            column(fb, format!("/{quantity}")),
        );
        let (sa, sb) = (
            column(fa, format!("/stderr/{quantity}")),
            column(fb, format!("/stderr/{quantity}")),
        );
        let at = |v: &[Option<f64>], k: usize| v.get(k).copied().flatten();
        let bins = va.len().min(vb.len());
        let difference: Vec<Option<f64>> =
            (0..bins).map(|k| Some(at(&va, k)? - at(&vb, k)?)).collect();
        let z: Vec<Option<f64>> = (0..bins)
            .map(|k| {
                let d = difference[k]?;
                let se = at(&sa, k)?.hypot(at(&sb, k)?);
                (se > 0.0).then(|| d / se)
            })
            .collect();
        let largest = z.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        json!({
            "label": label,
            "quantity": quantity,
            "point": a,
            "minus_point": b,
            "grid": fa["grid"],
            "difference": difference,
            "z": z,
            "largest_z": largest,
        })
    }
}

#[typetag::serde]
impl Analysis for FieldDifference {
    fn validate(&self, swept: &[String]) -> Result<(), FieldError> {
        for (name, v) in [("at", self.at), ("minus", self.minus)] {
            discflow_core::error::finite(name, v)?;
        }
        for (k, q) in self.quantities.iter().enumerate() {
            if !QUANTITIES.iter().any(|(name, _)| name == q) {
                let known: Vec<&str> = QUANTITIES.iter().map(|(n, _)| *n).collect();
                return Err(FieldError::new(
                    format!("quantities.{k}"),
                    format!("unknown field `{q}`; expected one of {}", known.join(", ")),
                ));
            }
        }
        crate::swept::check(self.x.as_deref(), swept, PATH)
    }

    fn analyse(&self, points: &[Value], swept: &[String]) -> Result<Value, String> {
        let x = crate::swept::path(self.x.as_deref(), swept, PATH)?;
        let others: Vec<&String> = swept.iter().filter(|s| **s != x).collect();
        let param = |k: usize, path: &str| {
            points[k].pointer(&format!("/params/{}", path.replace('/', "~1")))
        };
        let value = |k: usize| param(k, &x).and_then(Value::as_f64);
        let rest =
            |k: usize| -> Vec<Option<&Value>> { others.iter().map(|o| param(k, o)).collect() };
        let mut maps = Vec::new();
        for (curve, a) in (0..points.len())
            .filter(|&k| same(value(k), self.at))
            .enumerate()
        {
            let Some(b) =
                (0..points.len()).find(|&k| same(value(k), self.minus) && rest(k) == rest(a))
            else {
                return Err(format!(
                    "no point at {x} = {} beside the one at {}",
                    self.minus, self.at
                ));
            };
            let mut label = format!("{x} = {} minus {}", self.at, self.minus);
            for (o, v) in others.iter().zip(rest(a)) {
                label.push_str(&format!(
                    ", {o} = {}",
                    v.map_or("?".into(), Value::to_string)
                ));
            }
            for q in &self.quantities {
                let mut entry = self.entry(points, (a, b), q, &format!("{q}: {label}"));
                entry["name"] = json!(format!("{}-{curve}", q.replace('_', "-")));
                maps.push(entry);
            }
        }
        if maps.is_empty() {
            return Err(format!("no point at {x} = {}", self.at));
        }
        Ok(json!({ "x": x, "at": self.at, "minus": self.minus, "maps": maps }))
    }

    fn maps(&self) -> Vec<MapFigure> {
        let map = |stem: &str, values: &str, label: &str| MapFigure {
            stem: stem.into(),
            title: String::new(),
            label: label.into(),
            groups: Some("/maps".into()),
            grid: "/grid".into(),
            values: values.into(),
            diverging: true,
        };
        vec![
            map("field-difference", "/difference", "difference"),
            map("field-difference-z", "/z", "z (standard errors)"),
        ]
    }

    fn describe(&self, result: &Value) -> Vec<String> {
        let maps = result["maps"].as_array().map_or(&[][..], Vec::as_slice);
        maps.iter()
            .map(|m| match m.get("error").and_then(Value::as_str) {
                Some(e) => format!("{}: {e}", m["label"].as_str().unwrap_or("")),
                None => format!(
                    "{}: largest |difference| / stderr {:.1}",
                    m["label"].as_str().unwrap_or(""),
                    m["largest_z"].as_f64().unwrap_or(0.0)
                ),
            })
            .collect()
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Analysis,
        name: "FieldDifference",
        summary: "the Fields maps of one sweep point minus another's, per curve, with the difference in standard errors",
        example: "type = \"FieldDifference\"\nat = 13.5\nminus = 15.0\nx = \"boundaries.1.height\"   # optional when one path is swept\nquantities = [\"area_fraction\", \"vy\"]   # optional",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(h: f64, alpha: f64, phi: [f64; 2], se: [f64; 2]) -> Value {
        json!({
            "params": { "h": h, "alpha": alpha },
            "observers": { "Fields": {
                "grid": { "x0": 0.0, "y0": 0.0, "bin": 1.0, "nx": 2, "ny": 1 },
                "area_fraction": phi, "vy": [null, -0.1],
                "stderr": { "area_fraction": se, "vy": [null, 0.01] },
            }},
        })
    }

    #[test]
    fn each_curve_gets_its_difference_and_its_z_map() {
        let points = [
            point(13.5, 0.3, [0.8, 0.5], [0.01, 0.02]),
            point(15.0, 0.3, [0.7, 0.5], [0.02, 0.0]),
            point(13.5, 0.4, [0.6, 0.6], [0.01, 0.01]),
            point(15.0, 0.4, [0.6, 0.9], [0.01, 0.01]),
        ];
        let swept = ["h".to_string(), "alpha".to_string()];
        let a = FieldDifference {
            x: Some("h".into()),
            at: 13.5,
            minus: 15.0,
            quantities: vec!["area_fraction".into(), "vy".into()],
            observer: "Fields".into(),
        };
        a.validate(&swept).unwrap();
        let r = a.analyse(&points, &swept).unwrap();
        let maps = r["maps"].as_array().unwrap();
        assert_eq!(maps.len(), 4);
        assert_eq!(maps[0]["point"], 0);
        assert_eq!(maps[0]["minus_point"], 1);
        let d = maps[0]["difference"].as_array().unwrap();
        assert!((d[0].as_f64().unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(d[1].as_f64(), Some(0.0));
        let z = maps[0]["z"].as_array().unwrap();
        assert!((z[0].as_f64().unwrap() - 0.1 / 0.01f64.hypot(0.02)).abs() < 1e-9);
        // the second curve: alpha 0.4
        assert_eq!(maps[2]["point"], 2);
        assert_eq!(maps[2]["minus_point"], 3);
        assert!((maps[2]["difference"][1].as_f64().unwrap() + 0.3).abs() < 1e-12);
        // vy: a bin without a value has no difference
        assert!(maps[1]["difference"][0].is_null());
    }

    #[test]
    fn a_missing_point_and_an_unknown_field_are_named() {
        let swept = ["h".to_string()];
        let a = FieldDifference {
            x: None,
            at: 13.5,
            minus: 16.0,
            quantities: every_quantity(),
            observer: "Fields".into(),
        };
        let points = [point(13.5, 0.3, [0.8, 0.5], [0.01, 0.02])];
        assert_eq!(
            a.analyse(&points, &swept).unwrap_err(),
            "no point at h = 16 beside the one at 13.5"
        );
        let bad = FieldDifference {
            quantities: vec!["speed".into()],
            ..a
        };
        let e = bad.validate(&swept).unwrap_err();
        assert!(e.to_string().contains("unknown field `speed`"), "{e}");
    }
}
