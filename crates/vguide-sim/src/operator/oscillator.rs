//! A sinusoid sampled at a fixed period, by rotating its phasor instead of taking a sine
//! every tick.

/// `sin(ω k T + φ)` at ticks `k = 0, 1, 2, …`: the phasor `(cos, sin)` of the phase, turned
/// by the fixed angle `ω T` each tick (four products and two sums, where a `sin` costs
/// about 90 instructions). Rounding makes the phasor's length and angle drift by a few
/// ulps a tick at most, about `1e-10` after a million ticks; each operator's tremor lives
/// for one block of trials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Oscillator {
    cos: f64,
    sin: f64,
    step_cos: f64,
    step_sin: f64,
}

impl Oscillator {
    /// At phase `phase` (rad), advancing by `step` (rad) a tick.
    pub(crate) fn new(phase: f64, step: f64) -> Self {
        Self {
            cos: phase.cos(),
            sin: phase.sin(),
            step_cos: step.cos(),
            step_sin: step.sin(),
        }
    }

    /// This tick's `sin` of the phase; the phase then moves on by a step.
    pub(crate) fn next(&mut self) -> f64 {
        let now = self.sin;
        (self.cos, self.sin) =
            vguide_core::turn::turned((self.cos, self.sin), (self.step_cos, self.step_sin));
        now
    }
}

#[cfg(test)]
mod tests {
    use super::Oscillator;

    #[test]
    fn it_follows_the_sine_over_a_million_ticks() {
        let (phase, omega, dt) = (2.3, std::f64::consts::TAU * 11.7, 1e-3);
        let mut o = Oscillator::new(phase, omega * dt);
        let mut worst: f64 = 0.0;
        for k in 0..1_000_000u32 {
            let exact = (omega * (f64::from(k) * dt) + phase).sin();
            worst = worst.max((o.next() - exact).abs());
        }
        assert!(worst < 1e-9, "drifted by {worst:e}");
        // And it is a sine of that frequency, not a constant.
        let mut o = Oscillator::new(0.0, 0.5);
        let first: Vec<f64> = (0..3).map(|_| o.next()).collect();
        assert_eq!(first[0], 0.0);
        assert!((first[1] - 0.5f64.sin()).abs() < 1e-16);
        assert!((first[2] - 1.0f64.sin()).abs() < 1e-15);
    }
}
