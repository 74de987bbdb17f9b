//! Figures, as PNG and SVG: flow rates against the swept parameter (paper
//! Figs. 3, 4a, 5a), complementary distributions (Figs. 4b, 5b, 6) and
//! snapshots of a hopper (Fig. 1b).
//!
//! Every figure is drawn by one function generic over the plotters backend,
//! once into a bitmap and once into SVG, from data only: the same summary
//! gives the same bytes.

use std::path::Path;
use std::sync::Once;

use discflow_core::scene::Shape;
use discflow_core::{ParticleState, Primitive, World};
use discflow_observers::Ccdf;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::full_palette;

use crate::results::{MeanErr, PointSummary, Summary};
use crate::runner::{RunError, output_error};
use crate::study::Study;

const FONT: &str = "sans-serif";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // An embedded font: bitmaps need no fonts installed on the machine.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// The curve colours, in order (the paper's Fig. 3 uses purple, green, red,
/// brown, pink, grey for its six driving strengths).
const COLOURS: [RGBColor; 8] = [
    full_palette::PURPLE,
    full_palette::GREEN_800,
    full_palette::RED,
    full_palette::BROWN,
    full_palette::PINK_A400,
    full_palette::GREY_600,
    full_palette::BLUE,
    full_palette::ORANGE_800,
];

fn colour(k: usize) -> RGBColor {
    COLOURS[k % COLOURS.len()]
}

type DrawResult = Result<(), String>;

/// A figure that can draw itself on any backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// Draws `fig` into `<stem>.png` and `<stem>.svg` under `dir`, each written
/// to a temporary name first and renamed, so no half-drawn figure is left.
fn both(dir: &Path, stem: &str, size: (u32, u32), fig: &impl Figure) -> Result<(), RunError> {
    register_font();
    let png = dir.join(format!("{stem}.png"));
    let tmp = dir.join(format!(".{stem}.tmp.png"));
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| output_error(&png, e))?;
        fig.draw(&root).map_err(|e| output_error(&png, e))?;
        root.present().map_err(|e| output_error(&png, e))?;
    }
    std::fs::rename(&tmp, &png).map_err(|e| output_error(&png, e))?;
    let svg = dir.join(format!("{stem}.svg"));
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| output_error(&svg, e))?;
        fig.draw(&root).map_err(|e| output_error(&svg, e))?;
        root.present().map_err(|e| output_error(&svg, e))?;
    }
    crate::results::write_atomic(&svg, text.as_bytes()).map_err(|e| output_error(&svg, e))
}

/// One curve of a figure: the points sharing every swept value but `x`.
struct Group {
    label: String,
    points: Vec<(f64, usize)>,
}

fn number(v: Option<&serde_json::Value>) -> Option<f64> {
    v.and_then(|v| v.as_f64())
}

/// Points grouped into curves (every swept value but `x` equal), each
/// sorted by `x`.
fn groups(study: &Study, summary: &Summary, x: &str) -> Option<Vec<Group>> {
    let mut out: Vec<(Vec<String>, Group)> = Vec::new();
    let curve = study.curve_axis();
    for (i, p) in summary.points.iter().enumerate() {
        let xv = number(p.params.get(x))?;
        let key: Vec<String> = study
            .sweep
            .iter()
            .filter(|(path, _)| path != x)
            .map(|(path, _)| {
                let label = match &curve {
                    Some((c, l)) if c == path => l.clone(),
                    _ => path.clone(),
                };
                format!(
                    "{label} = {}",
                    crate::outputs::cell_json(p.params.get(path))
                )
            })
            .collect();
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, g)) => g.points.push((xv, i)),
            None => out.push((
                key.clone(),
                Group {
                    label: key.join(", "),
                    points: vec![(xv, i)],
                },
            )),
        }
    }
    for (_, g) in &mut out {
        g.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    Some(out.into_iter().map(|(_, g)| g).collect())
}

/// Writes every figure the study's results allow into `out`.
pub fn figures(study: &Study, summary: &Summary, out: &Path) -> Result<(), RunError> {
    let Some((x, x_label)) = study.x_axis() else {
        return Ok(());
    };
    let Some(groups) = groups(study, summary, &x) else {
        return Ok(());
    };
    if summary.points.len() >= 2 {
        flow_figure(study, summary, &groups, &x_label, out)?;
    }
    for (observer, stem, x_desc, y_desc) in [
        (
            "EgressIntervals",
            "ccdf-egress-intervals",
            "τ (cycles)",
            "P(Δt ≥ τ)",
        ),
        ("HitStatistics", "ccdf-hits", "ν", "P(|n_hit| ≥ ν)"),
    ] {
        for (k, g) in groups.iter().enumerate() {
            let curves: Vec<(String, Ccdf)> = g
                .points
                .iter()
                .filter_map(|(xv, i)| {
                    let merged = summary.points[*i].observers.get(observer)?;
                    let ccdf: Ccdf = serde_json::from_value(merged.get("ccdf")?.clone()).ok()?;
                    Some((format!("{x_label} = {xv}"), ccdf))
                })
                .collect();
            if curves.is_empty() {
                continue;
            }
            let name = if groups.len() == 1 {
                stem.to_string()
            } else {
                format!("{stem}-{k}")
            };
            let title = if g.label.is_empty() {
                format!("{}: {y_desc}", summary.scenario)
            } else {
                format!("{}: {y_desc}, {}", summary.scenario, g.label)
            };
            both(
                out,
                &name,
                (900, 700),
                &CcdfFigure {
                    title: &title,
                    x_desc,
                    y_desc,
                    curves: &curves,
                },
            )?;
        }
    }
    Ok(())
}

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

fn flow_figure(
    study: &Study,
    summary: &Summary,
    groups: &[Group],
    x_label: &str,
    out: &Path,
) -> Result<(), RunError> {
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
        return Ok(());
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
    groups: &'a [Group],
    x_label: &'a str,
    y_desc: &'a str,
    title: &'a str,
    normalized: bool,
    companions: &'a [(String, String)],
    bounds: (f64, f64, f64, f64),
}

impl Figure for FlowFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let FlowFigure {
            summary,
            groups,
            x_label,
            y_desc,
            title,
            normalized,
            companions,
            bounds,
        } = *self;
        let (x0, x1, y0, y1) = bounds;
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FONT, 26))
            .margin(18)
            .x_label_area_size(52)
            .y_label_area_size(72)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_desc)
            .label_style((FONT, 17))
            .axis_desc_style((FONT, 20))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| e.to_string())?;
        // shading where the first companion is below J_o (J_i < J_o: paper Fig. 4a)
        if normalized && !companions.is_empty() {
            for (k, g) in groups.iter().enumerate() {
                let curve: Vec<(f64, f64)> = g
                    .points
                    .iter()
                    .filter_map(|(x, i)| {
                        let c = summary.points[*i].companions.get(&companions[0].0)?;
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
        }
        if normalized {
            chart
                .draw_series(LineSeries::new(
                    [(x0, 1.0), (x1, 1.0)],
                    BLACK.mix(0.6).stroke_width(1),
                ))
                .map_err(|e| e.to_string())?
                .label("J = J_o")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 24, y)], BLACK.mix(0.6)));
        }
        for (k, g) in groups.iter().enumerate() {
            let c = colour(k);
            let main: Vec<(f64, MeanErr)> = g
                .points
                .iter()
                .map(|(x, i)| (*x, y_of(&summary.points[*i], normalized)))
                .collect();
            let main_name = if normalized { "J_a/J_o" } else { "J" };
            let label = if g.label.is_empty() {
                main_name.to_string()
            } else {
                format!("{main_name}, {}", g.label)
            };
            series(&mut chart, &main, c, false, &label)?;
            for (name, clabel) in companions {
                let data: Vec<(f64, MeanErr)> = g
                    .points
                    .iter()
                    .filter_map(|(x, i)| {
                        let s = summary.points[*i].companions.get(name)?;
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
                let label = if g.label.is_empty() {
                    clabel
                } else {
                    format!("{clabel}, {}", g.label)
                };
                series(&mut chart, &data, c, true, &label)?;
            }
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

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// One curve with markers and error bars; `dashed` for companions.
fn series<'a, DB: DrawingBackend + 'a>(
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

fn padded(v: &[f64], frac: f64) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo {
        hi - lo
    } else {
        lo.abs().max(1.0) * 0.1
    };
    (lo - frac * span, hi + frac * span)
}

struct CcdfFigure<'a> {
    title: &'a str,
    x_desc: &'a str,
    y_desc: &'a str,
    curves: &'a [(String, Ccdf)],
}

impl Figure for CcdfFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        ccdf_chart(root, self.title, self.x_desc, self.y_desc, self.curves)
    }
}

fn ccdf_chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    curves: &[(String, Ccdf)],
) -> DrawResult {
    let pts = |c: &Ccdf| -> Vec<(f64, f64)> {
        c.x.iter()
            .zip(&c.p)
            .filter(|(x, p)| **x > 0 && **p > 0.0)
            .map(|(x, p)| (*x as f64, *p))
            .collect()
    };
    let all: Vec<(f64, f64)> = curves.iter().flat_map(|(_, c)| pts(c)).collect();
    if all.is_empty() {
        return Ok(());
    }
    let x1 = all.iter().map(|p| p.0).fold(1.0, f64::max) * 1.5;
    let y0 = all.iter().map(|p| p.1).fold(1.0, f64::min) / 1.5;
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 22))
        .margin(18)
        .x_label_area_size(52)
        .y_label_area_size(80)
        .build_cartesian_2d((1.0f64..x1).log_scale(), (y0..1.2f64).log_scale())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 19))
        .x_labels(6)
        .y_labels(8)
        .x_label_formatter(&|v| {
            if *v >= 1.0 {
                format!("{v:.0}")
            } else {
                format!("{v}")
            }
        })
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, (label, c)) in curves.iter().enumerate() {
        let col = colour(k);
        chart
            .draw_series(LineSeries::new(pts(c), col.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], col.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(|e| e.to_string())
}

/// The colour of a disc with counters `n_no_hit >= 0`, `n_hit <= 0`: red
/// for a run of accepted moves, blue for a run of rejections, on a linear
/// scale saturating at `scale`.
fn streak_colour(n_no_hit: i64, n_hit: i64, scale: f64) -> RGBColor {
    let s = if n_no_hit > 0 {
        n_no_hit as f64
    } else {
        n_hit as f64
    };
    let t = (s.abs() / scale).min(1.0);
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
    let grey = (225u8, 225u8, 225u8);
    if s >= 0.0 {
        RGBColor(mix(grey.0, 200), mix(grey.1, 20), mix(grey.2, 20))
    } else {
        RGBColor(mix(grey.0, 20), mix(grey.1, 60), mix(grey.2, 200))
    }
}

/// What the discs' colours show in a snapshot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colouring {
    /// The Tetris counters: red for `n_no_hit`, blue for `n_hit`.
    Streak,
    /// The speed (molecular dynamics).
    Speed,
}

/// Draws a snapshot of `world` (paper Fig. 1b) into `<stem>.png` and `.svg`.
pub fn snapshot(
    world: &World,
    title: &str,
    colouring: Colouring,
    dir: &Path,
    stem: &str,
) -> Result<(), RunError> {
    let scene = world.scene();
    let p = world.particles();
    let mut lo = scene.area().min;
    let mut hi = scene.area().max;
    if let Some(c) = scene.container() {
        lo = discflow_core::DVec2::new(c.region.min.x - 1.0, c.region.min.y - 2.0);
        hi = discflow_core::DVec2::new(c.region.max.x + 1.0, c.region.max.y + 2.0);
    }
    let magnitude = |i: usize| match colouring {
        Colouring::Streak => p.streak[i].abs() as f64,
        Colouring::Speed => p.velocity[i].length(),
    };
    let mut streaks: Vec<f64> = (0..p.len())
        .filter(|&i| p.state[i] == ParticleState::Active)
        .map(magnitude)
        .collect();
    streaks.sort_by(f64::total_cmp);
    let floor = if colouring == Colouring::Streak {
        1.0
    } else {
        1e-12
    };
    let scale = streaks
        .get(streaks.len() * 95 / 100)
        .copied()
        .unwrap_or(1.0)
        .max(floor);
    let plot_px = 760u32;
    let aspect = (hi.y - lo.y) / (hi.x - lo.x);
    let size = (plot_px + 190, (plot_px as f64 * aspect) as u32 + 90);
    let fig = SnapshotFigure {
        world,
        title,
        colouring,
        lo,
        hi,
        scale,
        plot_px,
    };
    both(dir, stem, size, &fig)
}

struct SnapshotFigure<'a> {
    world: &'a World,
    title: &'a str,
    colouring: Colouring,
    lo: discflow_core::DVec2,
    hi: discflow_core::DVec2,
    scale: f64,
    plot_px: u32,
}

impl Figure for SnapshotFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let SnapshotFigure {
            world,
            title,
            colouring,
            lo,
            hi,
            scale,
            plot_px,
        } = *self;
        let scene = world.scene();
        let p = world.particles();
        // discs outside the frame (MD discs in flight above the top) are
        // counted in the title, not drawn squashed onto its edge
        let inside = |x: discflow_core::DVec2| x.cmpge(lo).all() && x.cmple(hi).all();
        let outside = (0..p.len())
            .filter(|&i| p.state[i] == ParticleState::Active && !inside(p.position[i]))
            .count();
        let title = if outside > 0 {
            let discs = if outside == 1 { "disc" } else { "discs" };
            format!("{title} ({outside} {discs} outside the frame)")
        } else {
            title.to_string()
        };
        let (left, right) = root.split_horizontally(plot_px + 60);
        let mut chart = ChartBuilder::on(&left)
            .caption(&title, (FONT, 20))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(40)
            .build_cartesian_2d(lo.x..hi.x, lo.y..hi.y)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .label_style((FONT, 14))
            .draw()
            .map_err(|e| e.to_string())?;
        let (px, _) = chart.plotting_area().get_pixel_range();
        let per_unit = (px.end - px.start) as f64 / (hi.x - lo.x);
        let radius = |r: f64| ((r * per_unit).round() as i32).max(1);
        for piece in scene.pieces() {
            match &piece.shape {
                Shape::Primitive(Primitive::Segment(s)) => {
                    chart
                        .draw_series(LineSeries::new(
                            [(s.a.x, s.a.y), (s.b.x, s.b.y)],
                            full_palette::GREEN_700.stroke_width(3),
                        ))
                        .map_err(|e| e.to_string())?;
                }
                Shape::Primitive(Primitive::Disc { centre, radius: r }) => {
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            (centre.x, centre.y),
                            radius(*r),
                            full_palette::GREEN_700.stroke_width(3),
                        )))
                        .map_err(|e| e.to_string())?;
                }
                Shape::Custom(_) => {}
            }
        }
        chart
            .draw_series(
                (0..p.len())
                    .filter(|&i| p.state[i] == ParticleState::Active && inside(p.position[i]))
                    .map(|i| {
                        let c = match colouring {
                            Colouring::Streak => streak_colour(p.n_no_hit(i), p.n_hit(i), scale),
                            // speeds on the red half of the same scale
                            Colouring::Speed => speed_colour(p.velocity[i].length(), scale),
                        };
                        Circle::new(
                            (p.position[i].x, p.position[i].y),
                            radius(p.radius[i]),
                            c.filled(),
                        )
                    }),
            )
            .map_err(|e| e.to_string())?;
        colour_bar(&right, scale, colouring)
    }
}

fn speed_colour(speed: f64, scale: f64) -> RGBColor {
    streak_colour((1000.0 * speed / scale).round() as i64, 0, 1000.0)
}

fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: f64,
    colouring: Colouring,
) -> DrawResult {
    if colouring == Colouring::Speed {
        return speed_bar(area, scale);
    }
    let (w, h) = area.dim_in_pixel();
    let (top, bottom) = (60i32, h as i32 - 60);
    let x = 20i32;
    let steps = 100;
    for k in 0..steps {
        let t = k as f64 / (steps - 1) as f64; // 0 at the bottom (-scale) to 1 at the top (+scale)
        let s = (2.0 * t - 1.0) * scale;
        let c = if s >= 0.0 {
            streak_colour(s.round() as i64, 0, scale)
        } else {
            streak_colour(0, s.round() as i64, scale)
        };
        let y = bottom - ((bottom - top) as f64 * t) as i32;
        let step = (bottom - top) / steps + 1;
        area.draw(&Rectangle::new([(x, y - step), (x + 24, y)], c.filled()))
            .map_err(|e| e.to_string())?;
    }
    let style = (FONT, 14).into_font().color(&BLACK);
    let label = |v: f64| format!("{v:.0}");
    area.draw(&Text::new(
        format!("n_no_hit {}", label(scale)),
        (x, top - 28),
        style.clone(),
    ))
    .map_err(|e| e.to_string())?;
    area.draw(&Text::new(
        "0".to_string(),
        (x + 30, (top + bottom) / 2 - 7),
        style.clone(),
    ))
    .map_err(|e| e.to_string())?;
    area.draw(&Text::new(
        format!("n_hit -{}", label(scale)),
        (x, bottom + 12),
        style,
    ))
    .map_err(|e| e.to_string())?;
    let _ = w;
    Ok(())
}

fn speed_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, scale: f64) -> DrawResult {
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = (60i32, h as i32 - 60);
    let x = 20i32;
    let steps = 100;
    for k in 0..steps {
        let t = k as f64 / (steps - 1) as f64;
        let y = bottom - ((bottom - top) as f64 * t) as i32;
        let step = (bottom - top) / steps + 1;
        let c = speed_colour(t * scale, scale);
        area.draw(&Rectangle::new([(x, y - step), (x + 24, y)], c.filled()))
            .map_err(|e| e.to_string())?;
    }
    let style = (FONT, 14).into_font().color(&BLACK);
    area.draw(&Text::new(
        format!("speed {scale:.3}"),
        (x, top - 28),
        style.clone(),
    ))
    .map_err(|e| e.to_string())?;
    area.draw(&Text::new("0".to_string(), (x, bottom + 12), style))
        .map_err(|e| e.to_string())?;
    Ok(())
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
