use std::f64::consts::TAU;

use nalgebra::Unit;

use super::{Curve, Locator, Point, Projection, Vector, plane_basis, window_from_global};
use crate::error::{CoreError, CoreResult};

/// A full circle (closed), traversed counter-clockwise about its normal, starting at
/// `center + radius·e1` where `(e1, e2, normal)` is a right-handed frame (`e1 = +x` for a
/// normal along `+z`).
///
/// ```
/// use vguide_core::path::{Circle, Curve, Point, Vector};
/// let c = Circle::new(Point::origin(), 0.05, Vector::z()).unwrap();
/// assert!((c.length() - 2.0 * std::f64::consts::PI * 0.05).abs() < 1e-12);
/// let p = c.nearest(&Point::new(0.0, 0.1, 0.0));
/// assert!((p.point - Point::new(0.0, 0.05, 0.0)).norm() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct Circle {
    center: Point,
    radius: f64,
    normal: Unit<Vector>,
    e1: Vector,
    e2: Vector,
}

impl Circle {
    /// This circle in the device's frame (see [`Registration`](crate::registration)),
    /// starting where the mapped start point is.
    pub fn registered(&self, r: &crate::registration::Registration) -> CoreResult<Self> {
        let mut c = Self::new(
            r.point_to_device(&self.center),
            self.radius * r.scale(),
            r.direction_to_device(&self.normal),
        )?;
        c.e1 = r.direction_to_device(&self.e1);
        c.e2 = r.direction_to_device(&self.e2);
        Ok(c)
    }

    /// A circle of positive radius about a non-zero normal.
    pub fn new(center: Point, radius: f64, normal: Vector) -> CoreResult<Self> {
        if !center.iter().all(|c| c.is_finite()) {
            return Err(CoreError::InvalidPath {
                reason: "circle center must be finite".into(),
            });
        }
        crate::error::positive("radius", radius)?;
        if !normal.iter().all(|c| c.is_finite()) || normal.norm() < 1e-12 {
            return Err(CoreError::InvalidPath {
                reason: format!("circle normal {normal:?} must be finite and non-zero"),
            });
        }
        let normal = Unit::new_normalize(normal);
        let (e1, e2) = plane_basis(&normal);
        Ok(Self {
            center,
            radius,
            normal,
            e1,
            e2,
        })
    }

    /// The circle's centre, m.
    pub fn center(&self) -> Point {
        self.center
    }
    /// The circle's radius, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// The unit normal about which the circle runs counter-clockwise.
    pub fn normal(&self) -> Unit<Vector> {
        self.normal
    }
}

impl Circle {
    /// `(cos, sin)` of the angle `s / r`.
    fn angle(&self, s: f64) -> (f64, f64) {
        let th = s / self.radius;
        (th.cos(), th.sin())
    }
    fn point_at_angle(&self, cos: f64, sin: f64) -> Point {
        self.center + self.radius * (cos * self.e1 + sin * self.e2)
    }
    fn tangent_at_angle(&self, cos: f64, sin: f64) -> Unit<Vector> {
        Unit::new_unchecked(-sin * self.e1 + cos * self.e2)
    }
}

impl Curve for Circle {
    fn length(&self) -> f64 {
        TAU * self.radius
    }
    fn is_closed(&self) -> bool {
        true
    }
    fn point(&self, s: f64) -> Point {
        let (cos, sin) = self.angle(s);
        self.point_at_angle(cos, sin)
    }
    fn tangent(&self, s: f64) -> Unit<Vector> {
        let (cos, sin) = self.angle(s);
        self.tangent_at_angle(cos, sin)
    }
    fn tangent_at(&self, p: &Projection) -> Unit<Vector> {
        match p.locator {
            Locator::Angle { s, cos, sin } if s == p.s => self.tangent_at_angle(cos, sin),
            _ => self.tangent(p.s),
        }
    }
    fn point_and_tangent(&self, s: f64) -> (Point, Unit<Vector>) {
        let (cos, sin) = self.angle(s);
        (
            self.point_at_angle(cos, sin),
            self.tangent_at_angle(cos, sin),
        )
    }
    fn nearest(&self, x: &Point) -> Projection {
        let r = x - self.center;
        let (u, v) = (r.dot(&self.e1), r.dot(&self.e2));
        let rho_squared = u * u + v * v;
        // At the axis every point is equally near; angle 0 is as good as any.
        let (th, cos, sin) = if rho_squared < 1e-30 {
            (0.0, 1.0, 0.0)
        } else {
            // `atan2` lies in [−π, π], where this is exactly `rem_euclid(TAU)` without
            // its `fmod`. The nearest point's direction is `(u, v)` itself: its cosine
            // and sine are read off it (to an ulp or two), not taken of the angle again.
            let th = v.atan2(u);
            let rho = rho_squared.sqrt();
            (if th < 0.0 { th + TAU } else { th }, u / rho, v / rho)
        };
        let s = self.wrap(th * self.radius);
        let point = self.point_at_angle(cos, sin);
        Projection {
            s,
            point,
            distance: (x - point).norm(),
            at_window_edge: false,
            locator: Locator::Angle { s, cos, sin },
        }
    }
    fn nearest_in_range(&self, x: &Point, s_lo: f64, s_hi: f64) -> Projection {
        window_from_global(self, x, s_lo, s_hi)
    }
}
