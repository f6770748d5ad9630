//! The operator's parameters and the population subjects are drawn from (every default
//! with its source in the module docs of [`operator`](super)).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use vguide_core::range::{Range, check};

use crate::error::SimError;

/// One operator's parameters, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatorParams {
    /// Hand stiffness `K_h`, N/m.
    pub hand_stiffness: f64,
    /// Hand damping `B_h`, N·s/m.
    pub hand_damping: f64,
    /// Mass of the hand and arm moving with the device, kg (added to the device's).
    pub hand_mass: f64,
    /// Time constant `τ_a` with which the intent re-anchors to the hand, s.
    pub reanchor_time: f64,
    /// Reaction delay `τ_d` of the response to a felt cue, s.
    pub reaction_delay: f64,
    /// Cue compliance `c_f`: intended speed given up per newton of unexpected resistance,
    /// (m/s)/N. Zero: the operator ignores what the fixture says.
    pub cue_compliance: f64,
    /// Signal-dependent noise `σ`: standard deviation as a fraction of the voluntary force.
    pub motor_noise: f64,
    /// Bandwidth of the motor noise, Hz.
    pub noise_bandwidth_hz: f64,
    /// Tremor amplitude of the intended position, m.
    pub tremor_amplitude: f64,
    /// Tremor frequency, Hz.
    pub tremor_frequency: f64,
    /// Learning rate `η` per pass, in [0, 1].
    pub learning_rate: f64,
    /// The speed a fresh operator believes in, constant along the path, m/s.
    pub initial_speed: f64,
}

impl OperatorParams {
    /// Checks every range; the error names the parameter, its value and the range.
    pub fn validate(&self) -> Result<(), SimError> {
        let checks: [(&str, f64, f64, f64); 12] = [
            ("operator.hand_stiffness", self.hand_stiffness, 0.0, 1e4),
            ("operator.hand_damping", self.hand_damping, 0.0, 1e3),
            ("operator.hand_mass", self.hand_mass, 0.0, 10.0),
            ("operator.reanchor_time", self.reanchor_time, 1e-3, 10.0),
            ("operator.reaction_delay", self.reaction_delay, 0.0, 1.0),
            ("operator.cue_compliance", self.cue_compliance, 0.0, 10.0),
            ("operator.motor_noise", self.motor_noise, 0.0, 1.0),
            (
                "operator.noise_bandwidth_hz",
                self.noise_bandwidth_hz,
                0.01,
                1e3,
            ),
            (
                "operator.tremor_amplitude",
                self.tremor_amplitude,
                0.0,
                0.01,
            ),
            (
                "operator.tremor_frequency",
                self.tremor_frequency,
                0.0,
                100.0,
            ),
            ("operator.learning_rate", self.learning_rate, 0.0, 1.0),
            ("operator.initial_speed", self.initial_speed, 1e-4, 2.0),
        ];
        for (key, value, lo, hi) in checks {
            check(key, value, Range::Closed(lo, hi))?;
        }
        Ok(())
    }
}

/// A parameter of the population: one value for every subject, or a uniform range.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Spread {
    /// The same value for every subject.
    Fixed(f64),
    /// Drawn uniformly from `[lo, hi]` per subject.
    Uniform([f64; 2]),
}

impl Spread {
    /// Both ends (or the value) multiplied by `factor`.
    pub fn scaled(self, factor: f64) -> Spread {
        match self {
            Spread::Fixed(v) => Spread::Fixed(v * factor),
            Spread::Uniform([lo, hi]) => Spread::Uniform([lo * factor, hi * factor]),
        }
    }

    fn draw(&self, key: &str, rng: &mut ChaCha8Rng) -> Result<f64, SimError> {
        match *self {
            Spread::Fixed(v) => Ok(v),
            Spread::Uniform([lo, hi]) => {
                if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                    return Err(SimError::OutOfRange {
                        key: key.into(),
                        value: format!("[{lo}, {hi}]"),
                        range: "a number or [lo, hi] with lo <= hi".into(),
                    });
                }
                Ok(if lo == hi {
                    lo
                } else {
                    rng.random_range(lo..=hi)
                })
            }
        }
    }
}

/// `[operator]`: the population virtual subjects are drawn from. Every key is a number
/// (all subjects the same) or `[lo, hi]` (uniform per subject). Defaults and their sources
/// are in `docs/operator-model.md`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Population {
    /// `K_h`, N/m. Default [100, 300].
    pub hand_stiffness: Spread,
    /// `B_h`, N·s/m. Default [3, 8].
    pub hand_damping: Spread,
    /// kg. Default [0.1, 0.3].
    pub hand_mass: Spread,
    /// `τ_a`, s. Default [0.1, 0.2].
    pub reanchor_time: Spread,
    /// `τ_d`, s. Default [0.1, 0.2].
    pub reaction_delay: Spread,
    /// `c_f`, (m/s)/N. Default [0.2, 0.4].
    pub cue_compliance: Spread,
    /// `σ`. Default [0.05, 0.15].
    pub motor_noise: Spread,
    /// Hz. Default 5.
    pub noise_bandwidth_hz: Spread,
    /// m. Default [5e-5, 1.5e-4].
    pub tremor_amplitude: Spread,
    /// Hz. Default [8, 12].
    pub tremor_frequency: Spread,
    /// `η`. Default [0.2, 0.4].
    pub learning_rate: Spread,
    /// A fresh operator believes the profile's mean speed times `1 + offset`. Default
    /// [-0.3, 0.3].
    pub initial_speed_offset: Spread,
}

impl Default for Population {
    fn default() -> Self {
        Self {
            hand_stiffness: Spread::Uniform([100.0, 300.0]),
            hand_damping: Spread::Uniform([3.0, 8.0]),
            hand_mass: Spread::Uniform([0.1, 0.3]),
            reanchor_time: Spread::Uniform([0.1, 0.2]),
            reaction_delay: Spread::Uniform([0.1, 0.2]),
            cue_compliance: Spread::Uniform([0.2, 0.4]),
            motor_noise: Spread::Uniform([0.05, 0.15]),
            noise_bandwidth_hz: Spread::Fixed(5.0),
            tremor_amplitude: Spread::Uniform([5e-5, 1.5e-4]),
            tremor_frequency: Spread::Uniform([8.0, 12.0]),
            learning_rate: Spread::Uniform([0.2, 0.4]),
            initial_speed_offset: Spread::Uniform([-0.3, 0.3]),
        }
    }
}

impl Population {
    /// The population's keys, in the order of [`Population::spread_mut`].
    pub const KEYS: [&'static str; 12] = [
        "hand_stiffness",
        "hand_damping",
        "hand_mass",
        "reanchor_time",
        "reaction_delay",
        "cue_compliance",
        "motor_noise",
        "noise_bandwidth_hz",
        "tremor_amplitude",
        "tremor_frequency",
        "learning_rate",
        "initial_speed_offset",
    ];

    /// The spread of key `index` of [`Population::KEYS`] (`None` past the end).
    pub fn spread_mut(&mut self, index: usize) -> Option<&mut Spread> {
        Some(match index {
            0 => &mut self.hand_stiffness,
            1 => &mut self.hand_damping,
            2 => &mut self.hand_mass,
            3 => &mut self.reanchor_time,
            4 => &mut self.reaction_delay,
            5 => &mut self.cue_compliance,
            6 => &mut self.motor_noise,
            7 => &mut self.noise_bandwidth_hz,
            8 => &mut self.tremor_amplitude,
            9 => &mut self.tremor_frequency,
            10 => &mut self.learning_rate,
            11 => &mut self.initial_speed_offset,
            _ => return None,
        })
    }

    /// This population with key `i`'s spread multiplied by `factors[i]` (a perturbed
    /// operator model, for sensitivity analysis).
    pub fn scaled(&self, factors: &[f64; 12]) -> Population {
        let mut p = *self;
        for (i, f) in factors.iter().enumerate() {
            if let Some(s) = p.spread_mut(i) {
                *s = s.scaled(*f);
            }
        }
        p
    }

    /// Draws one subject for a profile whose mean speed is `mean_speed`, from `seed`.
    pub fn draw(&self, mean_speed: f64, seed: u64) -> Result<OperatorParams, SimError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let offset = self
            .initial_speed_offset
            .draw("operator.initial_speed_offset", &mut rng)?;
        if !(offset > -1.0 && offset < 10.0) {
            return Err(SimError::OutOfRange {
                key: "operator.initial_speed_offset".into(),
                value: offset.to_string(),
                range: "in (-1, 10)".into(),
            });
        }
        let params = OperatorParams {
            hand_stiffness: self
                .hand_stiffness
                .draw("operator.hand_stiffness", &mut rng)?,
            hand_damping: self.hand_damping.draw("operator.hand_damping", &mut rng)?,
            hand_mass: self.hand_mass.draw("operator.hand_mass", &mut rng)?,
            reanchor_time: self
                .reanchor_time
                .draw("operator.reanchor_time", &mut rng)?,
            reaction_delay: self
                .reaction_delay
                .draw("operator.reaction_delay", &mut rng)?,
            cue_compliance: self
                .cue_compliance
                .draw("operator.cue_compliance", &mut rng)?,
            motor_noise: self.motor_noise.draw("operator.motor_noise", &mut rng)?,
            noise_bandwidth_hz: self
                .noise_bandwidth_hz
                .draw("operator.noise_bandwidth_hz", &mut rng)?,
            tremor_amplitude: self
                .tremor_amplitude
                .draw("operator.tremor_amplitude", &mut rng)?,
            tremor_frequency: self
                .tremor_frequency
                .draw("operator.tremor_frequency", &mut rng)?,
            learning_rate: self
                .learning_rate
                .draw("operator.learning_rate", &mut rng)?,
            initial_speed: mean_speed * (1.0 + offset),
        };
        params.validate()?;
        Ok(params)
    }
}
