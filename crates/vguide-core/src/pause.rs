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
