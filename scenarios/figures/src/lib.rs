//! # discflow-figures
//!
//! The figures of a finished study, as PNG and SVG, drawn with plotters
//! from data only (the same summary gives the same bytes):
//!
//! - `flow` — the flow rate (or `J_a/J_o`) against the swept parameter,
//!   with companions and references (paper Figs. 3, 4a, 5a);
//! - every figure an observer declares ([`discflow_core::Observer::figures`]),
//!   such as the CCDFs of the egress intervals and of `|n_hit|` (Figs. 4b,
//!   5b, 6): this crate knows no observer by name;
//! - the heat maps observers and analyses declare
//!   ([`discflow_core::Observer::maps`]), with the boundaries on top;
//! - [`snapshot`]: a system's boundaries and discs (Fig. 1b).
//!
//! The scenario crate writes results and tables and knows nothing of
//! drawing; the command line passes [`draw`] to the runner.

mod analysed;
mod canvas;
mod curves;
mod flow;
mod mapped;
mod observed;
mod snapshot;

use std::path::{Path, PathBuf};

use discflow_scenarios::results::Summary;
use discflow_scenarios::{RunError, Study};

pub use snapshot::{Colouring, snapshot};

/// Writes every figure of a finished study into `out` and returns the files
/// written: the flow-rate figure for a sweep of two points or more, then
/// each observer's declared figures. Its signature is
/// [`discflow_scenarios::runner::DrawFigures`].
pub fn draw(study: &Study, summary: &Summary, out: &Path) -> Result<Vec<PathBuf>, RunError> {
    let mut files = Vec::new();
    let Some(curves) = curves::curves(study, summary) else {
        return Ok(files);
    };
    if let Some((_, x_label)) = study.x_axis()
        && summary.points.len() >= 2
    {
        files.extend(flow::draw(study, summary, &curves, &x_label, out)?);
    }
    let info = study.runs[0].loaded.model_info();
    for keyed in discflow_scenarios::outputs::keyed_observers(study) {
        for spec in keyed.observer.figures() {
            let declared = observed::Declared {
                key: &keyed.key,
                stem: keyed.stem(&spec.stem),
                spec,
            };
            files.extend(observed::draw(
                study, summary, &curves, &declared, &info, out,
            )?);
        }
    }
    for (a, key) in study.keyed_analyses() {
        let Some(result) = summary.analyses.get(&key) else {
            continue;
        };
        let suffix = key.strip_prefix(a.typetag_name()).unwrap_or("");
        for spec in a.figures() {
            let stem = format!("{}{suffix}", spec.stem);
            files.extend(analysed::draw(summary, result, &spec, &stem, &info, out)?);
        }
    }
    files.extend(mapped::draw(study, summary, &info, out)?);
    Ok(files)
}

/// Redraws the figures of a finished output folder from its `summary.json`
/// (`discflow plot DIR`).
pub fn redraw(dir: &Path) -> Result<(Summary, Vec<PathBuf>), RunError> {
    let (_, _, study) = discflow_scenarios::merge::study_of(dir)?;
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        RunError::Merge(format!(
            "{}: {e} (is the run finished? a shard folder needs `discflow merge` first)",
            path.display()
        ))
    })?;
    let summary: Summary = serde_json::from_str(&text)
        .map_err(|e| RunError::Merge(format!("{}: {e}", path.display())))?;
    let files = draw(&study, &summary, dir)?;
    Ok((summary, files))
}
