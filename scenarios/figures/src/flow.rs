//! The flow rate against the swept parameter (paper Figs. 3, 4a, 5a).

use std::path::{Path, PathBuf};

use discflow_scenarios::results::{CompanionSummary, MeanErr, PointSummary, Summary};
use discflow_scenarios::{RunError, Study};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::canvas::{DrawResult, FONT, Figure, both, colour, padded};
use crate::curves::Curve;

fn y_of(p: &PointSummary, normalized: bool) -> MeanErr {
    if normalized {
        p.normalized.unwrap_or(MeanErr {
            mean: None,
            stderr: None,
        })
    } else {
        p.flow_rate
    }
}

/// Point `p`'s companion `name` where it is drawn: not where most of its
/// replicas clogged (its mean is that of the few that flowed).
fn drawn_companion<'a>(p: &'a PointSummary, name: &str) -> Option<&'a CompanionSummary> {
    p.companions.get(name).filter(|c| !c.mostly_clogged())
}

/// `flow.png`: `J` (or `J_a/J_o` with `[normalize]`) against the swept
/// parameter, one curve per value of the curve parameter, error bars, each
/// replica's own value faint behind them (a cross where it clogged; a
/// point where most clogged is left off its curve), the line `J = J_o`,
/// each companion dashed, and the region where the first companion is
/// below `J_o` shaded (paper Figs. 3, 4a, 5a).
pub(crate) fn draw(
    study: &Study,
    summary: &Summary,
    groups: &[Curve],
    x_label: &str,
    out: &Path,
) -> Result<Vec<PathBuf>, RunError> {
    let normalized = study.normalize.is_some();
    let unit = &summary.time_unit;
    let y_desc = if normalized {
        "J / J_o".to_string()
    } else {
        format!("J (per {unit})")
    };
    // every value drawn, to size the axes
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for p in &summary.points {
        xs.extend(groups.iter().flat_map(|g| g.points.iter().map(|(x, _)| *x)));
        let jo = p
            .reference
            .and_then(|r| summary.references.get(r))
            .and_then(|r| r.flow_rate.mean);
        for r in &p.replicas {
            match (normalized, jo) {
                (false, _) => ys.push(r.flow_rate),
                (true, Some(jo)) if jo > 0.0 => ys.push(r.flow_rate / jo),
                _ => {}
            }
        }
        let mut add = |m: MeanErr| {
            if let Some(v) = m.mean {
                let e = m.stderr.unwrap_or(0.0);
                ys.push(v - e);
                ys.push(v + e);
            }
        };
        add(y_of(p, normalized));
        for c in p.companions.values() {
            add(if normalized {
                c.normalized.unwrap_or(MeanErr {
                    mean: None,
                    stderr: None,
                })
            } else {
                c.flow_rate
            });
        }
    }
    if ys.is_empty() {
        return Ok(Vec::new());
    }
    if normalized {
        ys.push(1.0);
    }
    let (x0, x1) = padded(&xs, 0.04);
    let (y0, y1) = padded(&ys, 0.08);
    let title = format!(
        "{}: {}",
        summary.scenario,
        if normalized {
            "normalised flow rate"
        } else {
            "flow rate"
        }
    );
    let companions: Vec<(String, String)> = study
        .companions
        .iter()
        .map(|c| (c.name.clone(), c.label().to_string()))
        .collect();
    let fig = FlowFigure {
        summary,
        groups,
        x_label,
        y_desc: &y_desc,
        title: &title,
        normalized,
        companions: &companions,
        bounds: (x0, x1, y0, y1),
    };
    both(out, "flow", (1000, 720), &fig)
}

struct FlowFigure<'a> {
    summary: &'a Summary,
    groups: &'a [Curve],
    x_label: &'a str,
    y_desc: &'a str,
    title: &'a str,
    normalized: bool,
    companions: &'a [(String, String)],
    bounds: (f64, f64, f64, f64),
}

impl Figure for FlowFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let (x0, x1, y0, y1) = self.bounds;
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, (FONT, 26))
            .margin(18)
            .x_label_area_size(52)
            .y_label_area_size(72)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(self.x_label)
            .y_desc(self.y_desc)
            .label_style((FONT, 17))
            .axis_desc_style((FONT, 20))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| e.to_string())?;
        if self.normalized {
            self.shade_below_one(&mut chart)?;
            chart
                .draw_series(LineSeries::new(
                    [(x0, 1.0), (x1, 1.0)],
                    BLACK.mix(0.6).stroke_width(1),
                ))
                .map_err(|e| e.to_string())?
                .label("J = J_o")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 24, y)], BLACK.mix(0.6)));
        }
        for (k, g) in self.groups.iter().enumerate() {
            self.curve(&mut chart, k, g)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font((FONT, 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .draw()
            .map_err(|e| e.to_string())?;
        Ok(())
    }
}

impl FlowFigure<'_> {
    /// Shading where the first companion is below `J_o` (`J_i < J_o`:
    /// paper Fig. 4a).
    fn shade_below_one<'c, DB: DrawingBackend + 'c>(
        &self,
        chart: &mut Chart<'c, DB>,
    ) -> DrawResult {
        let Some((first, _)) = self.companions.first() else {
            return Ok(());
        };
        let (_, _, y0, y1) = self.bounds;
        for (k, g) in self.groups.iter().enumerate() {
            let curve: Vec<(f64, f64)> = g
                .points
                .iter()
                .filter_map(|(x, i)| {
                    let c = drawn_companion(&self.summary.points[*i], first)?;
                    Some((*x, c.normalized?.mean?))
                })
                .collect();
            for (a, b) in below_one(&curve) {
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(a, y0), (b, y1)],
                        colour(k).mix(0.10).filled(),
                    )))
                    .map_err(|e| e.to_string())?;
            }
        }
        Ok(())
    }

    /// Curve `k`: the flow rate, solid, and each companion's, dashed.
    fn curve<'c, DB: DrawingBackend + 'c>(
        &self,
        chart: &mut Chart<'c, DB>,
        k: usize,
        g: &Curve,
    ) -> DrawResult {
        let (summary, normalized) = (self.summary, self.normalized);
        let c = colour(k);
        let labelled = |name: &str| {
            if g.label.is_empty() {
                name.to_string()
            } else {
                format!("{name}, {}", g.label)
            }
        };
        // a point where most replicas clogged is left off its curve: its
        // mean is that of the few that flowed (its replicas stay drawn)
        let main: Vec<(f64, MeanErr)> = g
            .points
            .iter()
            .filter(|(_, i)| !summary.points[*i].mostly_clogged())
            .map(|(x, i)| (*x, y_of(&summary.points[*i], normalized)))
            .collect();
        let main_name = if normalized { "J_a/J_o" } else { "J" };
        self.replica_dots(chart, g, c)?;
        series(chart, &main, c, false, &labelled(main_name))?;
        for (name, clabel) in self.companions {
            let data: Vec<(f64, MeanErr)> = g
                .points
                .iter()
                .filter_map(|(x, i)| {
                    let s = drawn_companion(&summary.points[*i], name)?;
                    Some((
                        *x,
                        if normalized {
                            s.normalized?
                        } else {
                            s.flow_rate
                        },
                    ))
                })
                .collect();
            let clabel = if normalized {
                format!("{clabel}/J_o")
            } else {
                clabel.clone()
            };
            series(chart, &data, c, true, &labelled(&clabel))?;
        }
        Ok(())
    }
}

impl FlowFigure<'_> {
    /// Each replica's own value behind curve `g`'s markers: a faint dot
    /// for one that flowed, a faint cross for one that clogged (left out of
    /// the mean). Where the replicas split into two groups (a bimodal
    /// point), the mean and its error bar alone would mislead.
    fn replica_dots<'c, DB: DrawingBackend + 'c>(
        &self,
        chart: &mut Chart<'c, DB>,
        g: &Curve,
        c: RGBColor,
    ) -> DrawResult {
        let summary = self.summary;
        let mut flowed = Vec::new();
        let mut clogged = Vec::new();
        for (x, i) in &g.points {
            let p = &summary.points[*i];
            let scale = if self.normalized {
                match p
                    .reference
                    .and_then(|r| summary.references.get(r))
                    .and_then(|r| r.flow_rate.mean)
                {
                    Some(jo) if jo > 0.0 => 1.0 / jo,
                    _ => continue,
                }
            } else {
                1.0
            };
            for r in &p.replicas {
                let at = (*x, r.flow_rate * scale);
                if r.clogged {
                    clogged.push(at)
                } else {
                    flowed.push(at)
                }
            }
        }
        let faint = c.mix(0.4);
        chart
            .draw_series(
                flowed
                    .into_iter()
                    .map(|p| Circle::new(p, 3, faint.filled())),
            )
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(
                clogged
                    .into_iter()
                    .map(|p| Cross::new(p, 3, faint.stroke_width(1))),
            )
            .map_err(|e| e.to_string())?;
        Ok(())
    }
}

pub(crate) type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// One curve with markers and error bars; `dashed` for companions.
pub(crate) fn series<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    data: &[(f64, MeanErr)],
    c: RGBColor,
    dashed: bool,
    label: &str,
) -> DrawResult {
    let pts: Vec<(f64, f64)> = data
        .iter()
        .filter_map(|(x, m)| Some((*x, m.mean?)))
        .collect();
    if pts.is_empty() {
        return Ok(());
    }
    let style = c.stroke_width(2);
    let anno = if dashed {
        chart
            .draw_series(DashedLineSeries::new(pts.clone(), 8, 5, style))
            .map_err(|e| e.to_string())?
    } else {
        chart
            .draw_series(LineSeries::new(pts.clone(), style))
            .map_err(|e| e.to_string())?
    };
    anno.label(label).legend(move |(x, y)| {
        let line =
            EmptyElement::at((x, y)) + PathElement::new([(0, 0), (24, 0)], c.stroke_width(2));
        if dashed {
            line + TriangleMarker::new((12, 0), 6, c.filled()) + Circle::new((12, 0), 0, c.filled())
        } else {
            line + TriangleMarker::new((12, 0), 0, c.filled()) + Circle::new((12, 0), 5, c.filled())
        }
    });
    chart
        .draw_series(data.iter().filter_map(|(x, m)| {
            let (v, e) = (m.mean?, m.stderr?);
            Some(ErrorBar::new_vertical(
                *x,
                v - e,
                v,
                v + e,
                c.stroke_width(1),
                8,
            ))
        }))
        .map_err(|e| e.to_string())?;
    if dashed {
        chart
            .draw_series(pts.iter().map(|p| TriangleMarker::new(*p, 7, c.filled())))
            .map_err(|e| e.to_string())?;
    } else {
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 5, c.filled())))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The x-intervals where a piecewise-linear curve lies below 1.
fn below_one(curve: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for w in 0..curve.len() {
        let (x, y) = curve[w];
        if y < 1.0 && start.is_none() {
            start = Some(if w == 0 {
                x
            } else {
                cross(curve[w - 1], curve[w])
            });
        }
        if y >= 1.0
            && let Some(s) = start.take()
        {
            out.push((s, cross(curve[w - 1], curve[w])));
        }
    }
    if let (Some(s), Some(last)) = (start, curve.last()) {
        out.push((s, last.0));
    }
    out
}

fn cross((xa, ya): (f64, f64), (xb, yb): (f64, f64)) -> f64 {
    if (yb - ya).abs() < 1e-300 {
        xa
    } else {
        xa + (1.0 - ya) * (xb - xa) / (yb - ya)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shading_follows_the_crossings() {
        let curve = [
            (9.0, 0.8),
            (10.0, 0.9),
            (11.0, 1.1),
            (12.0, 1.2),
            (13.0, 0.9),
        ];
        let parts = below_one(&curve);
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0].0, 9.0);
        assert!((parts[0].1 - 10.5).abs() < 1e-12);
        assert!((parts[1].0 - (12.0 + 0.2 / 0.3)).abs() < 1e-12);
        assert_eq!(parts[1].1, 13.0);
    }
}
