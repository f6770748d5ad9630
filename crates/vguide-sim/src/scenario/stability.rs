//! The scenario's sampled loop checked before it runs ([`vguide_core::stability`]): an
//! unstable loop is refused with the smallest change that fixes it, a loop within a
//! quarter of its limit is warned about, and everything else passes in silence.

use vguide_core::controller::Controller;
use vguide_core::stability::{self, Assessment, Knob, SampledDevice};

use super::ScenarioConfig;
use crate::error::SimError;

/// How the period is set, for the message's "shorten it" advice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PeriodSource {
    /// `sim.dt` (`vguide simulate`, experiments).
    SimDt,
    /// `--rate` (a real-time session).
    Rate,
}

fn knob_name(knob: Knob) -> (&'static str, &'static str) {
    match knob {
        Knob::VelocityGain => ("fixture.k_pf", "N·s/m"),
        Knob::CouplingStiffness => ("coupling.stiffness", "N/m"),
    }
}

impl ScenarioConfig {
    /// Checks `controller`'s loop on `[device]` at `period_s`, with one tick of delay.
    /// `Ok(Some(warning))` near the limit; an error when unstable, unless `unchecked`.
    pub fn check_stability(
        &self,
        controller: &Controller,
        period_s: f64,
        source: PeriodSource,
    ) -> Result<Option<String>, SimError> {
        let device = SampledDevice {
            mass_kg: crate::error::check_within("device.mass", self.device.mass, 1e-3, 100.0)?,
            damping_n_s_per_m: crate::error::check_within(
                "device.damping",
                self.device.damping,
                0.0,
                1e3,
            )?,
            period_s,
            delay_ticks: 1,
        };
        let (fixture, coupling) = (controller.fixture(), controller.coupling());
        let v_max = controller.field().speed_profile().max_speed();
        let (knob, value) = stability::knob(fixture, coupling);
        let (name, unit) = knob_name(knob);
        let period = match source {
            PeriodSource::SimDt => format!("sim.dt = {period_s} s"),
            PeriodSource::Rate => format!("--rate {} Hz", 1.0 / period_s),
        };
        match stability::assess(&device, fixture, coupling, v_max) {
            Assessment::Stable { .. } => Ok(None),
            Assessment::NearLimit { radius, limit } => Ok(Some(format!(
                "{name} = {value} {unit} at {period} is within a quarter of the sampled loop's stability limit of {limit:.4} {unit} (spectral radius {radius:.6} with one tick of delay)"
            ))),
            Assessment::Unstable {
                radius,
                gain_limit,
                period_limit,
                floor_limit,
            } => {
                let mut fixes = Vec::new();
                if let Some(f) = floor_limit {
                    fixes.push(format!(
                        "raise fixture.k_delta_min above {f:.4} (the passive gain's floor, reached whenever the proxy runs faster than v_d)"
                    ));
                }
                if let Some(g) = gain_limit {
                    fixes.push(format!("lower {name} below its limit of {g:.4} {unit}"));
                }
                if let Some(t) = period_limit {
                    fixes.push(match source {
                        PeriodSource::SimDt => format!("shorten sim.dt below {t:.4e} s"),
                        PeriodSource::Rate => {
                            format!("raise --rate above {:.0} Hz", (1.0 / t).ceil())
                        }
                    });
                }
                let fix = if fixes.is_empty() {
                    "add device damping".to_string()
                } else {
                    fixes.join(" or ")
                };
                let text = format!(
                    "the sampled loop is unstable: {name} = {value} {unit} on device.mass = {} kg, device.damping = {} N·s/m at {period} gives a one-tick map with spectral radius {radius:.6} > 1 (force held over the tick, one tick of delay), so small motions grow. To fix it, {fix}",
                    self.device.mass, self.device.damping
                );
                if self.unchecked {
                    Ok(Some(format!("--unchecked: {text}")))
                } else {
                    Err(SimError::Unstable(format!(
                        "{text} (--unchecked runs it anyway)"
                    )))
                }
            }
        }
    }
}
