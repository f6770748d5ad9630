use nalgebra::Unit;

use super::{Curve, Locator, Point, Projection, Vector, window_from_global};
use crate::error::{CoreError, CoreResult};

/// A straight segment from `start` to `end` (open).
///
/// ```
/// use vguide_core::path::{Curve, LineSegment, Point};
/// let line = LineSegment::new(Point::origin(), Point::new(0.1, 0.0, 0.0)).unwrap();
/// assert!((line.length() - 0.1).abs() < 1e-12);
/// let p = line.nearest(&Point::new(0.05, 0.02, 0.0));
/// assert!((p.s - 0.05).abs() < 1e-12 && (p.distance - 0.02).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct LineSegment {
    start: Point,
    direction: Unit<Vector>,
    length: f64,
}

impl LineSegment {
    /// A segment between two distinct finite points.
    pub fn new(start: Point, end: Point) -> CoreResult<Self> {
        if !start.iter().chain(end.iter()).all(|c| c.is_finite()) {
            return Err(CoreError::InvalidPath {
                reason: "line end points must be finite".into(),
            });
        }
        let d = end - start;
        let length = d.norm();
        if length < 1e-9 {
            return Err(CoreError::InvalidPath {
                reason: format!("line start and end coincide (length {length:e} m, need > 1e-9 m)"),
            });
        }
        Ok(Self {
            start,
            direction: Unit::new_normalize(d),
            length,
        })
    }
}

impl Curve for LineSegment {
    fn length(&self) -> f64 {
        self.length
    }
    fn is_closed(&self) -> bool {
        false
    }
    fn point(&self, s: f64) -> Point {
        self.start + self.direction.as_ref() * s.clamp(0.0, self.length)
    }
    fn tangent(&self, _s: f64) -> Unit<Vector> {
        self.direction
    }
    fn nearest(&self, x: &Point) -> Projection {
        let s = (x - self.start)
            .dot(&self.direction)
            .clamp(0.0, self.length);
        let point = self.point(s);
        Projection {
            s,
            point,
            distance: (x - point).norm(),
            at_window_edge: false,
            locator: Locator::None,
        }
    }
    fn nearest_in_range(&self, x: &Point, s_lo: f64, s_hi: f64) -> Projection {
        window_from_global(self, x, s_lo, s_hi)
    }
}
