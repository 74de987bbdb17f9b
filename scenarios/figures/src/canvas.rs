//! What every figure shares: the embedded font, the colours, and drawing
//! one figure into both a PNG and an SVG file.

use std::path::{Path, PathBuf};
use std::sync::Once;

use discflow_scenarios::RunError;
use discflow_scenarios::runner::output_error;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::full_palette;

pub(crate) const FONT: &str = "sans-serif";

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

/// The colour of curve `k`.
pub(crate) fn colour(k: usize) -> RGBColor {
    COLOURS[k % COLOURS.len()]
}

pub(crate) type DrawResult = Result<(), String>;

/// A figure that can draw itself on any backend.
pub(crate) trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// Draws `fig` into `<stem>.png` and `<stem>.svg` under `dir`, each written
/// to a temporary name first and renamed, so no half-drawn figure is left.
/// Returns the two files.
pub(crate) fn both(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    fig: &impl Figure,
) -> Result<Vec<PathBuf>, RunError> {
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
    discflow_scenarios::results::write_atomic(&svg, text.as_bytes())
        .map_err(|e| output_error(&svg, e))?;
    Ok(vec![png, svg])
}

/// The range of `v`, widened by `frac` of its span on each side.
pub(crate) fn padded(v: &[f64], frac: f64) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = if hi > lo {
        hi - lo
    } else {
        lo.abs().max(1.0) * 0.1
    };
    (lo - frac * span, hi + frac * span)
}
