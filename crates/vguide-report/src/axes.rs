//! A panel's axes: the data's range, the ranges drawn (padded, equal-aspect where asked,
//! whole trials), and short tick labels.

use crate::plot::Panel;

/// How a panel's axes are scaled.
#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub enum Aspect {
    /// Each axis fits its data.
    #[default]
    Free,
    /// One data unit is as long on both axes, and neither spans less than `min_span` (so
    /// that noise on a flat axis is not blown up to the panel's height).
    Equal {
        /// The least span of either axis, in data units.
        min_span: f64,
    },
}

/// The data range of a panel's curves, error bars and bands: `((x0, x1), (y0, y1))`.
pub fn data_range(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |px: f64, py: f64| {
        if px.is_finite() && py.is_finite() {
            x = (x.0.min(px), x.1.max(px));
            y = (y.0.min(py), y.1.max(py));
        }
    };
    for s in &panel.series {
        for (i, p) in s.points.iter().enumerate() {
            take(p.0, p.1);
            if let Some(&(lo, hi)) = s.errors.get(i) {
                take(p.0, lo);
                take(p.0, hi);
            }
        }
    }
    for b in &panel.bands {
        for &(px, lo, hi) in &b.points {
            take(px, lo);
            take(px, hi);
        }
    }
    (x, y)
}

/// The axes' ranges for a plotting area of `pixels` (w, h): the data range, padded, with
/// the panel's aspect applied.
pub fn axis_ranges(panel: &Panel, pixels: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let (mut x, mut y) = data_range(panel);
    if !x.0.is_finite() {
        x = (0.0, 1.0);
        y = (0.0, 1.0);
    }
    let widen = |r: (f64, f64), span: f64| {
        let c = 0.5 * (r.0 + r.1);
        (c - 0.5 * span, c + 0.5 * span)
    };
    match panel.aspect {
        Aspect::Free => {
            if x.1 - x.0 < 1e-12 {
                x.1 = x.0 + 1.0;
            }
            if panel.integer_x {
                x = (x.0 - 0.5, x.1 + 0.5);
            }
            let pad = ((y.1 - y.0) * 0.06).max(1e-9);
            (x, (y.0 - pad, y.1 + pad))
        }
        Aspect::Equal { min_span } => {
            let (w, h) = (pixels.0.max(1.0), pixels.1.max(1.0));
            let per_px = ((x.1 - x.0) / w)
                .max((y.1 - y.0) / h)
                .max(min_span / w.min(h))
                * 1.08;
            (widen(x, per_px * w), widen(y, per_px * h))
        }
    }
}

/// A tick label: at most four significant digits, no trailing zeros, a true minus.
pub fn tidy(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return "0".into();
    }
    let digits = (3 - v.abs().log10().floor() as i32).clamp(0, 8) as usize;
    let mut s = format!("{v:.digits$}");
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if s == "-0" {
        s = "0".into();
    }
    s.replace('-', "−")
}
