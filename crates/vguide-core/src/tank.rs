//! An energy tank for the proxy's push (method §5.4): the active fixture may put out only
//! the energy that the tank holds.
//!
//! Each tick the proxy steps by `Δx_p` against the coupling, whose force on the device is
//! `f = k_r (x_p⁺ − x_m) + b_c (ẋ_p − ẋ_m)`. The work the proxy's step does through the
//! coupling is `W = f · Δx_p`: negative when the coupling drags the proxy (the user's
//! motion dissipated in the proxy's admittance), positive when the proxy's velocity bias
//! (the active fixture's push toward `v_d`, or `f_push`) drives the coupling. The tank
//! settles each tick as `E ← min(E_max, E − W + P_trickle T)` and starts full.
//!
//! The bias is scaled by `β ∈ [0, 1]` before the step: `β` follows a smooth ramp
//! (smoothstep of `E / E_fade`, `E_fade` a tenth of `E_max`) so the push fades out as the
//! tank empties, and is then cut to the largest value whose work `W(β)` (a quadratic in
//! `β`, solved exactly) fits in what the tank holds. Only the bias is scaled: the proxy's
//! admittance, and with it the lateral guidance toward the path, stays.

use crate::error::{CoreResult, bounded};

/// The tank's state and limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyTank {
    capacity_j: f64,
    trickle_w: f64,
    level_j: f64,
}

/// The work of one tick's step along one axis, as a function of the bias scale `β`:
/// the step is `s0 + β s1` and the work `K step² − J step`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StepWork {
    /// The step with no bias, m.
    pub s0: f64,
    /// The step the full bias adds, m.
    pub s1: f64,
    /// `k_r + b_c / T`, N/m.
    pub k: f64,
    /// `k_r e + b_c v`: the coupling's force on the device before the step, N.
    pub j: f64,
}

impl StepWork {
    /// The work at bias scale `beta`, J.
    pub fn at(&self, beta: f64) -> f64 {
        let step = self.s0 + beta * self.s1;
        self.k * step * step - self.j * step
    }
}

impl EnergyTank {
    /// A full tank of `capacity_j` J (> 0, ≤ 1e3) refilled by `trickle_w` W (≥ 0, ≤ 1e3).
    pub fn new(capacity_j: f64, trickle_w: f64) -> CoreResult<Self> {
        bounded(
            "tank_max_j",
            capacity_j,
            (0.0, false),
            1e3,
            "> 0 and <= 1e3 J",
        )?;
        bounded(
            "tank_trickle_w",
            trickle_w,
            (0.0, true),
            1e3,
            ">= 0 and <= 1e3 W",
        )?;
        Ok(Self {
            capacity_j,
            trickle_w,
            level_j: capacity_j,
        })
    }

    /// `E_max`, J.
    pub fn capacity_j(&self) -> f64 {
        self.capacity_j
    }
    /// The trickle, W.
    pub fn trickle_w(&self) -> f64 {
        self.trickle_w
    }
    /// What the tank holds now, J.
    pub fn level_j(&self) -> f64 {
        self.level_j
    }

    fn available(&self, dt_s: f64) -> f64 {
        (self.level_j + self.trickle_w * dt_s).min(self.capacity_j)
    }

    /// The smooth ramp: 1 above a tenth of the capacity, 0 when empty.
    fn ramp(&self, dt_s: f64) -> f64 {
        let x = (self.available(dt_s) / (0.1 * self.capacity_j)).clamp(0.0, 1.0);
        x * x * (3.0 - 2.0 * x)
    }

    /// The bias scale for this tick: the ramp, cut so that the step's work (`parallel`
    /// along `δ_d`, plus `perpendicular_j`, which the bias does not change) fits in the
    /// tank.
    pub(crate) fn bias_scale(&self, parallel: &StepWork, perpendicular_j: f64, dt_s: f64) -> f64 {
        let ramp = self.ramp(dt_s);
        let room = self.available(dt_s) - perpendicular_j;
        if parallel.at(ramp) <= room {
            return ramp;
        }
        // a β² + b β + c ≤ 0, with c = W(0) − room.
        let a = parallel.k * parallel.s1 * parallel.s1;
        let b = (2.0 * parallel.k * parallel.s0 - parallel.j) * parallel.s1;
        let c = parallel.at(0.0) - room;
        if c >= 0.0 || a <= 0.0 {
            return 0.0;
        }
        let root = (b * b - 4.0 * a * c).sqrt();
        // The larger root, in the form that does not cancel.
        let beta = if b >= 0.0 {
            -2.0 * c / (b + root)
        } else {
            (root - b) / (2.0 * a)
        };
        beta.clamp(0.0, ramp)
    }

    /// Settles the tick: the step did `work_j` J through the coupling.
    pub(crate) fn settle(&mut self, work_j: f64, dt_s: f64) {
        self.level_j = (self.level_j - work_j + self.trickle_w * dt_s).clamp(0.0, self.capacity_j);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cut_scale_spends_exactly_what_the_tank_holds() {
        let mut tank = EnergyTank::new(1.0, 0.0).unwrap();
        tank.level_j = 0.5;
        // Far more work at full bias than the tank holds.
        let w = StepWork {
            s0: 0.0,
            s1: 1.0,
            k: 1.0,
            j: -1.0,
        };
        let beta = tank.bias_scale(&w, 0.0, 1e-3);
        assert!(beta > 0.0 && beta < 1.0);
        // β² + β = 0.5 → β = (−1 + √3) / 2.
        assert!((beta - (3f64.sqrt() - 1.0) / 2.0).abs() < 1e-12, "{beta}");
        assert!((w.at(beta) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn an_empty_tank_gives_no_push_and_a_full_one_all_of_it() {
        let w = StepWork {
            s0: 0.0,
            s1: 1e-4,
            k: 100.0,
            j: 0.0,
        };
        let mut tank = EnergyTank::new(1.0, 0.0).unwrap();
        assert_eq!(tank.bias_scale(&w, 0.0, 1e-3), 1.0);
        tank.settle(2.0, 1e-3);
        assert_eq!(tank.level_j(), 0.0, "never below empty");
        assert_eq!(tank.bias_scale(&w, 0.0, 1e-3), 0.0);
        tank.settle(-5.0, 1e-3);
        assert_eq!(tank.level_j(), 1.0, "never above full");
    }

    /// The work of `w` at bias scale `beta`, written out here rather than by
    /// [`StepWork::at`].
    fn work(w: &StepWork, beta: f64) -> f64 {
        let step = w.s0 + beta * w.s1;
        w.k * step * step - w.j * step
    }

    /// A full tank of 1 J whose room, once the perpendicular work is taken, is `room` J.
    fn with_room(room: f64) -> (EnergyTank, f64) {
        (EnergyTank::new(1.0, 0.0).unwrap(), 1.0 - room)
    }

    #[test]
    fn the_getters_say_what_was_built_and_the_trickle_adds_to_the_room() {
        let mut tank = EnergyTank::new(2.0, 3.0).unwrap();
        assert_eq!(
            (tank.capacity_j(), tank.trickle_w(), tank.level_j()),
            (2.0, 3.0, 2.0)
        );
        // 2 − 1.5 + 3 × 0.1 J; then the next tick's trickle on top, below the capacity.
        tank.settle(1.5, 0.1);
        assert!((tank.level_j() - 0.8).abs() < 1e-12, "{}", tank.level_j());
        assert!((tank.available(0.1) - 1.1).abs() < 1e-12);
        assert_eq!(tank.available(10.0), 2.0, "never more than the capacity");
    }

    #[test]
    fn the_ramp_is_a_smoothstep_over_a_tenth_of_the_capacity() {
        let mut tank = EnergyTank::new(2.0, 0.0).unwrap();
        // x = E / 0.2 J; the ramp is x² (3 − 2x).
        for (level, ramp) in [(0.05, 0.15625), (0.1, 0.5), (0.15, 0.84375), (0.5, 1.0)] {
            tank.level_j = level;
            assert!((tank.ramp(1e-3) - ramp).abs() < 1e-12, "at {level} J");
        }
    }

    #[test]
    fn the_perpendicular_work_takes_its_share_of_the_room() {
        // W(β) = 2e-3 β² J; with 0.5e-3 J of room, β² = 1/4.
        let w = StepWork {
            s0: 0.0,
            s1: 1e-3,
            k: 2000.0,
            j: 0.0,
        };
        let (tank, perpendicular_j) = with_room(0.5e-3);
        let beta = tank.bias_scale(&w, perpendicular_j, 1e-3);
        assert!((beta - 0.5).abs() < 1e-9, "{beta}");
    }

    #[test]
    fn the_cut_scale_is_the_root_a_bisection_finds() {
        for (w, room) in [
            // W(0) = 4e-5 J and W(1) = 1.19e-3 J, rising between (b > 0).
            (
                StepWork {
                    s0: 2e-4,
                    s1: 5e-4,
                    k: 3000.0,
                    j: 0.4,
                },
                5e-4,
            ),
            // W(β) = 1e-3 (1 + β)² − 2.5e-3 (1 + β) J falls to β = 0.25, then rises
            // through −1.2e-3 J at β ≈ 0.852 (b < 0).
            (
                StepWork {
                    s0: 1e-3,
                    s1: 1e-3,
                    k: 1000.0,
                    j: 2.5,
                },
                -1.2e-3,
            ),
        ] {
            let (tank, perpendicular_j) = with_room(room);
            let beta = tank.bias_scale(&w, perpendicular_j, 1e-3);
            // The work fits below the root and not above it: bisect for it.
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if work(&w, mid) <= room {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            assert!((beta - lo).abs() < 1e-9, "{beta} against {lo}");
            assert!(beta > 0.3 && beta < 0.9, "a cut inside the ramp: {beta}");
        }
    }

    #[test]
    fn a_cut_by_a_sliver_of_room_is_exact_to_rounding() {
        // With b² far above |4ac|, the root's textbook form (−b + √(b² − 4ac)) / 2a would
        // lose all but about 7 of its digits.
        let w = StepWork {
            s0: 1e-3,
            s1: 1e-3,
            k: 1000.0,
            j: 0.0,
        };
        let mut tank = EnergyTank::new(5e-3, 0.0).unwrap();
        tank.level_j = work(&w, 0.0) + 1e-12;
        // Exact: the two are within a factor of 2 of each other.
        let c = work(&w, 0.0) - tank.level_j;
        let (a, b) = (w.k * w.s1 * w.s1, 2.0 * w.k * w.s0 * w.s1);
        // The larger root of a β² + b β + c as a series in c, to (ac/b²)² ≈ 1e-19.
        let expected = -c / b - a * c * c / b.powi(3);
        let beta = tank.bias_scale(&w, 0.0, 1e-3);
        assert!(
            (beta / expected - 1.0).abs() < 1e-12,
            "{beta} against {expected}"
        );
    }

    #[test]
    fn a_push_that_gives_energy_back_is_never_cut() {
        // W(β) = 1e-3 (1 − β)² J: the step alone needs more than the 0.5e-3 J of room,
        // the full push none.
        let w = StepWork {
            s0: 1e-3,
            s1: -1e-3,
            k: 1000.0,
            j: 0.0,
        };
        let (tank, perpendicular_j) = with_room(0.5e-3);
        assert_eq!(tank.bias_scale(&w, perpendicular_j, 1e-3), 1.0);
    }

    #[test]
    fn a_step_that_no_scale_can_pay_for_gets_no_push() {
        // W(β) = 1e-3 (1 + β)² − 3e-3 (1 + β) J is least, −2.25e-3 J, at β = 0.5: never
        // within a room of −2.5e-3 J (the perpendicular step alone spent more than the
        // tank holds).
        let w = StepWork {
            s0: 1e-3,
            s1: 1e-3,
            k: 1000.0,
            j: 3.0,
        };
        let (tank, perpendicular_j) = with_room(-2.5e-3);
        assert_eq!(tank.bias_scale(&w, perpendicular_j, 1e-3), 0.0);
    }

    #[test]
    fn bad_limits_name_the_field() {
        let e = EnergyTank::new(0.0, 0.0).unwrap_err().to_string();
        assert!(e.contains("tank_max_j"), "{e}");
        let e = EnergyTank::new(1.0, -1.0).unwrap_err().to_string();
        assert!(e.contains("tank_trickle_w"), "{e}");
    }
}
