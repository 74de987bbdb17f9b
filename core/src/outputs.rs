//! Figures and tables that an observer's results give, declared as data.
//!
//! An observer lists them ([`crate::Observer::figures`],
//! [`crate::Observer::tables`]); the study writes the tables as CSV and the
//! figures crate draws the figures, for every observer alike, from the
//! observer's results combined over each sweep point's replicas
//! ([`crate::Observer::merge`]). Values are found in those results by JSON
//! pointer (`"/ccdf/x"`). In labels, `{steps}` stands for the model's
//! steps ("cycles", "time steps") and `{time}` for its unit of time.

/// How an axis is scaled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scale {
    /// Linear.
    #[default]
    Linear,
    /// Logarithmic (non-positive values are left out).
    Log,
}

/// One axis of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Its label.
    pub label: String,
    /// Its scale.
    pub scale: Scale,
}

impl Axis {
    /// A linear axis.
    pub fn linear(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            scale: Scale::Linear,
        }
    }

    /// A logarithmic axis.
    pub fn log(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            scale: Scale::Log,
        }
    }
}

/// What a figure shows of the combined results of each sweep point.
#[derive(Debug, Clone, PartialEq)]
pub enum Plot {
    /// One line per point: `y` against `x`, two arrays of the same length
    /// in the point's combined result (a distribution, a profile).
    Lines {
        /// Pointer to the x values.
        x: String,
        /// Pointer to the y values.
        y: String,
    },
    /// One marker per point: a number of its combined result, optionally
    /// with an error bar, against the study's swept parameter (the x axis's
    /// label is then the study's).
    Points {
        /// Pointer to the value.
        y: String,
        /// Pointer to its standard error.
        error: Option<String>,
    },
}

/// A figure an observer declares: one file per curve of a sweep (the
/// points that share every swept value but the horizontal one).
#[derive(Debug, Clone, PartialEq)]
pub struct FigureSpec {
    /// File stem: `<stem>.png` and `<stem>.svg` (`-k` added for curve `k`
    /// of several, `_2` for a second observer of the same type).
    pub stem: String,
    /// Title, after the scenario's name.
    pub title: String,
    /// The horizontal axis.
    pub x: Axis,
    /// The vertical axis.
    pub y: Axis,
    /// What is drawn.
    pub plot: Plot,
}

/// A table an observer declares: `<stem>.csv` with one row per sweep point
/// and entry, the point's parameters first, then the columns.
#[derive(Debug, Clone, PartialEq)]
pub struct TableSpec {
    /// File stem (`_2` added for a second observer of the same type).
    pub stem: String,
    /// Column name and pointer: to a number (one row per point) or to an
    /// array (one row per entry; every array column of a table has the same
    /// length, a number column is repeated on each row).
    pub columns: Vec<(String, String)>,
}

/// `label` with `{steps}` and `{time}` replaced by a model's words.
pub fn fill_label(label: &str, steps: &str, time: &str) -> String {
    label.replace("{steps}", steps).replace("{time}", time)
}
