//! Hand-force inputs `f_h(t)`: scripted stand-ins for an operator.

use std::f64::consts::TAU;

use std::sync::Arc;

use nalgebra::Unit;
use vguide_core::path::{Curve, Path, Point, Vector};
use vguide_core::tracking::{Tracker, TrackingConfig};
use vguide_device::probe::VectorCell;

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
    /// A hand led by a pointer: a spring and damper from the master to a target point
    /// stored from another thread (the trainer's mouse), saturated at `max_force`. No
    /// target stored (NaN) means the hand lets go.
    Pointer(Box<PointerHand>),
    /// The experiments' simulated operator (`crate::operator`): it drives the device along
    /// the path at the speed it believes, reacts to the force it feels, and stops at an
    /// open path's end.
    Operator(Box<crate::operator::Operator>),
    /// Samples `(t, f)` interpolated linearly, held at the ends.
    Table {
        /// Strictly increasing times, s.
        t: Vec<f64>,
        /// Forces, N.
        f: Vec<Vector>,
    },
}

/// The pointer-led hand's state.
#[derive(Debug, Clone)]
pub struct PointerHand {
    /// The target, device frame, m.
    pub target_m: Arc<VectorCell>,
    /// N/m.
    pub stiffness: f64,
    /// N·s/m.
    pub damping: f64,
    /// N.
    pub max_force: f64,
    /// The previous call's time and master position, for the velocity.
    last: Option<(f64, Point)>,
}

impl PointerHand {
    /// A hand with no target yet.
    pub fn new(stiffness: f64, damping: f64, max_force: f64) -> Self {
        Self {
            target_m: Arc::new(VectorCell::default()),
            stiffness,
            damping,
            max_force,
            last: None,
        }
    }

    fn force(&mut self, t: f64, x: &Point) -> Vector {
        let velocity = match self.last {
            Some((t0, x0)) if t > t0 => (x - x0) / (t - t0),
            _ => Vector::zeros(),
        };
        self.last = Some((t, *x));
        let target = self.target_m.load();
        if !target.iter().all(|v| v.is_finite()) {
            return Vector::zeros();
        }
        let f = (Point::from(target) - x) * self.stiffness - velocity * self.damping;
        let norm = f.norm();
        if norm > self.max_force {
            f * (self.max_force / norm)
        } else {
            f
        }
    }
}

impl HandInput {
    /// The target cell of a pointer-led hand.
    pub fn pointer(&self) -> Option<Arc<VectorCell>> {
        match self {
            HandInput::Pointer(hand) => Some(hand.target_m.clone()),
            _ => None,
        }
    }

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

    /// The hand force at time `t` for a master at `x` moving at `v` while the device's
    /// motors push with `device_force`, on `path`, N. Only the operator feels the device;
    /// the scripted inputs are [`force`](Self::force).
    pub fn force_felt(
        &mut self,
        t: f64,
        x: &Point,
        v: &Vector,
        device_force: &Vector,
        path: &Path,
    ) -> Vector {
        match self {
            HandInput::Operator(operator) => {
                if !operator.pass_started() {
                    operator.start_pass(path, x);
                }
                operator.force(path, x, v, device_force)
            }
            _ => self.force(t, x, path),
        }
    }

    /// The hand force at time `t` for a master at `x`, on `path`, N (the operator, which
    /// needs what it feels, gets no force from the device here).
    pub fn force(&mut self, t: f64, x: &Point, path: &Path) -> Vector {
        match self {
            HandInput::None => Vector::zeros(),
            HandInput::Operator(_) => {
                self.force_felt(t, x, &Vector::zeros(), &Vector::zeros(), path)
            }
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
            HandInput::Pointer(hand) => hand.force(t, x),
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
