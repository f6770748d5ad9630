//! A simulated master: a point mass with viscous damping and optional Coulomb friction,
//! integrated between servo ticks with the commanded force held (a sampled-data system).

use vguide_core::path::{Point, Vector};

use crate::error::{SimError, check_non_negative, check_positive};

/// Physical parameters of the simulated device.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceParams {
    /// Effective mass `m`, kg.
    pub mass: f64,
    /// Viscous damping `b_m`, N·s/m.
    pub damping: f64,
    /// Coulomb friction magnitude, N (0 for none).
    pub coulomb_friction: f64,
}

impl DeviceParams {
    /// Checks `mass > 0`, `damping >= 0`, `coulomb_friction >= 0`.
    pub fn validate(&self) -> Result<(), SimError> {
        check_positive("device.mass", self.mass)?;
        check_non_negative("device.damping", self.damping)?;
        check_non_negative("device.coulomb", self.coulomb_friction)?;
        Ok(())
    }
}

/// Below this speed the device may stick under Coulomb friction, m/s.
const STICK_SPEED: f64 = 1e-7;

/// The simulated master's state and dynamics `m ẍ = F − b_m ẋ − f_c(ẋ)`.
#[derive(Debug, Clone)]
pub struct SimDevice {
    params: DeviceParams,
    position: Point,
    velocity: Vector,
    /// The last sub-step's coefficients, reused while the sub-step length stays the same.
    step: Option<LinearStep>,
}

impl SimDevice {
    /// A device at rest or moving, at the given state.
    pub fn new(params: DeviceParams, position: Point, velocity: Vector) -> Result<Self, SimError> {
        params.validate()?;
        Ok(Self {
            params,
            position,
            velocity,
            step: None,
        })
    }

    /// Position, m.
    pub fn position(&self) -> Point {
        self.position
    }
    /// Velocity, m/s.
    pub fn velocity(&self) -> Vector {
        self.velocity
    }
    /// Parameters.
    pub fn params(&self) -> &DeviceParams {
        &self.params
    }

    /// Advances by `dt` seconds with the external force `force` (commanded + hand) held
    /// constant. With Coulomb friction the friction force is re-evaluated at every one of
    /// `substeps` sub-steps. Without it the dynamics are linear and the force is constant,
    /// so the exact solution over the whole tick is taken in one step, whatever
    /// `substeps` says: sub-steps of an exact solution compose to the same motion, and
    /// differ from one step only by rounding.
    pub fn step(&mut self, force: &Vector, dt: f64, substeps: usize) {
        if self.params.coulomb_friction <= 0.0 {
            let (dx, v) = self.linear_step(dt).apply(&self.velocity, force);
            self.position += dx;
            self.velocity = v;
            return;
        }
        let n = substeps.max(1);
        let step = self.linear_step(dt / n as f64);
        for _ in 0..n {
            let f = force - self.friction(force);
            let (dx, v) = step.apply(&self.velocity, &f);
            if v.dot(&self.velocity) < 0.0 {
                // Friction cannot reverse the motion within a sub-step: stop instead.
                self.position += dx * 0.5;
                self.velocity = Vector::zeros();
            } else {
                self.position += dx;
                self.velocity = v;
            }
        }
    }

    /// The exact step's coefficients for a step of `h`, kept while `h` stays the same.
    fn linear_step(&mut self, h: f64) -> LinearStep {
        match self.step {
            Some(step) if step.h == h => step,
            _ => {
                let step = LinearStep::new(self.params.mass, self.params.damping, h);
                self.step = Some(step);
                step
            }
        }
    }

    fn friction(&self, force: &Vector) -> Vector {
        let mu = self.params.coulomb_friction;
        let speed = self.velocity.norm();
        if speed > STICK_SPEED {
            self.velocity * (mu / speed)
        } else {
            let f = force.norm();
            // Static friction balances any force up to `mu`.
            if f <= mu { *force } else { force * (mu / f) }
        }
    }
}

/// Exact displacement and final velocity of `m v̇ = f − b v` over `h`, for constant `f`.
pub fn exact_linear_step(m: f64, b: f64, v0: &Vector, f: &Vector, h: f64) -> (Vector, Vector) {
    LinearStep::new(m, b, h).apply(v0, f)
}

/// The scalar coefficients of [`exact_linear_step`] for one mass, damping and step: worked
/// out once (an `expm1` and a few divisions) and applied each sub-step, with the same
/// arithmetic, so the step is the same to the bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearStep {
    /// The step, s.
    pub h: f64,
    coefficients: Coefficients,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Coefficients {
    /// `b h / m < 1e-6`: the series in `u`, which avoids cancellation when the damping is
    /// negligible.
    Series {
        b: f64,
        h_over_m: f64,
        v_factor: f64,
        half_h2_over_m: f64,
        x_factor: f64,
    },
    /// Written without the terminal velocity f/b, which is huge for light damping and
    /// cancels: 1 − e^{−u} by expm1, and u − (1 − e^{−u}) by its series for small u.
    Exact {
        v_from_v: f64,
        v_from_f: f64,
        x_from_v: f64,
        x_from_f: f64,
    },
}

impl LinearStep {
    /// The coefficients for mass `m`, damping `b` and step `h`.
    pub fn new(m: f64, b: f64, h: f64) -> Self {
        let u = b * h / m;
        let coefficients = if u < 1e-6 {
            Coefficients::Series {
                b,
                h_over_m: h / m,
                v_factor: 1.0 - 0.5 * u,
                half_h2_over_m: h * h / (2.0 * m),
                x_factor: 1.0 - u / 3.0,
            }
        } else {
            let gone = -(-u).exp_m1();
            let excess = if u < 1e-3 {
                u * u * (0.5 - u * (1.0 / 6.0 - u * (1.0 / 24.0 - u / 120.0)))
            } else {
                u - gone
            };
            Coefficients::Exact {
                v_from_v: 1.0 - gone,
                v_from_f: gone / b,
                x_from_v: m / b * gone,
                x_from_f: m / (b * b) * excess,
            }
        };
        Self { h, coefficients }
    }

    /// Displacement and final velocity from velocity `v0` under the constant force `f`.
    pub fn apply(&self, v0: &Vector, f: &Vector) -> (Vector, Vector) {
        match self.coefficients {
            Coefficients::Series {
                b,
                h_over_m,
                v_factor,
                half_h2_over_m,
                x_factor,
            } => {
                let dv = (f - v0 * b) * h_over_m;
                let v = v0 + dv * v_factor;
                let dx = v0 * self.h + (f - v0 * b) * half_h2_over_m * x_factor;
                (dx, v)
            }
            Coefficients::Exact {
                v_from_v,
                v_from_f,
                x_from_v,
                x_from_f,
            } => (v0 * x_from_v + f * x_from_f, v0 * v_from_v + f * v_from_f),
        }
    }
}
