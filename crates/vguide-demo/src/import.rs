//! `vguide demo import`: a recorded motion (CSV of `t,x,y,z`) becomes a [`Guide`].
//!
//! The pipeline, each step with its option:
//! 1. validate: header with `t`, `x`, `y`, `z` (extra columns ignored), finite numbers,
//!    strictly increasing times, at least 3 distinct points, some motion;
//! 2. drop exact duplicate samples (same time and position), counting them;
//! 3. smooth positions by local quadratic regression (Savitzky–Golay on real timestamps)
//!    over `position_window_s`;
//! 4. speed by central differences of the smoothed positions, smoothed in turn over
//!    `speed_window_s`;
//! 5. pauses: speed below `pause_speed` for at least `pause_min_s`; each becomes one path
//!    point (the mean of its samples) with that dwell;
//! 6. resample the path uniformly in arclength every `resample_step_m`.

use std::path::{Path as FsPath, PathBuf};

use crate::error::{DemoError, check_non_negative, check_positive};
use crate::guide::{FORMAT, Guide, GuidePause, Provenance, VERSION};
use crate::smooth::{half_window_for, smooth};

/// Units of the positions in a demonstration file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Units {
    /// Metres.
    #[default]
    Metres,
    /// Millimetres (device-native recordings); converted to metres on reading.
    Millimetres,
}

impl Units {
    fn scale(self) -> f64 {
        match self {
            Units::Metres => 1.0,
            Units::Millimetres => 1e-3,
        }
    }
    fn name(self) -> &'static str {
        match self {
            Units::Metres => "m",
            Units::Millimetres => "mm",
        }
    }
}

/// Options of the import pipeline, with their defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImportOptions {
    /// Units of the file's positions. Default metres.
    pub units: Units,
    /// Position smoothing window, s. Default 0.2 (two periods of 10 Hz tremor).
    pub position_window_s: f64,
    /// Speed smoothing window, s. Default 0.2.
    pub speed_window_s: f64,
    /// Polynomial degree of both filters, 1–3. Default 2.
    pub filter_order: usize,
    /// Pause threshold, m/s. Default 0.005.
    pub pause_speed: f64,
    /// Shortest pause, s. Default 0.25.
    pub pause_min_s: f64,
    /// Arclength step of the resampled path, m. Default 0.001.
    pub resample_step_m: f64,
    /// A demonstration whose samples all lie within this distance of each other never
    /// moved, m. Default 0.001.
    pub min_extent_m: f64,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            units: Units::Metres,
            position_window_s: 0.2,
            speed_window_s: 0.2,
            filter_order: 2,
            pause_speed: 0.005,
            pause_min_s: 0.25,
            resample_step_m: 0.001,
            min_extent_m: 0.001,
        }
    }
}

impl ImportOptions {
    /// Checks every option's range.
    pub fn validate(&self) -> Result<(), DemoError> {
        check_positive("--position-window", self.position_window_s)?;
        check_positive("--speed-window", self.speed_window_s)?;
        if !(1..=crate::smooth::MAX_ORDER).contains(&self.filter_order) {
            return Err(DemoError::Option {
                name: "--filter-order",
                value: self.filter_order.to_string(),
                range: format!("1 to {}", crate::smooth::MAX_ORDER),
            });
        }
        check_non_negative("--pause-speed", self.pause_speed)?;
        check_positive("--pause-min", self.pause_min_s)?;
        check_positive("--resample-step", self.resample_step_m)?;
        check_non_negative("--min-extent", self.min_extent_m)?;
        Ok(())
    }
}

/// A validated demonstration: strictly increasing times and finite positions in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// Times, s.
    pub t: Vec<f64>,
    /// Positions, m.
    pub p: Vec<[f64; 3]>,
    /// Rows read (before dropping duplicates).
    pub rows_read: usize,
    /// Exact duplicates dropped.
    pub duplicates_dropped: usize,
    /// The file read.
    pub source: PathBuf,
    /// Its units.
    pub units: Units,
}

/// Reads and validates a demonstration CSV (header required).
pub fn read_demonstration(path: &FsPath, units: Units) -> Result<Demonstration, DemoError> {
    let file = std::fs::File::open(path).map_err(|source| DemoError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_demonstration_from(
        std::io::BufReader::with_capacity(1 << 20, file),
        path,
        units,
    )
}

/// [`read_demonstration`] from any reader; `path` names it in errors.
pub fn read_demonstration_from(
    reader: impl std::io::Read,
    path: &FsPath,
    units: Units,
) -> Result<Demonstration, DemoError> {
    let line_err = |line: usize, message: String| DemoError::Line {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut csv = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(reader);
    let header = csv
        .headers()
        .map_err(|e| line_err(1, e.to_string()))?
        .clone();
    let find = |name: &str| header.iter().position(|h| h.eq_ignore_ascii_case(name));
    let mut columns = [0usize; 4];
    for (slot, name) in columns.iter_mut().zip(["t", "x", "y", "z"]) {
        *slot = find(name).ok_or_else(|| {
            line_err(
                1,
                format!(
                    "missing column {name:?}: the header is {:?}, and needs t,x,y,z",
                    header.iter().collect::<Vec<_>>()
                ),
            )
        })?;
    }
    let scale = units.scale();
    let mut demo = Demonstration {
        t: Vec::new(),
        p: Vec::new(),
        rows_read: 0,
        duplicates_dropped: 0,
        source: path.to_path_buf(),
        units,
    };
    let mut record = csv::StringRecord::new();
    loop {
        match csv.read_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                let line = e.position().map_or(0, |p| p.line() as usize);
                return Err(line_err(line, e.to_string()));
            }
        }
        let line = record
            .position()
            .map_or(demo.rows_read + 2, |p| p.line() as usize);
        demo.rows_read += 1;
        let mut v = [0.0; 4];
        for (k, (&c, name)) in columns.iter().zip(["t", "x", "y", "z"]).enumerate() {
            let field = record
                .get(c)
                .ok_or_else(|| line_err(line, format!("missing value for column {name:?}")))?;
            let value: f64 = field
                .parse()
                .map_err(|_| line_err(line, format!("{name} = {field:?} is not a number")))?;
            if !value.is_finite() {
                return Err(line_err(
                    line,
                    format!("{name} = {value}: values must be finite"),
                ));
            }
            v[k] = value;
        }
        let p = [v[1] * scale, v[2] * scale, v[3] * scale];
        if let (Some(&t_prev), Some(p_prev)) = (demo.t.last(), demo.p.last()) {
            if v[0] == t_prev && p == *p_prev {
                demo.duplicates_dropped += 1;
                continue;
            }
            if v[0] <= t_prev {
                return Err(line_err(
                    line,
                    format!(
                        "t = {} is not after the previous sample's t = {t_prev}: times must increase",
                        v[0]
                    ),
                ));
            }
        }
        demo.t.push(v[0]);
        demo.p.push(p);
    }
    let mut distinct = 0;
    for (i, p) in demo.p.iter().enumerate() {
        if i == 0 || *p != demo.p[i - 1] {
            distinct += 1;
        }
    }
    if distinct < 3 {
        return Err(DemoError::Demonstration {
            path: path.to_path_buf(),
            message: format!("needs at least 3 distinct points, found {distinct}"),
        });
    }
    Ok(demo)
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Runs steps 3–6 on a validated demonstration.
pub fn build_guide(demo: &Demonstration, options: &ImportOptions) -> Result<Guide, DemoError> {
    options.validate()?;
    let n = demo.t.len();
    let extent = {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &demo.p {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        distance(&lo, &hi)
    };
    if extent < options.min_extent_m {
        return Err(DemoError::Demonstration {
            path: demo.source.clone(),
            message: format!(
                "the demonstration never moves: all samples lie within {:.3} mm (needs at least {:.3} mm)",
                extent * 1e3,
                options.min_extent_m * 1e3
            ),
        });
    }
    let t = &demo.t;
    let order = options.filter_order;
    let smoothed = smooth(
        t,
        &demo.p,
        half_window_for(t, options.position_window_s),
        order,
    );

    // Speed: central differences of the smoothed positions, then smoothed in turn.
    let raw_speed: Vec<[f64; 1]> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            [distance(&smoothed[b], &smoothed[a]) / (t[b] - t[a])]
        })
        .collect();
    let speed: Vec<f64> = smooth(
        t,
        &raw_speed,
        half_window_for(t, options.speed_window_s),
        order,
    )
    .into_iter()
    .map(|v| v[0].max(0.0))
    .collect();

    // Pauses: runs below the threshold lasting at least pause_min_s.
    let mut runs = Vec::new();
    let mut i = 0;
    while i < n {
        if speed[i] < options.pause_speed {
            let start = i;
            while i + 1 < n && speed[i + 1] < options.pause_speed {
                i += 1;
            }
            let end = i;
            // Crossing times interpolated between samples, each moved inward by the time
            // the speed takes from the threshold to zero, extrapolated linearly from its
            // slope at the crossing (v_th / |dv/dt|): the smoothed speed meets zero about
            // linearly, so the dwell counts the time still, not the slow-down around it.
            let cross = |a: usize, b: usize| {
                let (va, vb) = (speed[a], speed[b]);
                let slope = (vb - va) / (t[b] - t[a]);
                let u = if (vb - va).abs() > 0.0 {
                    ((options.pause_speed - va) / (vb - va)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let settle = if slope.abs() > 0.0 {
                    (options.pause_speed / slope.abs()).min(t[b] - t[a] + 0.5 * options.pause_min_s)
                } else {
                    0.0
                };
                (t[a] + u * (t[b] - t[a]), settle)
            };
            let (t0, t1) = match (start > 0, end + 1 < n) {
                (true, true) => {
                    let ((c0, s0), (c1, s1)) = (cross(start - 1, start), cross(end, end + 1));
                    (c0 + s0, (c1 - s1).max(c0 + s0))
                }
                (false, _) => (t[0], t[end]),
                (_, false) => (t[start], t[n - 1]),
            };
            if t1 - t0 >= options.pause_min_s {
                // Stillness at the very start or end is waiting, not a pause along the
                // path: it is collapsed too, but carries no dwell.
                let interior = start > 0 && end + 1 < n;
                runs.push((start, end, t1 - t0, interior));
            }
        }
        i += 1;
    }

    // The path: smoothed samples with every pause collapsed to its mean point.
    let mut path_points: Vec<[f64; 3]> = Vec::with_capacity(n);
    let mut path_speed: Vec<f64> = Vec::with_capacity(n);
    let mut pause_marks: Vec<(usize, f64)> = Vec::new(); // (index into path_points, dwell)
    let mut runs_iter = runs.iter().peekable();
    let mut i = 0;
    while i < n {
        if let Some(&&(start, end, dwell, interior)) = runs_iter.peek() {
            if i == start {
                let count = (end - start + 1) as f64;
                let mut mean = [0.0; 3];
                for p in &smoothed[start..=end] {
                    for k in 0..3 {
                        mean[k] += p[k] / count;
                    }
                }
                if interior {
                    pause_marks.push((path_points.len(), dwell));
                    path_points.push(mean);
                    path_speed.push(0.0);
                } else if start == 0 {
                    // Waiting before the motion: the path starts where the motion does.
                    path_points.push(smoothed[end]);
                    path_speed.push(speed[end]);
                }
                // Stillness after the motion is dropped: its mean can sit behind the last
                // moving sample (filter lag) and would end the path with a reversal.
                i = end + 1;
                runs_iter.next();
                continue;
            }
        }
        path_points.push(smoothed[i]);
        path_speed.push(speed[i]);
        i += 1;
    }

    // Arclength of the collapsed path, then uniform resampling.
    let mut cum = Vec::with_capacity(path_points.len());
    cum.push(0.0);
    for w in path_points.windows(2) {
        let last = *cum.last().unwrap_or(&0.0);
        cum.push(last + distance(&w[0], &w[1]));
    }
    let total = *cum.last().unwrap_or(&0.0);
    if path_points.len() < 2 || total < options.min_extent_m {
        return Err(DemoError::Demonstration {
            path: demo.source.clone(),
            message: format!(
                "nothing is left of the path once the still parts are removed ({:.3} mm): the demonstration never moves faster than --pause-speed = {} m/s for long",
                total * 1e3,
                options.pause_speed
            ),
        });
    }
    let step = options.resample_step_m.min(total / 2.0);
    let count = (total / step).floor() as usize;
    let mut targets: Vec<f64> = (0..=count).map(|k| k as f64 * step).collect();
    // End exactly at the path's end, without a sliver of a last segment (its direction
    // would be mostly noise).
    let remainder = total - targets[targets.len() - 1];
    if remainder > 0.5 * step || targets.len() < 3 {
        targets.push(total);
    } else if let Some(last) = targets.last_mut() {
        *last = total;
    }
    let mut points = Vec::with_capacity(targets.len());
    let mut v = Vec::with_capacity(targets.len());
    let mut j = 0;
    for &s in &targets {
        while j + 2 < cum.len() && cum[j + 1] < s {
            j += 1;
        }
        let len = cum[j + 1] - cum[j];
        let u = if len > 0.0 {
            ((s - cum[j]) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (a, b) = (&path_points[j], &path_points[j + 1]);
        points.push([
            a[0] + u * (b[0] - a[0]),
            a[1] + u * (b[1] - a[1]),
            a[2] + u * (b[2] - a[2]),
        ]);
        v.push(path_speed[j] + u * (path_speed[j + 1] - path_speed[j]));
    }
    // The ends of a motion wiggle as it slows (above the pause threshold, so not still):
    // drop end points that would leave a sliver of a segment or a reversal, whose
    // direction is noise, so the guide starts and ends heading the way the motion did.
    trim_ends(&mut points, &mut v, &mut targets, 0.5 * step);
    // Arclength as the resampled polyline measures it (chords), so that the guide's `s`
    // and the polyline built from it agree exactly.
    let mut s = Vec::with_capacity(points.len());
    s.push(0.0);
    for w in points.windows(2) {
        let last = *s.last().unwrap_or(&0.0);
        s.push(last + distance(&w[0], &w[1]));
    }
    let to_resampled = |s_orig: f64| {
        let k = targets
            .partition_point(|&x| x <= s_orig)
            .saturating_sub(1)
            .min(targets.len() - 2);
        let u = ((s_orig - targets[k]) / (targets[k + 1] - targets[k])).clamp(0.0, 1.0);
        s[k] + u * (s[k + 1] - s[k])
    };
    let pauses = pause_marks
        .iter()
        .map(|&(idx, dwell)| GuidePause {
            s: to_resampled(cum[idx]),
            dwell_s: dwell,
        })
        .collect();

    let rate = 1.0 / {
        let mut periods: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let mid = periods.len() / 2;
        *periods.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    Ok(Guide {
        format: FORMAT.into(),
        version: VERSION,
        length_m: *s.last().unwrap_or(&0.0),
        duration_s: t[n - 1] - t[0],
        samples: n,
        s,
        points,
        speed: v,
        pauses,
        provenance: Provenance {
            source: demo.source.display().to_string(),
            source_units: demo.units.name().into(),
            sample_rate_hz: rate,
            rows_read: demo.rows_read,
            duplicates_dropped: demo.duplicates_dropped,
            position_filter: format!(
                "local polynomial regression (Savitzky-Golay on timestamps), degree {order}"
            ),
            position_window_s: options.position_window_s,
            speed_window_s: options.speed_window_s,
            filter_order: order,
            pause_speed_m_per_s: options.pause_speed,
            pause_min_s: options.pause_min_s,
            resample_step_m: step,
            created_by: concat!("vguide ", env!("CARGO_PKG_VERSION")).into(),
        },
    })
}

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Removes the next-to-end points (at both ends, from all three lists) while the end
/// segment is shorter than `min_len` or turns back on the one before it.
fn trim_ends(points: &mut Vec<[f64; 3]>, v: &mut Vec<f64>, targets: &mut Vec<f64>, min_len: f64) {
    let bad = |a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]| {
        // Segment b→c is the end one; a→b the one before it.
        distance(b, c) < min_len || dot(&sub(c, b), &sub(b, a)) < 0.0
    };
    while points.len() > 3 {
        let n = points.len();
        if !bad(&points[n - 3], &points[n - 2], &points[n - 1]) {
            break;
        }
        points.remove(n - 2);
        v.remove(n - 2);
        targets.remove(n - 2);
    }
    while points.len() > 3 {
        if !bad(&points[2], &points[1], &points[0]) {
            break;
        }
        points.remove(1);
        v.remove(1);
        targets.remove(1);
    }
}

/// Reads, validates and converts a demonstration file in one go.
pub fn import(path: &FsPath, options: &ImportOptions) -> Result<Guide, DemoError> {
    options.validate()?;
    let demo = read_demonstration(path, options.units)?;
    build_guide(&demo, options)
}
