//! Gravity compensation of the master: the force that holds the stylus against its own
//! weight, as a constant or as an affine function of the position,
//! `f_g(x) = c + G x`, and its least-squares fit from the forces that held the stylus
//! still at a few poses.
//!
//! The compensation is added to the controller's force before the safety supervisor, so
//! the force limit applies to the sum, and it is logged (`fg_*`).

use nalgebra::{Matrix3, SMatrix, SVector};

use crate::error::{CoreError, CoreResult};
use crate::path::{Point, Vector};

/// The largest compensation accepted, N: a stylus, not an arm.
pub const MAX_COMPENSATION_N: f64 = 10.0;

/// The force that cancels gravity on the master at a position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravityModel {
    /// `c`, N.
    pub constant: Vector,
    /// `G`, N/m (zero for a constant model).
    pub gradient: Matrix3<f64>,
}

impl GravityModel {
    /// A constant compensation `c`, N.
    pub fn constant(c: Vector) -> CoreResult<Self> {
        Self::affine(c, Matrix3::zeros())
    }

    /// `c + G x`, checked: every entry finite, `|c| <= MAX_COMPENSATION_N`.
    pub fn affine(constant: Vector, gradient: Matrix3<f64>) -> CoreResult<Self> {
        if !constant
            .iter()
            .chain(gradient.iter())
            .all(|v| v.is_finite())
        {
            return Err(CoreError::OutOfRange {
                name: "gravity_compensation",
                value: f64::NAN,
                range: "finite numbers",
            });
        }
        if constant.norm() > MAX_COMPENSATION_N {
            return Err(CoreError::OutOfRange {
                name: "gravity_compensation",
                value: constant.norm(),
                range: "at most 10 N",
            });
        }
        Ok(Self { constant, gradient })
    }

    /// The compensating force at `x`, N.
    pub fn force(&self, x: &Point) -> Vector {
        self.constant + self.gradient * x.coords
    }

    /// The least-squares model from `(pose, holding force)` pairs: the affine model when the
    /// poses span three dimensions (at least four, not coplanar), else the constant one (the
    /// mean force). `None` without any pair.
    pub fn fit(samples: &[(Point, Vector)]) -> Option<Self> {
        if samples.is_empty() {
            return None;
        }
        let n = samples.len() as f64;
        let mean = samples.iter().map(|(_, f)| f).sum::<Vector>() / n;
        let constant_only = Self::constant(mean).ok();
        if samples.len() < 4 {
            return constant_only;
        }
        // Normal equations of [1, x, y, z] → f, one right-hand side per force axis.
        let mut ata = SMatrix::<f64, 4, 4>::zeros();
        let mut atb = SMatrix::<f64, 4, 3>::zeros();
        for (x, f) in samples {
            let row = SVector::<f64, 4>::new(1.0, x.x, x.y, x.z);
            ata += row * row.transpose();
            atb += row * f.transpose();
        }
        // Poses that do not span three dimensions leave the system singular.
        let scale = ata.diagonal().max().max(1e-300);
        let Some(solution) = ata
            .lu()
            .solve(&atb)
            .filter(|_| ata.determinant().abs() > 1e-12 * scale.powi(4))
        else {
            return constant_only;
        };
        let constant = Vector::new(solution[(0, 0)], solution[(0, 1)], solution[(0, 2)]);
        let gradient = solution.fixed_view::<3, 3>(1, 0).transpose();
        Self::affine(constant, gradient).ok().or(constant_only)
    }
}
