//! Figures (PNG and SVG) with plotters, text drawn from a font embedded in the binary
//! (DejaVu Sans, `assets/`), so figures render on machines without system fonts.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

/// The embedded font.
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Width and height of every figure (px).
pub const SIZE: (u32, u32) = (960, 540);

static REGISTER: Once = Once::new();

/// Registers the embedded font (once).
pub(crate) fn register_font() {
    REGISTER.call_once(|| {
        // The font is compiled in and known to parse; a failure would show as missing
        // text, and the tests decode the figures.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A figure that could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {}: {message}", path.display())]
pub struct PlotError {
    /// The figure.
    pub path: PathBuf,
    /// Why.
    pub message: String,
}

/// One line of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Colour index into the palette.
    pub color: usize,
    /// Dashed (e.g. for ground truth).
    pub dashed: bool,
}

/// One panel: title, axis labels (with units) and lines.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Title.
    pub title: String,
    /// x-axis label, with its unit.
    pub x_label: String,
    /// y-axis label, with its unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// x positions of vertical markers (e.g. curriculum stage changes), with labels.
    pub markers: Vec<(f64, String)>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(120, 120, 120),
];

fn bounds(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let pts = panel.series.iter().flat_map(|s| s.points.iter()).filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    if x1 - x0 < 1e-9 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.08).max(1e-3);
    ((x0, x1), (y0 - pad, y1 + pad))
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> Result<(), String> {
    let ((x0, x1), (y0, y1)) = bounds(panel);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    for (x, label) in &panel.markers {
        let style = ShapeStyle::from(&RGBColor(150, 150, 150)).stroke_width(1);
        chart.draw_series(LineSeries::new([(*x, y0), (*x, y1)], style)).map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(Text::new(label.clone(), (*x, y1), ("sans-serif", 14).into_font())))
            .map_err(|e| e.to_string())?;
    }
    for s in &panel.series {
        let color = PALETTE[s.color % PALETTE.len()];
        let style = ShapeStyle::from(&color).stroke_width(2);
        let pts = s.points.iter().copied().filter(|p| p.0.is_finite() && p.1.is_finite());
        let drawn = if s.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 8, 5, style)).map_err(|e| e.to_string())?
        } else {
            chart.draw_series(LineSeries::new(pts, style)).map_err(|e| e.to_string())?
        };
        drawn
            .label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

fn draw_all<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, panels: &[Panel]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (a, p) in areas.iter().zip(panels) {
        draw_panel(a, p)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Draws `panels` stacked vertically into `<base>.png` and `<base>.svg`; returns both
/// paths. Each panel is `SIZE` tall.
pub fn figure(base: &Path, panels: &[Panel]) -> Result<[PathBuf; 2], PlotError> {
    register_font();
    let size = (SIZE.0, SIZE.1 * panels.len().max(1) as u32);
    let png = base.with_extension("png");
    let svg = base.with_extension("svg");
    let err = |path: &Path, message: String| PlotError { path: path.to_path_buf(), message };
    // Draw to temporary files, then rename: a figure is never half written.
    let tmp_png = png.with_extension("png.tmp.png");
    let tmp_svg = png.with_extension("svg.tmp.svg");
    draw_all(BitMapBackend::new(&tmp_png, size).into_drawing_area(), panels).map_err(|m| err(&png, m))?;
    draw_all(SVGBackend::new(&tmp_svg, size).into_drawing_area(), panels).map_err(|m| err(&svg, m))?;
    std::fs::rename(&tmp_png, &png).map_err(|e| err(&png, e.to_string()))?;
    std::fs::rename(&tmp_svg, &svg).map_err(|e| err(&svg, e.to_string()))?;
    Ok([png, svg])
}
