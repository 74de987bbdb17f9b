//! The figures study analyses declare ([`discflow_core::Analysis::figures`]):
//! for each fitted curve, its data as markers with error bars and its model
//! as a line, in the curve's colour.

use std::path::{Path, PathBuf};

use discflow_core::outputs::fill_label;
use discflow_core::{FitFigure, ModelInfo};
use discflow_scenarios::{RunError, Summary};

use crate::canvas::{both, colour};
use crate::observed::{Chart, Series, numbers, titled};

/// Draws `spec` from the analysis result `result` into `<stem>.png` and
/// `.svg`; nothing when it holds no drawable data.
pub(crate) fn draw(
    summary: &Summary,
    result: &serde_json::Value,
    spec: &FitFigure,
    stem: &str,
    info: &ModelInfo,
    out: &Path,
) -> Result<Vec<PathBuf>, RunError> {
    let groups = result
        .pointer(&spec.groups)
        .and_then(|g| g.as_array())
        .map_or(&[][..], Vec::as_slice);
    let get =
        |entry: &serde_json::Value, at: &str| entry.pointer(at).map(numbers).unwrap_or_default();
    let mut series = Vec::new();
    for (k, entry) in groups.iter().enumerate() {
        let (x, y, e) = (
            get(entry, &spec.data.0),
            get(entry, &spec.data.1),
            get(entry, &spec.data.2),
        );
        let data = Series {
            label: String::new(),
            colour: colour(k),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            errors: x
                .iter()
                .zip(&y)
                .zip(&e)
                .map(|((x, y), e)| (*x, y - e, y + e))
                .collect(),
            band: Vec::new(),
            markers: true,
            joined: false,
        };
        let (cx, cy) = (get(entry, &spec.curve.0), get(entry, &spec.curve.1));
        let label = entry
            .pointer(&spec.label)
            .and_then(|l| l.as_str())
            .unwrap_or("");
        let curve = Series {
            label: if label.is_empty() {
                "fit".into()
            } else {
                label.to_string()
            },
            colour: colour(k),
            points: cx.into_iter().zip(cy).collect(),
            errors: Vec::new(),
            band: Vec::new(),
            markers: false,
            joined: true,
        };
        series.extend([data, curve]);
    }
    series.retain(|s| !s.points.is_empty());
    if series.is_empty() {
        return Ok(Vec::new());
    }
    let fill = |l: &str| fill_label(l, info.steps, info.time_unit);
    let title = titled(&summary.scenario, &spec.title, "");
    let fig = Chart {
        title: &title,
        x: (&fill(&spec.x.label), spec.x.scale),
        y: (&fill(&spec.y.label), spec.y.scale),
        series: &series,
    };
    both(out, stem, (1000, 720), &fig)
}
