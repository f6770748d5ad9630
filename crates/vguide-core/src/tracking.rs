//! Tracked projection: the nearest point searched in a window around the previous tick's
//! answer, so that a self-crossing path is followed branch by branch.

use crate::error::{CoreResult, positive};
use crate::path::{Curve, Path, Point, Projection};

/// How the tracked nearest point searches and when it gives up on the window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingConfig {
    /// Half-width of the arclength window searched around the previous `s*`, m. On a
    /// polyline the window is further capped at
    /// [`MAX_WINDOW_SEGMENTS`](crate::path::MAX_WINDOW_SEGMENTS) segments each side.
    pub window_m: f64,
    /// When the windowed nearest point is farther than this, a global search is made and
    /// taken if it is less than half as far, m.
    pub reacquire_distance_m: f64,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        Self {
            window_m: 0.02,
            reacquire_distance_m: 0.03,
        }
    }
}

impl TrackingConfig {
    /// Checks that both distances are finite and positive.
    pub fn validate(&self) -> CoreResult<()> {
        positive("window_m", self.window_m)?;
        positive("reacquire_distance_m", self.reacquire_distance_m)?;
        Ok(())
    }
}

/// Times the window is slid forward or back before falling back to a global search.
const MAX_WINDOW_SLIDES: usize = 4;

/// State of the tracked nearest point `s*`.
#[derive(Debug, Clone)]
pub struct Tracker {
    config: TrackingConfig,
    s: Option<f64>,
    reacquisitions: u64,
}

impl Tracker {
    /// A tracker that has not yet acquired the path.
    pub fn new(config: TrackingConfig) -> CoreResult<Self> {
        config.validate()?;
        Ok(Self {
            config,
            s: None,
            reacquisitions: 0,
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

    /// Forgets the path; the next update acquires it globally.
    pub fn reset(&mut self) {
        self.s = None;
    }

    /// Advances `s*` for the tool point `x` and returns the projection (with `s` wrapped
    /// into the path's range).
    pub fn update(&mut self, path: &Path, x: &Point) -> Projection {
        let mut p = match self.s {
            None => path.nearest(x),
            Some(s_prev) => self.track(path, x, s_prev),
        };
        p.s = path.wrap(p.s);
        self.s = Some(p.s);
        p
    }

    fn track(&mut self, path: &Path, x: &Point, s_prev: f64) -> Projection {
        let mut centre = s_prev;
        let mut p = Projection {
            s: s_prev,
            point: *x,
            distance: f64::INFINITY,
            at_window_edge: true,
        };
        for _ in 0..=MAX_WINDOW_SLIDES {
            let (lo, hi) = path.tracking_window(centre, self.config.window_m);
            p = path.nearest_in_range(x, lo, hi);
            if !p.at_window_edge {
                break;
            }
            centre = p.s;
        }
        if p.at_window_edge || p.distance > self.config.reacquire_distance_m {
            let global = path.nearest(x);
            if p.at_window_edge || global.distance < 0.5 * p.distance {
                self.reacquisitions += 1;
                return global;
            }
        }
        p
    }
}
