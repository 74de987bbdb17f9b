//! The heat maps a study's observers and analyses declare
//! ([`discflow_core::Observer::maps`], [`discflow_core::Analysis::maps`]),
//! read out of a summary once, for the `.npy` files written here and the
//! figures the figures crate draws.

use std::path::{Path, PathBuf};

use discflow_core::outputs::{FieldGrid, MapFigure};

use crate::outputs::{cell_json, keyed_observers};
use crate::results::{self, Summary};
use crate::runner::{RunError, output_error};
use crate::study::Study;

/// One map to draw and write.
#[derive(Debug, Clone, PartialEq)]
pub struct Map {
    /// File stem (`<stem>.npy`, `.png`, `.svg`).
    pub stem: String,
    /// Title, the point's parameters or the entry's label included.
    pub title: String,
    /// Colour bar label.
    pub label: String,
    /// Colours symmetric about zero.
    pub diverging: bool,
    /// The sweep point whose boundaries are drawn on top.
    pub point: usize,
    /// The bins.
    pub grid: FieldGrid,
    /// Bin values, rows from the bottom (`None`: no value).
    pub values: Vec<Option<f64>>,
}

/// The map a figure declares in `result` (a point's combined observer
/// result, or an analysis's entry), if it has a grid and values that fit
/// it.
fn read(result: &serde_json::Value, spec: &MapFigure) -> Option<(FieldGrid, Vec<Option<f64>>)> {
    let grid: FieldGrid = serde_json::from_value(result.pointer(&spec.grid)?.clone()).ok()?;
    let values: Vec<Option<f64>> = result
        .pointer(&spec.values)?
        .as_array()?
        .iter()
        .map(serde_json::Value::as_f64)
        .collect();
    (values.len() == grid.len() && values.iter().any(Option::is_some)).then_some((grid, values))
}

/// A point's swept values, `h = 13.5, alpha = 0.333`.
fn point_label(summary: &Summary, k: usize) -> String {
    summary
        .sweep
        .iter()
        .map(|path| format!("{path} = {}", cell_json(summary.points[k].params.get(path))))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Every declared map of a finished study: for each observer's map, one
/// per point with results (`<stem>-<k>` for point `k`; `<stem>` when the
/// study has one point); for each analysis's, one per entry of its groups
/// (`<stem>-<name>` with the entry's `/name`, else its index). Maps without
/// a single value are left out.
pub fn maps(study: &Study, summary: &Summary) -> Vec<Map> {
    let mut out = Vec::new();
    let single = summary.points.len() == 1;
    for keyed in keyed_observers(study) {
        for spec in keyed.observer.maps() {
            let stem = keyed.stem(&spec.stem);
            for (k, p) in summary.points.iter().enumerate() {
                let Some((grid, values)) = p.observers.get(&keyed.key).and_then(|r| read(r, &spec))
                else {
                    continue;
                };
                let at = point_label(summary, k);
                out.push(Map {
                    stem: if single {
                        stem.clone()
                    } else {
                        format!("{stem}-{k}")
                    },
                    title: if at.is_empty() {
                        spec.title.clone()
                    } else {
                        format!("{}, {at}", spec.title)
                    },
                    label: spec.label.clone(),
                    diverging: spec.diverging,
                    point: k,
                    grid,
                    values,
                });
            }
        }
    }
    for (a, key) in study.keyed_analyses() {
        let Some(result) = summary.analyses.get(&key) else {
            continue;
        };
        let suffix = key.strip_prefix(a.typetag_name()).unwrap_or("");
        for spec in a.maps() {
            let entries = match &spec.groups {
                Some(g) => result
                    .pointer(g)
                    .and_then(|v| v.as_array())
                    .cloned()
                    .unwrap_or_default(),
                None => vec![result.clone()],
            };
            for (j, entry) in entries.iter().enumerate() {
                let Some((grid, values)) = read(entry, &spec) else {
                    continue;
                };
                let point = entry
                    .get("point")
                    .and_then(serde_json::Value::as_u64)
                    .map_or(0, |p| p as usize)
                    .min(summary.points.len().saturating_sub(1));
                let label = entry.get("label").and_then(|l| l.as_str()).unwrap_or("");
                let name = entry
                    .get("name")
                    .and_then(|n| n.as_str())
                    .map_or_else(|| j.to_string(), str::to_string);
                out.push(Map {
                    stem: format!("{}{suffix}-{name}", spec.stem),
                    title: [spec.title.as_str(), label]
                        .into_iter()
                        .filter(|s| !s.is_empty())
                        .collect::<Vec<_>>()
                        .join(", "),
                    label: spec.label.clone(),
                    diverging: spec.diverging,
                    point,
                    grid,
                    values,
                });
            }
        }
    }
    out
}

/// `values` as a NumPy `.npy` file (format 1.0): little-endian float64 of
/// shape `(ny, nx)`, rows from the bottom of the map, NaN for no value.
pub fn npy(grid: &FieldGrid, values: &[Option<f64>]) -> Vec<u8> {
    let dict = format!(
        "{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, {}), }}",
        grid.ny, grid.nx
    );
    // magic (6) + version (2) + length (2) + header, padded with spaces to
    // a multiple of 64 and ended by a newline
    let unpadded = 10 + dict.len() + 1;
    let header = format!(
        "{dict}{}\n",
        " ".repeat(unpadded.next_multiple_of(64) - unpadded)
    );
    let mut out = Vec::with_capacity(10 + header.len() + 8 * values.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in values {
        out.extend_from_slice(&v.unwrap_or(f64::NAN).to_le_bytes());
    }
    out
}

/// Writes every map of the study as `<stem>.npy` into `out`; returns the
/// files.
pub fn write(study: &Study, summary: &Summary, out: &Path) -> Result<Vec<PathBuf>, RunError> {
    let mut files = Vec::new();
    for map in maps(study, summary) {
        let path = out.join(format!("{}.npy", map.stem));
        results::write_atomic(&path, &npy(&map.grid, &map.values))
            .map_err(|e| output_error(&path, e))?;
        files.push(path);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_files_have_numpys_header_and_the_values_in_rows() {
        let grid = FieldGrid {
            x0: 0.0,
            y0: 0.0,
            bin: 1.0,
            nx: 3,
            ny: 2,
        };
        let bytes = npy(
            &grid,
            &[Some(1.0), None, Some(3.0), Some(4.0), Some(5.0), Some(6.0)],
        );
        assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
        let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + len) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
        assert!(header.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }"));
        assert!(header.ends_with('\n'));
        let data: Vec<f64> = bytes[10 + len..]
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(data.len(), 6);
        assert!(data[1].is_nan());
        assert_eq!((data[0], data[5]), (1.0, 6.0));
    }
}
