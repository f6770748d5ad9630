//! What a search by slopes proved, kept for the next ticks. Along segment `k` the
//! distance from `x` falls while `a_k = (x − v_k)·u_k` exceeds the segment's length and
//! rises while `a_k < 0`; `u_k` being a unit vector, `a_k` moves by at most `|x − x₀|`
//! when `x` moves from `x₀`. So segments the search saw falling (or rising) by at least
//! `σ` still fall (or rise) at any `x` within `σ` of it, and the window is decided by
//! projecting onto the others alone, as the search by slopes decides it: a handful of
//! projections a tick, and no slope tests.
//!
//! Only open polylines keep a memo, so a window's positions are plain segment indices.

use std::sync::atomic::{AtomicU64, Ordering};

use super::slopes::TIE_MARGIN;
use super::window::{Best, project_on};
use super::{Point, Polyline, Projection};

/// Segments beyond the stretch the slopes decided and the one either side of it, on either
/// side, that a memo leaves uncovered (projected onto while it holds): the wider, the
/// longer a memo lasts, and the more it projects onto each tick. None is cheapest: on the
/// trajectory study (325-vertex open guide, `--subjects 1`) 1,518.9 M instructions in all,
/// against 1,574.5 M with one and 1,641.2 M with two (callgrind, the same answers).
const MEMO_WIDENING: usize = 0;

/// Most segments a memo's answer projects onto; beyond this, a fresh search is cheaper.
const MAX_MEMO_CANDIDATES: usize = 4 * MEMO_WIDENING + 8;

/// Gives each polyline built an identity, so a memo is read only by the polyline that
/// made it (a clone keeps the identity, and the geometry).
static NEXT_POLYLINE_ID: AtomicU64 = AtomicU64::new(1);

/// A new polyline identity (never 0, which marks an empty memo).
pub(super) fn next_polyline_id() -> u64 {
    NEXT_POLYLINE_ID.fetch_add(1, Ordering::Relaxed)
}

/// What a polyline's last windowed search by slopes proved, kept by the caller (a
/// [`Tracker`](crate::tracking::Tracker)) between ticks. It changes no answer, only how
/// fast it is found: a memo made by another polyline, or none, is ignored.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WindowMemo {
    /// The identity of the polyline that made it; 0 for none.
    polyline: u64,
    /// The point the proof was made at, m.
    x: Point,
    /// How far from `x` the covered segments still surely fall or rise, m.
    slack_m: f64,
    /// Covered segments `[start, end)` along which the distance fell.
    falling: (usize, usize),
    /// Covered segments `[start, end)` along which the distance rose.
    rising: (usize, usize),
    /// The first and last segments of the last window searched, whether or not from the
    /// memo: guesses for the next window's.
    window: (usize, usize),
}

impl WindowMemo {
    /// Forgets what was proved; the next search proves afresh.
    pub fn forget(&mut self) {
        self.polyline = 0;
    }

    /// The first and last segments of the last window `polyline` searched with this memo.
    pub(super) fn window_of(&self, polyline: &Polyline) -> Option<(usize, usize)> {
        (self.polyline == polyline.id).then_some(self.window)
    }

    /// Where the proof held was made, if one is held: unchanged by a call that answered
    /// from the memo. For tests.
    #[doc(hidden)]
    pub fn made_at(&self) -> Option<Point> {
        (self.polyline != 0).then_some(self.x)
    }
}

impl Polyline {
    /// The memo a search by slopes of the window `first .. first + count` at `x` proves,
    /// which found that the distance falls along positions `[0, falling)` and rises along
    /// `[rising, count)` (with `falling <= rising`).
    pub(super) fn memo_from_slopes(
        &self,
        x: &Point,
        (first, count): (usize, usize),
        (falling, rising): (usize, usize),
    ) -> WindowMemo {
        let a = first + falling.saturating_sub(1 + MEMO_WIDENING);
        let b = first + (rising + 1 + MEMO_WIDENING).min(count);
        let end = first + count;
        let slope = |k: usize| (x - self.vertices[k]).dot(&self.segment_direction[k]);
        let falls_by = (first..a)
            .map(|k| slope(k) - (self.cumulative_s[k + 1] - self.cumulative_s[k]))
            .fold(f64::INFINITY, f64::min);
        let rises_by = (b..end).map(|k| -slope(k)).fold(f64::INFINITY, f64::min);
        // The search's own margin: far above the rounding of any `a_k` and of `|x − x₀|`.
        let margin = self.slopes.margin(x);
        WindowMemo {
            polyline: self.id,
            x: *x,
            slack_m: falls_by.min(rises_by) - margin,
            falling: (first, a),
            rising: (b, end),
            window: (first, end - 1),
        }
    }

    /// The nearest point of `[lo, hi]` (segments `first .. first + count`, an open
    /// polyline's) from `memo` alone, as the search by slopes finds it; `None` when the
    /// memo is another polyline's, `x` has moved beyond its slack, it leaves too many
    /// segments uncovered, or a vertex bounding a covered run is not clearly farther than
    /// the answer.
    pub(super) fn nearest_from_memo(
        &self,
        x: &Point,
        (lo, hi): (f64, f64),
        (first, count): (usize, usize),
        memo: &mut WindowMemo,
    ) -> Option<Projection> {
        // False for a NaN `x` as for one moved too far.
        let within_slack = (x - memo.x).norm() < memo.slack_m;
        if memo.polyline != self.id || !within_slack {
            return None;
        }
        let end = first + count;
        memo.window = (first, end - 1);
        let within = |(a, b): (usize, usize)| (a.clamp(first, end), b.clamp(first, end));
        let ((fa, fb), (ra, rb)) = (within(memo.falling), within(memo.rising));
        // The distance falls along the covered run to its last vertex `fb` (which may lie
        // beyond the window's end) and rises along the other from its first, `ra`.
        let (falls, rises) = (fa < fb, ra < rb);
        let uncovered = [(first, fa), (fb, ra), (rb, end)];
        let total: usize = uncovered.iter().map(|&(a, b)| b.saturating_sub(a)).sum();
        if total > MAX_MEMO_CANDIDATES {
            return None;
        }
        let mut best = Best {
            d2: f64::INFINITY,
            order: 0,
            s: lo,
            point: Point::origin(),
            segment: first,
        };
        for (a, b) in uncovered.into_iter().filter(|(a, b)| a < b) {
            // Each run's vertices, directions and arclengths sliced once (no bounds check a
            // segment).
            let starts = &self.cumulative_s[a..=b];
            let segments = self.vertices[a..b]
                .iter()
                .zip(&self.segment_direction[a..b]);
            for (k, (segment, c)) in segments.zip(starts.windows(2)).enumerate() {
                let (s, point) = project_on(x, segment, (c[0], c[1] - c[0]), (lo, hi));
                let d2 = (x - point).norm_squared();
                if d2 < best.d2 {
                    best = Best {
                        d2,
                        order: a + k - first,
                        s,
                        point,
                        segment: a + k,
                    };
                }
            }
        }
        let clear = best.d2 + TIE_MARGIN * (best.d2 + self.slopes.extent_squared());
        let farther = |k: usize| (x - self.vertices[k]).norm_squared() > clear;
        if (falls && !farther(fb)) || (rises && !farther(ra)) {
            return None;
        }
        Some(self.projection_in_range(best.s, best.point, best.d2, (lo, hi), best.segment))
    }
}
