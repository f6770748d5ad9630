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
}

impl SimDevice {
    /// A device at rest or moving, at the given state.
    pub fn new(params: DeviceParams, position: Point, velocity: Vector) -> Result<Self, SimError> {
        params.validate()?;
        Ok(Self {
            params,
            position,
            velocity,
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
    /// constant. Without Coulomb friction each sub-step is the exact solution of the linear
    /// dynamics, so `substeps = 1` is already exact; with friction the friction force is
    /// re-evaluated at every sub-step.
    pub fn step(&mut self, force: &Vector, dt: f64, substeps: usize) {
        let n = substeps.max(1);
        let h = dt / n as f64;
        for _ in 0..n {
            let f = force - self.friction(force);
            let (dx, v) =
                exact_linear_step(self.params.mass, self.params.damping, &self.velocity, &f, h);
            if self.params.coulomb_friction > 0.0 && v.dot(&self.velocity) < 0.0 {
                // Friction cannot reverse the motion within a sub-step: stop instead.
                self.position += dx * 0.5;
                self.velocity = Vector::zeros();
            } else {
                self.position += dx;
                self.velocity = v;
            }
        }
    }

    fn friction(&self, force: &Vector) -> Vector {
        let mu = self.params.coulomb_friction;
        if mu == 0.0 {
            return Vector::zeros();
        }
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
    let u = b * h / m;
    if u < 1e-6 {
        // Series in u avoids cancellation when the damping is negligible.
        let dv = (f - v0 * b) * (h / m);
        let v = v0 + dv * (1.0 - 0.5 * u);
        let dx = v0 * h + (f - v0 * b) * (h * h / (2.0 * m)) * (1.0 - u / 3.0);
        return (dx, v);
    }
    // Written without the terminal velocity f/b, which is huge for light damping and
    // cancels: 1 − e^{−u} by expm1, and u − (1 − e^{−u}) by its series for small u.
    let gone = -(-u).exp_m1();
    let excess = if u < 1e-3 {
        u * u * (0.5 - u * (1.0 / 6.0 - u * (1.0 / 24.0 - u / 120.0)))
    } else {
        u - gone
    };
    let v = v0 * (1.0 - gone) + f * (gone / b);
    let dx = v0 * (m / b * gone) + f * (m / (b * b) * excess);
    (dx, v)
}
