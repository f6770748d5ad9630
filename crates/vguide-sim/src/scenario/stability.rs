//! The scenario's sampled loop checked before it runs ([`vguide_core::stability`]): an
//! unstable loop is refused with the smallest change that fixes it, a loop within a
//! quarter of its limit is warned about, and everything else passes in silence.

use vguide_core::controller::Controller;
use vguide_core::stability::teleop::{ReflectionLoop, SlaveLoop, largest_admittance};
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
    /// Checks `controller`'s loop on `[device]` at `period_s`, with one tick of delay, and
    /// the slave's loops where there is a `[slave]`. Warnings near a limit; an error when
    /// unstable, unless `unchecked`.
    pub fn check_stability(
        &self,
        controller: &Controller,
        period_s: f64,
        source: PeriodSource,
    ) -> Result<Vec<String>, SimError> {
        let mut warnings: Vec<String> = self
            .check_master_stability(controller, period_s, source)?
            .into_iter()
            .collect();
        if let Some(slave) = &self.slave {
            warnings.extend(self.check_slave_stability(slave, controller, period_s)?);
        }
        Ok(warnings)
    }

    fn check_master_stability(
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

impl ScenarioConfig {
    /// The slave's loops ([`vguide_core::stability::teleop`]): the second spring on the arm
    /// (refused when unstable, unless `unchecked`) and, with a wall, the contact force
    /// reflected through the loop's delay (a warning past its estimate).
    fn check_slave_stability(
        &self,
        slave: &crate::slave::SlaveTable,
        controller: &Controller,
        period_s: f64,
    ) -> Result<Vec<String>, SimError> {
        let mut warnings = Vec::new();
        // The spring is vguide's to close for the simulated arm (on its present state) and
        // for a CRTK arm on servo_cf (on a measured_cp at least a tick old); on servo_cp
        // the arm's own controller follows.
        let delay_ticks = match (slave.kind.as_str(), slave.command.as_str()) {
            ("crtk", "servo_cp") => None,
            ("crtk", _) => Some(1),
            _ => Some(0),
        };
        if let Some(delay_ticks) = delay_ticks {
            let arm = SampledDevice {
                mass_kg: crate::error::check_within("slave.mass", slave.mass, 1e-3, 100.0)?,
                damping_n_s_per_m: crate::error::check_non_negative(
                    "slave.arm_damping",
                    slave.arm_damping,
                )?,
                period_s,
                delay_ticks,
            };
            let spring = SlaveLoop {
                arm,
                stiffness: slave.stiffness,
                damping: slave.damping,
            };
            if !spring.is_stable() {
                let fix = spring.stiffness_limit(slave.stiffness).map_or(
                    "raise slave.damping or slave.arm_damping".to_string(),
                    |k| format!("lower slave.stiffness below {k:.1} N/m"),
                );
                let text = format!(
                    "the slave's sampled loop is unstable: slave.stiffness = {} N/m, slave.damping = {} N·s/m on slave.mass = {} kg, slave.arm_damping = {} N·s/m at a {period_s} s period ({delay_ticks} tick of delay) gives a one-tick map with spectral radius {:.6} > 1. To fix it, {fix}",
                    slave.stiffness,
                    slave.damping,
                    slave.mass,
                    slave.arm_damping,
                    spring.radius()
                );
                if !self.unchecked {
                    return Err(SimError::Unstable(format!(
                        "{text} (--unchecked runs it anyway)"
                    )));
                }
                warnings.push(format!("--unchecked: {text}"));
            }
        }
        if slave.kind == "sim" && slave.wall_stiffness > 0.0 {
            let filter = vguide_core::teleop::TremorFilter::new(slave.tremor_filter_hz, period_s)
                .map_err(|e| SimError::OutOfRange {
                key: "slave.tremor_filter_hz".into(),
                value: vguide_core::range::number(slave.tremor_filter_hz),
                range: e.to_string(),
            })?;
            let v_max = controller.field().speed_profile().max_speed();
            let reflection = ReflectionLoop {
                spring: slave.stiffness,
                wall: slave.wall_stiffness,
                scale: slave.scale,
                force_scale: slave.force_scale.unwrap_or(1.0),
                admittance: largest_admittance(controller.fixture(), controller.coupling(), v_max),
                delay_s: period_s + filter.lag_s(),
            };
            let margin = reflection.margin();
            if margin > 1.0 {
                warnings.push(format!(
                    "in contact with the slave's wall the reflected force may oscillate: a reflected stiffness of {:.1} N/m (force_scale · scale · the spring and the wall in series) on a proxy admittance of {} m/(N·s) through a delay of {:.1} ms (a tick plus the tremor filter's lag) is {margin:.2} times the delayed loop's limit a·k·τ < π/2. Lower slave.force_scale below {:.4}, or turn the tremor filter off (slave.tremor_filter_hz = 0)",
                    reflection.reflected_stiffness(),
                    reflection.admittance,
                    reflection.delay_s * 1e3,
                    reflection.force_scale_limit()
                ));
            }
        }
        Ok(warnings)
    }
}
