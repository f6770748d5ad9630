//! Local polynomial regression: the Savitzky–Golay filter generalised to uneven sampling.
//!
//! Each output sample is the value at `t_i` of the least-squares polynomial of degree
//! `order` through the `2·half + 1` samples around it (the window is shifted inward at the
//! ends, as Savitzky–Golay's end treatment does). On uniform samples this is exactly the
//! Savitzky–Golay smoother; on jittered timestamps it uses the real times.
//!
//! Windows wider than [`MAX_FIT_POINTS`] samples (high-rate recordings) are fitted through
//! an even subset of their samples, including the centre: the window's duration, and so the
//! filter's cutoff, stays the same while the cost per sample stays bounded.

use nalgebra::{Matrix4, SMatrix};

/// Highest polynomial degree supported.
pub const MAX_ORDER: usize = 3;

/// Most samples one local fit uses.
pub const MAX_FIT_POINTS: usize = 65;

/// Window bounds `[lo, hi]` of `2·half + 1` samples around `i`, shifted inside `0..n`.
fn window(i: usize, half: usize, n: usize) -> (usize, usize) {
    let width = (2 * half + 1).min(n);
    let lo = i.saturating_sub(half).min(n - width);
    (lo, lo + width - 1)
}

/// Smooths `D` columns of values sampled at times `t` (all the same length).
pub fn smooth<const D: usize>(
    t: &[f64],
    values: &[[f64; D]],
    half: usize,
    order: usize,
) -> Vec<[f64; D]> {
    assert_eq!(t.len(), values.len(), "one value per time");
    let order = order.min(MAX_ORDER);
    let n = t.len();
    if n == 0 {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (lo, hi) = window(i, half, n);
        // Conditioning: times relative to t_i, scaled by the window's span.
        let scale = ((t[hi] - t[lo]) / 2.0).max(f64::EPSILON);
        let mut normal = Matrix4::<f64>::zeros();
        let mut rhs = SMatrix::<f64, 4, D>::zeros();
        // Stride through wide windows, anchored on i so the centre sample is always used.
        let stride = (hi - lo).div_ceil(MAX_FIT_POINTS - 1).max(1);
        let first = lo + (i - lo) % stride;
        for j in (first..=hi).step_by(stride) {
            let tau = (t[j] - t[i]) / scale;
            let mut powers = [1.0; 4];
            for k in 1..=order {
                powers[k] = powers[k - 1] * tau;
            }
            for a in 0..=order {
                for b in 0..=order {
                    normal[(a, b)] += powers[a] * powers[b];
                }
                for d in 0..D {
                    rhs[(a, d)] += powers[a] * values[j][d];
                }
            }
        }
        // Unused degrees become identity rows, so the 4×4 solve leaves them zero.
        for a in order + 1..4 {
            normal[(a, a)] = 1.0;
        }
        let row = match normal.lu().solve(&rhs) {
            Some(coeffs) => std::array::from_fn(|d| coeffs[(0, d)]),
            None => values[i],
        };
        out.push(row);
    }
    out
}

/// The half-width in samples of a window of `window_s` seconds at the median period of `t`.
pub fn half_window_for(t: &[f64], window_s: f64) -> usize {
    if t.len() < 2 {
        return 0;
    }
    let mut periods: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let mid = periods.len() / 2;
    let median = *periods.select_nth_unstable_by(mid, f64::total_cmp).1;
    ((window_s / median / 2.0).round() as usize).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_polynomials_of_its_order_exactly_even_on_uneven_times() {
        let t: Vec<f64> = (0..50)
            .map(|i| i as f64 * 0.01 + 0.003 * ((i * 7 % 5) as f64))
            .collect();
        let cubic: Vec<[f64; 1]> = t
            .iter()
            .map(|&x| [1.0 - 2.0 * x + 3.0 * x * x - 0.5 * x * x * x])
            .collect();
        let out = smooth(&t, &cubic, 4, 3);
        for (a, b) in out.iter().zip(&cubic) {
            assert!((a[0] - b[0]).abs() < 1e-10);
        }
    }

    #[test]
    fn matches_savitzky_golay_coefficients_on_uniform_samples() {
        // Classic SG quadratic, window 5: (−3, 12, 17, 12, −3) / 35 at the centre.
        let t: Vec<f64> = (0..5).map(|i| i as f64).collect();
        let impulse: Vec<[f64; 1]> = (0..5).map(|i| [if i == 0 { 1.0 } else { 0.0 }]).collect();
        let out = smooth(&t, &impulse, 2, 2);
        assert!((out[2][0] - (-3.0 / 35.0)).abs() < 1e-12, "{}", out[2][0]);
    }

    /// RMS gain of the 0.2 s quadratic window for a sinusoid of `f` Hz sampled at
    /// `rate` Hz for 20 s (the first and last 10% left out: end effects).
    fn gain(f: f64, rate: f64) -> f64 {
        let n = (20.0 * rate) as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
        let x: Vec<[f64; 1]> = t
            .iter()
            .map(|&x| [(std::f64::consts::TAU * f * x).sin()])
            .collect();
        let out = smooth(&t, &x, half_window_for(&t, 0.2), 2);
        let inner = n / 10..n - n / 10;
        let rms = |v: &[[f64; 1]]| {
            (v[inner.clone()].iter().map(|v| v[0] * v[0]).sum::<f64>() / inner.len() as f64).sqrt()
        };
        rms(&out) / rms(&x)
    }

    #[test]
    fn wide_windows_are_subsampled_but_keep_their_cutoff() {
        // At 10 kHz a 0.2 s window holds 2001 samples; the fit strides through 65 of them.
        let (pass, stop) = (gain(1.0, 10_000.0), gain(10.0, 10_000.0));
        assert!(pass > 0.98 && stop < 0.3, "{pass} {stop}");
        let t: Vec<f64> = (0..20_000).map(|i| i as f64 * 1e-4).collect();
        let cubic: Vec<[f64; 1]> = t.iter().map(|&x| [x * x * x - x]).collect();
        let out = smooth(&t, &cubic, 1000, 3);
        assert!(
            out.iter()
                .zip(&cubic)
                .all(|(a, b)| (a[0] - b[0]).abs() < 1e-9)
        );
    }

    #[test]
    fn passes_motion_and_attenuates_tremor() {
        assert!(
            gain(1.0, 100.0) > 0.98,
            "1 Hz motion gain {}",
            gain(1.0, 100.0)
        );
        for f in [8.0, 10.0, 12.0] {
            assert!(
                gain(f, 100.0) < 0.3,
                "{f} Hz tremor gain {}",
                gain(f, 100.0)
            );
        }
    }
}
