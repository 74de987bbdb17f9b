//! Study analyses: computations on a finished study's points, such as a fit
//! of the flow rate against a swept parameter.

use std::fmt::Debug;

use crate::error::FieldError;
use crate::outputs::{Axis, MapFigure};

/// Reads the summaries of a study's sweep points and computes something
/// from all of them together (a fit across the sweep), declared in the
/// scenario file as `[[analyses]]`.
///
/// Contract: [`Analysis::validate`] once, when the scenario is loaded,
/// with the swept paths; [`Analysis::analyse`] once the study's points are
/// summarised (after `discflow run` and `discflow merge`), with the swept
/// paths again and each point's entry of `summary.json`'s `points` (its `params`, `flow_rate`
/// `{mean, stderr}`, `normalized`, `clogged`, `runs` and its observers'
/// combined results). Its result goes into `summary.json`'s `analyses`, and
/// the figures it declares ([`Analysis::figures`]) are drawn from that
/// result. An analysis that cannot compute (too few points) returns an
/// error message: the study keeps its results, records the message and
/// warns. Analyses read results; they never run anything.
///
/// ```
/// use discflow_core::{Analysis, FieldError, serde_json};
/// use serde::{Deserialize, Serialize};
///
/// /// The largest flow rate of the sweep.
/// #[derive(Debug, Clone, Serialize, Deserialize)]
/// #[serde(deny_unknown_fields)]
/// struct Peak {}
///
/// #[typetag::serde]
/// impl Analysis for Peak {
///     fn analyse(&self, points: &[serde_json::Value], _swept: &[String]) -> Result<serde_json::Value, String> {
///         let best = points
///             .iter()
///             .filter_map(|p| p.pointer("/flow_rate/mean")?.as_f64())
///             .fold(f64::NEG_INFINITY, f64::max);
///         Ok(serde_json::json!({ "peak": best }))
///     }
/// }
///
/// let a: Box<dyn Analysis> = discflow_core::toml::from_str("type = \"Peak\"").unwrap();
/// let points = [serde_json::json!({ "flow_rate": { "mean": 0.2 } })];
/// assert_eq!(a.analyse(&points, &[]).unwrap()["peak"], 0.2);
/// ```
#[typetag::serde(tag = "type")]
pub trait Analysis: Debug + Send + Sync + dyn_clone::DynClone {
    /// Checks the fields against the study's swept paths; the error names
    /// the field.
    fn validate(&self, _swept: &[String]) -> Result<(), FieldError> {
        Ok(())
    }
    /// The result, as JSON, from every point's summary in sweep order and
    /// the swept paths (the keys of the points' `params` that vary; the
    /// others are the command line's overrides).
    fn analyse(
        &self,
        points: &[serde_json::Value],
        swept: &[String],
    ) -> Result<serde_json::Value, String>;
    /// The figures drawn from the result (default: none).
    fn figures(&self) -> Vec<FitFigure> {
        Vec::new()
    }
    /// The heat maps drawn from the result, and written as `.npy`
    /// (default: none).
    fn maps(&self) -> Vec<MapFigure> {
        Vec::new()
    }
    /// Lines that `discflow run` prints of the result (default: none).
    fn describe(&self, _result: &serde_json::Value) -> Vec<String> {
        Vec::new()
    }
}

dyn_clone::clone_trait_object!(Analysis);

/// A figure of an analysis's result: for each entry of the array at
/// `groups` (one fit per curve of the sweep), its data as markers with
/// error bars and its model as a line. Pointers are relative to an entry.
#[derive(Debug, Clone, PartialEq)]
pub struct FitFigure {
    /// File stem: `<stem>.png` and `<stem>.svg` (`_2` added for a second
    /// analysis of the same type).
    pub stem: String,
    /// Title, after the scenario's name.
    pub title: String,
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// Pointer to the array of entries in the result.
    pub groups: String,
    /// Pointer to an entry's legend label.
    pub label: String,
    /// Pointers to an entry's data: x, y and standard errors.
    pub data: (String, String, String),
    /// Pointers to an entry's model line: x and y.
    pub curve: (String, String),
}
