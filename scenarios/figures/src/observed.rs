//! The figures observers declare ([`discflow_core::Observer::figures`]),
//! drawn from each point's combined results, the same way for every
//! observer: one line per point ([`Plot::Lines`], one file per curve of the
//! sweep), or one marker per point against the swept parameter
//! ([`Plot::Points`], one curve per curve of the sweep).

use std::path::{Path, PathBuf};

use discflow_core::ModelInfo;
use discflow_core::outputs::{FigureSpec, Plot, Scale, fill_label};
use discflow_scenarios::{RunError, Study, Summary};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;

use crate::canvas::{DrawResult, FONT, Figure, both, colour, padded};
use crate::curves::Curve;

/// One drawn series.
pub(crate) struct Series {
    pub label: String,
    pub colour: RGBColor,
    pub points: Vec<(f64, f64)>,
    /// `(x, low, high)` error bars.
    pub errors: Vec<(f64, f64, f64)>,
    /// `(x, low, high)` of a band shaded about the line.
    pub band: Vec<(f64, f64, f64)>,
    pub markers: bool,
    /// Whether a line joins the points.
    pub joined: bool,
}

/// A figure an observer declared, and where its data are.
pub(crate) struct Declared<'a> {
    /// The observer's key in the results ([`discflow_core::observer::keys`]).
    pub key: &'a str,
    /// The file stem: the declared one, with the key's `_2` for a second
    /// observer of the same type.
    pub stem: String,
    /// The declaration.
    pub spec: FigureSpec,
}

/// Draws one declared figure.
pub(crate) fn draw(
    study: &Study,
    summary: &Summary,
    curves: &[Curve],
    declared: &Declared<'_>,
    info: &ModelInfo,
    out: &Path,
) -> Result<Vec<PathBuf>, RunError> {
    let (key, stem, spec) = (declared.key, &declared.stem, &declared.spec);
    let fill = |l: &str| fill_label(l, info.steps, info.time_unit);
    let mut files = Vec::new();
    match &spec.plot {
        Plot::Lines { x, y } | Plot::Band { x, y, .. } => {
            let band = match &spec.plot {
                Plot::Band { lower, upper, .. } => Some((lower.as_str(), upper.as_str())),
                _ => None,
            };
            for (k, curve) in curves.iter().enumerate() {
                let series = lines(study, summary, curve, key, (x, y), band, spec);
                if series.iter().all(|s| s.points.is_empty()) {
                    continue;
                }
                let name = if curves.len() == 1 {
                    stem.clone()
                } else {
                    format!("{stem}-{k}")
                };
                let title = titled(&summary.scenario, &spec.title, &curve.label);
                let fig = Chart {
                    title: &title,
                    x: (&fill(&spec.x.label), spec.x.scale),
                    y: (&fill(&spec.y.label), spec.y.scale),
                    series: &series,
                };
                files.extend(both(out, &name, (900, 700), &fig)?);
            }
        }
        Plot::Points { y, error } => {
            let Some((_, x_label)) = study.x_axis() else {
                return Ok(files);
            };
            let series = points(summary, curves, key, y, error.as_deref(), spec);
            if series.iter().all(|s| s.points.is_empty()) {
                return Ok(files);
            }
            let title = titled(&summary.scenario, &spec.title, "");
            let fig = Chart {
                title: &title,
                x: (&x_label, Scale::Linear),
                y: (&fill(&spec.y.label), spec.y.scale),
                series: &series,
            };
            files.extend(both(out, stem, (1000, 720), &fig)?);
        }
    }
    Ok(files)
}

pub(crate) fn titled(scenario: &str, title: &str, curve: &str) -> String {
    if curve.is_empty() {
        format!("{scenario}: {title}")
    } else {
        format!("{scenario}: {title}, {curve}")
    }
}

/// The numbers of a JSON array (or one number).
pub(crate) fn numbers(v: &serde_json::Value) -> Vec<f64> {
    match v {
        serde_json::Value::Array(items) => items.iter().filter_map(|x| x.as_f64()).collect(),
        other => other.as_f64().into_iter().collect(),
    }
}

/// Whether a point can be drawn on axes of these scales.
fn drawable((x, y): (f64, f64), spec: &FigureSpec) -> bool {
    let fits = |v: f64, s: Scale| v.is_finite() && (s == Scale::Linear || v > 0.0);
    fits(x, spec.x.scale) && fits(y, spec.y.scale)
}

/// One line per point of `curve`, with its band (pointers to the lower and
/// upper edges) when given.
fn lines(
    study: &Study,
    summary: &Summary,
    curve: &Curve,
    key: &str,
    (x, y): (&str, &str),
    band: Option<(&str, &str)>,
    spec: &FigureSpec,
) -> Vec<Series> {
    let x_label = study.x_axis().map(|(_, l)| l);
    curve
        .points
        .iter()
        .enumerate()
        .filter_map(|(k, (xv, i))| {
            let result = summary.points[*i].observers.get(key)?;
            let xs = numbers(result.pointer(x)?);
            let ys = numbers(result.pointer(y)?);
            let band = band
                .and_then(|(lo, hi)| {
                    Some((numbers(result.pointer(lo)?), numbers(result.pointer(hi)?)))
                })
                .map(|(lo, hi)| {
                    xs.iter()
                        .zip(lo.into_iter().zip(hi))
                        .map(|(&x, (lo, hi))| (x, lo, hi))
                        .filter(|&(x, lo, hi)| drawable((x, lo), spec) && drawable((x, hi), spec))
                        .collect()
                })
                .unwrap_or_default();
            let points = xs
                .into_iter()
                .zip(ys)
                .filter(|p| drawable(*p, spec))
                .collect();
            Some(Series {
                label: match &x_label {
                    Some(l) => format!("{l} = {xv}"),
                    None => summary.scenario.clone(),
                },
                colour: colour(k),
                points,
                errors: Vec::new(),
                band,
                markers: false,
                joined: true,
            })
        })
        .collect()
}

/// One series per curve: each point's value against the swept parameter.
fn points(
    summary: &Summary,
    curves: &[Curve],
    key: &str,
    y: &str,
    error: Option<&str>,
    spec: &FigureSpec,
) -> Vec<Series> {
    curves
        .iter()
        .enumerate()
        .map(|(k, curve)| {
            let mut s = Series {
                label: curve.label.clone(),
                colour: colour(k),
                points: Vec::new(),
                errors: Vec::new(),
                band: Vec::new(),
                markers: true,
                joined: true,
            };
            for (xv, i) in &curve.points {
                let Some(result) = summary.points[*i].observers.get(key) else {
                    continue;
                };
                let Some(v) = result.pointer(y).and_then(|v| v.as_f64()) else {
                    continue;
                };
                if !drawable((*xv, v), spec) {
                    continue;
                }
                s.points.push((*xv, v));
                if let Some(e) = error.and_then(|p| result.pointer(p)?.as_f64()) {
                    s.errors.push((*xv, v - e, v + e));
                }
            }
            s
        })
        .collect()
}

/// A chart of series on axes of any scales.
pub(crate) struct Chart<'a> {
    pub title: &'a str,
    pub x: (&'a str, Scale),
    pub y: (&'a str, Scale),
    pub series: &'a [Series],
}

/// The range an axis shows: a padded one when linear, a factor 1.5 wider
/// each way when logarithmic.
fn range(values: impl Iterator<Item = f64>, scale: Scale) -> (f64, f64) {
    let v: Vec<f64> = values.collect();
    match scale {
        Scale::Linear => padded(&v, 0.06),
        Scale::Log => {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (lo / 1.5, hi * 1.5)
        }
    }
}

impl Figure for Chart<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let all = || self.series.iter().flat_map(|s| s.points.iter());
        let errs = || self.series.iter().flat_map(|s| s.errors.iter());
        let (x0, x1) = range(all().map(|p| p.0), self.x.1);
        let bands = || self.series.iter().flat_map(|s| s.band.iter());
        let (y0, y1) = range(
            all()
                .map(|p| p.1)
                .chain(errs().chain(bands()).flat_map(|e| [e.1, e.2])),
            self.y.1,
        );
        match (self.x.1, self.y.1) {
            (Scale::Linear, Scale::Linear) => self.on(root, x0..x1, y0..y1),
            (Scale::Log, Scale::Linear) => self.on(root, (x0..x1).log_scale(), y0..y1),
            (Scale::Linear, Scale::Log) => self.on(root, x0..x1, (y0..y1).log_scale()),
            (Scale::Log, Scale::Log) => self.on(root, (x0..x1).log_scale(), (y0..y1).log_scale()),
        }
    }
}

/// Tick labels: whole numbers, or powers of ten on a log axis.
fn tick(v: &f64, scale: Scale) -> String {
    match scale {
        Scale::Log if (1.0..1e5).contains(v) => format!("{v:.0}"),
        Scale::Log => format!("{v:.0e}"),
        Scale::Linear => format!("{v}"),
    }
}

impl Chart<'_> {
    fn on<DB, X, Y>(&self, root: &DrawingArea<DB, Shift>, x: X, y: Y) -> DrawResult
    where
        DB: DrawingBackend,
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, (FONT, 22))
            .margin(18)
            .x_label_area_size(52)
            .y_label_area_size(80)
            .build_cartesian_2d(x, y)
            .map_err(|e| e.to_string())?;
        let (xs, ys) = (self.x.1, self.y.1);
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(self.x.0)
            .y_desc(self.y.0)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 19))
            .light_line_style(WHITE.mix(0.0));
        if xs == Scale::Log {
            mesh.x_labels(6).x_label_formatter(&|v| tick(v, Scale::Log));
        }
        if ys == Scale::Log {
            mesh.y_labels(8).y_label_formatter(&|v| tick(v, Scale::Log));
        }
        mesh.draw().map_err(|e| e.to_string())?;
        for s in self.series {
            let c = s.colour;
            if !s.band.is_empty() {
                // the lower edge out, the upper edge back: one shaded polygon
                let outline: Vec<(f64, f64)> = s
                    .band
                    .iter()
                    .map(|&(x, lo, _)| (x, lo))
                    .chain(s.band.iter().rev().map(|&(x, _, hi)| (x, hi)))
                    .collect();
                chart
                    .draw_series(std::iter::once(Polygon::new(outline, c.mix(0.18).filled())))
                    .map_err(|e| e.to_string())?;
            }
            let line = if s.joined {
                s.points.clone()
            } else {
                Vec::new()
            };
            let anno = chart
                .draw_series(LineSeries::new(line, c.stroke_width(2)))
                .map_err(|e| e.to_string())?;
            if !s.label.is_empty() {
                anno.label(s.label.clone()).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 24, y)], c.stroke_width(2))
                });
            }
            if s.markers {
                chart
                    .draw_series(s.points.iter().map(|p| Circle::new(*p, 5, c.filled())))
                    .map_err(|e| e.to_string())?;
            }
            chart
                .draw_series(s.errors.iter().map(|&(x, lo, hi)| {
                    ErrorBar::new_vertical(x, lo, 0.5 * (lo + hi), hi, c.stroke_width(1), 8)
                }))
                .map_err(|e| e.to_string())?;
        }
        if self.series.iter().any(|s| !s.label.is_empty()) {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font((FONT, 15))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.4))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}
