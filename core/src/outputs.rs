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
    /// [`Plot::Lines`] with a shaded band about each line: `lower` and
    /// `upper`, arrays of the same length as `x` (a confidence band).
    Band {
        /// Pointer to the x values.
        x: String,
        /// Pointer to the y values.
        y: String,
        /// Pointer to the band's lower edge.
        lower: String,
        /// Pointer to its upper edge.
        upper: String,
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

/// The square bins a field is given on: `nx × ny` bins of side `bin`, the
/// lower left corner at `(x0, y0)`. A field's values are a flat array in
/// rows from the bottom: bin `(ix, iy)` is entry `iy * nx + ix`.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FieldGrid {
    /// Left edge.
    pub x0: f64,
    /// Bottom edge.
    pub y0: f64,
    /// Side of a bin.
    pub bin: f64,
    /// Bins across.
    pub nx: usize,
    /// Bins up.
    pub ny: usize,
}

impl FieldGrid {
    /// Number of bins.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the grid has no bin.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The centre of bin `k` (of the flat array).
    pub fn centre(&self, k: usize) -> (f64, f64) {
        let (ix, iy) = (k % self.nx, k / self.nx);
        (
            self.x0 + (ix as f64 + 0.5) * self.bin,
            self.y0 + (iy as f64 + 0.5) * self.bin,
        )
    }
}

/// A heat map a plugin declares, with the scene's boundaries drawn on top,
/// and its values written as `<stem>-<k>.npy` (float64, shape `(ny, nx)`,
/// NaN where a bin has no value).
///
/// For an observer ([`crate::Observer::maps`]): one map per sweep point,
/// from the point's combined result (`k` is the point's index). For an
/// analysis ([`crate::Analysis::maps`]): one per entry of the array at
/// `groups` in its result, each entry naming at `/point` the sweep point
/// whose boundaries are drawn (and at `/name`, optionally, what follows
/// `<stem>-` in its file names). Pointers `grid` (to a [`FieldGrid`]) and
/// `values` (to the flat array, `null` for an empty bin) are relative to
/// the point's result or to the entry.
#[derive(Debug, Clone, PartialEq)]
pub struct MapFigure {
    /// File stem.
    pub stem: String,
    /// Title, after the scenario's name and the point's parameters.
    pub title: String,
    /// The colour bar's label.
    pub label: String,
    /// Pointer to the entries (analyses only).
    pub groups: Option<String>,
    /// Pointer to the bins.
    pub grid: String,
    /// Pointer to the values.
    pub values: String,
    /// Colours symmetric about zero (a difference), instead of from the
    /// smallest value to the largest.
    pub diverging: bool,
}

/// What an observer points out in a picture of a world (`discflow
/// snapshot`, [`crate::Observer::highlights`]): a line through `path`,
/// drawn over the discs, named in the legend by `label`.
#[derive(Debug, Clone, PartialEq)]
pub struct Highlight {
    /// What it is (`"arch: 5 discs"`).
    pub label: String,
    /// The points it joins.
    pub path: Vec<glam::DVec2>,
}

/// `label` with `{steps}` and `{time}` replaced by a model's words.
pub fn fill_label(label: &str, steps: &str, time: &str) -> String {
    label.replace("{steps}", steps).replace("{time}", time)
}
