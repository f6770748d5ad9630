use std::f64::consts::TAU;

use nalgebra::Unit;

use super::{Curve, Locator, Point, Projection, Vector, plane_basis, window_from_global};
use crate::error::{CoreError, CoreResult};
use crate::turn::turned_by_small;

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
    /// `1 / radius`: arclength to angle by a product, not a division, 1/m.
    per_radius: f64,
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
            per_radius: 1.0 / radius,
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
        let th = s * self.per_radius;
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
    /// Turns from the anchor's angle when it is an [`Locator::Angle`] at most
    /// [`MAX_SERIES_TURN_RAD`](crate::turn::MAX_SERIES_TURN_RAD) away
    /// ([`turned_by_small`]: about 30 ticks at 1 kHz of a
    /// hand at 0.1 m/s on the experiments' 5 cm circle); otherwise takes the angle's
    /// cosine and sine and anchors there. The anchor is kept while it serves, so that turns
    /// never compound: every answer is at most one turn from an exact cosine and sine.
    fn point_and_tangent_from(&self, s: f64, anchor: Locator) -> (Point, Unit<Vector>, Locator) {
        let from_anchor = match anchor {
            Locator::Angle { s: at, cos, sin } => {
                turned_by_small((cos, sin), (s - at) * self.per_radius)
            }
            _ => None,
        };
        let ((cos, sin), anchor) = match from_anchor {
            Some(phasor) => (phasor, anchor),
            None => {
                let (cos, sin) = self.angle(s);
                ((cos, sin), Locator::Angle { s, cos, sin })
            }
        };
        (
            self.point_at_angle(cos, sin),
            self.tangent_at_angle(cos, sin),
            anchor,
        )
    }
    fn nearest(&self, x: &Point) -> Projection {
        let (u, v) = self.in_plane(x);
        let rho_squared = u * u + v * v;
        // At the axis every point is equally near; angle 0 is as good as any.
        let (th, cos, sin) = if rho_squared < AXIS_RHO_SQUARED {
            (0.0, 1.0, 0.0)
        } else {
            // `atan2` lies in [−π, π], where this is exactly `rem_euclid(TAU)` without
            // its `fmod`. The nearest point's direction is `(u, v)` itself: its cosine
            // and sine are read off it (to an ulp or two), not taken of the angle again.
            let th = v.atan2(u);
            let th = if th < 0.0 { th + TAU } else { th };
            let per_rho = 1.0 / rho_squared.sqrt();
            (th, u * per_rho, v * per_rho)
        };
        self.projection_at_angle(x, self.wrap(th * self.radius), cos, sin)
    }
    fn nearest_in_range(&self, x: &Point, s_lo: f64, s_hi: f64) -> Projection {
        window_from_global(self, x, s_lo, s_hi)
    }
    /// From the last projection's angle, when `near` holds it at `s`: the turn to the new
    /// point's direction, without `atan2` (`Circle::turned_from`). Otherwise, and for
    /// turns too large for that, the range search.
    fn nearest_in_window(&self, x: &Point, s: f64, half_width_m: f64, near: Locator) -> Projection {
        if let Locator::Angle { s: at, cos, sin } = near {
            if at == s {
                if let Some(p) = self.turned_from(x, s, (cos, sin), half_width_m) {
                    return p;
                }
            }
        }
        let (lo, hi) = self.tracking_window(s, half_width_m);
        self.nearest_in_range(x, lo, hi)
    }
}

/// Below this squared distance from the axis a point has no direction from the centre.
const AXIS_RHO_SQUARED: f64 = 1e-30;

/// The largest turn, as its sine, that [`asin_of_small`] takes.
const MAX_SERIES_TURN: f64 = 1.0 / 128.0;

/// `asin(t)` for `|t| <= MAX_SERIES_TURN` by its series to `t⁷`; the first term left out,
/// `35 t⁹ / 1152`, is below `4e-19 |t|` there.
fn asin_of_small(t: f64) -> f64 {
    let t2 = t * t;
    t * (1.0 + t2 * (1.0 / 6.0 + t2 * (3.0 / 40.0 + t2 * (5.0 / 112.0))))
}

impl Circle {
    /// The nearest point to `x` from a known projection at arclength `s` whose direction
    /// from the centre is `(cos, sin)`: `s` plus the radius times the turn between that
    /// direction and `x`'s, its sine read off their cross product. Found only for a
    /// turn of less than a quarter circle, either way, with a sine of at most `1/128` (a step of
    /// `r/128` a tick), that stays within `half_width_m` of `s`, where it is the range
    /// search's answer (the same point and distance; `s` to rounding, about 1e-17 m a
    /// tick); `None` otherwise, and on the axis.
    fn turned_from(
        &self,
        x: &Point,
        s: f64,
        (cos, sin): (f64, f64),
        half_width_m: f64,
    ) -> Option<Projection> {
        let (u, v) = self.in_plane(x);
        let rho_squared = u * u + v * v;
        // On the axis (or for a non-finite point, where the comparison fails) there is
        // no direction to turn to.
        let off_axis = rho_squared >= AXIS_RHO_SQUARED;
        if !off_axis {
            return None;
        }
        let per_rho = 1.0 / rho_squared.sqrt();
        let (c, sn) = (u * per_rho, v * per_rho);
        let (turn_sin, turn_cos) = (cos * sn - sin * c, cos * c + sin * sn);
        let small_forward_turn = turn_cos > 0.0 && turn_sin.abs() <= MAX_SERIES_TURN;
        if !small_forward_turn {
            return None;
        }
        let step = self.radius * asin_of_small(turn_sin);
        if step.abs() > half_width_m {
            return None;
        }
        Some(self.projection_at_angle(x, s + step, c, sn))
    }

    /// `x`'s coordinates from the centre in the circle's plane, along `e1` and `e2`.
    fn in_plane(&self, x: &Point) -> (f64, f64) {
        let r = x - self.center;
        (r.dot(&self.e1), r.dot(&self.e2))
    }

    /// The projection of `x` onto the point at `(cos, sin)`, at arclength `s` (unwrapped
    /// or not; its locator holds `s` wrapped). Inlined into the turn, the tick's usual
    /// way here: called, it cost about 25 instructions more a tick.
    #[inline(always)]
    fn projection_at_angle(&self, x: &Point, s: f64, cos: f64, sin: f64) -> Projection {
        let point = self.point_at_angle(cos, sin);
        Projection {
            s,
            point,
            distance: (x - point).norm(),
            at_window_edge: false,
            locator: Locator::Angle {
                s: self.wrap(s),
                cos,
                sin,
            },
        }
    }
}
