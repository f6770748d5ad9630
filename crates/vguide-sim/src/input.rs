//! Hand-force inputs `f_h(t)`: scripted stand-ins for an operator.

use std::f64::consts::TAU;

use nalgebra::Unit;
use vguide_core::path::{Curve, Path, Point, Vector};
use vguide_core::tracking::{Tracker, TrackingConfig};

/// A scripted hand force, evaluated once per servo tick and held over it.
#[derive(Debug, Clone)]
pub enum HandInput {
    /// No hand force (the hand lets go).
    None,
    /// `magnitude · direction` from `start` on.
    Step {
        /// N.
        magnitude: f64,
        /// Unit direction.
        direction: Unit<Vector>,
        /// s.
        start: f64,
    },
    /// Rises linearly from 0 at `start` to `magnitude` at `start + duration`, then holds.
    Ramp {
        /// N.
        magnitude: f64,
        /// Unit direction.
        direction: Unit<Vector>,
        /// s.
        start: f64,
        /// Rise time, s (> 0).
        duration: f64,
    },
    /// `magnitude · sin(2π f (t − start) + phase) · direction` from `start` on.
    Sinusoid {
        /// Amplitude, N.
        magnitude: f64,
        /// Unit direction.
        direction: Unit<Vector>,
        /// s.
        start: f64,
        /// Hz.
        frequency: f64,
        /// rad.
        phase: f64,
    },
    /// A constant `magnitude` along the path tangent at the master's (tracked) nearest
    /// point, from `start` on.
    Tangent {
        /// N.
        magnitude: f64,
        /// s.
        start: f64,
        /// The operator's own tracker, so that it follows a self-crossing path branch by
        /// branch.
        tracker: Box<Tracker>,
    },
    /// Samples `(t, f)` interpolated linearly, held at the ends.
    Table {
        /// Strictly increasing times, s.
        t: Vec<f64>,
        /// Forces, N.
        f: Vec<Vector>,
    },
}

impl HandInput {
    /// A `tangent` input with a fresh tracker.
    pub fn tangent(
        magnitude: f64,
        start: f64,
        tracking: TrackingConfig,
    ) -> Result<Self, vguide_core::error::CoreError> {
        Ok(HandInput::Tangent {
            magnitude,
            start,
            tracker: Box::new(Tracker::new(tracking)?),
        })
    }

    /// The hand force at time `t` for a master at `x`, on `path`, N.
    pub fn force(&mut self, t: f64, x: &Point, path: &Path) -> Vector {
        match self {
            HandInput::None => Vector::zeros(),
            HandInput::Step {
                magnitude,
                direction,
                start,
            } => {
                if t >= *start {
                    direction.as_ref() * *magnitude
                } else {
                    Vector::zeros()
                }
            }
            HandInput::Ramp {
                magnitude,
                direction,
                start,
                duration,
            } => {
                let u = ((t - *start) / *duration).clamp(0.0, 1.0);
                direction.as_ref() * (*magnitude * u)
            }
            HandInput::Sinusoid {
                magnitude,
                direction,
                start,
                frequency,
                phase,
            } => {
                if t < *start {
                    Vector::zeros()
                } else {
                    direction.as_ref()
                        * (*magnitude * (TAU * *frequency * (t - *start) + *phase).sin())
                }
            }
            HandInput::Tangent {
                magnitude,
                start,
                tracker,
            } => {
                let p = tracker.update(path, x);
                if t >= *start {
                    path.tangent(p.s).as_ref() * *magnitude
                } else {
                    Vector::zeros()
                }
            }
            HandInput::Table { t: ts, f } => {
                let i = ts.partition_point(|&x| x <= t);
                if i == 0 {
                    f[0]
                } else if i == ts.len() {
                    f[f.len() - 1]
                } else {
                    let u = (t - ts[i - 1]) / (ts[i] - ts[i - 1]);
                    f[i - 1] * (1.0 - u) + f[i] * u
                }
            }
        }
    }
}
