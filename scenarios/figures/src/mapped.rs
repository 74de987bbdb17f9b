//! The heat maps observers and analyses declare
//! ([`discflow_scenarios::maps`]), each with the boundaries of its sweep
//! point drawn on top.

use std::path::{Path, PathBuf};

use discflow_core::outputs::fill_label;
use discflow_core::{DVec2, ModelInfo, Scene};
use discflow_scenarios::maps::Map;
use discflow_scenarios::{RunError, Study, Summary};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::canvas::{DrawResult, FONT, Figure, both};
use crate::snapshot::{draw_outlines, plane_chart};

/// Draws every map of the study; returns the files.
pub(crate) fn draw(
    study: &Study,
    summary: &Summary,
    info: &ModelInfo,
    out: &Path,
) -> Result<Vec<PathBuf>, RunError> {
    let mut files = Vec::new();
    for map in discflow_scenarios::maps::maps(study, summary) {
        let Some(point) = study.points.get(map.point) else {
            continue;
        };
        let scene = &study.runs[point.run].loaded.scene;
        let fill = |l: &str| fill_label(l, info.steps, info.time_unit);
        let (title, label) = (
            format!("{}: {}", summary.scenario, fill(&map.title)),
            fill(&map.label),
        );
        let g = &map.grid;
        let plot_px = 640u32;
        let aspect = (g.ny as f64 / g.nx as f64).clamp(0.3, 2.5);
        let size = (plot_px + 170, (plot_px as f64 * aspect) as u32 + 90);
        let fig = MapFigure {
            map: &map,
            scene,
            title: &title,
            label: &label,
            plot_px,
        };
        files.extend(both(out, &map.stem, size, &fig)?);
    }
    Ok(files)
}

struct MapFigure<'a> {
    map: &'a Map,
    scene: &'a Scene,
    title: &'a str,
    label: &'a str,
    plot_px: u32,
}

/// The colour scale of a map: from `lo` to `hi`, or symmetric about zero.
#[derive(Clone, Copy)]
struct Scale {
    lo: f64,
    hi: f64,
    diverging: bool,
}

impl Scale {
    fn of(map: &Map) -> Self {
        let values = map
            .values
            .iter()
            .flatten()
            .copied()
            .filter(|v| v.is_finite());
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        if map.diverging {
            let m = lo.abs().max(hi.abs()).max(1e-300);
            return Self {
                lo: -m,
                hi: m,
                diverging: true,
            };
        }
        let hi = if hi > lo { hi } else { lo + 1.0 };
        Self {
            lo,
            hi,
            diverging: false,
        }
    }

    /// The colour of `v`: viridis-like from dark blue through green to
    /// yellow, or blue through white to red about zero.
    fn colour(&self, v: f64) -> RGBColor {
        let t = ((v - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0);
        let stops: &[(u8, u8, u8)] = if self.diverging {
            &[(59, 76, 192), (247, 247, 247), (180, 4, 38)]
        } else {
            &[
                (68, 1, 84),
                (59, 82, 139),
                (33, 145, 140),
                (94, 201, 98),
                (253, 231, 37),
            ]
        };
        let x = t * (stops.len() - 1) as f64;
        let k = (x.floor() as usize).min(stops.len() - 2);
        let f = x - k as f64;
        let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
        let (a, b) = (stops[k], stops[k + 1]);
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }
}

impl Figure for MapFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let (map, g) = (self.map, &self.map.grid);
        let (x1, y1) = (g.x0 + g.nx as f64 * g.bin, g.y0 + g.ny as f64 * g.bin);
        let (left, right) = root.split_horizontally(self.plot_px + 60);
        let (lo, hi) = (DVec2::new(g.x0, g.y0), DVec2::new(x1, y1));
        let mut chart = plane_chart(&left, self.title, 16, lo, hi)?;
        let scale = Scale::of(map);
        let empty = RGBColor(225, 225, 225);
        chart
            .draw_series(map.values.iter().enumerate().map(|(k, v)| {
                let (ix, iy) = ((k % g.nx) as f64, (k / g.nx) as f64);
                let corner = (g.x0 + ix * g.bin, g.y0 + iy * g.bin);
                let c = v
                    .filter(|v| v.is_finite())
                    .map_or(empty, |v| scale.colour(v));
                Rectangle::new([corner, (corner.0 + g.bin, corner.1 + g.bin)], c.filled())
            }))
            .map_err(|e| e.to_string())?;
        let (px, _) = chart.plotting_area().get_pixel_range();
        let per_unit = (px.end - px.start) as f64 / (x1 - g.x0);
        draw_outlines(&mut chart, self.scene, per_unit)?;
        colour_bar(&right, scale, self.label)
    }
}

/// The colour bar: the scale from bottom to top, its ends and middle
/// labelled.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: Scale,
    label: &str,
) -> DrawResult {
    let (_, h) = area.dim_in_pixel();
    let (top, bottom) = (60i32, h as i32 - 60);
    let x = 20i32;
    let steps = 100;
    let step = (bottom - top) / steps + 1;
    for k in 0..steps {
        let t = k as f64 / (steps - 1) as f64;
        let y = bottom - ((bottom - top) as f64 * t) as i32;
        let c = scale.colour(scale.lo + t * (scale.hi - scale.lo));
        area.draw(&Rectangle::new([(x, y - step), (x + 24, y)], c.filled()))
            .map_err(|e| e.to_string())?;
    }
    let style = (FONT, 13).into_font().color(&BLACK);
    let text = |s: String, at: (i32, i32)| {
        area.draw(&Text::new(s, at, style.clone()))
            .map_err(|e| e.to_string())
    };
    text(label.to_string(), (4, top - 40))?;
    text(format!("{:.4}", scale.hi), (x + 30, top - 6))?;
    text(
        format!("{:.4}", 0.5 * (scale.lo + scale.hi)),
        (x + 30, (top + bottom) / 2 - 7),
    )?;
    text(format!("{:.4}", scale.lo), (x + 30, bottom - 8))
}
