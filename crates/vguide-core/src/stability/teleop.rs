//! The slave's loops (teleoperation through the proxy, `crate::teleop`), checked like the
//! master's.
//!
//! - **The second spring on the arm.** A spring `K_s` and damper `B_s`, their force held
//!   over the tick, on the arm's mass and damping: the master's one-tick map with a proxy
//!   that does not move (admittance 0), so its spectral radius says whether the arm settles
//!   on a set-point. With no damping anywhere the held spring is marginal (radius 1) for
//!   `K_s T² / m < 4` with the current state, and grows beyond.
//! - **The contact force reflected onto the proxy.** In contact with a wall of stiffness
//!   `k_w`, a proxy displacement `Δx_p` moves the set-point by `scale · Δx_p` and, once
//!   settled, the contact force by `k_c · scale · Δx_p` with `k_c = K_s k_w / (K_s + k_w)`
//!   (the two springs in series). The proxy, an admittance `a`, then integrates a reflected
//!   stiffness `k_f = force_scale · scale · k_c` through the loop's delay `τ` (a tick, plus
//!   the tremor filter's lag). `ẋ = −a k_f x(t − τ)` is stable exactly when
//!   `a k_f τ < π/2`: the check reports `a k_f τ / (π/2)`, a margin above 1 meaning the
//!   contact oscillates. It leaves out the master's spring on the proxy and the arm's own
//!   lag, so it is an estimate, given as a warning.

use crate::fixture::{Coupling, Fixture};
use crate::stability::{
    AxisFeedback, SampledDevice, UNSTABLE_ABOVE, largest_stable, worst_case_axes,
};

/// The arm and its second spring, per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlaveLoop {
    /// The arm, its sampling and delay.
    pub arm: SampledDevice,
    /// `K_s`, N/m.
    pub stiffness: f64,
    /// `B_s`, N·s/m.
    pub damping: f64,
}

impl SlaveLoop {
    fn feedback(&self, stiffness: f64) -> AxisFeedback {
        AxisFeedback::Proxy {
            admittance: 0.0,
            stiffness,
            coupling_damping: self.damping,
        }
    }

    /// The spectral radius of the arm's one-tick map on a fixed set-point.
    pub fn radius(&self) -> f64 {
        self.arm.spectral_radius(self.feedback(self.stiffness))
    }

    /// Whether the arm settles (radius at most [`UNSTABLE_ABOVE`]).
    pub fn is_stable(&self) -> bool {
        self.radius() <= UNSTABLE_ABOVE
    }

    /// The largest stable `K_s` up to `hi`, where the loop is stable at a vanishing one and
    /// not at `hi`.
    pub fn stiffness_limit(&self, hi: f64) -> Option<f64> {
        let stable = |k: f64| self.arm.spectral_radius(self.feedback(k)) <= UNSTABLE_ABOVE;
        let lo = hi * 1e-9;
        (stable(lo) && !stable(hi)).then(|| largest_stable(lo, hi, stable))
    }
}

/// The contact force reflected onto the proxy, per the wall's normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReflectionLoop {
    /// `K_s`, N/m.
    pub spring: f64,
    /// `k_w`, N/m.
    pub wall: f64,
    /// Slave displacement per proxy displacement.
    pub scale: f64,
    /// The share of the contact force reflected.
    pub force_scale: f64,
    /// The proxy's largest admittance, m/(N·s).
    pub admittance: f64,
    /// The loop's delay, s: a tick plus the tremor filter's lag.
    pub delay_s: f64,
}

impl ReflectionLoop {
    /// `k_f = force_scale · scale · K_s k_w / (K_s + k_w)`, N/m.
    pub fn reflected_stiffness(&self) -> f64 {
        self.force_scale * self.scale * self.spring * self.wall / (self.spring + self.wall)
    }

    /// `a k_f τ / (π/2)`: above 1, the delayed loop oscillates.
    pub fn margin(&self) -> f64 {
        self.admittance * self.reflected_stiffness() * self.delay_s / std::f64::consts::FRAC_PI_2
    }

    /// The `force_scale` at which the margin is 1 (infinite where nothing is reflected).
    pub fn force_scale_limit(&self) -> f64 {
        let per_unit = ReflectionLoop {
            force_scale: 1.0,
            ..*self
        }
        .margin();
        if per_unit > 0.0 {
            1.0 / per_unit
        } else {
            f64::INFINITY
        }
    }
}

/// The proxy's largest admittance over the fixture's worst-case axes, m/(N·s) (0 where the
/// fixture has no proxy).
pub fn largest_admittance(fixture: &Fixture, coupling: &Coupling, max_desired_speed: f64) -> f64 {
    worst_case_axes(fixture, coupling, max_desired_speed)
        .iter()
        .map(|axis| match axis {
            AxisFeedback::Proxy { admittance, .. } => *admittance,
            _ => 0.0,
        })
        .fold(0.0, f64::max)
}
