//! The supervisor's limits: [`SafetyConfig`] with its defaults and one validation, and the
//! `[safety]` table of a scenario file ([`SafetyTable`]), parsed with unknown keys refused.

use serde::{Deserialize, Serialize};
use thiserror::Error;
use vguide_core::range::{Range, check};

/// Limits and timings, each with a sane default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SafetyConfig {
    /// Force saturation, N; the lower of this and the device's nominal maximum applies.
    /// Default 3.3.
    pub max_force_n: f64,
    /// Largest change of force per second, N/s (an impulse limit). Default 1000 (1 N per
    /// millisecond).
    pub max_force_rate_n_per_s: f64,
    /// Safe engage: the requested force must stay below this, N … Default 0.2.
    pub engage_threshold_n: f64,
    /// … for this many ticks in a row … Default 3.
    pub engage_ticks: u32,
    /// … before force ramps up from zero over this time, s. Default 0.5.
    pub engage_ramp_s: f64,
    /// Watchdog: a sample older than this trips it, ms. Default 30 (and at least two ticks).
    pub watchdog_ms: f64,
    /// Device speed above which force is cut, m/s. Default 1.0.
    pub max_velocity_m_per_s: f64,
    /// Proxy–master stretch above which force is cut, m. Default 0.03.
    pub max_stretch_m: f64,
    /// Timing fault when the mean period exceeds this multiple of the nominal one.
    /// Default 2.
    pub timing_factor: f64,
    /// Wall time the mean period is taken over, s: the loop is judged on the ticks that
    /// ran in each window of this length, so a stalled loop faults within two windows
    /// however few ticks it manages. Default 0.25.
    pub timing_window_s: f64,
    /// Time constant of the running mean of |force| compared with the device's continuous
    /// force rating, s. Default 2.
    pub continuous_window_s: f64,
    /// How far outside the device's workspace the tool may go before force is cut, m.
    /// Default 0.01.
    pub workspace_margin_m: f64,
    /// The passivity layer: observe the port's energy, or also damp what the loop
    /// generated. Default observe.
    pub passivity: crate::passivity::PassivityMode,
    /// The passivity controller's damping bound, N·s/m. Default 5.
    pub max_pc_damping: f64,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        Self {
            max_force_n: 3.3,
            max_force_rate_n_per_s: 1000.0,
            engage_threshold_n: 0.2,
            engage_ticks: 3,
            engage_ramp_s: 0.5,
            watchdog_ms: 30.0,
            max_velocity_m_per_s: 1.0,
            max_stretch_m: 0.03,
            timing_factor: 2.0,
            timing_window_s: 0.25,
            continuous_window_s: 2.0,
            workspace_margin_m: 0.01,
            passivity: crate::passivity::PassivityMode::Observe,
            max_pc_damping: 5.0,
        }
    }
}

/// A safety configuration value out of range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("safety.{key} = {}: must be {range}", vguide_core::range::number(*value))]
pub struct SafetyConfigError {
    /// The key.
    pub key: &'static str,
    /// The value.
    pub value: f64,
    /// The valid range.
    pub range: String,
}

impl SafetyConfig {
    /// Checks every value for a loop running at `rate_hz`.
    pub fn validate(&self, rate_hz: f64) -> Result<(), SafetyConfigError> {
        let two_ticks_ms = 2000.0 / rate_hz;
        // Ranges that make physical sense for a hand-held haptic device: a limit can be
        // tightened, never switched off (1e308 is refused, not taken as "no limit").
        let checks: [(&'static str, f64, Range); 13] = [
            (
                "max_pc_damping",
                self.max_pc_damping,
                Range::Closed(0.0, 100.0),
            ),
            ("max_force", self.max_force_n, Range::Closed(0.01, 50.0)),
            (
                "max_force_rate",
                self.max_force_rate_n_per_s,
                Range::Closed(1.0, 1e5),
            ),
            (
                "engage_threshold",
                self.engage_threshold_n,
                Range::Closed(1e-3, 5.0),
            ),
            (
                "engage_ticks",
                f64::from(self.engage_ticks),
                Range::Closed(1.0, 1e5),
            ),
            ("engage_ramp", self.engage_ramp_s, Range::Closed(0.0, 10.0)),
            (
                "max_velocity",
                self.max_velocity_m_per_s,
                Range::Closed(1e-3, 5.0),
            ),
            ("max_stretch", self.max_stretch_m, Range::Closed(1e-4, 0.2)),
            (
                "continuous_window",
                self.continuous_window_s,
                Range::Closed(0.01, 600.0),
            ),
            (
                "workspace_margin",
                self.workspace_margin_m,
                Range::Closed(0.0, 0.1),
            ),
            (
                "watchdog_ms",
                self.watchdog_ms,
                Range::Closed(two_ticks_ms, 1000.0),
            ),
            (
                "timing_factor",
                self.timing_factor,
                Range::Closed(1.01, 20.0),
            ),
            (
                "timing_window",
                self.timing_window_s,
                Range::Closed(0.01, 10.0),
            ),
        ];
        for (key, value, range) in checks {
            if let Err(e) = check(key, value, range) {
                let range = if key == "watchdog_ms" {
                    format!("between two ticks ({two_ticks_ms} ms at {rate_hz} Hz) and 1000 ms")
                } else {
                    e.range
                };
                return Err(SafetyConfigError { key, value, range });
            }
        }
        Ok(())
    }
}

/// The `[safety]` table of a scenario: every key optional, unknown keys refused. Names are
/// those of the file (`max_force`, not `max_force_n`); units are SI and in docs/config.md.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyTable {
    /// N.
    pub max_force: Option<f64>,
    /// N/s.
    pub max_force_rate: Option<f64>,
    /// N.
    pub engage_threshold: Option<f64>,
    /// Ticks.
    pub engage_ticks: Option<u32>,
    /// s.
    pub engage_ramp: Option<f64>,
    /// ms.
    pub watchdog_ms: Option<f64>,
    /// m/s.
    pub max_velocity: Option<f64>,
    /// m.
    pub max_stretch: Option<f64>,
    /// Multiple of the nominal period.
    pub timing_factor: Option<f64>,
    /// s.
    pub continuous_window: Option<f64>,
    /// m.
    pub workspace_margin: Option<f64>,
    /// s.
    pub timing_window: Option<f64>,
    /// `observe` or `control`.
    pub passivity: Option<crate::passivity::PassivityMode>,
    /// N·s/m.
    pub max_pc_damping: Option<f64>,
}

impl SafetyTable {
    /// The limits, with defaults for the keys not given, validated for `rate_hz`.
    pub fn to_config(&self, rate_hz: f64) -> Result<SafetyConfig, SafetyConfigError> {
        let d = SafetyConfig::default();
        let config = SafetyConfig {
            max_force_n: self.max_force.unwrap_or(d.max_force_n),
            max_force_rate_n_per_s: self.max_force_rate.unwrap_or(d.max_force_rate_n_per_s),
            engage_threshold_n: self.engage_threshold.unwrap_or(d.engage_threshold_n),
            engage_ticks: self.engage_ticks.unwrap_or(d.engage_ticks),
            engage_ramp_s: self.engage_ramp.unwrap_or(d.engage_ramp_s),
            watchdog_ms: self.watchdog_ms.unwrap_or(d.watchdog_ms),
            max_velocity_m_per_s: self.max_velocity.unwrap_or(d.max_velocity_m_per_s),
            max_stretch_m: self.max_stretch.unwrap_or(d.max_stretch_m),
            timing_factor: self.timing_factor.unwrap_or(d.timing_factor),
            continuous_window_s: self.continuous_window.unwrap_or(d.continuous_window_s),
            workspace_margin_m: self.workspace_margin.unwrap_or(d.workspace_margin_m),
            timing_window_s: self.timing_window.unwrap_or(d.timing_window_s),
            passivity: self.passivity.unwrap_or(d.passivity),
            max_pc_damping: self.max_pc_damping.unwrap_or(d.max_pc_damping),
        };
        config.validate(rate_hz)?;
        Ok(config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_table_key_reaches_the_config_and_missing_keys_keep_their_defaults() {
        let table = SafetyTable {
            max_force: Some(2.0),
            max_force_rate: Some(500.0),
            engage_threshold: Some(0.1),
            engage_ticks: Some(5),
            engage_ramp: Some(0.25),
            watchdog_ms: Some(20.0),
            max_velocity: Some(0.5),
            max_stretch: Some(0.02),
            timing_factor: Some(3.0),
            continuous_window: Some(1.0),
            workspace_margin: Some(0.005),
            timing_window: Some(0.5),
            passivity: Some(crate::passivity::PassivityMode::Control),
            max_pc_damping: Some(2.0),
        };
        let c = table.to_config(1000.0).unwrap();
        let got = (
            c.max_force_n,
            c.max_force_rate_n_per_s,
            c.engage_threshold_n,
            c.engage_ticks,
            c.engage_ramp_s,
            c.watchdog_ms,
            c.max_velocity_m_per_s,
            c.max_stretch_m,
            c.timing_factor,
            c.continuous_window_s,
            c.workspace_margin_m,
            c.timing_window_s,
        );
        assert_eq!(c.passivity, crate::passivity::PassivityMode::Control);
        assert_eq!(c.max_pc_damping, 2.0);
        assert_eq!(
            got,
            (
                2.0, 500.0, 0.1, 5, 0.25, 20.0, 0.5, 0.02, 3.0, 1.0, 0.005, 0.5
            )
        );
        assert_eq!(
            SafetyTable::default().to_config(1000.0).unwrap(),
            SafetyConfig::default()
        );
        let bad = SafetyTable {
            max_force: Some(-1.0),
            ..SafetyTable::default()
        };
        assert_eq!(bad.to_config(1000.0).unwrap_err().key, "max_force");
    }
}
