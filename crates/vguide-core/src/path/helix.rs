use std::f64::consts::TAU;

use nalgebra::Unit;

use super::{Curve, Locator, Point, Projection, Vector, plane_basis};
use crate::error::{CoreError, CoreResult, positive};

/// Longest helix, m: longer ones are no path a hand follows, and their queries would be
/// slow enough to block a servo loop.
pub const MAX_LENGTH_M: f64 = 1000.0;

/// A circular helix (open) about `axis` through `center`: it starts at
/// `center + radius·e1` and rises by `pitch` along the axis per turn, for `turns` turns.
///
/// ```
/// use vguide_core::path::{Curve, Helix, Point, Vector};
/// let h = Helix::new(Point::origin(), Vector::z(), 0.03, 0.01, 2.0).unwrap();
/// let q = h.point(h.length() * 0.3);
/// assert!((h.nearest(&q).s - h.length() * 0.3).abs() < 1e-9);
/// ```
#[derive(Debug, Clone)]
pub struct Helix {
    center: Point,
    axis: Unit<Vector>,
    radius: f64,
    rise_per_radian: f64,
    /// |dP/dθ|, m per radian.
    speed: f64,
    turns: f64,
    e1: Vector,
    e2: Vector,
}

/// Angular step of the coarse scan before Newton refinement, rad.
const SCAN_STEP_RAD: f64 = 0.25;

impl Helix {
    /// This helix in the device's frame (see [`Registration`](crate::registration)),
    /// starting where the mapped start point is.
    pub fn registered(&self, r: &crate::registration::Registration) -> CoreResult<Self> {
        let mut h = Self::new(
            r.point_to_device(&self.center),
            r.direction_to_device(&self.axis),
            self.radius * r.scale(),
            self.rise_per_radian * TAU * r.scale(),
            self.turns,
        )?;
        h.e1 = r.direction_to_device(&self.e1);
        h.e2 = r.direction_to_device(&self.e2);
        Ok(h)
    }

    /// A helix with positive radius and turns; `pitch` (m per turn) may be any finite value.
    pub fn new(
        center: Point,
        axis: Vector,
        radius: f64,
        pitch: f64,
        turns: f64,
    ) -> CoreResult<Self> {
        positive("radius", radius)?;
        positive("turns", turns)?;
        crate::error::finite("pitch", pitch)?;
        if !center.iter().all(|c| c.is_finite())
            || !axis.iter().all(|c| c.is_finite())
            || axis.norm() < 1e-12
        {
            return Err(CoreError::InvalidPath {
                reason: "helix center and axis must be finite, axis non-zero".into(),
            });
        }
        let axis = Unit::new_normalize(axis);
        let (e1, e2) = plane_basis(&axis);
        let rise_per_radian = pitch / TAU;
        let length = radius.hypot(rise_per_radian) * TAU * turns;
        if !(length.is_finite() && length <= MAX_LENGTH_M) {
            return Err(CoreError::InvalidPath {
                reason: format!(
                    "a helix of {} m (radius {radius} m, pitch {pitch} m, {turns} turns): at most {MAX_LENGTH_M} m",
                    crate::range::number(length)
                ),
            });
        }
        Ok(Self {
            center,
            axis,
            radius,
            rise_per_radian,
            speed: radius.hypot(rise_per_radian),
            turns,
            e1,
            e2,
        })
    }

    fn at_angle(&self, th: f64) -> Point {
        self.center
            + self.radius * (th.cos() * self.e1 + th.sin() * self.e2)
            + self.rise_per_radian * th * self.axis.as_ref()
    }

    fn squared_distance(&self, x: &Point, th: f64) -> f64 {
        (self.at_angle(th) - x).norm_squared()
    }

    /// Newton on `g(θ) = (P(θ) − x)·P'(θ)` from `th`, kept inside `[lo, hi]`.
    fn refine(&self, x: &Point, mut th: f64, lo: f64, hi: f64) -> f64 {
        let axial = self.rise_per_radian * self.axis.as_ref();
        for _ in 0..12 {
            let (c, s) = (th.cos(), th.sin());
            let d1 = self.radius * (-s * self.e1 + c * self.e2) + axial;
            let d2 = -self.radius * (c * self.e1 + s * self.e2);
            let r = self.at_angle(th) - x;
            let dg = d1.norm_squared() + r.dot(&d2);
            if dg <= 0.0 {
                break;
            }
            let next = (th - r.dot(&d1) / dg).clamp(lo, hi);
            let done = (next - th).abs() < 1e-13;
            th = next;
            if done {
                break;
            }
        }
        th
    }
}

impl Curve for Helix {
    fn length(&self) -> f64 {
        self.speed * TAU * self.turns
    }
    fn is_closed(&self) -> bool {
        false
    }
    fn point(&self, s: f64) -> Point {
        self.at_angle(s.clamp(0.0, self.length()) / self.speed)
    }
    fn tangent(&self, s: f64) -> Unit<Vector> {
        let th = s.clamp(0.0, self.length()) / self.speed;
        let d = self.radius * (-th.sin() * self.e1 + th.cos() * self.e2)
            + self.rise_per_radian * self.axis.as_ref();
        Unit::new_unchecked(d / self.speed)
    }
    fn nearest(&self, x: &Point) -> Projection {
        let mut p = self.nearest_in_range(x, 0.0, self.length());
        p.at_window_edge = false;
        p
    }
    fn nearest_in_range(&self, x: &Point, s_lo: f64, s_hi: f64) -> Projection {
        let lo = s_lo.max(0.0) / self.speed;
        let hi = s_hi.min(self.length()).max(s_lo.max(0.0)) / self.speed;
        // Coarse scan; every local minimum of the samples (about one per turn) is refined
        // by Newton, since neighbouring turns can be almost equally near.
        let n = (((hi - lo) / SCAN_STEP_RAD).ceil() as usize).max(1);
        let step = (hi - lo) / n as f64;
        let sample = |i: usize| self.squared_distance(x, lo + step * i as f64);
        let (mut th, mut best_d2) = (lo, f64::INFINITY);
        let (mut prev, mut here) = (f64::INFINITY, sample(0));
        for i in 0..=n {
            let next = if i < n { sample(i + 1) } else { f64::INFINITY };
            if here <= prev && here <= next {
                let centre = lo + step * i as f64;
                let refined =
                    self.refine(x, centre, (centre - step).max(lo), (centre + step).min(hi));
                let refined_d2 = self.squared_distance(x, refined);
                let (candidate, d2) = if refined_d2 <= here {
                    (refined, refined_d2)
                } else {
                    (centre, here)
                };
                if d2 < best_d2 {
                    (th, best_d2) = (candidate, d2);
                }
            }
            (prev, here) = (here, next);
        }
        let point = self.at_angle(th);
        let edge_tol = 1e-9 / self.speed;
        Projection {
            s: th * self.speed,
            point,
            distance: (x - point).norm(),
            at_window_edge: (th - lo).abs() < edge_tol && lo > 0.0
                || (th - hi).abs() < edge_tol && hi < self.length() / self.speed,
            locator: Locator::None,
        }
    }
}
