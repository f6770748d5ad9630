//! Paths parametrised by arclength `s ∈ [0, L]`, with a continuous unit tangent.
//!
//! Every shape implements [`Curve`]; [`Path`] is the closed set of shapes that the rest of
//! the crate works with (an enum, so that the per-tick path has static dispatch and no
//! boxing).

mod blocks;
mod circle;
mod helix;
mod line;
mod polyline;
mod slopes;

pub use circle::Circle;
pub use helix::Helix;
pub use line::LineSegment;
pub use polyline::{
    GlobalMemo, MAX_WINDOW_SEGMENTS, MIN_SEGMENT_LENGTH_M, Polyline, WindowMemo, WindowSearch,
};

use nalgebra::{Point3, Unit, Vector3};

/// Position in the path's frame, metres.
pub type Point = Point3<f64>;
/// Direction or displacement, metres (or unitless for unit vectors).
pub type Vector = Vector3<f64>;

/// The nearest point of a path to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Arclength of the nearest point, m. For a closed path a windowed query may return
    /// a value outside `[0, L)` (unwrapped around the window); wrap it with
    /// [`Curve::wrap`].
    pub s: f64,
    /// The nearest point itself, m.
    pub point: Point,
    /// Distance from the query point to `point`, m.
    pub distance: f64,
    /// True when a windowed query found its minimum on the window's boundary rather than
    /// inside it (the true nearest point may lie outside the window).
    pub at_window_edge: bool,
    /// What the search learnt about where the point lies, so that [`Curve::tangent_at`]
    /// needs no second lookup. [`Locator::None`] is always correct.
    pub locator: Locator,
}

/// Where on its curve a projection landed, beyond its arclength. A curve checks that it
/// still fits the projection's `s` before it uses it, and otherwise looks `s` up again, so
/// the tangent it gives is the same either way (on a circle, the same to rounding).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Locator {
    /// Nothing known: the tangent is looked up from `s`.
    #[default]
    None,
    /// The polyline segment that holds the point.
    Segment(usize),
    /// A circle's angle `s / r` at arclength `s`, as its cosine and sine: those of the
    /// projected point's direction from the centre, which equal `cos(s / r)` and
    /// `sin(s / r)` to an ulp or two.
    Angle {
        /// The arclength they were taken at, m.
        s: f64,
        /// `cos(s / r)`, to rounding.
        cos: f64,
        /// `sin(s / r)`, to rounding.
        sin: f64,
    },
}

/// A curve parametrised by arclength.
pub trait Curve {
    /// Total arclength `L`, m.
    fn length(&self) -> f64;
    /// True when the curve closes on itself (its `s` wraps at `L`).
    fn is_closed(&self) -> bool;
    /// The point at arclength `s` (wrapped or clamped into range first), m.
    fn point(&self, s: f64) -> Point;
    /// The unit tangent at `s`, continuous in `s`.
    fn tangent(&self, s: f64) -> Unit<Vector>;
    /// The unit tangent at a projection's `s`: exactly `tangent(p.s)`, found with what the
    /// search learnt (its [`Locator`]) where the curve can. A circle takes it from the
    /// projected point's own direction, which agrees with `tangent(p.s)` to rounding.
    fn tangent_at(&self, p: &Projection) -> Unit<Vector> {
        self.tangent(p.s)
    }
    /// `(point(s), tangent(s))` exactly, found with one lookup where the curve can.
    fn point_and_tangent(&self, s: f64) -> (Point, Unit<Vector>) {
        (self.point(s), self.tangent(s))
    }
    /// [`Curve::point_and_tangent`] for a query near earlier ones: `anchor` is the
    /// [`Locator`] an earlier call returned (or [`Locator::None`]), and the one to hand the
    /// next call comes back with the answer. A circle turns from the anchor's angle by a
    /// short series instead of taking a cosine and sine, while the turn is small: the same
    /// point and tangent to a few ulps. Other curves answer exactly, with no anchor.
    fn point_and_tangent_from(&self, s: f64, anchor: Locator) -> (Point, Unit<Vector>, Locator) {
        let _ = anchor;
        let (point, tangent) = self.point_and_tangent(s);
        (point, tangent, Locator::None)
    }
    /// The globally nearest point to `x`.
    fn nearest(&self, x: &Point) -> Projection;
    /// The nearest point to `x` among those with arclength in `[s_lo, s_hi]`.
    ///
    /// On a closed curve the range may extend past `0` or `L`; the returned `s` is then in
    /// the same unwrapped coordinate as the range. On an open curve the range is clipped
    /// to `[0, L]`.
    fn nearest_in_range(&self, x: &Point, s_lo: f64, s_hi: f64) -> Projection;

    /// The arclength window `[lo, hi]` a tracker should search around `s` for a requested
    /// half-width. Shapes with discrete structure (polylines) may narrow it to bound the
    /// work per query.
    fn tracking_window(&self, s: f64, half_width_m: f64) -> (f64, f64) {
        (s - half_width_m, s + half_width_m)
    }

    /// The nearest point to `x` in the tracking window around `s`: exactly
    /// `nearest_in_range(x, lo, hi)` with `(lo, hi) = tracking_window(s, half_width_m)`.
    /// `near` is the [`Locator`] of the last projection near `s`; a polyline starts its
    /// lookups there (the answer is the same for any `near`). A circle turns from the angle
    /// `near` holds at `s`: the same point and distance, and `s` to rounding.
    fn nearest_in_window(&self, x: &Point, s: f64, half_width_m: f64, near: Locator) -> Projection {
        let _ = near;
        let (lo, hi) = self.tracking_window(s, half_width_m);
        self.nearest_in_range(x, lo, hi)
    }

    /// [`Curve::nearest_in_window`], with `memo` carrying what the last search proved from
    /// one call to the next: an open polyline answers from it while it holds, which passes
    /// over most of the window. The answer is the same for any `memo`.
    fn nearest_in_window_remembering(
        &self,
        x: &Point,
        s: f64,
        half_width_m: f64,
        near: Locator,
        memo: &mut WindowMemo,
    ) -> Projection {
        let _ = memo;
        self.nearest_in_window(x, s, half_width_m, near)
    }

    /// [`Curve::nearest`] when it is nearer than `than_m`, else `None`. `memo` carries
    /// what the last such search found: a polyline answers `None` from it, without
    /// searching, while `x` stays close enough to where it searched for the distance to be
    /// surely no less. The answer is the same for any `memo`.
    fn nearest_if_nearer(
        &self,
        x: &Point,
        than_m: f64,
        memo: &mut GlobalMemo,
    ) -> Option<Projection> {
        let _ = memo;
        let p = self.nearest(x);
        (p.distance < than_m).then_some(p)
    }

    /// Wraps (closed) or clamps (open) an arclength into the curve's range.
    #[inline]
    fn wrap(&self, s: f64) -> f64 {
        let l = self.length();
        if self.is_closed() {
            // `rem_euclid` without its `fmod` for the first 64 laps either side.
            let w = crate::lap::rem_euclid(s, l);
            // rem_euclid can return exactly l for tiny negative inputs.
            if w >= l { 0.0 } else { w }
        } else {
            s.clamp(0.0, l)
        }
    }
}

/// Any of the path shapes vguide supports.
#[derive(Debug, Clone)]
pub enum Path {
    /// A straight segment.
    Line(LineSegment),
    /// A full circle (closed).
    Circle(Circle),
    /// A circular helix.
    Helix(Helix),
    /// A sampled path, open or closed.
    Polyline(Polyline),
}

macro_rules! dispatch {
    ($self:ident, $p:ident => $e:expr) => {
        match $self {
            Path::Line($p) => $e,
            Path::Circle($p) => $e,
            Path::Helix($p) => $e,
            Path::Polyline($p) => $e,
        }
    };
}
/// `dispatch!(path, shape => expr)`: `expr` with `shape` bound to the shape a [`Path`]
/// holds, compiled once for each.
pub(crate) use dispatch;

impl Curve for Path {
    fn length(&self) -> f64 {
        dispatch!(self, p => p.length())
    }
    fn is_closed(&self) -> bool {
        dispatch!(self, p => p.is_closed())
    }
    fn point(&self, s: f64) -> Point {
        dispatch!(self, p => p.point(s))
    }
    fn tangent(&self, s: f64) -> Unit<Vector> {
        dispatch!(self, p => p.tangent(s))
    }
    fn tangent_at(&self, q: &Projection) -> Unit<Vector> {
        dispatch!(self, p => p.tangent_at(q))
    }
    fn point_and_tangent(&self, s: f64) -> (Point, Unit<Vector>) {
        dispatch!(self, p => p.point_and_tangent(s))
    }
    fn point_and_tangent_from(&self, s: f64, anchor: Locator) -> (Point, Unit<Vector>, Locator) {
        dispatch!(self, p => p.point_and_tangent_from(s, anchor))
    }
    fn nearest(&self, x: &Point) -> Projection {
        dispatch!(self, p => p.nearest(x))
    }
    fn nearest_in_range(&self, x: &Point, s_lo: f64, s_hi: f64) -> Projection {
        dispatch!(self, p => p.nearest_in_range(x, s_lo, s_hi))
    }
    fn tracking_window(&self, s: f64, half_width_m: f64) -> (f64, f64) {
        dispatch!(self, p => p.tracking_window(s, half_width_m))
    }
    fn nearest_in_window(&self, x: &Point, s: f64, half_width_m: f64, near: Locator) -> Projection {
        dispatch!(self, p => p.nearest_in_window(x, s, half_width_m, near))
    }
    fn nearest_in_window_remembering(
        &self,
        x: &Point,
        s: f64,
        half_width_m: f64,
        near: Locator,
        memo: &mut WindowMemo,
    ) -> Projection {
        dispatch!(self, p => p.nearest_in_window_remembering(x, s, half_width_m, near, memo))
    }
    fn nearest_if_nearer(
        &self,
        x: &Point,
        than_m: f64,
        memo: &mut GlobalMemo,
    ) -> Option<Projection> {
        dispatch!(self, p => p.nearest_if_nearer(x, than_m, memo))
    }
}

impl From<LineSegment> for Path {
    fn from(p: LineSegment) -> Self {
        Path::Line(p)
    }
}
impl From<Circle> for Path {
    fn from(p: Circle) -> Self {
        Path::Circle(p)
    }
}
impl From<Helix> for Path {
    fn from(p: Helix) -> Self {
        Path::Helix(p)
    }
}
impl From<Polyline> for Path {
    fn from(p: Polyline) -> Self {
        Path::Polyline(p)
    }
}

/// Two unit vectors `(e1, e2)` completing `n` to a right-handed orthonormal frame, with
/// `e1 × e2 = n`. Deterministic, so a circle with normal `+z` starts on `+x`.
impl Path {
    /// This path in the device's frame: every point mapped by `r`, lengths scaled by its
    /// scale; point `s` of this path is point `k·s` of the registered one.
    pub fn registered(
        &self,
        r: &crate::registration::Registration,
    ) -> crate::error::CoreResult<Path> {
        Ok(match self {
            Path::Line(l) => LineSegment::new(
                r.point_to_device(&l.point(0.0)),
                r.point_to_device(&l.point(l.length())),
            )?
            .into(),
            Path::Circle(c) => c.registered(r)?.into(),
            Path::Helix(h) => h.registered(r)?.into(),
            Path::Polyline(p) => Polyline::new(
                p.vertices().iter().map(|v| r.point_to_device(v)).collect(),
                p.is_closed(),
            )?
            .into(),
        })
    }
}

pub(crate) fn plane_basis(n: &Unit<Vector>) -> (Vector, Vector) {
    let seed = if n.x.abs() < 0.9 {
        Vector::x()
    } else {
        Vector::y()
    };
    let e1 = (seed - n.as_ref() * seed.dot(n)).normalize();
    let e2 = n.cross(&e1);
    (e1, e2)
}

/// For a closed curve: the representative `s + k·L` nearest to `centre`.
pub(crate) fn unwrap_near(s: f64, centre: f64, length: f64) -> f64 {
    s + crate::lap::round((centre - s) / length) * length
}

/// Shared windowed projection for shapes whose global nearest point is cheap: take the
/// global answer if it lies in the window, otherwise the nearer window end.
pub(crate) fn window_from_global<C: Curve + ?Sized>(
    curve: &C,
    x: &Point,
    s_lo: f64,
    s_hi: f64,
) -> Projection {
    let (lo, hi) = if curve.is_closed() {
        (s_lo, s_hi)
    } else {
        (s_lo.max(0.0), s_hi.min(curve.length()))
    };
    let global = curve.nearest(x);
    let s = if curve.is_closed() {
        unwrap_near(global.s, 0.5 * (lo + hi), curve.length())
    } else {
        global.s
    };
    if s >= lo && s <= hi {
        return Projection {
            s,
            at_window_edge: false,
            ..global
        };
    }
    let at = |s_end: f64| {
        let point = curve.point(s_end);
        Projection {
            s: s_end,
            point,
            distance: (x - point).norm(),
            at_window_edge: true,
            locator: Locator::None,
        }
    };
    let (a, b) = (at(lo), at(hi));
    if a.distance <= b.distance { a } else { b }
}
