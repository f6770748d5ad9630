//! The guide file: one self-describing, versioned JSON document holding a demonstration's
//! path (uniform in arclength), its speed profile, its pauses and its provenance.
//!
//! JSON was chosen over TOML because a guide holds up to millions of numbers, which JSON
//! arrays keep compact and every plotting tool reads directly.
//!
//! ```json
//! { "format": "vguide-guide", "version": 1,
//!   "length_m": 0.31, "duration_s": 7.2, "samples": 720,
//!   "s": [0.0, 0.001, …], "points": [[x, y, z], …], "speed": [0.0, 0.012, …],
//!   "pauses": [{ "s": 0.15, "dwell_s": 1.0 }],
//!   "provenance": { "source": "demo.csv", "sample_rate_hz": 100.0, … } }
//! ```

use std::path::Path as FsPath;

use serde::{Deserialize, Serialize};
use vguide_core::prelude::*;

use crate::error::DemoError;

/// The `format` string every guide carries.
pub const FORMAT: &str = "vguide-guide";
/// The version this build writes and reads.
pub const VERSION: u32 = 1;

/// Where a guide came from and how it was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The demonstration file.
    pub source: String,
    /// Units of the source positions (`m` or `mm`).
    pub source_units: String,
    /// Median sample rate of the demonstration, Hz.
    pub sample_rate_hz: f64,
    /// Rows read from the source.
    pub rows_read: usize,
    /// Exact duplicate samples dropped.
    pub duplicates_dropped: usize,
    /// Position filter, in words.
    pub position_filter: String,
    /// Position filter window, s.
    pub position_window_s: f64,
    /// Speed filter window, s.
    pub speed_window_s: f64,
    /// Polynomial degree of both filters.
    pub filter_order: usize,
    /// Pause detection: speed threshold, m/s.
    pub pause_speed_m_per_s: f64,
    /// Pause detection: minimum duration, s.
    pub pause_min_s: f64,
    /// Arclength step of the resampled path, m.
    pub resample_step_m: f64,
    /// The program that wrote the guide.
    pub created_by: String,
}

/// A pause: where along the path, and for how long.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GuidePause {
    /// Arclength, m.
    pub s: f64,
    /// Dwell, s.
    pub dwell_s: f64,
}

/// Largest speed a guide may hold, m/s.
pub const MAX_SPEED: f64 = 5.0;
/// Largest guide file read, bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// A guide: a demonstration turned into a path, a speed profile and pauses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Guide {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// Path length, m.
    pub length_m: f64,
    /// Demonstration duration, s.
    pub duration_s: f64,
    /// Demonstration samples used (after dropping duplicates).
    pub samples: usize,
    /// Arclength of each path point, m (uniform steps, strictly increasing).
    pub s: Vec<f64>,
    /// Path points, m.
    pub points: Vec<[f64; 3]>,
    /// Demonstrated speed at each path point, m/s.
    pub speed: Vec<f64>,
    /// Detected pauses, by arclength.
    pub pauses: Vec<GuidePause>,
    /// How the guide was made.
    pub provenance: Provenance,
}

/// Summary statistics of a guide, as `vguide demo inspect` prints them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GuideSummary {
    /// Path length, m.
    pub length_m: f64,
    /// Demonstration duration, s.
    pub duration_s: f64,
    /// Demonstration samples.
    pub samples: usize,
    /// Points of the resampled path.
    pub path_points: usize,
    /// Lowest speed on the path, m/s.
    pub speed_min: f64,
    /// Mean speed while moving: length / (duration − total dwell), m/s.
    pub speed_mean: f64,
    /// Highest speed, m/s.
    pub speed_max: f64,
    /// The pauses.
    pub pauses: Vec<GuidePause>,
}

impl Guide {
    /// Checks every invariant a reader relies on.
    pub fn validate(&self, origin: &FsPath) -> Result<(), DemoError> {
        let bad = |message: String| DemoError::Guide {
            path: origin.to_path_buf(),
            message,
        };
        if self.format != FORMAT {
            return Err(bad(format!(
                "format is {:?}, expected {FORMAT:?}",
                self.format
            )));
        }
        if self.version != VERSION {
            return Err(bad(format!(
                "version {} is not supported (this build reads {VERSION})",
                self.version
            )));
        }
        let n = self.s.len();
        if n < 2 || self.points.len() != n || self.speed.len() != n {
            return Err(bad(format!(
                "needs at least 2 path points and equal lengths of s, points and speed (got {}, {}, {})",
                n,
                self.points.len(),
                self.speed.len()
            )));
        }
        for i in 0..n {
            if !self.s[i].is_finite() || self.points[i].iter().any(|c| !c.is_finite()) {
                return Err(bad(format!("path point {i} is not finite")));
            }
            if !(self.speed[i].is_finite() && self.speed[i] >= 0.0) {
                return Err(bad(format!(
                    "speed[{i}] = {}: must be finite and >= 0",
                    self.speed[i]
                )));
            }
            if i > 0 && self.s[i] <= self.s[i - 1] {
                return Err(bad(format!(
                    "s[{i}] = {} is not after s[{}] = {}",
                    self.s[i],
                    i - 1,
                    self.s[i - 1]
                )));
            }
        }
        self.check_derived(origin)?;
        for (i, p) in self.pauses.iter().enumerate() {
            if !(p.s.is_finite() && p.s >= 0.0 && p.s <= self.s[n - 1] + 1e-9) {
                return Err(bad(format!(
                    "pauses[{i}].s = {}: must be within [0, {}]",
                    p.s,
                    self.s[n - 1]
                )));
            }
            if !(p.dwell_s.is_finite() && p.dwell_s >= 0.0) {
                return Err(bad(format!(
                    "pauses[{i}].dwell_s = {}: must be finite and >= 0",
                    p.dwell_s
                )));
            }
        }
        Ok(())
    }

    /// Reads and validates a guide file.
    pub fn load(path: &FsPath) -> Result<Self, DemoError> {
        let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        if size > MAX_FILE_BYTES {
            return Err(DemoError::Guide {
                path: path.to_path_buf(),
                message: format!(
                    "{size} bytes: larger than any guide vguide writes ({MAX_FILE_BYTES} bytes)"
                ),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|source| DemoError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json(&text, path)
    }

    /// Parses and validates a guide from its JSON text; `origin` names it in errors.
    pub fn from_json(text: &str, origin: &FsPath) -> Result<Self, DemoError> {
        let guide: Guide = serde_json::from_str(text).map_err(|e| DemoError::Guide {
            path: origin.to_path_buf(),
            message: format!("line {}, column {}: {e}", e.line(), e.column()),
        })?;
        guide.validate(origin)?;
        Ok(guide)
    }

    /// The fields derived from the points are recomputed and must agree: `s` starts at 0
    /// and grows by each chord's length, `length_m` is the last `s`, `duration_s` is a
    /// positive time that holds every dwell, and speeds are ones a hand makes.
    fn check_derived(&self, origin: &FsPath) -> Result<(), DemoError> {
        let bad = |message: String| DemoError::Guide {
            path: origin.to_path_buf(),
            message,
        };
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 + 1e-6 * b.abs();
        if !close(self.s[0], 0.0) {
            return Err(bad(format!("s[0] = {}: must be 0", self.s[0])));
        }
        for i in 1..self.s.len() {
            let (a, b) = (&self.points[i - 1], &self.points[i]);
            let chord =
                ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt();
            if !close(self.s[i] - self.s[i - 1], chord) {
                return Err(bad(format!(
                    "s[{i}] - s[{}] = {} disagrees with the distance between points {} and {i} ({chord})",
                    i - 1,
                    self.s[i] - self.s[i - 1],
                    i - 1
                )));
            }
        }
        let last = self.s[self.s.len() - 1];
        if !close(self.length_m, last) {
            return Err(bad(format!(
                "length_m = {}: must equal the path's arclength {last}",
                self.length_m
            )));
        }
        let dwell: f64 = self.pauses.iter().map(|p| p.dwell_s).sum();
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 1e5)
            || self.duration_s < dwell
        {
            return Err(bad(format!(
                "duration_s = {}: must be in (0, 1e5] s and hold the pauses' {dwell} s",
                self.duration_s
            )));
        }
        if let Some((i, v)) = self.speed.iter().enumerate().find(|(_, v)| **v > MAX_SPEED) {
            return Err(bad(format!(
                "speed[{i}] = {v}: faster than a hand guides a stylus ({MAX_SPEED} m/s)"
            )));
        }
        Ok(())
    }

    /// Writes the guide as JSON.
    pub fn save(&self, path: &FsPath) -> Result<(), DemoError> {
        let text = serde_json::to_string(self).map_err(|e| DemoError::Guide {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        // Written beside the target and renamed over it: a failure leaves any earlier
        // file whole.
        let io = |source| DemoError::Io {
            path: path.to_path_buf(),
            source,
        };
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
        let mut tmp = tempfile::Builder::new()
            .permissions(
                <std::fs::Permissions as std::os::unix::fs::PermissionsExt>::from_mode(0o644),
            )
            .tempfile_in(dir.unwrap_or(FsPath::new(".")))
            .map_err(io)?;
        std::io::Write::write_all(&mut tmp, text.as_bytes()).map_err(io)?;
        tmp.persist(path).map_err(|e| io(e.error))?;
        Ok(())
    }

    /// Length, duration, speeds and pauses.
    pub fn summary(&self) -> GuideSummary {
        let dwell: f64 = self.pauses.iter().map(|p| p.dwell_s).sum();
        let moving = (self.duration_s - dwell).max(f64::EPSILON);
        GuideSummary {
            length_m: self.length_m,
            duration_s: self.duration_s,
            samples: self.samples,
            path_points: self.s.len(),
            speed_min: self.speed.iter().copied().fold(f64::INFINITY, f64::min),
            speed_mean: self.length_m / moving,
            speed_max: self.speed.iter().copied().fold(0.0, f64::max),
            pauses: self.pauses.clone(),
        }
    }

    /// The path, the speed profile (floored at `min_speed_fraction` of the mean moving
    /// speed, so that the slow-down into a pause cannot stall the guidance for good) and the
    /// pause schedule.
    pub fn to_field_parts(
        &self,
        min_speed_fraction: f64,
    ) -> CoreResult<(Polyline, SpeedProfile, PauseSchedule)> {
        let points = self
            .points
            .iter()
            .map(|p| Point::new(p[0], p[1], p[2]))
            .collect();
        let path = Polyline::new(points, false)?;
        let floor = min_speed_fraction.max(0.0) * self.summary().speed_mean;
        let v = self.speed.iter().map(|&v| v.max(floor)).collect();
        let speed = SpeedProfile::table(self.s.clone(), v)?;
        let pauses = self
            .pauses
            .iter()
            .map(|p| Pause {
                s: p.s,
                dwell_s: p.dwell_s,
            })
            .collect();
        let schedule = PauseSchedule::new(
            pauses,
            vguide_core::path::Curve::length(&path),
            PauseSchedule::DEFAULT_REACH_M,
            PauseSchedule::DEFAULT_RESUME_RAMP_S,
        )?;
        Ok((path, speed, schedule))
    }
}
