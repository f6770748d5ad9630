//! A polyline's windowed nearest-point search: the scan of every segment in the window
//! (the reference), and the search by blocks bounded by capsules that finds the same
//! segment with a fraction of the projections (`super::super::blocks`).

use std::sync::atomic::Ordering;

use arrayvec::ArrayVec;

use super::super::blocks::{BLOCK_SEGMENTS, MAX_RUNS, Run, may_hold};
use super::{Curve, Locator, Point, Polyline, Projection, Vector};

/// The runs of one windowed search, on the stack and never initialised beyond those used.
type Runs = ArrayVec<Run, MAX_RUNS>;

/// Nearest point to `x` on the segment from `a` along unit `u`, of length `len` and
/// unwrapped start `s0`, restricted to `[lo, hi]`: its arclength and the point.
#[inline(always)]
pub(super) fn project_on(
    x: &Point,
    (a, u): (&Point, &Vector),
    (s0, len): (f64, f64),
    (lo, hi): (f64, f64),
) -> (f64, Point) {
    let along = (x - a).dot(u);
    // A segment inside the range is clamped to its own ends, the bounds the general clamp
    // below computes there (`0` and `len`, bit for bit), without the range's.
    let t = if lo <= s0 && hi - s0 >= len {
        along.clamp(0.0, len)
    } else {
        let t_min = (lo - s0).max(0.0);
        let t_max = (hi - s0).min(len);
        along.clamp(t_min, t_max.max(t_min))
    };
    (s0 + t, a + u * t)
}

/// The nearest point found so far in a windowed search.
pub(super) struct Best {
    /// Squared distance, m².
    pub(super) d2: f64,
    /// Position of its segment in the range's order.
    pub(super) order: usize,
    /// Its arclength (unwrapped), m.
    pub(super) s: f64,
    /// The point.
    pub(super) point: Point,
    /// Its segment.
    pub(super) segment: usize,
}

impl Polyline {
    /// Nearest point on segment `i` (unwrapped start `s0`), restricted to `[lo, hi]`.
    /// Inlined into both searches: it is their inner loop.
    #[inline(always)]
    pub(super) fn project_on_segment(
        &self,
        x: &Point,
        i: usize,
        s0: f64,
        lo: f64,
        hi: f64,
    ) -> (f64, Point) {
        let len = self.cumulative_s[i + 1] - self.cumulative_s[i];
        let segment = (&self.vertices[i], &self.segment_direction[i]);
        project_on(x, segment, (s0, len), (lo, hi))
    }
    /// The nearest point with `s` in `[s_lo, s_hi]` by projecting onto every segment of the
    /// range in turn: the reference the block search is tested and benchmarked against
    /// (and its fallback for ranges of more than a few hundred segments).
    pub fn nearest_in_range_by_scan(&self, x: &Point, s_lo: f64, s_hi: f64) -> Projection {
        let guess = self.segment_hint.load(Ordering::Relaxed);
        self.nearest_by_scan_near(x, (s_lo, s_hi), guess)
    }

    /// [`Polyline::nearest_in_range_by_scan`], the range's first segment searched from
    /// `guess`.
    pub(super) fn nearest_by_scan_near(
        &self,
        x: &Point,
        (s_lo, s_hi): (f64, f64),
        guess: usize,
    ) -> Projection {
        let (lo, hi, lap_offset) = self.clip_range(s_lo, s_hi);
        let m = self.segment_count();
        // Walk the segments from the one holding `lo`, keeping the unwrapped start `s0`.
        let mut i = self.segment_near(lo - lap_offset, guess);
        let mut s0 = self.cumulative_s[i] + lap_offset;
        let mut best = (f64::INFINITY, lo, Point::origin(), i);
        loop {
            let (s, p) = self.project_on_segment(x, i, s0, lo, hi);
            let d2 = (x - p).norm_squared();
            if d2 < best.0 {
                best = (d2, s, p, i);
            }
            s0 += self.cumulative_s[i + 1] - self.cumulative_s[i];
            i += 1;
            if i == m {
                if !self.closed {
                    break;
                }
                i = 0;
            }
            if s0 >= hi {
                break;
            }
        }
        let (d2, s, point, segment) = best;
        self.projection_in_range(s, point, d2, (lo, hi), segment)
    }

    /// The range actually searched (an open path's clipped to `[0, L]`) and the unwrapped
    /// arclength of the lap it starts in.
    pub(super) fn clip_range(&self, s_lo: f64, s_hi: f64) -> (f64, f64, f64) {
        let (lo, hi) = if self.closed {
            (s_lo, s_hi.max(s_lo))
        } else {
            (s_lo.max(0.0), s_hi.min(self.length()).max(s_lo.max(0.0)))
        };
        let lap = if self.closed {
            (lo / self.length()).floor()
        } else {
            0.0
        };
        (lo, hi, lap * self.length())
    }

    /// The projection found in `[lo, hi]`, flagged when it sits on an edge of the range
    /// that is not an end of an open path.
    pub(super) fn projection_in_range(
        &self,
        s: f64,
        point: Point,
        d2: f64,
        (lo, hi): (f64, f64),
        segment: usize,
    ) -> Projection {
        let tol = 1e-12 * self.length().max(1.0);
        let at_lo = (s - lo).abs() <= tol && (self.closed || lo > 0.0);
        let at_hi = (s - hi).abs() <= tol && (self.closed || hi < self.length());
        Projection {
            s,
            point,
            distance: d2.sqrt(),
            at_window_edge: at_lo || at_hi,
            locator: Locator::Segment(segment),
        }
    }

    /// The segments of `[lo, hi]` in order (the first searched from `guess`), as runs
    /// within blocks with each block's bound for `x`, pushed onto the empty `runs` (filled
    /// in place: returned by value, the array would be copied); `None` when they need more
    /// than [`MAX_RUNS`] runs.
    fn runs_in_range(
        &self,
        x: &Point,
        (lo, hi, lap_offset): (f64, f64, f64),
        guess: usize,
        runs: &mut Runs,
    ) -> Option<()> {
        let m = self.segment_count();
        let mut i = self.segment_near(lo - lap_offset, guess);
        let mut offset = lap_offset;
        let mut order = 0;
        loop {
            let block = i / BLOCK_SEGMENTS;
            let block_end = ((block + 1) * BLOCK_SEGMENTS).min(m);
            // Segment k is visited while its start is below `hi` (the first always): the
            // rest of the block when its last segment starts below `hi`, else up to `hi`.
            let count = if self.cumulative_s[block_end - 1] + offset < hi {
                block_end - i
            } else {
                let mut count = 1;
                while i + count < block_end && self.cumulative_s[i + count] + offset < hi {
                    count += 1;
                }
                count
            };
            let (chord_d2, radius) = self.blocks.chord_distance(block, x);
            runs.try_push(Run {
                segment: i,
                count,
                offset,
                order,
                chord_d2,
                radius,
            })
            .ok()?;
            order += count;
            let next = i + count;
            if next < block_end {
                return Some(());
            }
            let next_start = self.cumulative_s[next] + offset;
            if next == m {
                if !self.closed {
                    return Some(());
                }
                offset += self.length();
            }
            // `next <= m`: wrap without an integer division.
            i = if next == m { 0 } else { next };
            if next_start >= hi {
                return Some(());
            }
        }
    }

    /// Projects `x` onto every segment of `run`, keeping the nearest in `best` (ties go to
    /// the earliest in the range, as in the scan).
    fn scan_run(&self, x: &Point, run: &Run, (lo, hi): (f64, f64), best: &mut Best) {
        for k in 0..run.count {
            let i = run.segment + k;
            let s0 = self.cumulative_s[i] + run.offset;
            let (s, p) = self.project_on_segment(x, i, s0, lo, hi);
            let d2 = (x - p).norm_squared();
            let order = run.order + k;
            if d2 < best.d2 || (d2 == best.d2 && order < best.order) {
                *best = Best {
                    d2,
                    order,
                    s,
                    point: p,
                    segment: i,
                };
            }
        }
    }

    /// The nearest point with `s` in `[s_lo, s_hi]`: the block whose chord is nearest first,
    /// then every other whose capsule does not rule it out.
    /// The same segment as [`Polyline::nearest_in_range_by_scan`] wins (ties go to the
    /// earliest in the range); `s` may differ from the scan's in the last bits, since each
    /// segment's start is read from the cumulative table rather than summed along the
    /// window.
    pub fn nearest_in_range_by_blocks(&self, x: &Point, s_lo: f64, s_hi: f64) -> Projection {
        let guess = self.segment_hint.load(Ordering::Relaxed);
        self.nearest_by_blocks_near(x, (s_lo, s_hi), guess)
    }

    /// [`Polyline::nearest_in_range_by_blocks`], the range's first segment searched from
    /// `guess`.
    pub(super) fn nearest_by_blocks_near(
        &self,
        x: &Point,
        (s_lo, s_hi): (f64, f64),
        guess: usize,
    ) -> Projection {
        let range = self.clip_range(s_lo, s_hi);
        let (lo, hi, _) = range;
        let mut runs = Runs::new();
        if self.runs_in_range(x, range, guess, &mut runs).is_none() {
            return self.nearest_by_scan_near(x, (s_lo, s_hi), guess);
        }
        let n = runs.len();
        // The block nearest by its bound first, for a close first answer; then every other
        // in order, skipped when its bound is beyond the best so far.
        let first = (0..n)
            .min_by(|&a, &b| runs[a].chord_d2.total_cmp(&runs[b].chord_d2))
            .unwrap_or(0);
        let mut best = Best {
            d2: f64::INFINITY,
            order: usize::MAX,
            s: lo,
            point: Point::origin(),
            segment: runs[first].segment,
        };
        self.scan_run(x, &runs[first], (lo, hi), &mut best);
        let mut reach = best.d2.sqrt();
        for (j, r) in runs.iter().enumerate() {
            if j != first && may_hold(r.chord_d2, r.radius, reach) {
                self.scan_run(x, r, (lo, hi), &mut best);
                reach = best.d2.sqrt();
            }
        }
        let Best {
            d2,
            s,
            point,
            segment,
            ..
        } = best;
        self.projection_in_range(s, point, d2, (lo, hi), segment)
    }
}
