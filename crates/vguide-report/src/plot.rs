//! Figures: stacked line-chart panels, PNG or SVG by file extension, with DejaVu Sans
//! embedded so that no system font library is needed.

use std::path::Path;
use std::sync::Once;

pub use crate::axes::{Aspect, axis_ranges, data_range, tidy};
use crate::error::ReportError;

type Result<T> = std::result::Result<T, ReportError>;
use plotters::coord::Shift;
use plotters::prelude::*;

static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

pub(crate) fn plot_error(path: &Path, e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

pub(crate) fn register_font() {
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
    /// A marker at every point, besides the line.
    pub marker: Option<Marker>,
    /// Vertical error bars, `(lo, hi)` per point (empty: none).
    pub errors: Vec<(f64, f64)>,
}

/// Line or marker style of a series.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Style {
    /// A solid line.
    Solid,
    /// A dashed line (references and analytic overlays).
    Dashed,
    /// A dotted line.
    Dotted,
    /// Markers at the points, no line (events such as pauses).
    Markers,
}

/// A marker shape, so that curves stay apart in grey print.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Marker {
    /// A filled circle.
    Circle,
    /// A filled square.
    Square,
    /// A filled triangle.
    Triangle,
    /// A cross.
    Cross,
    /// An open circle.
    Ring,
}

impl Series {
    fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        color: RGBColor,
        style: Style,
    ) -> Self {
        Self {
            label: label.into(),
            points,
            color,
            style,
            marker: (style == Style::Markers).then_some(Marker::Circle),
            errors: Vec::new(),
        }
    }
    /// A solid curve.
    pub fn solid(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self::new(label, points, color, Style::Solid)
    }
    /// A dashed curve.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self::new(label, points, color, Style::Dashed)
    }
    /// Markers only.
    pub fn markers(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self::new(label, points, color, Style::Markers)
    }
    /// This series drawn as `style` with `marker` at its points.
    pub fn styled(mut self, style: Style, marker: Option<Marker>) -> Self {
        self.style = style;
        self.marker = marker;
        self
    }
    /// This series with vertical error bars `(lo, hi)`, one per point.
    pub fn with_errors(mut self, errors: Vec<(f64, f64)>) -> Self {
        self.errors = errors;
        self
    }
}

/// A shaded band between two curves (an interquartile range, say), with its own legend
/// entry.
pub struct Band {
    /// Legend text.
    pub label: String,
    /// `(x, lo, hi)`, in x order.
    pub points: Vec<(f64, f64, f64)>,
    /// Fill colour (drawn translucent).
    pub color: RGBColor,
}

/// One chart in a figure.
#[derive(Default)]
pub struct Panel {
    /// Caption above the chart.
    pub title: String,
    /// X-axis label.
    pub x_label: String,
    /// Y-axis label.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Shaded bands, drawn under the curves.
    pub bands: Vec<Band>,
    /// Axis scaling.
    pub aspect: Aspect,
    /// Label the x axis at whole numbers only (trial numbers).
    pub integer_x: bool,
}

impl Panel {
    /// A panel with free axes and no bands.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            ..Panel::default()
        }
    }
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
/// Fifth curve.
pub const PURPLE: RGBColor = RGBColor(148, 103, 189);

/// Width of the legend column beside each chart, px: room for the longest label (about
/// 8 px a character at the legend's font), within [150, 420].
fn legend_width(panels: &[Panel]) -> u32 {
    let longest = panels
        .iter()
        .flat_map(|p| {
            p.series
                .iter()
                .map(|s| s.label.chars().count())
                .chain(p.bands.iter().map(|b| b.label.chars().count()))
        })
        .max()
        .unwrap_or(0);
    (longest as u32 * 8 + 56).clamp(150, 420)
}

/// Draws `panels` stacked vertically into `path` (`.svg` gives SVG, anything else PNG).
pub fn draw(path: &Path, panels: &[Panel]) -> Result<()> {
    draw_grid(path, panels, 1)
}

/// Draws `panels` in a grid of `columns` columns, row by row.
pub fn draw_grid(path: &Path, panels: &[Panel], columns: usize) -> Result<()> {
    register_font();
    let columns = columns.max(1);
    let rows = panels.len().div_ceil(columns).max(1);
    let legend = legend_width(panels);
    let size = if columns == 1 {
        (1000 + legend, 420 * rows as u32)
    } else {
        ((560 + legend) * columns as u32, 460 * rows as u32)
    };
    let is_svg = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    if is_svg {
        let root = SVGBackend::new(path, size).into_drawing_area();
        draw_on(path, &root, panels, (rows, columns), legend)?;
        root.present().map_err(|e| plot_error(path, e))?;
    } else {
        let root = BitMapBackend::new(path, size).into_drawing_area();
        draw_on(path, &root, panels, (rows, columns), legend)?;
        root.present().map_err(|e| plot_error(path, e))?;
    }
    Ok(())
}

fn draw_on<DB: DrawingBackend>(
    path: &Path,
    root: &DrawingArea<DB, Shift>,
    panels: &[Panel],
    grid: (usize, usize),
    legend: u32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| plot_error(path, e);
    root.fill(&WHITE).map_err(err)?;
    let areas = root.split_evenly(grid);
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let (w, _) = area.dim_in_pixel();
        let (chart_area, legend_area) = area.split_horizontally(w.saturating_sub(legend));
        draw_panel(path, panel, &chart_area)?;
        draw_legend(path, panel, &legend_area)?;
    }
    Ok(())
}

const X_LABEL_AREA: u32 = 48;
const Y_LABEL_AREA: u32 = 86;
const MARGIN: u32 = 14;
const CAPTION: u32 = 34;

fn draw_panel<DB: DrawingBackend>(
    path: &Path,
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| plot_error(path, e);
    let (w, h) = area.dim_in_pixel();
    let plot_px = (
        w.saturating_sub(Y_LABEL_AREA + 2 * MARGIN) as f64,
        h.saturating_sub(X_LABEL_AREA + 2 * MARGIN + CAPTION) as f64,
    );
    let ((x0, x1), (y0, y1)) = axis_ranges(panel, plot_px);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 21))
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let integer = |v: &f64| {
        if (v - v.round()).abs() < 1e-9 {
            format!("{}", v.round() as i64)
        } else {
            String::new()
        }
    };
    let ticks_x = if panel.integer_x {
        ((x1 - x0).round() as usize + 1).min(30)
    } else {
        8
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_labels(ticks_x)
        .y_labels(7)
        .y_label_formatter(&|v| tidy(*v))
        .label_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235));
    if panel.integer_x {
        mesh.x_label_formatter(&integer);
    } else {
        mesh.x_label_formatter(&|v| tidy(*v));
    }
    mesh.draw().map_err(err)?;
    for b in &panel.bands {
        let mut outline: Vec<(f64, f64)> = b.points.iter().map(|p| (p.0, p.1)).collect();
        outline.extend(b.points.iter().rev().map(|p| (p.0, p.2)));
        outline.retain(|p| p.0.is_finite() && p.1.is_finite());
        chart
            .draw_series(std::iter::once(Polygon::new(
                outline,
                b.color.mix(0.22).filled(),
            )))
            .map_err(err)?;
    }
    for s in &panel.series {
        draw_series(path, &mut chart, s)?;
    }
    Ok(())
}

/// Runs `$body` with `$e` bound to a marker element of shape `$m` at `$p` (each shape is
/// its own element type, so each arm is checked on its own).
macro_rules! with_marker {
    ($m:expr, $p:expr, $c:expr, |$e:ident| $body:expr) => {
        match $m {
            Marker::Circle => {
                let $e = Circle::new($p, 5, $c.filled());
                $body
            }
            Marker::Ring => {
                let $e = Circle::new($p, 5, $c.stroke_width(2));
                $body
            }
            Marker::Square => {
                let $e = EmptyElement::at($p) + Rectangle::new([(-4, -4), (4, 4)], $c.filled());
                $body
            }
            Marker::Triangle => {
                let $e = TriangleMarker::new($p, 6, $c.filled());
                $body
            }
            Marker::Cross => {
                let $e = Cross::new($p, 5, $c.stroke_width(2));
                $body
            }
        }
    };
}

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn draw_series<DB: DrawingBackend>(path: &Path, chart: &mut Chart<'_, DB>, s: &Series) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| plot_error(path, e);
    let color = s.color;
    let pts: Vec<(f64, f64)> = s
        .points
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    match s.style {
        Style::Dashed => {
            chart
                .draw_series(DashedLineSeries::new(
                    pts.clone(),
                    9,
                    5,
                    color.stroke_width(2),
                ))
                .map_err(err)?;
        }
        Style::Dotted => {
            chart
                .draw_series(DashedLineSeries::new(
                    pts.clone(),
                    2,
                    5,
                    color.stroke_width(2),
                ))
                .map_err(err)?;
        }
        Style::Solid => {
            chart
                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                .map_err(err)?;
        }
        Style::Markers => {}
    }
    for (p, &(lo, hi)) in s.points.iter().zip(&s.errors) {
        if !(p.0.is_finite() && lo.is_finite() && hi.is_finite()) {
            continue;
        }
        let bar = PathElement::new(vec![(p.0, lo), (p.0, hi)], color.stroke_width(2));
        chart.draw_series(std::iter::once(bar)).map_err(err)?;
        for end in [lo, hi] {
            let cap = EmptyElement::at((p.0, end))
                + PathElement::new(vec![(-5, 0), (5, 0)], color.stroke_width(2));
            chart.draw_series(std::iter::once(cap)).map_err(err)?;
        }
    }
    if let Some(m) = s.marker {
        for p in pts {
            with_marker!(m, p, color, |e| chart
                .draw_series(std::iter::once(e))
                .map(|_| ())
                .map_err(err))?;
        }
    }
    Ok(())
}

/// The legend, in its own column beside the chart so that it never covers data.
fn draw_legend<DB: DrawingBackend>(
    path: &Path,
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| plot_error(path, e);
    let font = ("sans-serif", 15).into_font();
    let mut y = (CAPTION + MARGIN + 6) as i32;
    let line = |y: i32, style: Style, color: RGBColor| -> Vec<PathElement<(i32, i32)>> {
        let seg = |a: i32, b: i32| PathElement::new(vec![(a, y), (b, y)], color.stroke_width(3));
        match style {
            Style::Solid => vec![seg(4, 30)],
            Style::Dashed => vec![seg(4, 13), seg(18, 30)],
            Style::Dotted => vec![seg(4, 7), seg(12, 15), seg(20, 23), seg(28, 30)],
            Style::Markers => vec![],
        }
    };
    for b in panel.bands.iter().filter(|b| !b.points.is_empty()) {
        area.draw(&Rectangle::new(
            [(4, y - 7), (30, y + 7)],
            b.color.mix(0.3).filled(),
        ))
        .map_err(err)?;
        area.draw(&Text::new(b.label.as_str(), (38, y - 8), font.clone()))
            .map_err(err)?;
        y += 24;
    }
    for s in panel.series.iter().filter(|s| !s.points.is_empty()) {
        for e in line(y, s.style, s.color) {
            area.draw(&e).map_err(err)?;
        }
        if let Some(m) = s.marker {
            with_marker!(m, (17, y), s.color, |e| area.draw(&e).map_err(err))?;
        }
        area.draw(&Text::new(s.label.as_str(), (38, y - 8), font.clone()))
            .map_err(err)?;
        y += 24;
    }
    Ok(())
}
