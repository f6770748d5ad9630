//! A polyline's windowed nearest point by slopes (`super::super::slopes`): the segments at
//! the window's start along which the distance surely falls, and those at its end along
//! which it surely rises, are passed over; only the stretch between them, and one segment
//! either side, is projected onto.
//!
//! Why the answer is the scan's: before the stretch the distance falls all the way to the
//! stretch's first vertex, and after it rises all the way from its last, so no passed-over
//! segment comes nearer than those vertices. The search checks that both lie farther than
//! its answer by more than rounding (by a segment's length squared when the slopes hold);
//! when they do not, or the window laps a closed path, it answers by blocks instead.

use std::sync::atomic::Ordering;

use super::super::blocks::BLOCK_SEGMENTS;
use super::memo::WindowMemo;
use super::tracking_window::WindowBounds;
use super::window::Best;
use super::{Curve, Point, Polyline, Projection};

/// How much farther than the answer the vertices bounding the projected stretch must be,
/// relative to `d² + extent²`: far above the rounding of either squared distance.
pub(super) const TIE_MARGIN: f64 = 4e-15;

/// What the search by slopes found: the nearest point, how many window positions the
/// distance falls along at the start and the first it rises from to the end, and the
/// segments it projected onto and tested one by one.
struct SlopeAnswer {
    best: Best,
    falling: usize,
    rising: usize,
    projected: usize,
    tested: usize,
}

impl SlopeAnswer {
    /// The answer as the window's projection.
    fn projection(&self, polyline: &Polyline, range: (f64, f64)) -> Projection {
        let best = &self.best;
        polyline.projection_in_range(best.s, best.point, best.d2, range, best.segment)
    }
}

/// A window's segments in order: position `q` is segment `first + q`, wrapped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct WindowSegments {
    first: usize,
    count: usize,
    /// Unwrapped arclength of the lap the window starts in, m.
    lap_offset: f64,
}

impl WindowSegments {
    /// Segments `first .. first + count` of the first lap.
    pub(super) fn in_first_lap((first, count): (usize, usize)) -> Self {
        Self {
            first,
            count,
            lap_offset: 0.0,
        }
    }
}

impl Polyline {
    /// The nearest point with `s` in `[s_lo, s_hi]`, by slopes: the same point as
    /// [`Polyline::nearest_in_range_by_scan`] (ties go to the earliest in the range), from
    /// a handful of projections and a test per block of the rest.
    pub fn nearest_in_range_by_slopes(&self, x: &Point, s_lo: f64, s_hi: f64) -> Projection {
        let guess = self.segment_hint.load(Ordering::Relaxed);
        self.nearest_by_slopes_near(x, (s_lo, s_hi), (guess, guess))
    }

    /// How [`Polyline::nearest_in_range_by_slopes`] goes at `x` over `[s_lo, s_hi]`:
    /// `Some((projections, tested))` when the slopes decide it, with the segments
    /// projected onto and those in blocks whose one test failed (tested one by one);
    /// `None` when it answers by blocks. For tests and benchmarks.
    #[doc(hidden)]
    pub fn slopes_projections(&self, x: &Point, s_lo: f64, s_hi: f64) -> Option<(usize, usize)> {
        let range = self.clip_range(s_lo, s_hi);
        let window = self.window_segments(range, (0, 0))?;
        let answer = self.nearest_by_slope_tests(x, (range.0, range.1), &window)?;
        Some((answer.projected, answer.tested))
    }

    /// [`Polyline::nearest_in_range_by_slopes`], the segments at the range's start and end
    /// searched from `guesses`.
    pub(super) fn nearest_by_slopes_near(
        &self,
        x: &Point,
        (s_lo, s_hi): (f64, f64),
        guesses: (usize, usize),
    ) -> Projection {
        let range = self.clip_range(s_lo, s_hi);
        self.window_segments(range, guesses)
            .and_then(|window| self.nearest_between_slopes(x, (range.0, range.1), window))
            .unwrap_or_else(|| self.nearest_by_blocks_near(x, (s_lo, s_hi), guesses.0))
    }

    /// [`Polyline::nearest_by_slopes_near`] over `[lo, hi]` (within the first lap) when
    /// its segments are known to be `segments`, `(first, count)`.
    pub(super) fn nearest_by_slopes_in(
        &self,
        x: &Point,
        (lo, hi): (f64, f64),
        segments: (usize, usize),
    ) -> Projection {
        self.nearest_between_slopes(x, (lo, hi), WindowSegments::in_first_lap(segments))
            .unwrap_or_else(|| self.nearest_by_blocks_near(x, (lo, hi), segments.0))
    }

    /// The segments of `[lo, hi]` (those starting below `hi`, the first always, as the scan
    /// visits them), the first and last searched from `guesses`; `None` when they would
    /// lap a closed path.
    #[inline(always)]
    pub(super) fn window_segments(
        &self,
        (lo, hi, lap_offset): (f64, f64, f64),
        (lo_guess, hi_guess): (usize, usize),
    ) -> Option<WindowSegments> {
        if self.closed && hi - lo >= self.length() {
            return None;
        }
        let m = self.segment_count();
        let first = self.segment_near(lo - lap_offset, lo_guess);
        let mut hi_in_lap = hi - lap_offset;
        let next_lap = self.closed && hi_in_lap >= self.length();
        if next_lap {
            hi_in_lap -= self.length();
        }
        let last = self.segment_near(hi_in_lap, hi_guess);
        let mut position = match (next_lap, last >= first) {
            (false, true) => last - first,
            (true, false) => last + m - first,
            _ => return None,
        };
        let window = WindowSegments {
            first,
            count: 0,
            lap_offset,
        };
        if position > 0 && self.segment_start(&window, position) >= hi {
            position -= 1;
        }
        Some(WindowSegments {
            count: position + 1,
            ..window
        })
    }

    /// Segment and unwrapped start of window position `q`.
    #[inline(always)]
    fn window_segment(&self, window: &WindowSegments, q: usize) -> (usize, f64) {
        let i = window.first + q;
        let m = self.segment_count();
        if i >= m {
            (
                i - m,
                self.cumulative_s[i - m] + window.lap_offset + self.length(),
            )
        } else {
            (i, self.cumulative_s[i] + window.lap_offset)
        }
    }

    /// Unwrapped start of window position `q`, m.
    fn segment_start(&self, window: &WindowSegments, q: usize) -> f64 {
        self.window_segment(window, q).1
    }

    /// [`Polyline::nearest_by_slopes_near`] over the window `bounds` of an open polyline,
    /// answered from `memo` where it still holds, and otherwise searched afresh with
    /// `memo` replaced by what the search proves (or forgotten, when the slopes do not
    /// decide).
    pub(super) fn nearest_by_slopes_remembering(
        &self,
        x: &Point,
        bounds: &WindowBounds,
        memo: &mut WindowMemo,
    ) -> Projection {
        debug_assert!(!self.closed);
        let range = self.clip_range(bounds.lo, bounds.hi);
        let (lo, hi, _) = range;
        // The window's segments where the segment bound set them; otherwise looked up from
        // the last window's ends, a segment or two from this one's (unless the memo is
        // another polyline's).
        let window = match bounds.segments(self.segment_count()) {
            Some(segments) => Some(WindowSegments::in_first_lap(segments)),
            None => {
                let guesses = memo
                    .window_of(self)
                    .unwrap_or_else(|| self.window_guesses(bounds));
                self.window_segments(range, guesses)
            }
        };
        let decided = window.and_then(|window| {
            let segments = (window.first, window.count);
            if let Some(p) = self.nearest_from_memo(x, (lo, hi), segments, memo) {
                return Some(p);
            }
            let answer = self.nearest_by_slope_tests(x, (lo, hi), &window)?;
            *memo = self.memo_from_slopes(x, segments, (answer.falling, answer.rising));
            Some(answer.projection(self, (lo, hi)))
        });
        decided.unwrap_or_else(|| {
            memo.forget();
            let guess = window.map_or_else(|| self.window_guesses(bounds).0, |w| w.first);
            self.nearest_by_blocks_near(x, (bounds.lo, bounds.hi), guess)
        })
    }

    /// Projects onto the stretch between the falling segments at the window's start and
    /// the rising ones at its end (one more either side); `None` when a vertex bounding
    /// the stretch is not clearly farther than the answer.
    fn nearest_between_slopes(
        &self,
        x: &Point,
        (lo, hi): (f64, f64),
        window: WindowSegments,
    ) -> Option<Projection> {
        let answer = self.nearest_by_slope_tests(x, (lo, hi), &window)?;
        Some(answer.projection(self, (lo, hi)))
    }

    /// [`Polyline::nearest_between_slopes`]'s nearest point, with what decided it.
    fn nearest_by_slope_tests(
        &self,
        x: &Point,
        (lo, hi): (f64, f64),
        window: &WindowSegments,
    ) -> Option<SlopeAnswer> {
        let mut tested = 0;
        let margin = self.slopes.margin(x);
        let falling = self.falling_prefix(x, window, margin, &mut tested);
        let rising = self.rising_suffix(x, window, (falling, margin), &mut tested);
        // The stretch neither walk passed over; where a vertex bounding it is not clearly
        // farther than its nearest point (the nearest point is at that vertex, or about as
        // near), one more segment either side, which the scan would answer on in a tie.
        let stretch = (falling, rising);
        let widened = (falling.saturating_sub(1), (rising + 1).min(window.count));
        let (best, projected) = match self.nearest_on_stretch(x, (lo, hi), window, stretch) {
            Some(best) => (best, rising - falling),
            None => (
                self.nearest_on_stretch(x, (lo, hi), window, widened)?,
                (rising - falling) + (widened.1 - widened.0),
            ),
        };
        Some(SlopeAnswer {
            best,
            falling,
            rising,
            projected,
            tested,
        })
    }

    /// The nearest point of window positions `[first, end)`, when the vertices bounding
    /// them (where the window goes on beyond them) are farther than it by more than
    /// rounding: then every segment the walks passed over, along which the distance falls
    /// to the first or rises from the last, is farther too.
    #[inline]
    fn nearest_on_stretch(
        &self,
        x: &Point,
        (lo, hi): (f64, f64),
        window: &WindowSegments,
        (first, end): (usize, usize),
    ) -> Option<Best> {
        let mut best = Best {
            d2: f64::INFINITY,
            order: first,
            s: lo,
            point: Point::origin(),
            segment: window.first,
        };
        for q in first..end {
            let (i, s0) = self.window_segment(window, q);
            let (s, point) = self.project_on_segment(x, i, s0, lo, hi);
            let d2 = (x - point).norm_squared();
            if d2 < best.d2 {
                best = Best {
                    d2,
                    order: q,
                    s,
                    point,
                    segment: i,
                };
            }
        }
        let clear = best.d2 + TIE_MARGIN * (best.d2 + self.slopes.extent_squared());
        let farther = |q: usize| {
            let (i, _) = self.window_segment(window, q);
            (x - self.vertices[i]).norm_squared() > clear
        };
        if (first > 0 && !farther(first)) || (end < window.count && !farther(end)) {
            return None;
        }
        Some(best)
    }

    /// The window's positions as at most two runs of plain segment indices `[start,
    /// end)`: from its first segment to its end (or to the last segment of a closed
    /// polyline), and on from segment 0 where it wraps the seam (empty otherwise).
    #[inline(always)]
    fn runs(&self, window: &WindowSegments) -> [(usize, usize); 2] {
        let m = self.segment_count();
        let end = window.first + window.count;
        if end <= m {
            [(window.first, end), (0, 0)]
        } else {
            [(window.first, m), (0, end - m)]
        }
    }

    /// How many segments at the window's start the distance from `x` surely falls along
    /// (by `margin`, [`SlopeBlocks::margin`](super::super::slopes::SlopeBlocks::margin));
    /// adds to `tested` the segments of blocks it tested one by one.
    fn falling_prefix(
        &self,
        x: &Point,
        window: &WindowSegments,
        margin: f64,
        tested: &mut usize,
    ) -> usize {
        let mut q = 0;
        for (start, end) in self.runs(window) {
            if let Some(k) = self.first_not_falling(x, (start, end), margin, tested) {
                return q + (k - start);
            }
            q += end - start;
        }
        window.count
    }

    /// The first segment of `[start, end)` along which the distance from `x` does not
    /// surely fall, a block's test at a time.
    #[inline(always)]
    fn first_not_falling(
        &self,
        x: &Point,
        (start, end): (usize, usize),
        margin: f64,
        tested: &mut usize,
    ) -> Option<usize> {
        if start >= end {
            return None;
        }
        let (mut block, last) = (start / BLOCK_SEGMENTS, (end - 1) / BLOCK_SEGMENTS);
        let mut reach = self.slopes.reach(block, x, margin);
        loop {
            let b = self.slopes.first_not_falling(block..last + 1, &reach)?;
            let segments = (b * BLOCK_SEGMENTS).max(start)..((b + 1) * BLOCK_SEGMENTS).min(end);
            *tested += segments.len();
            if let Some(k) = self.first_not_falling_segment(x, segments, margin) {
                return Some(k);
            }
            if b == last {
                return None;
            }
            self.slopes.step_forward(&mut reach, b);
            block = b + 1;
        }
    }

    /// The first window position from which the distance from `x` surely rises (by
    /// `margin`) along every segment to the window's end, no lower than `floor`; adds to
    /// `tested` the segments of blocks it tested one by one.
    fn rising_suffix(
        &self,
        x: &Point,
        window: &WindowSegments,
        (floor, margin): (usize, f64),
        tested: &mut usize,
    ) -> usize {
        let [first_run, wrapped] = self.runs(window);
        let wrapped_from = first_run.1 - first_run.0;
        // The wrapped run's positions follow the first run's.
        for (offset, (start, end)) in [(wrapped_from, wrapped), (0, first_run)] {
            let lowest = start + floor.saturating_sub(offset);
            if lowest < end {
                if let Some(k) = self.last_not_rising(x, (lowest, end), margin, tested) {
                    return offset + (k - start) + 1;
                }
            }
            if floor >= offset {
                break;
            }
        }
        floor
    }

    /// The last segment of `[start, end)` (not empty) along which the distance from `x`
    /// does not surely rise, a block's test at a time from the end.
    #[inline(always)]
    fn last_not_rising(
        &self,
        x: &Point,
        (start, end): (usize, usize),
        margin: f64,
        tested: &mut usize,
    ) -> Option<usize> {
        let mut block = (end - 1) / BLOCK_SEGMENTS;
        let mut reach = self.slopes.reach(block, x, margin);
        let mut i = end;
        loop {
            let block_start = (block * BLOCK_SEGMENTS).max(start);
            if !self.slopes.block_rises(block, &reach) {
                *tested += i - block_start;
                let vertices = &self.vertices[block_start..i];
                let directions = &self.segment_direction[block_start..i];
                let last = vertices
                    .iter()
                    .zip(directions)
                    .rposition(|(v, u)| (x - v).dot(u) >= -margin);
                if let Some(j) = last {
                    return Some(block_start + j);
                }
            }
            if block_start == start {
                return None;
            }
            i = block_start;
            self.slopes.step_back(&mut reach, block);
            block -= 1;
        }
    }

    /// The first of `segments` along which the distance from `x` does not fall by more
    /// than `margin`, tested one by one (over slices of the tables: no bounds check a
    /// segment).
    #[inline(always)]
    fn first_not_falling_segment(
        &self,
        x: &Point,
        segments: std::ops::Range<usize>,
        margin: f64,
    ) -> Option<usize> {
        let start = segments.start;
        let vertices = &self.vertices[segments.clone()];
        let directions = &self.segment_direction[segments.clone()];
        let arclength = &self.cumulative_s[start..segments.end + 1];
        let lengths = arclength.windows(2).map(|s| s[1] - s[0]);
        vertices
            .iter()
            .zip(directions)
            .zip(lengths)
            .position(|((v, u), h)| (x - v).dot(u) - h <= margin)
            .map(|k| start + k)
    }
}
