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

use crate::error::{DemoError, check_within};
use crate::guide::Guide;
pub use crate::pipeline::build_guide;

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
    pub(crate) fn name(self) -> &'static str {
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
        // Ranges for a hand-held device recorded at 10 Hz to 10 kHz.
        check_within("--position-window", self.position_window_s, 1e-4, 10.0)?;
        check_within("--speed-window", self.speed_window_s, 1e-4, 10.0)?;
        if !(1..=crate::smooth::MAX_ORDER).contains(&self.filter_order) {
            return Err(DemoError::Option {
                name: "--filter-order",
                value: self.filter_order.to_string(),
                range: format!("1 to {}", crate::smooth::MAX_ORDER),
            });
        }
        check_within("--pause-speed", self.pause_speed, 0.0, 1.0)?;
        check_within("--pause-min", self.pause_min_s, 1e-3, 600.0)?;
        check_within("--resample-step", self.resample_step_m, 1e-5, 0.1)?;
        check_within("--min-extent", self.min_extent_m, 0.0, 1.0)?;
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

/// The positions of the `t`, `x`, `y`, `z` columns in the header.
fn header_columns(header: &csv::StringRecord, path: &FsPath) -> Result<[usize; 4], DemoError> {
    let find = |name: &str| header.iter().position(|h| h.eq_ignore_ascii_case(name));
    let mut columns = [0usize; 4];
    for (slot, name) in columns.iter_mut().zip(["t", "x", "y", "z"]) {
        *slot = find(name).ok_or_else(|| DemoError::Line {
            path: path.to_path_buf(),
            line: 1,
            message: format!(
                "missing column {name:?}: the header is {:?}, and needs t,x,y,z",
                header.iter().collect::<Vec<_>>()
            ),
        })?;
    }
    Ok(columns)
}

/// `t, x, y, z` of one row, each finite, or what is wrong with it.
fn parse_row(record: &csv::StringRecord, columns: &[usize; 4]) -> Result<[f64; 4], String> {
    let mut v = [0.0; 4];
    for (k, (&c, name)) in columns.iter().zip(["t", "x", "y", "z"]).enumerate() {
        let field = record
            .get(c)
            .ok_or_else(|| format!("missing value for column {name:?}"))?;
        let value: f64 = field
            .parse()
            .map_err(|_| format!("{name} = {field:?} is not a number"))?;
        if !value.is_finite() {
            return Err(format!("{name} = {value}: values must be finite"));
        }
        v[k] = value;
    }
    Ok(v)
}

impl Demonstration {
    /// Adds a sample: an exact duplicate of the last one is counted and dropped; a time not
    /// after the last one is refused.
    fn push(&mut self, t: f64, p: [f64; 3]) -> Result<(), String> {
        if let (Some(&t_prev), Some(p_prev)) = (self.t.last(), self.p.last()) {
            if t == t_prev && p == *p_prev {
                self.duplicates_dropped += 1;
                return Ok(());
            }
            if t <= t_prev {
                return Err(format!(
                    "t = {t} is not after the previous sample's t = {t_prev}: times must increase"
                ));
            }
        }
        self.t.push(t);
        self.p.push(p);
        Ok(())
    }

    /// At least 3 distinct points.
    fn check_distinct(&self) -> Result<(), DemoError> {
        let distinct = 1 + self.p.windows(2).filter(|w| w[0] != w[1]).count();
        if distinct < 3 {
            return Err(DemoError::Demonstration {
                path: self.source.clone(),
                message: format!("needs at least 3 distinct points, found {distinct}"),
            });
        }
        Ok(())
    }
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
    let columns = header_columns(&header, path)?;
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
        let v = parse_row(&record, &columns).map_err(|m| line_err(line, m))?;
        demo.push(v[0], [v[1] * scale, v[2] * scale, v[3] * scale])
            .map_err(|m| line_err(line, m))?;
    }
    demo.check_distinct()?;
    Ok(demo)
}

/// Reads, validates and converts a demonstration file in one go.
pub fn import(path: &FsPath, options: &ImportOptions) -> Result<Guide, DemoError> {
    options.validate()?;
    let demo = read_demonstration(path, options.units)?;
    build_guide(&demo, options)
}
