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
pub enum PlotError {
    /// Drawing it failed.
    #[error("cannot draw {}: {message}", path.display())]
    Draw {
        /// The figure.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// Writing it failed.
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
}

/// One line of a chart.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Colour index into the palette.
    pub color: usize,
    /// Dashed (e.g. for ground truth).
    pub dashed: bool,
    /// Drawn thin and pale behind the others, and left out of the axis range (clipped to
    /// it): context such as a raw sensor signal.
    pub faint: bool,
}

/// One panel: title, axis labels (with units) and lines.
#[derive(Debug, Clone, Default)]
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
    /// A grey band from the left edge to this x, with its label (e.g. the first second,
    /// which the metrics leave out).
    pub shade_until: Option<(f64, String)>,
    /// Whole-number x tick labels only (e.g. iterations).
    pub integer_x: bool,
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
    let pts = panel
        .series
        .iter()
        .filter(|s| !s.faint)
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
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
    // Head room above the data for the legend, so it covers none of it.
    let span = (y1 - y0).max(1e-3);
    ((x0, x1), (y0 - 0.08 * span, y1 + 0.08 * span + LEGEND_ROOM * span))
}

/// Fraction of the data's height left free above it for the legend (per legend entry).
const LEGEND_ROOM: f64 = 0.12;

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> Result<(), String> {
    let ((x0, x1), (y0, y1)) = bounds(panel);
    // The legend's entries stack from the top: room for them (the bounds leave room for
    // about three; more entries take more).
    let entries = panel.series.iter().filter(|s| !s.name.is_empty()).count().max(1) as f64;
    let y1 = y1 + (entries - 3.0).max(0.0) * LEGEND_ROOM * (y1 - y0) / (1.0 + 3.0 * LEGEND_ROOM);
    let integer_x = panel.integer_x;
    let x_fmt = move |x: &f64| if integer_x { format!("{:.0}", x) } else { format!("{x:.1}") };
    let y_fmt = y_label;
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 22))
        .margin(12)
        .margin_right(28)
        .x_label_area_size(42)
        .y_label_area_size(84)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    let span_x = x1 - x0;
    let x_ticks = if integer_x { (span_x.round() as usize + 1).clamp(2, 11) } else { 11 };
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .x_labels(x_ticks)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    draw_marks(&mut chart, panel, ((x0, x1), (y0, y1)))?;
    draw_lines(&mut chart, panel, (y0, y1))?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// A y tick label: fewer decimals for larger numbers.
fn y_label(y: &f64) -> String {
    let a = y.abs();
    if a >= 100.0 {
        format!("{y:.0}")
    } else if a >= 10.0 {
        format!("{y:.1}")
    } else {
        format!("{y:.2}")
    }
}

/// A panel's chart.
type Chart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// The grey band and the vertical markers of a panel.
fn draw_marks<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    panel: &Panel,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
) -> Result<(), String> {
    let span_x = x1 - x0;
    if let Some((until, label)) = &panel.shade_until {
        let band = [(x0, y0), (until.min(x1), y1)];
        chart
            .draw_series(std::iter::once(Rectangle::new(band, RGBColor(225, 225, 225).mix(0.6).filled())))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(Text::new(
                label.clone(),
                (x0 + 0.01 * span_x, y0 + 0.04 * (y1 - y0)),
                ("sans-serif", 13).into_font(),
            )))
            .map_err(|e| e.to_string())?;
    }
    for (x, label) in &panel.markers {
        let style = ShapeStyle::from(&RGBColor(150, 150, 150)).stroke_width(1);
        chart.draw_series(LineSeries::new([(*x, y0), (*x, y1)], style)).map_err(|e| e.to_string())?;
        chart
            .draw_series(std::iter::once(Text::new(label.clone(), (*x, y1), ("sans-serif", 14).into_font())))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The lines of a panel, faint ones behind the others, each with its legend entry.
fn draw_lines<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    panel: &Panel,
    (y0, y1): (f64, f64),
) -> Result<(), String> {
    // Faint series first, behind the others.
    let ordered = panel.series.iter().filter(|s| s.faint).chain(panel.series.iter().filter(|s| !s.faint));
    for s in ordered {
        let color = PALETTE[s.color % PALETTE.len()];
        let style = if s.faint {
            ShapeStyle::from(&color.mix(0.35)).stroke_width(1)
        } else {
            ShapeStyle::from(&color).stroke_width(2)
        };
        let pts = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .map(move |(x, y)| (x, if s.faint { y.clamp(y0, y1) } else { y }));
        let drawn = if s.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 8, 5, style)).map_err(|e| e.to_string())?
        } else {
            chart.draw_series(LineSeries::new(pts, style)).map_err(|e| e.to_string())?
        };
        drawn
            .label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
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
    let size = (SIZE.0, SIZE.1 * panels.len().max(1) as u32);
    write_png_and_svg(base, size, |a| draw_all(a, panels), |a| draw_all(a, panels))
}

/// Draws one picture twice, as `<base>.png` and `<base>.svg` of `size` px, in memory,
/// then writes both ([`crate::io::write_atomic`]), so a figure is never half written.
fn write_png_and_svg(
    base: &Path,
    size: (u32, u32),
    png_draw: impl FnOnce(DrawingArea<BitMapBackend, Shift>) -> Result<(), String>,
    svg_draw: impl FnOnce(DrawingArea<SVGBackend, Shift>) -> Result<(), String>,
) -> Result<[PathBuf; 2], PlotError> {
    register_font();
    let png = base.with_extension("png");
    let svg = base.with_extension("svg");
    let err = |path: &Path, message: String| PlotError::Draw { path: path.to_path_buf(), message };
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    png_draw(BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area()).map_err(|m| err(&png, m))?;
    let png_bytes = encode_png(&rgb, size).map_err(|m| err(&png, m))?;
    let mut svg_text = String::new();
    svg_draw(SVGBackend::with_string(&mut svg_text, size).into_drawing_area()).map_err(|m| err(&svg, m))?;
    crate::io::all_or_nothing(|| {
        crate::io::write_atomic(&png, &png_bytes)?;
        crate::io::write_atomic(&svg, svg_text.as_bytes())
    })?;
    Ok([png, svg])
}

/// An RGB picture of `size` px as PNG bytes.
pub(crate) fn encode_png(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| format!("cannot encode the PNG: {e}"))?;
    writer.write_image_data(rgb).map_err(|e| format!("cannot encode the PNG: {e}"))?;
    writer.finish().map_err(|e| format!("cannot encode the PNG: {e}"))?;
    Ok(bytes)
}

/// One heat map: a value per (row, column) cell, and whether the cell passed.
#[derive(Debug, Clone)]
pub struct HeatPanel {
    /// Title.
    pub title: String,
    /// Column labels (left to right) and the axis label under them.
    pub columns: Vec<String>,
    /// x-axis label.
    pub x_label: String,
    /// Row labels (bottom to top) and the axis label beside them.
    pub rows: Vec<String>,
    /// y-axis label.
    pub y_label: String,
    /// `cells[row][column]`: the value shown (colour and number) and whether it passed;
    /// `None` is an empty cell.
    pub cells: Vec<Vec<Option<(f64, bool)>>>,
    /// The value at which the colour scale is fully red (values above it stay red).
    pub scale_max: f64,
}

/// Green (0) through yellow to red (`max`).
fn heat_color(v: f64, max: f64) -> RGBColor {
    let t = (v / max).clamp(0.0, 1.0);
    let (r, g) = if t < 0.5 { (2.0 * t, 1.0) } else { (1.0, 2.0 * (1.0 - t)) };
    RGBColor((60.0 + 190.0 * r) as u8, (60.0 + 160.0 * g) as u8, 70)
}

fn draw_heat<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &HeatPanel) -> Result<(), String> {
    let (nx, ny) = (panel.columns.len().max(1), panel.rows.len().max(1));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(46)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .disable_y_axis()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(|e| e.to_string())?;
    // Row and column labels at the cell centres, just outside the plotting area.
    let base = area.get_base_pixel();
    let centred = |size| {
        TextStyle::from(("sans-serif", size).into_font()).color(&BLACK).pos(plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Center,
        ))
    };
    for (i, label) in panel.columns.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(i as f64 + 0.5, 0.0));
        area.draw(&Text::new(label.clone(), (px - base.0, py - base.1 + 12), centred(14)))
            .map_err(|e| e.to_string())?;
    }
    for (i, label) in panel.rows.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(0.0, i as f64 + 0.5));
        area.draw(&Text::new(label.clone(), (px - base.0 - 22, py - base.1), centred(14)))
            .map_err(|e| e.to_string())?;
    }
    for (r, row) in panel.cells.iter().enumerate() {
        for (c, cell) in row.iter().enumerate() {
            let Some((v, passed)) = cell else { continue };
            let (x, y) = (c as f64, r as f64);
            let fill = if v.is_finite() { heat_color(*v, panel.scale_max) } else { RGBColor(90, 90, 90) };
            chart
                .draw_series(std::iter::once(Rectangle::new([(x, y), (x + 1.0, y + 1.0)], fill.filled())))
                .map_err(|e| e.to_string())?;
            if !passed {
                // A walk that did not pass: a thick black frame inside the cell.
                let frame = [(x + 0.06, y + 0.06), (x + 0.94, y + 0.94)];
                chart
                    .draw_series(std::iter::once(Rectangle::new(frame, BLACK.stroke_width(3))))
                    .map_err(|e| e.to_string())?;
            }
            let text = if v.is_finite() { format!("{v:.1}") } else { "–".into() };
            let style = TextStyle::from(("sans-serif", 13).into_font()).color(&BLACK).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ),
            );
            chart
                .draw_series(std::iter::once(Text::new(text, (x + 0.5, y + 0.5), style)))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

/// Draws heat maps side by side into `<base>.png` and `<base>.svg`; returns both paths.
pub fn heatmaps(base: &Path, panels: &[HeatPanel]) -> Result<[PathBuf; 2], PlotError> {
    fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, panels: &[HeatPanel]) -> Result<(), String> {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (a, p) in areas.iter().zip(panels) {
            draw_heat(a, p)?;
        }
        root.present().map_err(|e| e.to_string())
    }
    let n = panels.len().max(1) as u32;
    let size = (SIZE.0 * n * 2 / 3, SIZE.1 + 60);
    write_png_and_svg(base, size, |a| draw(a, panels), |a| draw(a, panels))
}
