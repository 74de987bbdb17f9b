//! Everything a finished study writes besides the replica files:
//! `summary.json`, `summary.csv` and the figures. Shared by `run`, `merge`
//! and `plot`, so that they write the same bytes.

use std::path::Path;

use crate::results::{self, MeanErr, Results, Summary};
use crate::runner::{RunError, output_error};
use crate::study::Study;

/// Writes `summary.json`, `summary.csv` and the figures into `out`.
pub fn write(
    study: &Study,
    summary: &Summary,
    results: &Results,
    out: &Path,
) -> Result<(), RunError> {
    let _ = results;
    let json = out.join("summary.json");
    results::write_atomic(&json, results::to_json(summary).as_bytes())
        .map_err(|e| output_error(&json, e))?;
    let csv_path = out.join("summary.csv");
    let csv = summary_csv(study, summary).map_err(|e| output_error(&csv_path, e))?;
    results::write_atomic(&csv_path, csv.as_bytes()).map_err(|e| output_error(&csv_path, e))?;
    crate::plot::figures(study, summary, out)
}

fn cell_f64(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

/// A parameter value as text (strings without quotes).
pub fn cell_json(v: Option<&serde_json::Value>) -> String {
    match v {
        None | Some(serde_json::Value::Null) => String::new(),
        Some(serde_json::Value::String(s)) => s.clone(),
        Some(other) => other.to_string(),
    }
}

/// One row per point: the parameters as columns, then the flow rates.
pub fn summary_csv(study: &Study, summary: &Summary) -> Result<String, csv::Error> {
    let mut columns: Vec<String> = Vec::new();
    for p in &summary.points {
        for k in p.params.keys() {
            if !columns.contains(k) {
                columns.push(k.clone());
            }
        }
    }
    let normalized = study.normalize.is_some();
    let mut header = columns.clone();
    header.extend(["runs", "clogged", "flow_rate", "flow_rate_stderr"].map(String::from));
    if normalized {
        header.extend(
            [
                "normalized",
                "normalized_stderr",
                "reference_flow_rate",
                "reference_flow_rate_stderr",
            ]
            .map(String::from),
        );
    }
    for c in &study.companions {
        for col in ["runs", "clogged", "flow_rate", "flow_rate_stderr"] {
            header.push(format!("{}_{col}", c.name));
        }
        if normalized {
            header.push(format!("{}_normalized", c.name));
            header.push(format!("{}_normalized_stderr", c.name));
        }
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&header)?;
    let none = MeanErr {
        mean: None,
        stderr: None,
    };
    for p in &summary.points {
        let mut row: Vec<String> = columns.iter().map(|c| cell_json(p.params.get(c))).collect();
        row.push(p.runs.to_string());
        row.push(p.clogged.to_string());
        row.push(cell_f64(p.flow_rate.mean));
        row.push(cell_f64(p.flow_rate.stderr));
        if normalized {
            let n = p.normalized.unwrap_or(none);
            let r = p
                .reference
                .map_or(none, |k| summary.references[k].flow_rate);
            row.extend([
                cell_f64(n.mean),
                cell_f64(n.stderr),
                cell_f64(r.mean),
                cell_f64(r.stderr),
            ]);
        }
        for c in &study.companions {
            match p.companions.get(&c.name) {
                Some(s) => {
                    row.extend([
                        s.runs.to_string(),
                        s.clogged.to_string(),
                        cell_f64(s.flow_rate.mean),
                        cell_f64(s.flow_rate.stderr),
                    ]);
                    if normalized {
                        let n = s.normalized.unwrap_or(none);
                        row.extend([cell_f64(n.mean), cell_f64(n.stderr)]);
                    }
                }
                None => row.extend(std::iter::repeat_n(
                    String::new(),
                    if normalized { 6 } else { 4 },
                )),
            }
        }
        w.write_record(&row)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| csv::Error::from(e.into_error()))?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}
