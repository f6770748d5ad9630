//! Bumpless changes. When the fixture or its gains change mid-session, the new law's force
//! can differ from the old one's by newtons. Classical bumpless transfer removes the jump:
//! at the switch, the difference `Δ = f_old − f_new` is taken as an offset, added to the new
//! force and faded to zero over the blend time `τ`. The force is continuous at the switch,
//! and the offset changes by at most `|Δ| T / τ` per tick (6.6 N · 1 ms / 200 ms = 33 mN at
//! the worst, far under the supervisor's 1 N-per-tick impulse limit). Pausing and resuming
//! guidance fade a gain on the controller's force between 1 and 0 over the same time.

use vguide_core::path::Vector;

/// The blend state, carried by the servo loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bumpless {
    blend_s: f64,
    offset: Vector,
    remaining_s: f64,
    capture: bool,
    gain: f64,
    gain_target: f64,
    last: Vector,
}

impl Bumpless {
    /// Blends over `blend_s` seconds (0 switches at once; negative or non-finite values
    /// are taken as 0).
    pub fn new(blend_s: f64) -> Self {
        Self {
            blend_s: if blend_s.is_finite() {
                blend_s.max(0.0)
            } else {
                0.0
            },
            offset: Vector::zeros(),
            remaining_s: 0.0,
            capture: false,
            gain: 1.0,
            gain_target: 1.0,
            last: Vector::zeros(),
        }
    }

    /// The law changes before the next [`apply`](Self::apply): blend from the last output.
    pub fn switch(&mut self) {
        self.capture = true;
    }

    /// Fades guidance out (`false`) or back in (`true`).
    pub fn set_guidance(&mut self, on: bool) {
        self.gain_target = if on { 1.0 } else { 0.0 };
        if self.blend_s == 0.0 {
            self.gain = self.gain_target;
        }
    }

    /// Guidance off at once: the next output is zero, with no fade.
    pub fn release(&mut self) {
        self.gain = 0.0;
        self.gain_target = 0.0;
        self.clear();
    }

    /// True while guidance is paused or fading.
    pub fn guidance_gain(&self) -> f64 {
        self.gain
    }

    /// True while an offset or a gain is still fading.
    pub fn blending(&self) -> bool {
        self.remaining_s > 0.0 || self.gain != self.gain_target
    }

    /// The force to command for the controller's `raw` force over a tick of `dt_s`.
    pub fn apply(&mut self, raw: Vector, dt_s: f64) -> Vector {
        if self.blend_s > 0.0 {
            let step = dt_s / self.blend_s;
            self.gain = if self.gain < self.gain_target {
                (self.gain + step).min(self.gain_target)
            } else {
                (self.gain - step).max(self.gain_target)
            };
        }
        let scaled = raw * self.gain;
        if self.capture {
            self.capture = false;
            if self.blend_s > 0.0 {
                self.offset = self.last - scaled;
                self.remaining_s = self.blend_s;
            }
        }
        let out = if self.remaining_s > 0.0 {
            let out = scaled + self.offset * (self.remaining_s / self.blend_s);
            self.remaining_s = (self.remaining_s - dt_s).max(0.0);
            out
        } else {
            scaled
        };
        self.last = out;
        out
    }

    /// Forgets the last output (after a fault or reset, force restarts from zero).
    pub fn clear(&mut self) {
        self.last = Vector::zeros();
        self.remaining_s = 0.0;
        self.capture = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_switch_is_continuous_and_fades_linearly() {
        let mut b = Bumpless::new(0.2);
        let old = Vector::new(2.0, 0.0, 0.0);
        assert_eq!(b.apply(old, 1e-3), old);
        b.switch();
        let new = Vector::new(-1.0, 0.5, 0.0);
        let first = b.apply(new, 1e-3);
        assert!((first - old).norm() < 1e-12, "continuous at the switch");
        let mut prev = first;
        let mut largest = 0.0f64;
        for _ in 0..250 {
            let f = b.apply(new, 1e-3);
            largest = largest.max((f - prev).norm());
            prev = f;
        }
        assert!((prev - new).norm() < 1e-12, "the new force after the blend");
        // |Δ| T / τ with |Δ| = |old − new|.
        let bound = (old - new).norm() * 1e-3 / 0.2;
        assert!(largest <= bound * (1.0 + 1e-9), "{largest} vs {bound}");
        assert!(!b.blending());
    }

    #[test]
    fn release_zeroes_at_once_and_resume_fades_in() {
        let mut b = Bumpless::new(0.1);
        let f = Vector::new(3.0, -1.0, 0.5);
        assert_eq!(b.apply(f, 1e-3), f);
        b.release();
        assert_eq!(
            b.apply(f, 1e-3),
            Vector::zeros(),
            "zero on the very next tick"
        );
        assert_eq!(b.apply(f, 1e-3), Vector::zeros(), "and held there");
        b.set_guidance(true);
        let first = b.apply(f, 1e-3);
        assert!(
            (first - f * 0.01).norm() < 1e-12,
            "fades in from zero: {first}"
        );
    }

    #[test]
    fn pause_fades_to_zero_and_resume_back() {
        let mut b = Bumpless::new(0.1);
        let f = Vector::new(1.0, 0.0, 0.0);
        b.set_guidance(false);
        let out: Vec<f64> = (0..150).map(|_| b.apply(f, 1e-3).x).collect();
        assert!(out.windows(2).all(|w| w[1] <= w[0]));
        assert_eq!(*out.last().unwrap(), 0.0);
        b.set_guidance(true);
        for _ in 0..150 {
            b.apply(f, 1e-3);
        }
        assert_eq!(b.apply(f, 1e-3), f);
    }
}
