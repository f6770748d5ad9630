//! What a polyline's last global search found, kept for the next ticks. The distance from
//! a point to a path is 1-Lipschitz in the point: it changes by at most `|x − x₀|` when
//! the point moves from `x₀` to `x`. So a search at `x₀` that found the path `d₀` away
//! proves it at least `d₀ − |x − x₀|` away from `x`, and a tracker asking whether the path
//! is nearer than some distance (a tool far off the guide, every tick) needs no search
//! while that bound, less a margin far above rounding, already says no.

use super::{Curve, Point, Polyline, Projection};

/// How far below the proved bound a distance may be found by rounding alone, relative to
/// `1 + |x| + |x₀| + extent` (m): the computed distances and `|x − x₀|` are each a few
/// ulps of the coordinates (about 1e-16 of them) from the exact ones.
const BOUND_MARGIN: f64 = 1e-9;

/// What a polyline's last global search found, kept by the caller (a
/// [`Tracker`](crate::tracking::Tracker)) between ticks. It changes no answer, only how
/// often the search runs: a memo made by another polyline, or none, is ignored.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GlobalMemo {
    /// The identity of the polyline that made it; 0 for none.
    polyline: u64,
    /// Where the search ran, m.
    x: Point,
    /// The distance it found, less the part of the rounding margin known then
    /// (`BOUND_MARGIN (1 + |x₀| + extent)`), m.
    floor_m: f64,
}

impl GlobalMemo {
    /// Where the search it holds ran, if it holds one: unchanged by a call that answered
    /// from the memo. For tests.
    #[doc(hidden)]
    pub fn searched_at(&self) -> Option<Point> {
        (self.polyline != 0).then_some(self.x)
    }
}

impl Polyline {
    /// [`Curve::nearest_if_nearer`] for a polyline: `None` without a search when `memo`
    /// (made by this polyline) proves the path no nearer than `than_m`; otherwise the
    /// global search, kept in `memo`.
    pub(super) fn nearest_if_nearer_remembering(
        &self,
        x: &Point,
        than_m: f64,
        memo: &mut GlobalMemo,
    ) -> Option<Projection> {
        if memo.polyline == self.id {
            let proved = memo.floor_m - (x - memo.x).norm() - BOUND_MARGIN * x.coords.norm();
            // False for a NaN anywhere, which then searches.
            if proved >= than_m {
                return None;
            }
        }
        let p = self.nearest(x);
        let margin_m = BOUND_MARGIN * (1.0 + x.coords.norm() + self.slopes.extent_squared().sqrt());
        *memo = GlobalMemo {
            polyline: self.id,
            x: *x,
            floor_m: p.distance - margin_m,
        };
        (p.distance < than_m).then_some(p)
    }
}
