use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Unit;
use parry3d_f64::math::Vector as ParryVector;
use parry3d_f64::query::PointQueryWithLocation;
use parry3d_f64::shape::{Polyline as ParryPolyline, SegmentPointLocation};

use super::blocks::{BLOCK_SEGMENTS, Blocks};
use super::slopes::SlopeBlocks;
use super::{Curve, Locator, Point, Projection, Vector};

mod global_memo;
mod memo;
mod slopes;
mod tracking_window;
mod window;
use crate::error::{CoreError, CoreResult};
pub use global_memo::GlobalMemo;
pub use memo::WindowMemo;

/// Most segments a tracking window spans on either side of the current one. A window of
/// ±32 segments costs about 0.4 µs whatever the polyline's size.
pub const MAX_WINDOW_SEGMENTS: usize = 32;

/// Segments shorter than this are rejected as zero-length, m.
pub const MIN_SEGMENT_LENGTH_M: f64 = 1e-9;

/// How a polyline searches a window of its segments for the nearest point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WindowSearch {
    /// The segments along which the distance surely falls (at the window's start) or
    /// surely rises (at its end) are passed over, a block at a time, and the stretch
    /// between them projected onto (the default; it answers by blocks where it cannot
    /// decide).
    #[default]
    Slopes,
    /// Blocks of segments in order of a lower bound on their distance, stopping at the
    /// first that cannot hold a closer point.
    Blocks,
    /// Every segment of the window in turn: the reference, kept for comparisons.
    Scan,
}

/// A sampled path through vertices, open or closed, parametrised by arclength.
///
/// The tangent is continuous: each vertex carries the normalised mean of its two segment
/// directions, and the tangent is interpolated linearly across every segment (and
/// renormalised), so the guidance force does not chatter at vertices. Global nearest-point
/// queries use parry's bounding-volume hierarchy; windowed queries pass over the segments
/// along which the distance surely falls or rises ([`WindowSearch`]).
///
/// ```
/// use vguide_core::path::{Curve, Point, Polyline};
/// let p = Polyline::new(
///     vec![Point::origin(), Point::new(1.0, 0.0, 0.0), Point::new(1.0, 1.0, 0.0)],
///     false,
/// ).unwrap();
/// assert_eq!(p.length(), 2.0);
/// let q = p.nearest(&Point::new(1.2, 0.5, 0.0));
/// assert!((q.s - 1.5).abs() < 1e-12);
/// ```
pub struct Polyline {
    vertices: Vec<Point>,
    closed: bool,
    /// Arclength at the start of each segment, plus `L` at the end: `segments + 1` entries.
    cumulative_s: Vec<f64>,
    /// `L`, the last of `cumulative_s`, kept beside it: read several times a tick, without
    /// an index or its bounds check.
    length: f64,
    segment_direction: Vec<Vector>,
    vertex_tangent: Vec<Vector>,
    /// Boxed: it is large, and read only by global queries (not every tick).
    index: Box<ParryPolyline>,
    /// Segments in blocks with bounding capsules, for the windowed search.
    blocks: Blocks,
    /// The same blocks with the cones of their directions, for the search by slopes.
    slopes: SlopeBlocks,
    /// Which windowed search `nearest_in_range` runs.
    search: WindowSearch,
    /// The segment the last arclength lookup landed in. Servo-rate queries move a little
    /// each tick, so checking it (and its neighbours) first avoids a binary search over
    /// the whole path; relaxed atomics keep the type `Sync` at no cost.
    segment_hint: AtomicUsize,
    /// This polyline's identity, so that a [`WindowMemo`] is read only by the polyline
    /// that made it.
    id: u64,
}

impl Clone for Polyline {
    fn clone(&self) -> Self {
        Self {
            vertices: self.vertices.clone(),
            closed: self.closed,
            cumulative_s: self.cumulative_s.clone(),
            length: self.length,
            segment_direction: self.segment_direction.clone(),
            vertex_tangent: self.vertex_tangent.clone(),
            index: self.index.clone(),
            blocks: self.blocks.clone(),
            slopes: self.slopes.clone(),
            search: self.search,
            segment_hint: AtomicUsize::new(self.segment_hint.load(Ordering::Relaxed)),
            id: self.id,
        }
    }
}

impl std::fmt::Debug for Polyline {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Polyline")
            .field("vertices", &self.vertices.len())
            .field("closed", &self.closed)
            .field("length", &self.length())
            .finish()
    }
}

impl Polyline {
    /// A polyline through `vertices`. Rejects non-finite vertices, fewer than two
    /// vertices, and zero-length segments (naming the first offending vertex). A closed
    /// polyline may repeat its first vertex at the end; the repeat is dropped.
    pub fn new(mut vertices: Vec<Point>, closed: bool) -> CoreResult<Self> {
        if let Some(i) = vertices
            .iter()
            .position(|v| !v.iter().all(|c| c.is_finite()))
        {
            return Err(CoreError::InvalidPath {
                reason: format!(
                    "vertex {i} is not finite: {:?}",
                    vertices[i].coords.as_slice()
                ),
            });
        }
        if closed
            && vertices.len() > 2
            && (vertices[0] - vertices[vertices.len() - 1]).norm() < MIN_SEGMENT_LENGTH_M
        {
            vertices.pop();
        }
        let min_vertices = if closed { 3 } else { 2 };
        if vertices.len() < min_vertices {
            return Err(CoreError::InvalidPath {
                reason: format!(
                    "a {} polyline needs at least {min_vertices} distinct points, got {}",
                    if closed { "closed" } else { "open" },
                    vertices.len()
                ),
            });
        }
        let n = vertices.len();
        let segments = if closed { n } else { n - 1 };
        let mut cumulative_s = Vec::with_capacity(segments + 1);
        let mut segment_direction = Vec::with_capacity(segments);
        cumulative_s.push(0.0);
        for i in 0..segments {
            let d = vertices[(i + 1) % n] - vertices[i];
            let len = d.norm();
            if len < MIN_SEGMENT_LENGTH_M {
                return Err(CoreError::InvalidPath {
                    reason: format!(
                        "zero-length segment between vertices {i} and {} (length {len:e} m, need >= {MIN_SEGMENT_LENGTH_M:e} m); merge duplicate samples first",
                        (i + 1) % n
                    ),
                });
            }
            cumulative_s.push(cumulative_s[i] + len);
            segment_direction.push(d / len);
        }
        let vertex_tangent = (0..n)
            .map(|i| {
                let after = if i < segments {
                    Some(segment_direction[i])
                } else {
                    None
                };
                let before = if i > 0 {
                    Some(segment_direction[i - 1])
                } else if closed {
                    Some(segment_direction[segments - 1])
                } else {
                    None
                };
                match (before, after) {
                    (Some(b), Some(a)) => {
                        let m = a + b;
                        // A full reversal has no mean direction; keep the outgoing one.
                        if m.norm() < 1e-9 { a } else { m.normalize() }
                    }
                    (Some(d), None) | (None, Some(d)) => d,
                    (None, None) => unreachable!("at least one segment exists"),
                }
            })
            .collect();
        let parry_vertices = vertices
            .iter()
            .map(|v| ParryVector::new(v.x, v.y, v.z))
            .collect::<Vec<_>>();
        let indices = (0..segments)
            .map(|i| [i as u32, ((i + 1) % n) as u32])
            .collect();
        let index = Box::new(ParryPolyline::new(parry_vertices, Some(indices)));
        let blocks = Blocks::new(&vertices, segments);
        let slopes = SlopeBlocks::new(&vertices, &segment_direction);
        Ok(Self {
            vertices,
            closed,
            length: cumulative_s[segments],
            cumulative_s,
            segment_direction,
            vertex_tangent,
            index,
            blocks,
            slopes,
            search: WindowSearch::Slopes,
            segment_hint: AtomicUsize::new(0),
            id: memo::next_polyline_id(),
        })
    }

    /// This polyline with its windowed search set to `search` (both give the same point;
    /// [`WindowSearch::Scan`] is there to measure the other against).
    pub fn with_window_search(mut self, search: WindowSearch) -> Self {
        self.search = search;
        self
    }

    /// The vertices, m.
    pub fn vertices(&self) -> &[Point] {
        &self.vertices
    }

    /// Number of segments.
    pub fn segment_count(&self) -> usize {
        self.segment_direction.len()
    }

    /// Distance from `x` to the polyline by checking every segment: the slow reference that
    /// tests and benchmarks hold the BVH-backed [`Curve::nearest`] against.
    pub fn distance_by_scan(&self, x: &Point) -> f64 {
        let n = self.vertices.len();
        let mut best = f64::INFINITY;
        for i in 0..self.segment_count() {
            let a = self.vertices[i];
            let d = self.vertices[(i + 1) % n] - a;
            let t = ((x - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            best = best.min((x - (a + d * t)).norm_squared());
        }
        best.sqrt()
    }

    /// Index of the segment containing the (wrapped or clamped) arclength `s`.
    pub fn segment_at(&self, s: f64) -> usize {
        let i = self.segment_near(s, self.segment_hint.load(Ordering::Relaxed));
        self.segment_hint.store(i, Ordering::Relaxed);
        i
    }

    /// Where a lookup near a projection with locator `near` starts: its segment, or the
    /// shared hint when it has none.
    fn segment_guess(&self, near: Locator) -> usize {
        match near {
            Locator::Segment(i) => i,
            _ => self.segment_hint.load(Ordering::Relaxed),
        }
    }

    /// [`Polyline::segment_at`] searched from segment `guess` (any value gives the same
    /// answer; a good one, a few steps). Leaves the shared hint alone.
    ///
    /// Inlined where it is called for its usual case, `s` inside the guess (where the
    /// open polyline's looser end rules agree, and a closed one's `s` needs no wrap); the
    /// rest is a call.
    #[inline]
    fn segment_near(&self, s: f64, guess: usize) -> usize {
        if self.holds_within(guess, s) {
            return guess;
        }
        self.segment_near_searched(s, guess)
    }

    /// [`Polyline::segment_near`] when the guess does not hold `s` inside it.
    #[inline(never)]
    fn segment_near_searched(&self, s: f64, guess: usize) -> usize {
        // A closed polyline's `s` wraps into `[0, L)`. An open one's is not clamped: the
        // first segment holds all below it and the last all past it, so clamping changes
        // no answer (a NaN stays NaN either way).
        let s = if self.closed { self.wrap(s) } else { s };
        let c = self.cumulative_s.as_slice();
        let last = c.len() - 2;
        let guess = guess.min(last);
        // Segment `i` holds `s` in `[c_i, c_{i+1})`; the first also holds what lies below
        // it, the last what lies at or past its end. Servo-rate lookups land on the guess
        // or a neighbour almost always.
        let holds = |i: usize| (i == 0 || c[i] <= s) && (i == last || s < c[i + 1]);
        if holds(guess) {
            guess
        } else if guess > 0 && holds(guess - 1) {
            guess - 1
        } else if guess < last && holds(guess + 1) {
            guess + 1
        } else {
            // Gallop from the guess: the same partition point as a search of the whole
            // table, found in a few steps when `s` is near the guess.
            crate::lookup::partition_from(c, guess, s)
                .saturating_sub(1)
                .min(last)
        }
    }

    /// True when segment `i` exists and holds `s` in `[c_i, c_{i+1})`.
    fn holds_within(&self, i: usize, s: f64) -> bool {
        let c = &self.cumulative_s;
        i + 1 < c.len() && c[i] <= s && s < c[i + 1]
    }

    /// The point at (wrapped) arclength `s` on segment `i`.
    fn point_in_segment(&self, i: usize, s: f64) -> Point {
        let t = s - self.cumulative_s[i];
        self.vertices[i] + self.segment_direction[i] * t
    }

    /// The interpolated unit tangent at (wrapped) arclength `s` on segment `i`.
    #[inline(always)]
    fn tangent_in_segment(&self, i: usize, s: f64) -> Unit<Vector> {
        let len = self.cumulative_s[i + 1] - self.cumulative_s[i];
        let u = ((s - self.cumulative_s[i]) / len).clamp(0.0, 1.0);
        // The segment's end vertex, wrapped without an integer division (`i + 1 <= n`).
        let j = if i + 1 == self.vertices.len() {
            0
        } else {
            i + 1
        };
        let t = self.vertex_tangent[i] * (1.0 - u) + self.vertex_tangent[j] * u;
        let n = t.norm();
        if n < 1e-9 {
            Unit::new_unchecked(self.segment_direction[i])
        } else {
            // One division, not one per coordinate.
            Unit::new_unchecked(t * (1.0 / n))
        }
    }
}

/// The fewest segments a polyline has for a tracked search to prefetch the next tick's
/// data: a smaller one's tables (about 150 bytes a segment with its blocks) stay in a
/// core's cache from tick to tick.
const PREFETCH_MIN_SEGMENTS: usize = 2048;

impl Polyline {
    /// Asks for what the next tick's tracked search will read to be brought into cache,
    /// now that this one found its answer on segment `now` after the last one's on
    /// `before`: the segments about `now + (now − before)` (the tests one by one, the
    /// tangent's interpolation), the arclengths at that window's ends, and its blocks'
    /// cones, origins and groups (29 lines). A guide too large for the cache streams
    /// through it as the hand moves, and each tick would otherwise wait on a dozen or more
    /// lines from memory. Only hints: they change no answer.
    fn prefetch_next(&self, now: usize, before: usize) {
        use crate::prefetch::prefetch_lines;
        let next = (2 * now).wrapping_sub(before);
        let w = MAX_WINDOW_SEGMENTS;
        let near = next.wrapping_sub(4);
        prefetch_lines::<4, _>(&self.vertices, near);
        prefetch_lines::<4, _>(&self.segment_direction, near);
        prefetch_lines::<2, _>(&self.cumulative_s, near);
        prefetch_lines::<1, _>(&self.vertex_tangent, next);
        prefetch_lines::<1, _>(&self.cumulative_s, next.wrapping_sub(w));
        prefetch_lines::<1, _>(&self.cumulative_s, next.wrapping_add(w + 1));
        self.slopes.prefetch(next.wrapping_sub(w) / BLOCK_SEGMENTS);
    }
}

impl Curve for Polyline {
    fn length(&self) -> f64 {
        self.length
    }
    fn is_closed(&self) -> bool {
        self.closed
    }
    fn point(&self, s: f64) -> Point {
        let s = self.wrap(s);
        self.point_in_segment(self.segment_at(s), s)
    }
    fn tangent(&self, s: f64) -> Unit<Vector> {
        let s = self.wrap(s);
        self.tangent_in_segment(self.segment_at(s), s)
    }
    fn tangent_at(&self, p: &Projection) -> Unit<Vector> {
        match p.locator {
            // The segment `segment_at` would find for this `s` (the half-open interval).
            Locator::Segment(i)
                if i < self.segment_count()
                    && self.cumulative_s[i] <= p.s
                    && p.s < self.cumulative_s[i + 1] =>
            {
                self.tangent_in_segment(i, p.s)
            }
            _ => self.tangent(p.s),
        }
    }
    fn point_and_tangent(&self, s: f64) -> (Point, Unit<Vector>) {
        let s = self.wrap(s);
        let i = self.segment_at(s);
        (self.point_in_segment(i, s), self.tangent_in_segment(i, s))
    }
    fn nearest(&self, x: &Point) -> Projection {
        let (proj, (seg, location)) = self
            .index
            .project_local_point_and_get_location(ParryVector::new(x.x, x.y, x.z), false);
        let i = seg as usize;
        let len = self.cumulative_s[i + 1] - self.cumulative_s[i];
        let u = match location {
            SegmentPointLocation::OnVertex(0) => 0.0,
            SegmentPointLocation::OnVertex(_) => 1.0,
            SegmentPointLocation::OnEdge(w) => w[1],
        };
        let s = self.wrap(self.cumulative_s[i] + u * len);
        let point = Point::new(proj.point.x, proj.point.y, proj.point.z);
        Projection {
            s,
            point,
            distance: (x - point).norm(),
            at_window_edge: false,
            locator: Locator::Segment(i),
        }
    }
    fn nearest_in_range(&self, x: &Point, s_lo: f64, s_hi: f64) -> Projection {
        let guess = self.segment_hint.load(Ordering::Relaxed);
        self.nearest_in_range_near(x, (s_lo, s_hi), (guess, guess))
    }
    fn tracking_window(&self, s: f64, half_width_m: f64) -> (f64, f64) {
        let (lo, hi, _) =
            self.window_near(s, half_width_m, self.segment_hint.load(Ordering::Relaxed));
        (lo, hi)
    }
    fn nearest_in_window(&self, x: &Point, s: f64, half_width_m: f64, near: Locator) -> Projection {
        let bounds = self.window_bounds(s, half_width_m, self.segment_guess(near));
        self.nearest_in_bounds(x, &bounds)
    }
    // Kept out of line: inlined into every shape's tracker, it cost the circle's tick 2%.
    #[inline(never)]
    fn nearest_in_window_remembering(
        &self,
        x: &Point,
        s: f64,
        half_width_m: f64,
        near: Locator,
        memo: &mut WindowMemo,
    ) -> Projection {
        let p = if self.closed || self.search != WindowSearch::Slopes {
            self.nearest_in_window(x, s, half_width_m, near)
        } else {
            let bounds = self.window_bounds(s, half_width_m, self.segment_guess(near));
            self.nearest_by_slopes_remembering(x, &bounds, memo)
        };
        if let (Locator::Segment(now), Locator::Segment(before)) = (p.locator, near) {
            if self.segment_count() >= PREFETCH_MIN_SEGMENTS {
                self.prefetch_next(now, before);
            }
        }
        p
    }
    fn nearest_if_nearer(
        &self,
        x: &Point,
        than_m: f64,
        memo: &mut GlobalMemo,
    ) -> Option<Projection> {
        self.nearest_if_nearer_remembering(x, than_m, memo)
    }
}
