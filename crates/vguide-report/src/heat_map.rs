//! A heat map over a two-axis grid, each cell labelled with its value, with a colour bar
//! that gives the scale and its unit.

use std::path::Path;

use plotters::prelude::*;

use crate::error::ReportError;
use crate::plot::{plot_error, register_font, tidy};

/// What a heat map shows.
pub struct HeatMap<'a> {
    /// Caption.
    pub title: &'a str,
    /// X axis: its label (with unit) and the grid's values.
    pub x: (&'a str, &'a [f64]),
    /// Y axis: its label (with unit) and the grid's values.
    pub y: (&'a str, &'a [f64]),
    /// The colour bar's label: the value's name and unit.
    pub unit: &'a str,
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

/// Width of the colour bar's column, px.
const BAR_WIDTH: u32 = 170;

/// Draws a heat map of `value(i, j)` over the grid `x.1[i]` × `y.1[j]` into a PNG, each
/// cell labelled with its value, and a colour bar; cells without a value are grey and
/// marked "n/a".
pub fn heat_map(
    path: &Path,
    map: &HeatMap<'_>,
    value: &dyn Fn(usize, usize) -> Option<f64>,
) -> Result<(), ReportError> {
    register_font();
    let (x, y) = (map.x, map.y);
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
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    let size = (
        (90 * nx as u32 + 220).max(660) + BAR_WIDTH,
        (60 * ny as u32 + 170).max(440),
    );
    let root = BitMapBackend::new(path, size).into_drawing_area();
    let err = |e: DrawingAreaErrorKind<_>| plot_error(path, e);
    root.fill(&WHITE).map_err(err)?;
    let (main, bar) = root.split_horizontally(size.0 - BAR_WIDTH);
    let mut chart = ChartBuilder::on(&main)
        .caption(map.title, ("sans-serif", 21))
        .margin(14)
        .x_label_area_size(52)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
        .map_err(err)?;
    let fmt_tick = |axis: &[f64], v: f64| {
        let i = v.floor() as usize;
        if (v - v.floor() - 0.5).abs() < 1e-6 && i < axis.len() {
            tidy(axis[i])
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
    let u = |v: f64| if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
    for i in 0..nx {
        for j in 0..ny {
            let cell = cells[i * ny + j];
            let color = cell.map_or(RGBColor(200, 200, 200), |v| ramp(u(v)));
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
                Some(v) if u(v) > 0.6 => BLACK,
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
    colour_bar(path, &bar, (lo, hi), map.unit)?;
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(())
}

/// The colour bar: the ramp from `lo` (bottom) to `hi` (top), its values on the right.
fn colour_bar<DB: DrawingBackend>(
    path: &Path,
    area: &DrawingArea<DB, plotters::coord::Shift>,
    (lo, hi): (f64, f64),
    unit: &str,
) -> Result<(), ReportError>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| plot_error(path, e);
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut chart = ChartBuilder::on(area)
        .margin_top(48)
        .margin_bottom(66)
        .margin_left(8)
        .margin_right(4)
        .right_y_label_area_size(110)
        .build_cartesian_2d(0.0..1.0, lo..lo + span)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(unit)
        .y_labels(6)
        .y_label_formatter(&|v| tidy(*v))
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    let steps = 64;
    for k in 0..steps {
        let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, lo + a * span), (1.0, lo + b * span)],
                ramp(0.5 * (a + b)).filled(),
            )))
            .map_err(err)?;
    }
    Ok(())
}
