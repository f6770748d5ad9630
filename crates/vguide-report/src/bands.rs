//! Bands across subjects: each trace averaged within bins along x, then the median and
//! the interquartile range across traces per bin (the figures' bands).

use vguide_experiment::TraceSample;

/// Bins along the x axis of a band.
pub const BINS: usize = 120;

/// A band: the median line and the interquartile range of `y` against `x` across traces,
/// each trace first averaged within `BINS` bins of `[x0, x1]`.
pub struct Spread {
    /// `(x, median)` per bin that holds data.
    pub median: Vec<(f64, f64)>,
    /// `(x, first quartile, third quartile)` per bin that holds data.
    pub iqr: Vec<(f64, f64, f64)>,
}

/// The `q` quantile of sorted values, linearly interpolated (type 7, R's default).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (i, f) = (pos.floor() as usize, pos.fract());
    let next = sorted[(i + 1).min(sorted.len() - 1)];
    sorted[i] + f * (next - sorted[i])
}

/// Picks `(x, y)` from a sample, or skips it.
pub type Pick<'a> = &'a dyn Fn(&TraceSample) -> Option<(f64, f64)>;

/// The median and interquartile range across `traces` of `pick`'s y against its x, each
/// trace first averaged within each of `BINS` equal bins of `range`.
pub fn spread(traces: &[&[TraceSample]], range: (f64, f64), pick: Pick<'_>) -> Spread {
    let width = (range.1 - range.0) / BINS as f64;
    let mut per_bin: Vec<Vec<f64>> = vec![Vec::new(); BINS];
    for samples in traces {
        let mut sum = [(0.0, 0usize); BINS];
        for (x, y) in samples.iter().filter_map(pick) {
            let k = ((x - range.0) / width).floor();
            if k >= 0.0 && (k as usize) < BINS && y.is_finite() {
                sum[k as usize].0 += y;
                sum[k as usize].1 += 1;
            }
        }
        for (bin, (total, n)) in per_bin.iter_mut().zip(sum) {
            if n > 0 {
                bin.push(total / n as f64);
            }
        }
    }
    let mut out = Spread {
        median: Vec::new(),
        iqr: Vec::new(),
    };
    for (k, mut values) in per_bin.into_iter().enumerate() {
        if values.is_empty() {
            continue;
        }
        values.sort_by(f64::total_cmp);
        let x = range.0 + (k as f64 + 0.5) * width;
        out.median.push((x, quantile(&values, 0.5)));
        out.iqr
            .push((x, quantile(&values, 0.25), quantile(&values, 0.75)));
    }
    out
}
