//! The figure of a guide (`vguide demo inspect --plot`).

use std::path::Path;

use vguide_demo::Guide;

use crate::error::ReportError;
use crate::plot::{self, Aspect, Panel, Series};

/// The least span of a view's axes, mm.
const MIN_SPAN_MM: f64 = 10.0;

/// Draws a guide: top, front and side views of its path in mm with its pauses, and its
/// speed profile against arclength.
pub fn guide_figure(path: &Path, guide: &Guide) -> Result<(), ReportError> {
    let step = (guide.s.len() / 5000).max(1);
    let projection = |a: usize, b: usize| -> Vec<(f64, f64)> {
        guide
            .points
            .iter()
            .step_by(step)
            .map(|p| (p[a] * 1e3, p[b] * 1e3))
            .collect()
    };
    let pause_points = |a: usize, b: usize| -> Vec<(f64, f64)> {
        guide
            .pauses
            .iter()
            .map(|p| {
                let k = guide.s.partition_point(|&x| x < p.s).min(guide.s.len() - 1);
                (guide.points[k][a] * 1e3, guide.points[k][b] * 1e3)
            })
            .collect()
    };
    // Equal-aspect views, none spanning less than MIN_SPAN_MM, so that a flat axis shows
    // the path as flat and not its noise blown up to the panel's height.
    let view = |title: &str, a: usize, b: usize, xa: &str, ya: &str| {
        let mut panel = Panel::new(
            title,
            format!("{xa} (mm)"),
            format!("{ya} (mm)"),
            vec![
                Series::solid("path", projection(a, b), plot::BLUE),
                Series::markers("pauses", pause_points(a, b), plot::RED),
            ],
        );
        panel.aspect = Aspect::Equal {
            min_span: MIN_SPAN_MM,
        };
        panel
    };
    let speed: Vec<(f64, f64)> = guide
        .s
        .iter()
        .zip(&guide.speed)
        .step_by(step)
        .map(|(&s, &v)| (s * 1e3, v * 1e3))
        .collect();
    let pauses: Vec<(f64, f64)> = guide.pauses.iter().map(|p| (p.s * 1e3, 0.0)).collect();
    plot::draw_grid(
        path,
        &[
            view("top (x-y)", 0, 1, "x", "y"),
            view("front (x-z)", 0, 2, "x", "z"),
            view("side (y-z)", 1, 2, "y", "z"),
            Panel {
                title: "speed profile".into(),
                x_label: "arclength s (mm)".into(),
                y_label: "speed (mm/s)".into(),
                series: vec![
                    Series::solid("demonstrated v(s)", speed, plot::BLUE),
                    Series::markers("pauses", pauses, plot::RED),
                ],
                ..Panel::default()
            },
        ],
        2,
    )
}
