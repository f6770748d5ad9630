//! Registration: where a path, given in its own frame (the frame it was demonstrated or
//! written in), sits in the device's frame. A similarity transform,
//! `p_device = t + s · R · p_path`: a rotation `R`, a uniform scale `s` and a translation
//! `t`. Scaling a path scales its speeds by the same factor, so a guide keeps its timing.

use nalgebra::UnitQuaternion;

use crate::error::{CoreError, CoreResult};
use crate::path::{Point, Vector};

/// A similarity transform from a path's frame to the device's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Registration {
    rotation: UnitQuaternion<f64>,
    scale: f64,
    translation_m: Vector,
}

impl Default for Registration {
    fn default() -> Self {
        Self::identity()
    }
}

/// Smallest and largest scale accepted.
pub const SCALE_RANGE: (f64, f64) = (1e-3, 1e3);

impl Registration {
    /// The identity: the path's frame is the device's frame.
    pub fn identity() -> Self {
        Self {
            rotation: UnitQuaternion::identity(),
            scale: 1.0,
            translation_m: Vector::zeros(),
        }
    }

    /// A registration from a translation (m), rotations about the device's x, y and z axes
    /// applied in that order (degrees), and a scale.
    pub fn new(translation_m: Vector, rotation_deg: Vector, scale: f64) -> CoreResult<Self> {
        let within = |name: &'static str, value: f64, lo: f64, hi: f64, words: &'static str| {
            if value.is_finite() && (lo..=hi).contains(&value) {
                Ok(value)
            } else {
                Err(CoreError::OutOfRange {
                    name,
                    value,
                    range: words,
                })
            }
        };
        for c in translation_m.iter() {
            within(
                "registration.translation",
                *c,
                -1e3,
                1e3,
                "finite, in [-1000, 1000] m",
            )?;
        }
        for c in rotation_deg.iter() {
            within(
                "registration.rotation",
                *c,
                -360.0,
                360.0,
                "in [-360, 360] degrees",
            )?;
        }
        within(
            "registration.scale",
            scale,
            SCALE_RANGE.0,
            SCALE_RANGE.1,
            "in [0.001, 1000]",
        )?;
        let r = rotation_deg.map(f64::to_radians);
        Ok(Self {
            rotation: UnitQuaternion::from_euler_angles(r.x, r.y, r.z),
            scale,
            translation_m,
        })
    }

    /// Moves the registration so that the path point `path_point` lands on `device_point`
    /// (the trainer's "place here").
    pub fn placed_at(mut self, path_point: &Point, device_point: &Point) -> Self {
        let moved = self.point_to_device(path_point);
        self.translation_m += device_point - moved;
        self
    }

    /// True for the identity.
    pub fn is_identity(&self) -> bool {
        *self == Self::identity()
    }

    /// A point of the path's frame in the device's frame.
    pub fn point_to_device(&self, p_path: &Point) -> Point {
        Point::from(self.translation_m + self.rotation * (p_path.coords * self.scale))
    }

    /// A direction of the path's frame in the device's frame (rotated, not scaled).
    pub fn direction_to_device(&self, d_path: &Vector) -> Vector {
        self.rotation * d_path
    }

    /// Lengths and speeds of the path's frame in the device's frame.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The translation, m.
    pub fn translation_m(&self) -> Vector {
        self.translation_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_scale_and_angles_are_kept() {
        let r = Registration::new(
            Vector::new(0.1, -0.2, 0.3),
            Vector::new(30.0, -45.0, 120.0),
            2.5,
        )
        .unwrap();
        let (a, b, c) = (
            Point::new(0.01, 0.02, -0.03),
            Point::new(-0.04, 0.0, 0.05),
            Point::new(0.0, 0.07, 0.01),
        );
        let (da, db, dc) = (
            r.point_to_device(&a),
            r.point_to_device(&b),
            r.point_to_device(&c),
        );
        assert!(((da - db).norm() - 2.5 * (a - b).norm()).abs() < 1e-12);
        let cos = |u: Vector, v: Vector| u.dot(&v) / (u.norm() * v.norm());
        assert!((cos(db - da, dc - da) - cos(b - a, c - a)).abs() < 1e-12);
        // A rotation keeps handedness: the triple product scales by s³.
        let triple = |u: Vector, v: Vector, w: Vector| u.cross(&v).dot(&w);
        let before = triple(b - a, c - a, Vector::new(0.3, 0.1, 0.9));
        let after = triple(
            db - da,
            dc - da,
            r.direction_to_device(&Vector::new(0.3, 0.1, 0.9)) * 2.5,
        );
        assert!((after - before * 2.5f64.powi(3)).abs() < 1e-12);
    }

    #[test]
    fn a_quarter_turn_about_z_takes_x_to_y() {
        let r = Registration::new(Vector::zeros(), Vector::new(0.0, 0.0, 90.0), 1.0).unwrap();
        let p = r.point_to_device(&Point::new(1.0, 0.0, 0.0));
        assert!((p - Point::new(0.0, 1.0, 0.0)).norm() < 1e-12, "{p}");
    }

    #[test]
    fn placing_puts_the_point_where_asked() {
        let r = Registration::new(Vector::zeros(), Vector::new(10.0, 20.0, 30.0), 0.5)
            .unwrap()
            .placed_at(&Point::new(0.05, 0.0, 0.0), &Point::new(-0.01, 0.02, 0.03));
        let p = r.point_to_device(&Point::new(0.05, 0.0, 0.0));
        assert!((p - Point::new(-0.01, 0.02, 0.03)).norm() < 1e-12);
    }

    #[test]
    fn every_kind_of_path_maps_onto_its_registered_self() {
        use crate::path::{Circle, Curve, Helix, LineSegment, Path, Polyline};
        let r = Registration::new(
            Vector::new(0.02, 0.01, -0.03),
            Vector::new(15.0, 40.0, -70.0),
            1.7,
        )
        .unwrap();
        let paths: Vec<Path> = vec![
            LineSegment::new(Point::origin(), Point::new(0.1, 0.02, 0.0))
                .unwrap()
                .into(),
            Circle::new(Point::new(0.0, 0.0, 0.01), 0.04, Vector::new(0.0, 1.0, 1.0))
                .unwrap()
                .into(),
            Helix::new(Point::origin(), Vector::z(), 0.03, 0.01, 2.0)
                .unwrap()
                .into(),
            Polyline::new(
                vec![
                    Point::origin(),
                    Point::new(0.05, 0.0, 0.0),
                    Point::new(0.05, 0.04, 0.01),
                ],
                false,
            )
            .unwrap()
            .into(),
        ];
        for path in paths {
            let moved = path.registered(&r).unwrap();
            assert!((moved.length() - 1.7 * path.length()).abs() < 1e-9);
            assert_eq!(moved.is_closed(), path.is_closed());
            for i in 0..=20 {
                let s = path.length() * i as f64 / 20.0;
                let p = r.point_to_device(&path.point(s));
                let d = (moved.point(1.7 * s) - p).norm();
                assert!(
                    d < 1e-9,
                    "{path:?} point {i} is {d} m from where it should map"
                );
            }
        }
    }

    #[test]
    fn bad_values_are_refused_by_name() {
        let e = Registration::new(Vector::zeros(), Vector::zeros(), 0.0).unwrap_err();
        assert!(e.to_string().contains("scale"), "{e}");
        let e =
            Registration::new(Vector::new(f64::NAN, 0.0, 0.0), Vector::zeros(), 1.0).unwrap_err();
        assert!(e.to_string().contains("translation"), "{e}");
        let e = Registration::new(Vector::zeros(), Vector::new(0.0, 400.0, 0.0), 1.0).unwrap_err();
        assert!(e.to_string().contains("rotation"), "{e}");
    }
}
