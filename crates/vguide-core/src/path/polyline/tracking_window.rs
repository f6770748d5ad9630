//! A polyline's tracking window: where it lies around the tracked `s`, bounded by
//! [`MAX_WINDOW_SEGMENTS`] segments either side, guesses for its end segments, and the
//! search it runs.

use super::{Curve, MAX_WINDOW_SEGMENTS, Point, Polyline, Projection, WindowSearch};

impl Polyline {
    /// Arclength of vertex `k` in unwrapped coordinates: on a closed polyline `k` may be
    /// negative or exceed the segment count; on an open one it is clamped.
    #[inline]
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
        let bounds = self.window_bounds(s, half_width_m, guess);
        (bounds.lo, bounds.hi, self.window_guesses(&bounds))
    }

    /// [`Curve::tracking_window`], with `s`'s segment searched from `guess`; also returns
    /// that segment, unwrapped, and which ends the segment bound set.
    #[inline(always)]
    pub(super) fn window_bounds(&self, s: f64, half_width_m: f64, guess: usize) -> WindowBounds {
        let m = self.segment_count() as isize;
        // A tracked `s` is wrapped into the first lap, where `floor(s / L)` is 0 (a
        // quotient below 1 never rounds up to it): no division.
        let in_first_lap = (0.0..self.length()).contains(&s);
        let lap = if self.closed && !in_first_lap {
            (s / self.length()).floor()
        } else {
            0.0
        };
        let k = self.segment_near(s - lap * self.length(), guess) as isize + lap as isize * m;
        let w = MAX_WINDOW_SEGMENTS as isize;
        let (lo_free, first_vertex) = (s - half_width_m, self.vertex_s(k - w));
        let (hi_free, last_vertex) = (s + half_width_m, self.vertex_s(k + w + 1));
        WindowBounds {
            lo: lo_free.max(first_vertex),
            hi: hi_free.min(last_vertex),
            k,
            lo_at_vertex: lo_free <= first_vertex,
            hi_at_vertex: hi_free >= last_vertex,
        }
    }

    /// Guesses for the segments at the ends of the window `bounds`: where the segment
    /// bound set an end, its segment exactly (as [`Polyline::segment_guess_between`]
    /// finds it, without looking up either vertex again).
    pub(super) fn window_guesses(&self, bounds: &WindowBounds) -> (usize, usize) {
        let w = MAX_WINDOW_SEGMENTS as isize;
        let k = bounds.k;
        let lo_guess = if bounds.lo_at_vertex {
            self.segment_index(k - w)
        } else {
            self.segment_guess_between(k - w, k, bounds.lo)
        };
        let hi_guess = if bounds.hi_at_vertex {
            self.segment_index(k + w + 1)
        } else {
            self.segment_guess_between(k, k + w + 1, bounds.hi)
        };
        (lo_guess, hi_guess)
    }

    /// The segment of the unwrapped index `k`: wrapped round a closed polyline, clamped
    /// into an open one's.
    fn segment_index(&self, k: isize) -> usize {
        let m = self.segment_count() as isize;
        if self.closed {
            wrap_index(k, m).1
        } else {
            k.clamp(0, m - 1) as usize
        }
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
        self.segment_index(index)
    }

    /// The nearest point in the window `bounds`: by slopes over its segments where the
    /// segment bound set them ([`WindowBounds::segments`]), otherwise as
    /// [`Polyline::nearest_in_range_near`] finds it from the window's guesses.
    pub(super) fn nearest_in_bounds(&self, x: &Point, bounds: &WindowBounds) -> Projection {
        let range = (bounds.lo, bounds.hi);
        match bounds.segments(self.segment_count()) {
            Some(segments) if self.search == WindowSearch::Slopes => {
                self.nearest_by_slopes_in(x, range, segments)
            }
            _ => self.nearest_in_range_near(x, range, self.window_guesses(bounds)),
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

/// A tracking window `[lo, hi]` around the unwrapped segment `k` holding its centre, and
/// whether each end is the vertex [`MAX_WINDOW_SEGMENTS`] segments from `k`'s (the
/// segment bound set it) rather than the half width from the centre.
pub(super) struct WindowBounds {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) k: isize,
    lo_at_vertex: bool,
    hi_at_vertex: bool,
}

impl WindowBounds {
    /// The window's segments `(first, count)` when the segment bound set both its ends
    /// within the polyline's first lap (`0 <= k − w` and `k + w + 1 < m`, with `w` =
    /// [`MAX_WINDOW_SEGMENTS`]): `lo` and `hi` are then exactly the arclengths of
    /// vertices `k − w` and `k + w + 1`, so the window is segments `k − w ..= k + w`, as a
    /// lookup of its ends would find. `None` otherwise.
    pub(super) fn segments(&self, segment_count: usize) -> Option<(usize, usize)> {
        let w = MAX_WINDOW_SEGMENTS as isize;
        let (first, end) = (self.k - w, self.k + w + 1);
        let inside = first >= 0 && end < segment_count as isize;
        (self.lo_at_vertex && self.hi_at_vertex && inside)
            .then_some((first as usize, MAX_WINDOW_SEGMENTS * 2 + 1))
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

    use super::super::slopes::WindowSegments;
    use super::super::{Curve, MAX_WINDOW_SEGMENTS, Point, Polyline};

    /// A wavy loop (or open stretch) of `n` vertices, unevenly spaced.
    fn wavy(n: usize, closed: bool) -> Polyline {
        let vertices = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                let th =
                    std::f64::consts::TAU * (t + 0.03 * (5.0 * std::f64::consts::TAU * t).sin());
                Point::new(0.05 * th.cos(), 0.05 * th.sin(), 0.01 * (3.0 * th).cos())
            })
            .collect();
        Polyline::new(vertices, closed).unwrap()
    }

    /// The segments of the window `bounds` as a lookup of its ends finds them.
    fn looked_up(poly: &Polyline, bounds: &super::WindowBounds) -> Option<WindowSegments> {
        poly.window_segments(
            poly.clip_range(bounds.lo, bounds.hi),
            poly.window_guesses(bounds),
        )
    }

    /// The dense loop's windows are bounded by segments, except those reaching across the
    /// seam; a coarse loop's by the half width.
    #[test]
    fn windows_are_segment_bounded_on_dense_guides_away_from_the_seam() {
        let (dense, coarse) = (wavy(20_000, true), wavy(50, true));
        let step = dense.length() / 20_000.0;
        for (s, bounded) in [
            (0.1, true),
            (0.5 * step, false),
            (dense.length() - step, false),
        ] {
            let bounds = dense.window_bounds(s, 0.02, 0);
            assert_eq!(bounds.segments(20_000).is_some(), bounded, "s = {s}");
        }
        let bounds = coarse.window_bounds(0.1, 0.02, 0);
        assert_eq!(bounds.segments(50), None);
        // Windows centred at and between the vertices within 80 segments of either end, on
        // an open and a closed guide: where their segments are known, they are those a
        // lookup finds.
        for closed in [false, true] {
            let poly = wavy(2_000, closed);
            let m = poly.segment_count();
            let near_ends = (0..80).chain(m - 80..m).map(|k| k as isize);
            let mid = |k: isize| 0.5 * (poly.vertex_s(k) + poly.vertex_s(k + 1));
            let (mut known, mut unknown) = (0, 0);
            for s in near_ends.flat_map(|k| [poly.vertex_s(k), mid(k)]) {
                let bounds = poly.window_bounds(s, 0.02, 0);
                if let Some(segments) = bounds.segments(m) {
                    let window = WindowSegments::in_first_lap(segments);
                    assert_eq!(Some(window), looked_up(&poly, &bounds), "s = {s}");
                    known += 1;
                } else {
                    unknown += 1;
                }
            }
            assert!(known > 20 && unknown > 20, "{known} known, {unknown} not");
        }
    }

    proptest! {
        /// Where the segment bound sets a window's end, its guess is that vertex's segment
        /// (wrapped round a closed polyline, clamped into an open one, as worked here);
        /// elsewhere it is the guess interpolated by arclength. And where it sets both ends
        /// within the first lap, the window's known segments are those a lookup of its
        /// ends finds.
        #[test]
        fn window_guesses_and_known_segments_are_the_lookups(
            closed in any::<bool>(),
            n in 5usize..3000,
            at in 0.0f64..1.0,
            half_width in 1e-5f64..0.05,
            guess in 0usize..3000,
        ) {
            let poly = wavy(n, closed);
            let s = at * poly.length();
            let bounds = poly.window_bounds(s, half_width, guess);
            let (k, w) = (bounds.k, MAX_WINDOW_SEGMENTS as isize);
            let m = poly.segment_count() as isize;
            let segment = |v: isize| {
                if closed { v.rem_euclid(m) as usize } else { v.clamp(0, m - 1) as usize }
            };
            let lo_expected = if s - half_width <= poly.vertex_s(k - w) {
                segment(k - w)
            } else {
                poly.segment_guess_between(k - w, k, bounds.lo)
            };
            let hi_expected = if s + half_width >= poly.vertex_s(k + w + 1) {
                segment(k + w + 1)
            } else {
                poly.segment_guess_between(k, k + w + 1, bounds.hi)
            };
            prop_assert_eq!(poly.window_guesses(&bounds), (lo_expected, hi_expected));
            if let Some(segments) = bounds.segments(poly.segment_count()) {
                let known = WindowSegments::in_first_lap(segments);
                prop_assert_eq!(Some(known), looked_up(&poly, &bounds));
            }
        }

        #[test]
        fn wrap_index_is_div_and_rem_euclid(k in -10_000isize..10_000, m in 1isize..3000) {
            let (laps, index) = super::wrap_index(k, m);
            prop_assert_eq!((laps, index as isize), (k.div_euclid(m), k.rem_euclid(m)));
        }
    }
}
