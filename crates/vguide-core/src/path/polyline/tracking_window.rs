//! A polyline's tracking window: where it lies around the tracked `s`, bounded by
//! [`MAX_WINDOW_SEGMENTS`] segments either side, guesses for its end segments, and the
//! search it runs.

use super::{Curve, MAX_WINDOW_SEGMENTS, Point, Polyline, Projection, WindowSearch};

impl Polyline {
    /// Arclength of vertex `k` in unwrapped coordinates: on a closed polyline `k` may be
    /// negative or exceed the segment count; on an open one it is clamped.
    fn vertex_s(&self, k: isize) -> f64 {
        let m = self.segment_count() as isize;
        if self.closed {
            let (laps, index) = wrap_index(k, m);
            self.cumulative_s[index] + laps as f64 * self.length()
        } else {
            self.cumulative_s[k.clamp(0, m) as usize]
        }
    }

    /// [`Curve::tracking_window`], with `s`'s segment searched from `guess`; also returns
    /// guesses for the segments at the window's start and end (exact when the segment
    /// bound [`MAX_WINDOW_SEGMENTS`] sets them, interpolated by arclength otherwise).
    pub(super) fn window_near(
        &self,
        s: f64,
        half_width_m: f64,
        guess: usize,
    ) -> (f64, f64, (usize, usize)) {
        let (lo, hi, k) = self.window_bounds(s, half_width_m, guess);
        (lo, hi, self.window_guesses(k, (lo, hi)))
    }

    /// [`Curve::tracking_window`], with `s`'s segment searched from `guess`; also returns
    /// that segment, unwrapped.
    pub(super) fn window_bounds(
        &self,
        s: f64,
        half_width_m: f64,
        guess: usize,
    ) -> (f64, f64, isize) {
        let m = self.segment_count() as isize;
        let lap = if self.closed {
            (s / self.length()).floor()
        } else {
            0.0
        };
        let k = self.segment_near(s - lap * self.length(), guess) as isize + lap as isize * m;
        let w = MAX_WINDOW_SEGMENTS as isize;
        let lo = (s - half_width_m).max(self.vertex_s(k - w));
        let hi = (s + half_width_m).min(self.vertex_s(k + w + 1));
        (lo, hi, k)
    }

    /// Guesses for the segments at the ends of the window `[lo, hi]` around the unwrapped
    /// segment `k`.
    pub(super) fn window_guesses(&self, k: isize, (lo, hi): (f64, f64)) -> (usize, usize) {
        let w = MAX_WINDOW_SEGMENTS as isize;
        (
            self.segment_guess_between(k - w, k, lo),
            self.segment_guess_between(k, k + w + 1, hi),
        )
    }

    /// A guess for the segment holding `s` between the unwrapped vertices `a <= b`:
    /// interpolated by arclength, so exact for even sampling and at either end.
    fn segment_guess_between(&self, a: isize, b: isize, s: f64) -> usize {
        let m = self.segment_count() as isize;
        let (a, b) = if self.closed {
            (a, b)
        } else {
            (a.clamp(0, m), b.clamp(0, m))
        };
        let (base, top) = (self.vertex_s(a), self.vertex_s(b));
        // At either end (where the segment bound set the window), no division.
        let index = if s <= base || b <= a {
            a
        } else if s >= top {
            b
        } else {
            let fraction = ((s - base) / (top - base)).clamp(0.0, 1.0);
            a + (fraction * (b - a) as f64) as isize
        };
        if self.closed {
            wrap_index(index, m).1
        } else {
            index.clamp(0, m - 1) as usize
        }
    }

    /// [`Curve::nearest_in_range`] with the segments at the range's start and end searched
    /// from `guesses` (the answer is the same for any guesses).
    pub(super) fn nearest_in_range_near(
        &self,
        x: &Point,
        range: (f64, f64),
        (lo_guess, hi_guess): (usize, usize),
    ) -> Projection {
        match self.search {
            WindowSearch::Slopes => self.nearest_by_slopes_near(x, range, (lo_guess, hi_guess)),
            WindowSearch::Blocks => self.nearest_by_blocks_near(x, range, lo_guess),
            WindowSearch::Scan => self.nearest_by_scan_near(x, range, lo_guess),
        }
    }
}

/// `(k.div_euclid(m), k.rem_euclid(m))` for a segment index `k` unwrapped around a closed
/// polyline of `m` segments, without an integer division when `k` is within a lap of the
/// range (as a tracking window's indices are).
fn wrap_index(k: isize, m: isize) -> (isize, usize) {
    if (0..m).contains(&k) {
        (0, k as usize)
    } else if (m..2 * m).contains(&k) {
        (1, (k - m) as usize)
    } else if (-m..0).contains(&k) {
        (-1, (k + m) as usize)
    } else {
        (k.div_euclid(m), k.rem_euclid(m) as usize)
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn wrap_index_is_div_and_rem_euclid(k in -10_000isize..10_000, m in 1isize..3000) {
            let (laps, index) = super::wrap_index(k, m);
            prop_assert_eq!((laps, index as isize), (k.div_euclid(m), k.rem_euclid(m)));
        }
    }
}
