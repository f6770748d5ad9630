//! Figures: stacked line-chart panels, PNG or SVG by file extension, with DejaVu Sans
//! embedded so that no system font library is needed.

use std::path::Path;
use std::sync::Once;

use crate::error::ReportError;

type Result<T> = std::result::Result<T, ReportError>;
use plotters::coord::Shift;
use plotters::prelude::*;

static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn plot_error(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn register_font() {
    REGISTER.call_once(|| {
        // The font is compiled in and known to be valid; a failure would only lose labels.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One curve.
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Line colour.
    pub color: RGBColor,
    /// How to draw it.
    pub style: Style,
}

/// Line or marker style of a series.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// A solid line.
    Solid,
    /// A dashed line (references and analytic overlays).
    Dashed,
    /// Filled circles at the points, no line (events such as pauses).
    Markers,
}

impl Series {
    /// A solid curve.
    pub fn solid(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            style: Style::Solid,
        }
    }
    /// A dashed curve.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            style: Style::Dashed,
        }
    }
    /// Markers only.
    pub fn markers(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            style: Style::Markers,
        }
    }
}

/// One chart in a figure.
pub struct Panel {
    /// Caption above the chart.
    pub title: String,
    /// X-axis label.
    pub x_label: String,
    /// Y-axis label.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Put the legend at the lower right instead of the upper right.
    pub legend_lower_right: bool,
}

/// Colours used across figures.
pub const BLUE: RGBColor = RGBColor(31, 119, 180);
/// Second curve.
pub const ORANGE: RGBColor = RGBColor(255, 127, 14);
/// Third curve.
pub const GREEN: RGBColor = RGBColor(44, 160, 44);
/// References.
pub const GREY: RGBColor = RGBColor(90, 90, 90);
/// Fourth curve.
pub const RED: RGBColor = RGBColor(214, 39, 40);

/// Draws `panels` stacked vertically into `path` (`.svg` gives SVG, anything else PNG).
pub fn draw(path: &Path, panels: &[Panel]) -> Result<()> {
    draw_grid(path, panels, 1)
}

/// Draws `panels` in a grid of `columns` columns, row by row.
pub fn draw_grid(path: &Path, panels: &[Panel], columns: usize) -> Result<()> {
    register_font();
    let columns = columns.max(1);
    let rows = panels.len().div_ceil(columns).max(1);
    let size = if columns == 1 {
        (1000, 360 * rows as u32)
    } else {
        (620 * columns as u32, 460 * rows as u32)
    };
    let is_svg = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    if is_svg {
        let root = SVGBackend::new(path, size).into_drawing_area();
        draw_on(path, &root, panels, (rows, columns))?;
        root.present().map_err(|e| plot_error(path, e))?;
    } else {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        draw_on(path, &root, panels, (rows, columns))?;
        root.present().map_err(|e| plot_error(path, e))?;
    }
    Ok(())
}

fn bounds(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    for p in panel.series.iter().flat_map(|s| s.points.iter()) {
        if p.0.is_finite() && p.1.is_finite() {
            x = (x.0.min(p.0), x.1.max(p.0));
            y = (y.0.min(p.1), y.1.max(p.1));
        }
    }
    if !x.0.is_finite() {
        x = (0.0, 1.0);
        y = (0.0, 1.0);
    }
    if x.1 - x.0 < 1e-12 {
        x.1 = x.0 + 1.0;
    }
    let pad = ((y.1 - y.0) * 0.06).max(1e-9);
    ((x.0, x.1), (y.0 - pad, y.1 + pad))
}

fn draw_on<DB: DrawingBackend>(
    path: &Path,
    root: &DrawingArea<DB, Shift>,
    panels: &[Panel],
    grid: (usize, usize),
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| plot_error(path, e);
    root.fill(&WHITE).map_err(err)?;
    let areas = root.split_evenly(grid);
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let ((x0, x1), (y0, y1)) = bounds(panel);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(72)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 15))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        for s in &panel.series {
            let color = s.color;
            let pts = s
                .points
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite());
            let anno = match s.style {
                Style::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, color.stroke_width(2)))
                    .map_err(err)?,
                Style::Solid => chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(err)?,
                Style::Markers => chart
                    .draw_series(pts.map(|p| Circle::new(p, 6, color.filled())))
                    .map_err(err)?,
            };
            anno.label(s.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(3))
            });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .position(if panel.legend_lower_right {
                SeriesLabelPosition::LowerRight
            } else {
                SeriesLabelPosition::UpperRight
            })
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// A colour on a dark-blue → teal → yellow ramp for `u` in [0, 1].
fn ramp(u: f64) -> RGBColor {
    let stops = [
        (0.0, (48.0, 18.0, 59.0)),
        (0.5, (33.0, 145.0, 140.0)),
        (1.0, (253.0, 231.0, 37.0)),
    ];
    let u = u.clamp(0.0, 1.0);
    let (a, b) = if u <= 0.5 {
        (stops[0], stops[1])
    } else {
        (stops[1], stops[2])
    };
    let t = (u - a.0) / (b.0 - a.0);
    let mix = |x: f64, y: f64| (x + (y - x) * t).round() as u8;
    RGBColor(mix(a.1.0, b.1.0), mix(a.1.1, b.1.1), mix(a.1.2, b.1.2))
}

/// Draws a heat map of `value(i, j)` over the grid `x.1[i]` × `y.1[j]` into a PNG, each
/// cell labelled with its value; cells without a value are grey and marked "n/a".
pub fn heat_map(
    path: &Path,
    title: &str,
    x: (&str, &[f64]),
    y: (&str, &[f64]),
    value: &dyn Fn(usize, usize) -> Option<f64>,
) -> Result<()> {
    register_font();
    let (nx, ny) = (x.1.len(), y.1.len());
    let cells: Vec<Option<f64>> = (0..nx)
        .flat_map(|i| (0..ny).map(move |j| (i, j)))
        .map(|(i, j)| value(i, j).filter(|v| v.is_finite()))
        .collect();
    let (lo, hi) = cells
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let size = (
        (90 * nx as u32 + 200).max(640),
        (60 * ny as u32 + 160).max(420),
    );
    let root = BitMapBackend::new(path, size).into_drawing_area();
    let err = |e: DrawingAreaErrorKind<_>| plot_error(path, e);
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
        .map_err(err)?;
    let fmt_tick = |axis: &[f64], v: f64| {
        let i = v.floor() as usize;
        if (v - v.floor() - 0.5).abs() < 1e-6 && i < axis.len() {
            format!("{:.3}", axis[i])
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x.0)
        .y_desc(y.0)
        .x_labels(2 * nx + 1)
        .y_labels(2 * ny + 1)
        .x_label_formatter(&|v| fmt_tick(x.1, *v))
        .y_label_formatter(&|v| fmt_tick(y.1, *v))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    for i in 0..nx {
        for j in 0..ny {
            let cell = cells[i * ny + j];
            let color = match cell {
                Some(v) if hi > lo => ramp((v - lo) / (hi - lo)),
                Some(_) => ramp(0.5),
                None => RGBColor(200, 200, 200),
            };
            let (x0, y0) = (i as f64, j as f64);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, y0), (x0 + 1.0, y0 + 1.0)],
                    color.filled(),
                )))
                .map_err(err)?;
            let text = cell
                .map(|v| format!("{v:.2}"))
                .unwrap_or_else(|| "n/a".into());
            let ink = match cell {
                Some(v) if hi > lo && (v - lo) / (hi - lo) > 0.6 => BLACK,
                Some(_) => WHITE,
                None => BLACK,
            };
            chart
                .draw_series(std::iter::once(Text::new(
                    text,
                    (x0 + 0.22, y0 + 0.6),
                    ("sans-serif", 14).into_font().color(&ink),
                )))
                .map_err(err)?;
        }
    }
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}
