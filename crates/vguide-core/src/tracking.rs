//! Tracked projection: the nearest point searched in a window around the previous tick's
//! answer, so that a self-crossing path is followed branch by branch.

use crate::error::{CoreResult, positive};
use crate::path::{Curve, GlobalMemo, Locator, Point, Projection, WindowMemo};

/// How the tracked nearest point searches, when it holds still, and when it gives up on
/// the window.
///
/// Each tick the nearest point is searched in `[s* − window, s* + window]` (on a polyline
/// also at most [`MAX_WINDOW_SEGMENTS`](crate::path::MAX_WINDOW_SEGMENTS) segments each
/// side). If the minimum lies on the window's edge the window slides, up to four times, and
/// then a global search takes over. `s*` moves backwards only when that brings the path
/// more than `hysteresis_m` closer, so tremor cannot make it jitter, and a global
/// re-acquisition needs the windowed answer to stay worse for `reacquire_ticks` ticks: at a
/// crossing of two branches the window keeps the current branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingConfig {
    /// Half-width of the arclength window searched around the previous `s*`, m.
    pub window_m: f64,
    /// How much closer a point behind the current `s*` must be before `s*` moves back to
    /// it, m. (On the path this is how far back the tool must go.)
    pub hysteresis_m: f64,
    /// A global search is tried once the windowed nearest point is farther than this, m;
    /// it is taken when it is less than half as far for `reacquire_ticks` ticks in a row.
    pub reacquire_distance_m: f64,
    /// Consecutive ticks the global answer must be better before the tracker jumps to it.
    pub reacquire_ticks: u32,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        Self {
            window_m: 0.02,
            hysteresis_m: 0.0005,
            reacquire_distance_m: 0.03,
            reacquire_ticks: 20,
        }
    }
}

impl TrackingConfig {
    /// Checks the distances (window and re-acquisition distance `> 0`, hysteresis `>= 0`
    /// and below the window).
    pub fn validate(&self) -> CoreResult<()> {
        positive("window_m", self.window_m)?;
        crate::error::non_negative("hysteresis_m", self.hysteresis_m)?;
        if self.hysteresis_m >= self.window_m {
            return Err(crate::error::CoreError::OutOfRange {
                name: "hysteresis_m",
                value: self.hysteresis_m,
                range: "smaller than window_m",
            });
        }
        positive("reacquire_distance_m", self.reacquire_distance_m)?;
        Ok(())
    }
}

/// A tracker's state that decides its answers, without its search hints
/// ([`Tracker::step`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerStep {
    config: TrackingConfig,
    s: Option<f64>,
    lost_ticks: u32,
    reacquisitions: u64,
}

/// Times the window is slid forward or back before falling back to a global search.
const MAX_WINDOW_SLIDES: usize = 4;

/// State of the tracked nearest point `s*`.
#[derive(Debug, Clone)]
pub struct Tracker {
    config: TrackingConfig,
    s: Option<f64>,
    /// Where the last projection landed: where the next window's lookups start. It
    /// changes no answer, only how fast it is found.
    near: Locator,
    /// What the last windowed search proved, which lets the next pass over most of the
    /// window. Like `near`, it changes no answer.
    memo: WindowMemo,
    /// What the last global search while far from the path found, which lets the next
    /// ticks skip it while it surely finds nothing nearer. Like `near`, it changes no
    /// answer.
    global: GlobalMemo,
    reacquisitions: u64,
    lost_ticks: u32,
}

impl Tracker {
    /// A tracker that has not yet acquired the path.
    pub fn new(config: TrackingConfig) -> CoreResult<Self> {
        config.validate()?;
        Ok(Self {
            config,
            s: None,
            near: Locator::None,
            memo: WindowMemo::default(),
            global: GlobalMemo::default(),
            reacquisitions: 0,
            lost_ticks: 0,
        })
    }

    /// The tracker's configuration.
    pub fn config(&self) -> TrackingConfig {
        self.config
    }

    /// The current tracked arclength, if the path has been acquired.
    pub fn s(&self) -> Option<f64> {
        self.s
    }

    /// How many global re-acquisitions happened after the first acquisition.
    pub fn reacquisitions(&self) -> u64 {
        self.reacquisitions
    }

    /// What decides this tracker's next answers: a few words to keep from before an
    /// update, where a clone would copy its search hints too.
    pub fn step(&self) -> TrackerStep {
        TrackerStep {
            config: self.config,
            s: self.s,
            lost_ticks: self.lost_ticks,
            reacquisitions: self.reacquisitions,
        }
    }

    /// True when `self` answers any query exactly as the tracker `other` was taken from
    /// does: the same configuration, `s*` and count of lost ticks (re-acquisition counts
    /// may differ).
    pub fn in_step_with(&self, other: &TrackerStep) -> bool {
        self.config == other.config && self.s == other.s && self.lost_ticks == other.lost_ticks
    }

    /// Takes the update another tracker made, `before` → `after`, when `self` was in step
    /// with `before` ([`Tracker::in_step_with`]): the update `self` would have made for the
    /// same query, its re-acquisition count advanced as `before`'s was. The other's memo
    /// is not taken: it only speeds a search, and a tracker that follows seldom searches.
    pub fn follow(&mut self, before: &TrackerStep, after: &Tracker) {
        debug_assert!(self.in_step_with(before));
        self.s = after.s;
        self.near = after.near;
        self.lost_ticks = after.lost_ticks;
        self.reacquisitions += after.reacquisitions - before.reacquisitions;
    }

    /// Forgets the path; the next update acquires it globally.
    pub fn reset(&mut self) {
        self.s = None;
        self.near = Locator::None;
        self.memo.forget();
        // `global` stays: what it proved is about its polyline's distance from a point,
        // true whatever the tracker does.
        self.lost_ticks = 0;
    }

    /// Advances `s*` for the tool point `x` and returns the projection (with `s` wrapped
    /// into the path's range). `path` is a [`crate::path::Path`] or the shape one holds
    /// (the servo tick passes the shape, so that the calls on it inline); a tracker must
    /// be given the same path every update.
    pub fn update<C: Curve + ?Sized>(&mut self, path: &C, x: &Point) -> Projection {
        let mut p = match self.s {
            None => path.nearest(x),
            Some(s_prev) => self.track(path, x, s_prev),
        };
        p.s = path.wrap(p.s);
        self.s = Some(p.s);
        self.near = p.locator;
        p
    }

    fn track<C: Curve + ?Sized>(&mut self, path: &C, x: &Point, s_prev: f64) -> Projection {
        let mut centre = s_prev;
        let mut p = Projection {
            s: s_prev,
            point: *x,
            distance: f64::INFINITY,
            at_window_edge: true,
            locator: Locator::None,
        };
        let mut near = self.near;
        for _ in 0..=MAX_WINDOW_SLIDES {
            p = path.nearest_in_window_remembering(
                x,
                centre,
                self.config.window_m,
                near,
                &mut self.memo,
            );
            if !p.at_window_edge {
                break;
            }
            centre = p.s;
            near = p.locator;
        }
        if p.at_window_edge {
            // Out of the window's reach even after sliding: the tool has truly left.
            self.reacquisitions += 1;
            self.lost_ticks = 0;
            return path.nearest(x);
        }
        if p.distance > self.config.reacquire_distance_m {
            if let Some(global) = path.nearest_if_nearer(x, 0.5 * p.distance, &mut self.global) {
                self.lost_ticks += 1;
                if self.lost_ticks >= self.config.reacquire_ticks {
                    self.reacquisitions += 1;
                    self.lost_ticks = 0;
                    return global;
                }
            } else {
                self.lost_ticks = 0;
            }
        } else {
            self.lost_ticks = 0;
        }
        // The window's `s` is unwrapped around `s_prev`, so a smaller `s` is a step back.
        // Step back only when that brings the path more than `hysteresis_m` closer: tremor
        // on the path, or two nearly equidistant stretches (a curling end), cannot make s*
        // flip back and forth.
        if p.s < s_prev {
            let point = path.point(s_prev);
            let held = (x - point).norm();
            if held - p.distance <= self.config.hysteresis_m {
                return Projection {
                    s: s_prev,
                    point,
                    distance: held,
                    at_window_edge: false,
                    locator: Locator::None,
                };
            }
        }
        p
    }
}
