//! Allocation-free timing statistics for the servo loop: a fixed histogram with 1 µs bins.

/// Bins of 1 µs up to 100 ms; longer values land in the last bin (and `max` keeps them).
const BINS: usize = 100_000;

/// A histogram of durations in nanoseconds, allocated once before the loop starts.
#[derive(Debug, Clone)]
pub struct Histogram {
    bins: Box<[u32]>,
    count: u64,
    max_ns: u64,
    sum_ns: u128,
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

/// Summary of a histogram, µs.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Percentiles {
    /// Samples.
    pub count: u64,
    /// Mean, µs.
    pub mean_us: f64,
    /// Median, µs.
    pub p50_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
    /// 99.9th percentile, µs.
    pub p999_us: f64,
    /// Maximum, µs.
    pub max_us: f64,
}

impl Histogram {
    /// An empty histogram.
    pub fn new() -> Self {
        Self {
            bins: vec![0u32; BINS].into_boxed_slice(),
            count: 0,
            max_ns: 0,
            sum_ns: 0,
        }
    }

    /// Adds one duration.
    pub fn record(&mut self, ns: u64) {
        let bin = ((ns / 1000) as usize).min(BINS - 1);
        self.bins[bin] = self.bins[bin].saturating_add(1);
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
        self.sum_ns += u128::from(ns);
    }

    /// The value below which a fraction `q` of the samples lie (bin centre), µs.
    pub fn quantile_us(&self, q: f64) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        let target = ((q * self.count as f64).ceil() as u64).clamp(1, self.count);
        let mut seen = 0u64;
        for (i, &c) in self.bins.iter().enumerate() {
            seen += u64::from(c);
            if seen >= target {
                return if i == BINS - 1 {
                    self.max_ns as f64 / 1e3
                } else {
                    i as f64 + 0.5
                };
            }
        }
        self.max_ns as f64 / 1e3
    }

    /// The summary.
    pub fn percentiles(&self) -> Percentiles {
        Percentiles {
            count: self.count,
            mean_us: if self.count == 0 {
                0.0
            } else {
                self.sum_ns as f64 / self.count as f64 / 1e3
            },
            p50_us: self.quantile_us(0.5),
            p99_us: self.quantile_us(0.99),
            p999_us: self.quantile_us(0.999),
            max_us: self.max_ns as f64 / 1e3,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_a_uniform_spread() {
        let mut h = Histogram::new();
        for us in 1..=1000u64 {
            h.record(us * 1000 + 10);
        }
        let p = h.percentiles();
        assert_eq!(p.count, 1000);
        assert!((p.p50_us - 500.5).abs() < 1.0, "{p:?}");
        assert!((p.p99_us - 990.5).abs() < 1.0);
        assert!((p.max_us - 1000.01).abs() < 1e-6);
        assert!((p.mean_us - 500.51).abs() < 1e-6);
    }
}
