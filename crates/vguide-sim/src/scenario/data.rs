//! Data files a scenario names (polyline and hand-force CSVs) and vector keys, read with
//! errors that name the file, line or key.

use std::path::Path as FsPath;

use nalgebra::Unit;
use vguide_core::prelude::*;

use crate::error::{SimError, check_finite};

pub(crate) fn point(key: &str, v: [f64; 3]) -> Result<Point, SimError> {
    for (i, c) in v.iter().enumerate() {
        check_finite(&format!("{key}[{i}]"), *c)?;
    }
    Ok(Point::new(v[0], v[1], v[2]))
}

pub(super) fn unit(key: &str, v: [f64; 3]) -> Result<Unit<Vector>, SimError> {
    let p = point(key, v)?.coords;
    if p.norm() < 1e-12 {
        return Err(SimError::OutOfRange {
            key: key.into(),
            value: format!("{v:?}"),
            range: "a non-zero vector".into(),
        });
    }
    Ok(Unit::new_normalize(p))
}

/// Reads numeric CSV rows (header optional: a first row that does not parse as numbers is
/// skipped), requiring at least `columns` numbers per row. Returns `(line, values)`.
pub fn read_numeric_csv(path: &FsPath, columns: usize) -> Result<Vec<(usize, Vec<f64>)>, SimError> {
    let text = std::fs::read_to_string(path).map_err(|source| SimError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut rows = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(|e| SimError::DataFile {
            path: path.to_path_buf(),
            line: e.position().map_or(0, |p| p.line() as usize),
            message: e.to_string(),
        })?;
        let line = record.position().map_or(i + 1, |p| p.line() as usize);
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        let parsed: Result<Vec<f64>, _> =
            record.iter().take(columns).map(str::parse::<f64>).collect();
        match parsed {
            Err(_) if rows.is_empty() && i == 0 => continue, // header
            Err(_) => {
                return Err(SimError::DataFile {
                    path: path.to_path_buf(),
                    line,
                    message: format!(
                        "expected {columns} numbers, got {:?}",
                        record.iter().collect::<Vec<_>>()
                    ),
                });
            }
            Ok(values) if values.len() < columns => {
                return Err(SimError::DataFile {
                    path: path.to_path_buf(),
                    line,
                    message: format!("expected {columns} columns, got {}", values.len()),
                });
            }
            Ok(values) => {
                if let Some(j) = values.iter().position(|v| !v.is_finite()) {
                    return Err(SimError::DataFile {
                        path: path.to_path_buf(),
                        line,
                        message: format!(
                            "column {} is {}: values must be finite",
                            j + 1,
                            values[j]
                        ),
                    });
                }
                rows.push((line, values));
            }
        }
    }
    Ok(rows)
}

/// Loads a polyline CSV of x,y,z (m), naming the line of any zero-length segment.
pub fn load_polyline(path: &FsPath, closed: bool) -> Result<Polyline, SimError> {
    let rows = read_numeric_csv(path, 3)?;
    if rows.len() < 2 {
        return Err(SimError::DataFile {
            path: path.to_path_buf(),
            line: 0,
            message: format!(
                "a polyline needs at least 2 distinct points, found {} rows",
                rows.len()
            ),
        });
    }
    for w in rows.windows(2) {
        let (a, b) = (&w[0].1, &w[1].1);
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        if d < vguide_core::path::MIN_SEGMENT_LENGTH_M {
            return Err(SimError::DataFile {
                path: path.to_path_buf(),
                line: w[1].0,
                message: format!(
                    "point repeats the previous one (distance {d:e} m): a path needs distinct consecutive points"
                ),
            });
        }
    }
    let vertices = rows
        .iter()
        .map(|(_, v)| Point::new(v[0], v[1], v[2]))
        .collect();
    Polyline::new(vertices, closed).map_err(|e| SimError::DataFile {
        path: path.to_path_buf(),
        line: 0,
        message: e.to_string(),
    })
}
