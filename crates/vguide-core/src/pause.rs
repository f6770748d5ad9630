//! Pause-aware guidance **\[ext\]**: a demonstrated pause holds the desired speed at zero for
//! its dwell when the tracked point reaches it, then guidance resumes.
//!
//! The rule, per tick, from the tracked `s*`:
//! 1. The next pending pause (in order of arclength) is *reached* when
//!    `s* ≥ s_pause − reach_m`. From then on the pause factor is 0 for `dwell_s` seconds:
//!    `v_d = 0` and every push (`f_push`, end ramp) is scaled by 0, so no fixture drives the
//!    user during the dwell.
//! 2. After the dwell the factor rises linearly back to 1 over `resume_ramp_s`, so the
//!    active fixture resumes without a jolt. The passive fixture never pushes at all; for it
//!    the pause only changes the speed gain.
//! 3. Each pause fires once per traversal. A pause the user has already passed by more than
//!    `reach_m` when it becomes next (after a jump) is skipped. On a closed path the pauses
//!    re-arm when `s*` wraps.
//!
//! A user who holds still past the dwell is not held back: nothing in the rule waits for
//! motion, so a short pause and a long stop are told apart by the demonstrated dwell alone.

use crate::error::{CoreError, CoreResult, non_negative};

/// One demonstrated pause.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pause {
    /// Arclength of the pause point, m.
    pub s: f64,
    /// How long the demonstrator stayed still there, s.
    pub dwell_s: f64,
}

/// A validated, sorted list of pauses with the rule's two parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct PauseSchedule {
    pauses: Vec<Pause>,
    /// Distance before the pause point at which it counts as reached, m.
    pub reach_m: f64,
    /// Time over which guidance fades back in after a dwell, s.
    pub resume_ramp_s: f64,
}

impl PauseSchedule {
    /// The schedule on a path scaled by `k`: pause points move with the arclength; dwell
    /// times and the reach distance stay.
    pub fn scaled(&self, k: f64) -> Self {
        let mut out = self.clone();
        for p in &mut out.pauses {
            p.s *= k;
        }
        out
    }

    /// Default `reach_m`: 1 mm.
    pub const DEFAULT_REACH_M: f64 = 0.001;
    /// Default `resume_ramp_s`: 0.2 s.
    pub const DEFAULT_RESUME_RAMP_S: f64 = 0.2;

    /// Pauses on a path of length `length_m`: each `s` in `[0, length]`, dwell finite and
    /// `>= 0`; they are sorted by `s`.
    pub fn new(
        mut pauses: Vec<Pause>,
        length_m: f64,
        reach_m: f64,
        resume_ramp_s: f64,
    ) -> CoreResult<Self> {
        non_negative("reach_m", reach_m)?;
        non_negative("resume_ramp_s", resume_ramp_s)?;
        for p in &pauses {
            if !(p.s.is_finite() && p.s >= 0.0 && p.s <= length_m) {
                return Err(CoreError::OutOfRange {
                    name: "pause.s",
                    value: p.s,
                    range: "within [0, path length]",
                });
            }
            non_negative("pause.dwell_s", p.dwell_s)?;
        }
        pauses.sort_by(|a, b| a.s.total_cmp(&b.s));
        Ok(Self {
            pauses,
            reach_m,
            resume_ramp_s,
        })
    }

    /// No pauses.
    pub fn empty() -> Self {
        Self {
            pauses: Vec::new(),
            reach_m: Self::DEFAULT_REACH_M,
            resume_ramp_s: Self::DEFAULT_RESUME_RAMP_S,
        }
    }

    /// The pauses, sorted by arclength.
    pub fn pauses(&self) -> &[Pause] {
        &self.pauses
    }
}

/// Where the pause rule stands: which pause is next, and the time left in a dwell.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PauseClock {
    next: usize,
    /// Dwell time left, s (0 when not in a pause).
    remaining_s: f64,
    /// Time since the last dwell ended, s (`None` before any).
    since_resume_s: Option<f64>,
    last_s: Option<f64>,
}

impl PauseClock {
    /// Restarts the rule (after a reset or re-acquisition at start).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// True while a dwell is running.
    pub fn in_dwell(&self) -> bool {
        self.remaining_s > 0.0
    }

    /// Advances the rule by one tick of `dt_s` at tracked arclength `s`, and returns the
    /// factor in `[0, 1]` that scales the desired speed and every push.
    #[inline]
    pub fn update(
        &mut self,
        schedule: &PauseSchedule,
        s: f64,
        dt_s: f64,
        length_m: f64,
        closed: bool,
    ) -> f64 {
        let pauses = &schedule.pauses;
        if pauses.is_empty() {
            return 1.0;
        }
        match self.last_s {
            None => self.next = pauses.partition_point(|p| p.s < s - schedule.reach_m),
            Some(last) if closed && last - s > 0.5 * length_m => self.next = 0,
            _ => {}
        }
        self.last_s = Some(s);
        if self.remaining_s > 0.0 {
            self.remaining_s -= dt_s;
            if self.remaining_s > 0.0 {
                return 0.0;
            }
            self.remaining_s = 0.0;
            self.since_resume_s = Some(0.0);
            return 0.0;
        }
        while let Some(p) = pauses.get(self.next) {
            if s < p.s - schedule.reach_m {
                break;
            }
            self.next += 1;
            if s <= p.s + schedule.reach_m && p.dwell_s > 0.0 {
                self.remaining_s = p.dwell_s - dt_s;
                self.since_resume_s = None;
                return 0.0;
            }
        }
        match self.since_resume_s.as_mut() {
            Some(t) if schedule.resume_ramp_s > 0.0 && *t < schedule.resume_ramp_s => {
                *t += dt_s;
                (*t / schedule.resume_ramp_s).min(1.0)
            }
            _ => 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Pause, PauseClock, PauseSchedule};
    use crate::error::CoreError;

    /// Quarter-second ticks, so that every time below is exact in binary.
    const DT: f64 = 0.25;

    /// Pauses on a path of `length_m`, with a reach of 1/8 m and a resume ramp of 1/2 s.
    fn schedule_on(length_m: f64, pauses: &[(f64, f64)]) -> PauseSchedule {
        let pauses = pauses
            .iter()
            .map(|&(s, dwell_s)| Pause { s, dwell_s })
            .collect();
        PauseSchedule::new(pauses, length_m, 0.125, 0.5).unwrap()
    }

    /// The same on a 1 m path.
    fn schedule(pauses: &[(f64, f64)]) -> PauseSchedule {
        schedule_on(1.0, pauses)
    }

    /// The factors and dwell flags of a fresh clock's updates at arclengths `s` on a path
    /// of `length_m`, closed or not.
    fn run_on(
        schedule: &PauseSchedule,
        length_m: f64,
        closed: bool,
        s: &[f64],
    ) -> Vec<(f64, bool)> {
        let mut clock = PauseClock::default();
        s.iter()
            .map(|&s| {
                let factor = clock.update(schedule, s, DT, length_m, closed);
                (factor, clock.in_dwell())
            })
            .collect()
    }

    /// The same on an open path of 1 m.
    fn run(schedule: &PauseSchedule, s: &[f64]) -> Vec<(f64, bool)> {
        run_on(schedule, 1.0, false, s)
    }

    /// The factors alone on a closed path of `length_m`.
    fn run_closed(schedule: &PauseSchedule, length_m: f64, s: &[f64]) -> Vec<f64> {
        factors_of(run_on(schedule, length_m, true, s))
    }

    /// The factors of a run's updates, without their dwell flags.
    fn factors_of(run: Vec<(f64, bool)>) -> Vec<f64> {
        run.into_iter().map(|(factor, _)| factor).collect()
    }

    #[test]
    fn pauses_are_sorted_and_scale_with_the_path() {
        let schedule = schedule(&[(0.75, 1.0), (0.25, 2.0)]);
        let s: Vec<f64> = schedule.pauses().iter().map(|p| p.s).collect();
        assert_eq!(s, [0.25, 0.75]);
        let doubled = schedule.scaled(2.0);
        let s: Vec<f64> = doubled.pauses().iter().map(|p| p.s).collect();
        assert_eq!(s, [0.5, 1.5]);
        // Dwell times and the reach stay.
        assert_eq!(doubled.pauses()[0].dwell_s, 2.0);
        assert_eq!(doubled.reach_m, 0.125);
    }

    #[test]
    fn bad_pauses_name_the_field() {
        let bad = |pauses: Vec<Pause>, reach: f64| PauseSchedule::new(pauses, 1.0, reach, 0.2);
        let name = |r: Result<PauseSchedule, CoreError>| match r {
            Err(CoreError::OutOfRange { name, .. }) => name,
            other => panic!("expected an out-of-range error, got {other:?}"),
        };
        let at = |s: f64, dwell_s: f64| vec![Pause { s, dwell_s }];
        assert_eq!(name(bad(at(1.5, 1.0), 0.0)), "pause.s");
        assert_eq!(name(bad(at(-0.1, 1.0), 0.0)), "pause.s");
        assert_eq!(name(bad(at(0.5, -1.0), 0.0)), "pause.dwell_s");
        assert_eq!(name(bad(Vec::new(), -1.0)), "reach_m");
        // The ends themselves are valid places to pause.
        let ends = vec![
            Pause {
                s: 0.0,
                dwell_s: 0.0,
            },
            Pause {
                s: 1.0,
                dwell_s: 0.0,
            },
        ];
        assert!(bad(ends, 0.0).is_ok());
    }

    #[test]
    fn a_reached_pause_holds_zero_for_its_dwell_then_ramps_back() {
        // A 1 s dwell at 0.5 m, reached from 0.375 m (exactly its reach before it): four
        // ticks of zero, the reaching tick among them, then the 1/2 s ramp in two steps.
        let schedule = schedule(&[(0.5, 1.0)]);
        let s = [0.25, 0.375, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4];
        let expected = [
            (1.0, false),
            (0.0, true),
            (0.0, true),
            (0.0, true),
            (0.0, false),
            (0.5, false),
            (1.0, false),
            (1.0, false),
        ];
        assert_eq!(run(&schedule, &s), expected);
    }

    #[test]
    fn a_pause_passed_by_more_than_the_reach_is_skipped_and_one_at_the_reach_is_not() {
        let schedule = schedule(&[(0.5, 1.0)]);
        // A jump from 0.25 to just past 0.5 + reach: no dwell.
        let past = run(&schedule, &[0.25, 0.625 + 1e-9, 0.7]);
        assert_eq!(past, [(1.0, false); 3]);
        // A jump to exactly 0.5 + reach still counts as reaching it.
        assert_eq!(run(&schedule, &[0.25, 0.625]), [(1.0, false), (0.0, true)]);
    }

    #[test]
    fn the_first_update_finds_the_pauses_within_reach_either_side() {
        let two = schedule(&[(0.25, 1.0), (0.75, 1.0)]);
        // Starting past the first by more than the reach: the second is the one pending.
        let started = run(&two, &[0.5, 0.625]);
        assert_eq!(started, [(1.0, false), (0.0, true)]);
        // Starting within reach before a pause, or exactly the reach past one: reached.
        assert_eq!(run(&two, &[0.7]), [(0.0, true)]);
        assert_eq!(run(&two, &[0.375]), [(0.0, true)]);
    }

    #[test]
    fn a_pause_without_dwell_and_a_ramp_of_zero_leave_the_factor_at_one() {
        let none = run(&schedule(&[(0.5, 0.0)]), &[0.25, 0.5, 0.75]);
        assert_eq!(none, [(1.0, false); 3]);
        let pauses = vec![Pause {
            s: 0.5,
            dwell_s: 0.25,
        }];
        let sudden = PauseSchedule::new(pauses, 1.0, 0.125, 0.0).unwrap();
        // A quarter-second dwell: the one tick of zero ends it, then 1 at once.
        let back = run(&sudden, &[0.5, 0.5, 0.5]);
        assert_eq!(back, [(0.0, false), (1.0, false), (1.0, false)]);
    }

    #[test]
    fn a_reset_restarts_the_rule() {
        let schedule = schedule(&[(0.5, 1.0)]);
        let mut clock = PauseClock::default();
        for s in [0.25, 0.5, 0.5] {
            clock.update(&schedule, s, DT, 1.0, false);
        }
        assert!(clock.in_dwell());
        clock.reset();
        assert!(!clock.in_dwell());
        // The pause is pending again from where the rule restarts: a fresh 1 s dwell.
        let again: Vec<bool> = (0..4)
            .map(|_| {
                assert_eq!(clock.update(&schedule, 0.5, DT, 1.0, false), 0.0);
                clock.in_dwell()
            })
            .collect();
        assert_eq!(again, [true, true, true, false]);
    }

    #[test]
    fn a_closed_path_rearms_its_pauses_when_the_tracked_point_wraps() {
        let schedule = schedule(&[(0.5, 1.0)]);
        // Once passed, the pause fires again after the wrap (a step back of 0.85 m on a
        // 1 m loop), and not while the point stays at it after its dwell.
        let s = [0.25, 0.5, 0.5, 0.5, 0.5, 0.5, 0.9, 0.1, 0.5];
        let factors = run_closed(&schedule, 1.0, &s);
        assert_eq!(factors, [1.0, 0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 0.0]);
        // On an open path the same step back re-arms nothing.
        let open = factors_of(run(&schedule, &s));
        assert_eq!(open, [1.0, 0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0]);
        // A step back of exactly half the loop is not a wrap, nor is a smaller one on a
        // longer loop (0.5 m of 2 m).
        let half = run_closed(&schedule, 1.0, &[0.5, 0.5, 0.5, 0.5, 0.75, 0.25, 0.5]);
        assert_eq!(half, [0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0]);
        let long = schedule_on(2.0, &[(0.5, 1.0)]);
        let back = run_closed(&long, 2.0, &[0.5, 0.5, 0.5, 0.5, 1.0, 0.5]);
        assert_eq!(back, [0.0, 0.0, 0.0, 0.0, 0.5, 1.0]);
    }
}
