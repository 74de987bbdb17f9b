//! Everything a finished study writes besides the replica files and the
//! figures: `summary.json`, `summary.csv`, the tables its observers
//! declare ([`discflow_core::Observer::tables`]) and its maps' values. Shared by `run` and
//! `merge`, so that they write the same bytes.

use std::path::{Path, PathBuf};

use discflow_core::observer::{self, Observer};
use discflow_core::outputs::TableSpec;

use crate::results::{self, MeanErr, Summary};
use crate::runner::{RunError, output_error};
use crate::study::Study;

/// Writes `summary.json`, `summary.csv`, every declared table and every
/// declared map's `.npy` ([`crate::maps`]) into `out`; returns the tables'
/// and the maps' files.
pub fn write(study: &Study, summary: &Summary, out: &Path) -> Result<Vec<PathBuf>, RunError> {
    let put = |name: &str, text: &str| {
        let path = out.join(name);
        results::write_atomic(&path, text.as_bytes()).map_err(|e| output_error(&path, e))?;
        Ok(path)
    };
    put("summary.json", &results::to_json(summary))?;
    let csv = summary_csv(study, summary).map_err(|e| output_error(&out.join("summary.csv"), e))?;
    put("summary.csv", &csv)?;
    let mut files = Vec::new();
    for (stem, table) in tables(study, summary) {
        let name = format!("{stem}.csv");
        let csv = table.map_err(|e| output_error(&out.join(&name), e))?;
        files.push(put(&name, &csv)?);
    }
    files.extend(crate::maps::write(study, summary, out)?);
    Ok(files)
}

/// Every table the study's observers declare: file stem and CSV text.
pub fn tables(study: &Study, summary: &Summary) -> Vec<(String, Result<String, csv::Error>)> {
    let mut out = Vec::new();
    for keyed in keyed_observers(study) {
        for spec in keyed.observer.tables() {
            out.push((
                keyed.stem(&spec.stem),
                table_csv(summary, &keyed.key, &spec),
            ));
        }
    }
    out
}

/// An observer of a study with its key in the results.
pub struct Keyed<'a> {
    /// The configured observer.
    pub observer: &'a dyn Observer,
    /// Its key ([`observer::keys`]): the type name, `_2` added for a second
    /// observer of the same type.
    pub key: String,
}

impl Keyed<'_> {
    /// A declared file stem with the key's `_2`, if any, so that two
    /// observers of one type write two files.
    pub fn stem(&self, declared: &str) -> String {
        let suffix = &self.key[self.observer.typetag_name().len()..];
        format!("{declared}{suffix}")
    }
}

/// The study's observers (every run configures the same ones), keyed.
pub fn keyed_observers(study: &Study) -> Vec<Keyed<'_>> {
    let configured = &study.runs[0].loaded.scenario.observers;
    let keys = observer::keys(configured.iter().map(|o| o.typetag_name()));
    configured
        .iter()
        .zip(keys)
        .map(|(o, key)| Keyed {
            observer: o.as_ref(),
            key,
        })
        .collect()
}

/// The parameter columns of a summary: every overridden or swept path, in
/// the order the points first name them.
fn param_columns(summary: &Summary) -> Vec<String> {
    let mut columns: Vec<String> = Vec::new();
    for p in &summary.points {
        for k in p.params.keys() {
            if !columns.contains(k) {
                columns.push(k.clone());
            }
        }
    }
    columns
}

/// One declared table: for each point, one row per entry of its array
/// columns (a number column repeated on each), after the point's
/// parameters. A point without this observer's results has no rows.
fn table_csv(summary: &Summary, key: &str, spec: &TableSpec) -> Result<String, csv::Error> {
    let params = param_columns(summary);
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = params.clone();
    header.extend(spec.columns.iter().map(|(name, _)| name.clone()));
    w.write_record(&header)?;
    for p in &summary.points {
        let Some(result) = p.observers.get(key) else {
            continue;
        };
        let columns: Vec<Vec<String>> = spec
            .columns
            .iter()
            .map(|(_, pointer)| match result.pointer(pointer) {
                Some(serde_json::Value::Array(items)) => {
                    items.iter().map(|v| cell_json(Some(v))).collect()
                }
                other => vec![cell_json(other)],
            })
            .collect();
        let rows = columns.iter().map(Vec::len).max().unwrap_or(0);
        let fixed: Vec<String> = params.iter().map(|c| cell_json(p.params.get(c))).collect();
        for r in 0..rows {
            let mut row = fixed.clone();
            row.extend(columns.iter().map(|c| match c.len() {
                1 => c[0].clone(),
                _ => c.get(r).cloned().unwrap_or_default(),
            }));
            w.write_record(&row)?;
        }
    }
    let bytes = w
        .into_inner()
        .map_err(|e| csv::Error::from(e.into_error()))?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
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
    let columns = param_columns(summary);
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
