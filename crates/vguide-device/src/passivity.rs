//! The passivity observer and controller at the device port (Hannaford and Ryu, 2002),
//! a layer after the supervisor, usable with every fixture and backend.
//!
//! With the force `f_k` held over tick `k` while the master moves from `x_k` to
//! `x_{k+1}`, the energy the controller delivers to the device in that tick is exactly
//! `ΔW_k = f_k · (x_{k+1} − x_k)` (the sampled-data form: positions at ticks, no
//! velocity estimate). The observer keeps `E_obs(n) = −Σ_{k<n} ΔW_k`: the energy the
//! device has put into the controller. A controller that starts with nothing stored is
//! passive at the port while `E_obs ≥ 0`.
//!
//! The controller, when on, acts in two ways in a tick that starts with `E_obs < 0`:
//!
//! - an adaptive damper `−α v`, `α = −E_obs / (T |v|²)` bounded by `max_damping`, which
//!   dissipates what the loop generated when the motion is slow against the tick;
//! - a force scale `β ∈ [0, 1]` on everything it sends, halved after each tick that
//!   delivered energy while `E_obs < 0`. In a chatter at the sampling frequency the
//!   velocity at a tick's start says little about the tick's displacement, so no damper on
//!   it can cancel the exchange, and a strong one adds to it; what ends such a loop is
//!   less force. Halving bounds the deficit: after the first generating tick at most the
//!   sum of a halving series more, twice one tick's exchange. `β` recovers toward 1 over
//!   [`RECOVER_S`] once `E_obs ≥ 0` again (the user has put energy back).

use vguide_core::path::{Point, Vector};

/// What the layer does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PassivityMode {
    /// Observe only: the energy is logged, the force untouched.
    #[default]
    Observe,
    /// Observe, and damp whatever energy the loop generated.
    Control,
}

/// One tick of the layer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassivityOutput {
    /// The force to send, N (the input plus the controller's damping, re-saturated).
    pub force: Vector,
    /// `E_obs` at the start of this tick, J.
    pub energy_j: f64,
    /// The controller's damping `α` this tick, N·s/m (0 when it did not act).
    pub damping: f64,
    /// The controller's force scale `β` this tick (1 when it did not act).
    pub scale: f64,
}

/// The observer and controller.
#[derive(Debug, Clone, PartialEq)]
pub struct PassivityObserver {
    mode: PassivityMode,
    max_damping: f64,
    energy_j: f64,
    scale: f64,
    last: Option<(Point, Vector)>,
}

/// Time the force scale takes to recover from 0 to 1 once the port is passive again, s.
pub const RECOVER_S: f64 = 0.5;

/// Speeds below this are treated as rest: no damping can dissipate there, m/s.
const REST_M_PER_S: f64 = 1e-6;

impl PassivityObserver {
    /// A layer in `mode`, its damping bounded by `max_damping` N·s/m.
    pub fn new(mode: PassivityMode, max_damping: f64) -> Self {
        Self {
            mode,
            max_damping,
            energy_j: 0.0,
            scale: 1.0,
            last: None,
        }
    }

    /// The energy the device has put into the controller so far, J.
    pub fn energy_j(&self) -> f64 {
        self.energy_j
    }

    /// Starts over (after a reset: the stored energy is forgotten, not the motion).
    pub fn clear(&mut self) {
        self.energy_j = 0.0;
        self.scale = 1.0;
        self.last = None;
    }

    /// One tick: `position` and `velocity` read at its start, `force` the supervisor's
    /// (already saturated to `limit_n`), `dt` the period. Allocation-free.
    pub fn step(
        &mut self,
        position: &Point,
        velocity: &Vector,
        force: Vector,
        dt: f64,
        limit_n: f64,
    ) -> PassivityOutput {
        let mut delivered = 0.0;
        if let Some((x, f)) = self.last {
            delivered = f.dot(&(position - x));
            if delivered.is_finite() {
                self.energy_j -= delivered;
            }
        }
        let speed2 = velocity.norm_squared();
        let mut damping = 0.0;
        let mut out = force;
        if self.mode == PassivityMode::Control {
            if self.energy_j < 0.0 && delivered > 0.0 {
                self.scale *= 0.5;
            } else if self.energy_j >= 0.0 && dt > 0.0 {
                self.scale = (self.scale + dt / RECOVER_S).min(1.0);
            }
            if self.energy_j < 0.0 && speed2 > REST_M_PER_S * REST_M_PER_S && dt > 0.0 {
                damping = (-self.energy_j / (dt * speed2)).min(self.max_damping);
                out -= velocity * damping;
            }
            out *= self.scale;
            let n = out.norm();
            if n > limit_n && n.is_finite() {
                out *= limit_n / n;
            }
        }
        if !out.iter().all(|c| c.is_finite()) {
            out = Vector::zeros();
        }
        self.last = Some((*position, out));
        PassivityOutput {
            force: out,
            energy_j: self.energy_j,
            damping,
            scale: self.scale,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_observer_sums_the_held_force_times_the_displacement() {
        let mut p = PassivityObserver::new(PassivityMode::Observe, 10.0);
        let v = Vector::zeros();
        p.step(&Point::origin(), &v, Vector::new(1.0, 0.0, 0.0), 1e-3, 10.0);
        // 1 N held over 2 mm along x: 2 mJ delivered.
        let out = p.step(
            &Point::new(0.002, 0.0, 0.0),
            &v,
            Vector::new(0.0, 2.0, 0.0),
            1e-3,
            10.0,
        );
        assert!((out.energy_j + 0.002).abs() < 1e-15);
        // 2 N along y held while moving along x: no work.
        let out = p.step(
            &Point::new(0.003, 0.0, 0.0),
            &v,
            Vector::zeros(),
            1e-3,
            10.0,
        );
        assert!((out.energy_j + 0.002).abs() < 1e-15);
        assert_eq!(out.damping, 0.0, "observe only");
    }

    #[test]
    fn the_controller_damps_exactly_the_deficit_within_its_bound() {
        let mut p = PassivityObserver::new(PassivityMode::Control, 50.0);
        let v = Vector::new(0.1, 0.0, 0.0);
        p.step(&Point::origin(), &v, Vector::new(1.0, 0.0, 0.0), 1e-3, 10.0);
        let out = p.step(&Point::new(1e-4, 0.0, 0.0), &v, Vector::zeros(), 1e-3, 10.0);
        // Deficit 1e-4 J; α = 1e-4 / (1e-3 · 0.01) = 10 N·s/m, a force of −1 N along x,
        // scaled by 1/2 since the tick before delivered energy.
        assert!((out.damping - 10.0).abs() < 1e-9, "{}", out.damping);
        assert_eq!(out.scale, 0.5);
        assert!((out.force.x + 0.5).abs() < 1e-9, "{}", out.force.x);
        // Over the next 0.1 mm that force takes back half the deficit.
        let out = p.step(&Point::new(2e-4, 0.0, 0.0), &v, Vector::zeros(), 1e-3, 10.0);
        assert!((out.energy_j + 0.5e-4).abs() < 1e-15, "{}", out.energy_j);
        // That tick dissipated, so the scale holds; the damping asks for the rest.
        assert_eq!(out.scale, 0.5);
        assert!((out.damping - 5.0).abs() < 1e-9, "{}", out.damping);
    }

    #[test]
    fn the_scale_halves_on_each_generating_tick_in_deficit_and_recovers_when_passive() {
        let mut p = PassivityObserver::new(PassivityMode::Control, 0.0);
        let (v, push) = (Vector::zeros(), Vector::new(1.0, 0.0, 0.0));
        let mut x = 0.0;
        let mut scales = Vec::new();
        for _ in 0..4 {
            let out = p.step(&Point::new(x, 0.0, 0.0), &v, push, 1e-3, 10.0);
            scales.push(out.scale);
            // The device moves along the force: every tick delivers energy.
            x += 1e-3;
        }
        assert_eq!(scales, [1.0, 0.5, 0.25, 0.125]);
        // Pushed back against the force (the user puts energy in), the port is passive
        // again, and the scale climbs back by dt / RECOVER_S per tick.
        let out = p.step(&Point::new(x - 0.03, 0.0, 0.0), &v, push, 1e-3, 10.0);
        assert!(out.energy_j >= 0.0, "{}", out.energy_j);
        assert!(
            (out.scale - (0.125 + 1e-3 / RECOVER_S)).abs() < 1e-12,
            "{}",
            out.scale
        );
        assert!(
            (out.force.x - out.scale).abs() < 1e-12,
            "the force is scaled"
        );
    }
}
