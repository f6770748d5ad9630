//! Gravity compensation of the master: the force that holds the stylus against its own
//! weight, as a constant or as an affine function of the position,
//! `f_g(x) = c + G x`, and its least-squares fit from the forces that held the stylus
//! still at a few poses.
//!
//! The compensation is added to the controller's force before the safety supervisor, so
//! the force limit applies to the sum, and it is logged (`fg_*`).

use nalgebra::Matrix3;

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
        // Centred: f − f̄ = G (x − x̄), so G = Sᵀ C⁻¹ with C the poses' scatter and S
        // their cross-scatter with the forces; c = f̄ − G x̄.
        let x_mean = samples.iter().map(|(x, _)| x.coords).sum::<Vector>() / n;
        let mut c = Matrix3::<f64>::zeros();
        let mut cross = Matrix3::<f64>::zeros();
        for (x, f) in samples {
            let dx = x.coords - x_mean;
            c += dx * dx.transpose();
            cross += dx * (f - mean).transpose();
        }
        // Poses that do not span three dimensions (coplanar, collinear) leave C singular.
        let eig = c.symmetric_eigenvalues();
        let spans = eig.min() > 1e-9 * eig.max().max(f64::MIN_POSITIVE);
        if !spans {
            return constant_only;
        }
        let Some(c_inv) = c.try_inverse() else {
            return constant_only;
        };
        let gradient = cross.transpose() * c_inv;
        let constant = mean - gradient * x_mean;
        Self::affine(constant, gradient).ok().or(constant_only)
    }
}
