//! Virtual fixtures (method §3–§4 (docs/method.md)): each maps the field, the coupling force on the proxy and
//! the last proxy speed to a proxy admittance law, or (baselines) to a device force.

use crate::error::{CoreError, CoreResult, bounded, non_negative, positive};
use crate::field::FieldSample;
use crate::path::Vector;

/// The virtual coupling between proxy and master, and the proxy's admittance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coupling {
    /// `k_r`, stiffness of the proxy–master spring, N/m.
    pub stiffness: f64,
    /// `b`, damping between the proxy and its environment, N·s/m.
    pub damping: f64,
    /// `k_s`, admittance gain of the proxy, m/(N·s).
    pub admittance: f64,
    /// `b_c`, optional damper in parallel with the spring, N·s/m (0 is the paper's system).
    pub coupling_damping: f64,
}

impl Coupling {
    /// The paper's Table I, with `k_r` converted from N/mm as method §6 reads it.
    pub const TABLE_I: Coupling = Coupling {
        stiffness: 200.0,
        damping: 0.35,
        admittance: 1.0,
        coupling_damping: 0.0,
    };

    /// Checks every gain's range.
    pub fn validate(&self) -> CoreResult<()> {
        // Physical bounds for a hand-held device; inside them the stability check's
        // eigenvalues are well conditioned.
        bounded(
            "stiffness",
            self.stiffness,
            (0.0, false),
            1e7,
            "> 0 and <= 1e7 N/m",
        )?;
        bounded(
            "damping",
            self.damping,
            (0.0, true),
            1e4,
            ">= 0 and <= 1e4 N·s/m",
        )?;
        bounded(
            "admittance",
            self.admittance,
            (0.0, false),
            1e4,
            "> 0 and <= 1e4 m/(N·s)",
        )?;
        bounded(
            "coupling_damping",
            self.coupling_damping,
            (0.0, true),
            1e3,
            ">= 0 and <= 1e3 N·s/m",
        )?;
        Ok(())
    }

    /// Plain proxy admittance `k_s / (1 + k_s b)`, m/(N·s).
    pub fn free_admittance(&self) -> f64 {
        self.admittance / (1.0 + self.admittance * self.damping)
    }
}

/// Parameters of the impedance and active fixtures (paper eqs. 13–15).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedLoopParams {
    /// Track the desired speed (`true`) or push with a constant force (`false`).
    pub speed_guidance: bool,
    /// `k_pf`, proportional gain of the speed loop, N·s/m.
    pub k_pf: f64,
    /// `f_push`, constant push without speed guidance, N.
    pub f_push: f64,
}

impl SpeedLoopParams {
    /// Checks `k_pf >= 0` and `f_push` finite and `>= 0`.
    pub fn validate(&self) -> CoreResult<()> {
        bounded("k_pf", self.k_pf, (0.0, true), 1e4, ">= 0 and <= 1e4 N·s/m")?;
        non_negative("f_push", self.f_push)?;
        Ok(())
    }
}

/// Parameters of the passive fixture (paper eqs. 16–22).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassiveParams {
    /// Shape the gain by the speed error (`true`) or use `k_v` alone (`false`).
    pub speed_guidance: bool,
    /// `k_v`, base gain, dimensionless.
    pub k_v: f64,
    /// `k_sv`, exponent gain, s/m.
    pub k_sv: f64,
    /// `k_τ`, attenuation of non-preferred directions, in (0, 1].
    pub k_tau: f64,
    /// Lower clamp of `k_δ`.
    pub k_delta_min: f64,
    /// Upper clamp of `k_δ`.
    pub k_delta_max: f64,
}

impl PassiveParams {
    /// Table I's gains (`k_v = 1`, `k_sv = 1 s/m`) with speed guidance, `k_τ = 0.25` and
    /// `k_δ` clamped to [0.2, 10] (a floor the sampled loop is stable at: method §5): a starting point to override field by field.
    pub const TABLE_I: PassiveParams = PassiveParams {
        speed_guidance: true,
        k_v: 1.0,
        k_sv: 1.0,
        k_tau: 0.25,
        k_delta_min: 0.2,
        k_delta_max: 10.0,
    };

    /// Checks every range, including `0 < k_delta_min <= k_delta_max`.
    pub fn validate(&self) -> CoreResult<()> {
        positive("k_v", self.k_v)?;
        non_negative("k_sv", self.k_sv)?;
        crate::error::unit_interval("k_tau", self.k_tau)?;
        positive("k_delta_min", self.k_delta_min)?;
        positive("k_delta_max", self.k_delta_max)?;
        if self.k_delta_max < self.k_delta_min {
            return Err(CoreError::OutOfRange {
                name: "k_delta_max",
                value: self.k_delta_max,
                range: ">= k_delta_min",
            });
        }
        Ok(())
    }

    /// The speed gain `k_δ` for desired speed `v_d` and proxy speed `v̂_p`, clamped.
    pub fn speed_gain(&self, desired_speed: f64, proxy_speed: f64) -> f64 {
        if self.speed_guidance {
            (self.k_v * (self.k_sv * (desired_speed - proxy_speed)).exp())
                .clamp(self.k_delta_min, self.k_delta_max)
        } else {
            self.k_v
        }
    }
}

/// A virtual fixture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fixture {
    /// Zero force: the freehand baseline.
    None,
    /// The plain proxy of method §3, no guidance.
    Free,
    /// No proxy: the device is commanded `k_pf (u_d − ẋ_m)` or `f_push δ_d` (eq. 13).
    Impedance(SpeedLoopParams),
    /// A force on the proxy drives it toward the desired velocity (eqs. 14–15).
    Active(SpeedLoopParams),
    /// The admittance is shaped; nothing moves without a hand force (eqs. 16–22).
    Passive(PassiveParams),
}

/// The proxy's velocity law for one tick, in the frame of `δ_d`:
/// `ẋ_p = g∥ f∥ δ_d + g⊥ f⊥ + c∥ δ_d`, with `f` the coupling force on the proxy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProxyLaw {
    /// Admittance along `δ_d`, m/(N·s).
    pub parallel_gain: f64,
    /// Admittance across `δ_d`, m/(N·s).
    pub perpendicular_gain: f64,
    /// Velocity bias along `δ_d`, m/s.
    pub parallel_bias: f64,
}

impl ProxyLaw {
    /// The proxy velocity this law gives for coupling force `f`.
    pub fn velocity(&self, f: &Vector, direction: &Vector) -> Vector {
        let f_par = f.dot(direction);
        let f_perp = f - direction * f_par;
        direction * (self.parallel_gain * f_par + self.parallel_bias)
            + f_perp * self.perpendicular_gain
    }
}

/// `g / (1 + g b)`: an admittance `g` in series with the environment damping `b`.
fn damped(gain: f64, damping: f64) -> f64 {
    gain / (1.0 + gain * damping)
}

impl Fixture {
    /// Checks the fixture's parameters.
    pub fn validate(&self) -> CoreResult<()> {
        match self {
            Fixture::None | Fixture::Free => Ok(()),
            Fixture::Impedance(p) | Fixture::Active(p) => p.validate(),
            Fixture::Passive(p) => p.validate(),
        }
    }

    /// True for the fixtures that move a proxy (`free`, `active`, `passive`).
    pub fn uses_proxy(&self) -> bool {
        matches!(
            self,
            Fixture::Free | Fixture::Active(_) | Fixture::Passive(_)
        )
    }

    /// The proxy law for this tick, from the state at its start: the coupling force on the
    /// proxy `f` and the last proxy speed. `None` for the fixtures without a proxy.
    pub fn proxy_law(
        &self,
        coupling: &Coupling,
        sample: &FieldSample,
        coupling_force: &Vector,
        last_proxy_speed: f64,
    ) -> Option<ProxyLaw> {
        let (k_s, b) = (coupling.admittance, coupling.damping);
        // Computed where an arm uses it: not by the passive fixture's.
        let free = || coupling.free_admittance();
        match self {
            Fixture::None | Fixture::Impedance(_) => None,
            Fixture::Free => Some(ProxyLaw {
                parallel_gain: free(),
                perpendicular_gain: free(),
                parallel_bias: 0.0,
            }),
            Fixture::Active(p) if p.speed_guidance => {
                let den = 1.0 + k_s * (b + p.k_pf);
                Some(ProxyLaw {
                    parallel_gain: k_s / den,
                    perpendicular_gain: free(),
                    parallel_bias: k_s * p.k_pf * sample.desired_speed / den,
                })
            }
            Fixture::Active(p) => Some(ProxyLaw {
                parallel_gain: free(),
                perpendicular_gain: free(),
                parallel_bias: free() * p.f_push * sample.push_factor,
            }),
            Fixture::Passive(p) => {
                let k_delta = p.speed_gain(sample.desired_speed, last_proxy_speed);
                let g = k_s * k_delta;
                let forward = coupling_force.dot(&sample.direction) >= 0.0;
                let g_par = if forward { g } else { g * p.k_tau };
                Some(ProxyLaw {
                    parallel_gain: damped(g_par, b),
                    perpendicular_gain: damped(g * p.k_tau, b),
                    parallel_bias: 0.0,
                })
            }
        }
    }

    /// The device force of the fixtures without a proxy (`none`, `impedance`), N.
    pub fn direct_force(&self, sample: &FieldSample, master_velocity: &Vector) -> Option<Vector> {
        match self {
            Fixture::None => Some(Vector::zeros()),
            Fixture::Impedance(p) if p.speed_guidance => {
                Some((sample.desired_velocity() - master_velocity) * p.k_pf)
            }
            Fixture::Impedance(p) => {
                Some(sample.direction.as_ref() * (p.f_push * sample.push_factor))
            }
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::Point;
    use nalgebra::Unit;

    /// A field sample along `direction` with the given push factor (an open path's end
    /// ramp below 1), desired speed 0.1 m/s.
    fn sample(direction: Vector, push_factor: f64) -> FieldSample {
        let direction = Unit::new_normalize(direction);
        FieldSample {
            s: 0.0,
            nearest: Point::origin(),
            tangent: direction,
            correction: Vector::zeros(),
            direction,
            desired_speed: 0.1,
            push_factor,
        }
    }

    #[test]
    fn a_law_moves_the_proxy_by_its_gains_along_and_across_the_direction() {
        let law = ProxyLaw {
            parallel_gain: 0.5,
            perpendicular_gain: 0.25,
            parallel_bias: 0.1,
        };
        // δ_d = (0.6, 0.8, 0): f∥ = 3.6 N and f⊥ = (−0.16, 0.12, −1) N, so
        // ẋ_p = (0.5 × 3.6 + 0.1) δ_d + 0.25 f⊥ = (1.10, 1.55, −0.25) m/s.
        let v = law.velocity(&Vector::new(2.0, 3.0, -1.0), &Vector::new(0.6, 0.8, 0.0));
        assert!((v - Vector::new(1.10, 1.55, -0.25)).norm() < 1e-12, "{v}");
    }

    #[test]
    fn the_push_without_speed_guidance_fades_with_the_end_ramp() {
        let push = SpeedLoopParams {
            speed_guidance: false,
            k_pf: 0.0,
            f_push: 2.0,
        };
        let law = Fixture::Active(push)
            .proxy_law(
                &Coupling::TABLE_I,
                &sample(Vector::x(), 0.25),
                &Vector::zeros(),
                0.0,
            )
            .unwrap();
        // k_s / (1 + k_s b) = 1 / 1.35 m/(N·s), times 2 N, times a quarter.
        assert!((law.parallel_bias - 0.5 / 1.35).abs() < 1e-12, "{law:?}");
        // The impedance fixture's push is the force itself: 2 N times a quarter.
        let force = Fixture::Impedance(push)
            .direct_force(&sample(Vector::y(), 0.25), &Vector::zeros())
            .unwrap();
        assert!(
            (force - Vector::new(0.0, 0.5, 0.0)).norm() < 1e-12,
            "{force}"
        );
    }

    #[test]
    fn equal_clamps_of_k_delta_are_valid_and_crossed_ones_are_not() {
        let fixed = PassiveParams {
            k_delta_min: 2.0,
            k_delta_max: 2.0,
            ..PassiveParams::TABLE_I
        };
        assert!(fixed.validate().is_ok());
        let crossed = PassiveParams {
            k_delta_max: 1.5,
            ..fixed
        };
        let e = crossed.validate().unwrap_err().to_string();
        assert!(e.contains("k_delta_max") && e.contains("1.5"), "{e}");
    }
}
