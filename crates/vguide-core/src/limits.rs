//! Force limits and the faults the controller latches.

use crate::error::{CoreResult, positive};
use crate::path::Vector;

/// Saturates a force's magnitude, keeping its direction.
///
/// ```
/// use vguide_core::limits::ForceLimit;
/// use vguide_core::path::Vector;
/// let limit = ForceLimit::new(3.0).unwrap();
/// let (f, saturated) = limit.saturate(&Vector::new(6.0, 8.0, 0.0));
/// assert!(saturated && (f - Vector::new(1.8, 2.4, 0.0)).norm() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceLimit {
    max_force_n: f64,
}

impl ForceLimit {
    /// A limit of `max_force_n` newtons (finite, `> 0`).
    pub fn new(max_force_n: f64) -> CoreResult<Self> {
        Ok(Self {
            max_force_n: positive("max_force", max_force_n)?,
        })
    }

    /// The limit, N.
    pub fn max_force(&self) -> f64 {
        self.max_force_n
    }

    /// The force scaled down to the limit if needed, and whether it was.
    /// A non-finite force maps to zero (and counts as saturated).
    pub fn saturate(&self, force: &Vector) -> (Vector, bool) {
        let n = force.norm();
        if !n.is_finite() {
            (Vector::zeros(), true)
        } else if n > self.max_force_n {
            (force * (self.max_force_n / n), true)
        } else {
            (*force, false)
        }
    }
}

/// Why the controller stopped commanding force. Latched until [`reset`](crate::controller::Controller::reset).
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Fault {
    /// An input of the tick was NaN or infinite.
    #[error("non-finite input: {quantity}")]
    NonFiniteInput {
        /// Which input (`master position`, `master velocity`, `period`).
        quantity: &'static str,
    },
    /// The servo period was not positive.
    #[error("servo period must be > 0")]
    InvalidPeriod,
    /// The computed force (or proxy state) was NaN or infinite.
    #[error("non-finite {quantity} computed")]
    NonFiniteOutput {
        /// Which quantity went non-finite.
        quantity: &'static str,
    },
}

/// True when every coordinate is finite. `c · 0` is ±0 for a finite `c` and NaN for an
/// infinite or NaN one, and a sum with a NaN in it is NaN, so one comparison answers for all
/// three: no branch per coordinate (checks that run several times a servo tick).
pub(crate) fn all_finite(v: &Vector) -> bool {
    all_finite_each([v])
}

/// True when every coordinate of every vector is finite, by one comparison for them all
/// (as [`all_finite`]).
pub(crate) fn all_finite_each<const N: usize>(vs: [&Vector; N]) -> bool {
    vs.iter()
        .map(|v| v.x * 0.0 + v.y * 0.0 + v.z * 0.0)
        .sum::<f64>()
        == 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_finite_agrees_with_testing_each_coordinate() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -2.5e-3,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 4.0, // subnormal
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        for &x in &values {
            for &y in &values {
                for &z in &values {
                    let v = Vector::new(x, y, z);
                    let each = x.is_finite() && y.is_finite() && z.is_finite();
                    assert_eq!(all_finite(&v), each, "{v:?}");
                }
            }
        }
    }

    #[test]
    fn saturation_keeps_the_limit_and_flags_only_what_it_clipped() {
        let limit = ForceLimit::new(3.3).unwrap();
        assert_eq!(limit.max_force(), 3.3);
        // Exactly at the limit: passed through, not flagged.
        let at = Vector::new(3.3, 0.0, 0.0);
        assert_eq!(limit.saturate(&at), (at, false));
        // Above: scaled to the limit along its direction, flagged.
        let (f, clipped) = limit.saturate(&Vector::new(0.0, 6.6, 0.0));
        assert!(clipped && (f - Vector::new(0.0, 3.3, 0.0)).norm() < 1e-12);
        // Not finite: zero, flagged.
        assert_eq!(
            limit.saturate(&Vector::new(f64::NAN, 0.0, 0.0)),
            (Vector::zeros(), true)
        );
        assert!(ForceLimit::new(0.0).is_err() && ForceLimit::new(f64::INFINITY).is_err());
    }
}
