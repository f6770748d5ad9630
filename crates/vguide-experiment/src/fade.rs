//! Guidance as needed: the `fading` condition's schedule. A level `λ ∈ [0, 1]` scales the
//! fixture's guidance, `k_τ → 1 − λ (1 − k_τ)`, `k_sv → λ k_sv` (passive) and
//! `k_pf → λ k_pf` (impedance, active); at `λ = 0` the passive fixture is a plain isotropic
//! proxy. The level starts at 1; after each training trial it falls by `fading_step` when
//! the trial's Err is at most `fading_threshold` times the subject's first trial's, and
//! rises by the same step when it is above.

use vguide_core::fixture::Fixture;
use vguide_sim::Scenario;

use crate::config::ProtocolTable;
use crate::error::ExperimentError;

/// The fixture's guidance scaled to `level`.
pub fn faded(fixture: &Fixture, level: f64) -> Fixture {
    let level = level.clamp(0.0, 1.0);
    match *fixture {
        Fixture::Passive(mut p) => {
            p.k_tau = 1.0 - level * (1.0 - p.k_tau);
            p.k_sv *= level;
            Fixture::Passive(p)
        }
        Fixture::Active(mut p) => {
            p.k_pf *= level;
            Fixture::Active(p)
        }
        Fixture::Impedance(mut p) => {
            p.k_pf *= level;
            Fixture::Impedance(p)
        }
        other => other,
    }
}

/// One subject's fading schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    level: f64,
    step: f64,
    threshold: f64,
    reference: Option<f64>,
}

impl Schedule {
    /// Full guidance, with the protocol's step and threshold.
    pub fn new(protocol: &ProtocolTable) -> Self {
        Self {
            level: 1.0,
            step: protocol.fading_step,
            threshold: protocol.fading_threshold,
            reference: None,
        }
    }

    /// The level the next trial runs at.
    pub fn level(&self) -> f64 {
        self.level
    }

    /// `template` with its fixture faded to the current level.
    pub fn apply(&self, template: &Scenario) -> Result<Scenario, ExperimentError> {
        let mut scenario = template.clone();
        let fixture = faded(scenario.controller.fixture(), self.level);
        scenario
            .controller
            .set_fixture(fixture)
            .map_err(|source| ExperimentError::Sim {
                context: format!("fading to level {}", self.level),
                source: vguide_sim::SimError::Core {
                    context: "[fixture]".into(),
                    source,
                },
            })?;
        Ok(scenario)
    }

    /// Moves the level after a trial whose Err was `err`.
    pub fn update(&mut self, err: f64) {
        let reference = *self.reference.get_or_insert(err);
        self.level = if err <= self.threshold * reference {
            (self.level - self.step).max(0.0)
        } else {
            (self.level + self.step).min(1.0)
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vguide_core::fixture::{PassiveParams, SpeedLoopParams};

    #[test]
    fn level_zero_is_a_plain_proxy_and_one_the_full_gains() {
        let full = Fixture::Passive(PassiveParams::TABLE_I);
        assert_eq!(faded(&full, 1.0), full);
        let Fixture::Passive(none) = faded(&full, 0.0) else {
            unreachable!()
        };
        assert_eq!((none.k_tau, none.k_sv), (1.0, 0.0));
        let Fixture::Passive(half) = faded(&full, 0.5) else {
            unreachable!()
        };
        assert!((half.k_tau - 0.625).abs() < 1e-15 && (half.k_sv - 0.5).abs() < 1e-15);
        let active = Fixture::Active(SpeedLoopParams {
            speed_guidance: true,
            k_pf: 8.0,
            f_push: 0.0,
        });
        let Fixture::Active(p) = faded(&active, 0.25) else {
            unreachable!()
        };
        assert_eq!(p.k_pf, 2.0);
    }

    #[test]
    fn the_level_falls_while_err_stays_under_the_threshold_and_rises_when_it_does_not() {
        let mut s = Schedule::new(&ProtocolTable::default());
        // The first trial sets the reference, and is not above itself: down a step.
        s.update(1.0);
        assert_eq!(s.level(), 0.75);
        s.update(0.9);
        s.update(1.0);
        assert_eq!(s.level(), 0.25);
        s.update(1.5);
        assert_eq!(s.level(), 0.5, "Err rose above the first trial's: back up");
        for _ in 0..10 {
            s.update(0.5);
        }
        assert_eq!(s.level(), 0.0, "never below none");
    }
}
