//! A sweep beyond one machine: `--shard i/N` runs grid points `i−1, i−1+N, ...` (strided,
//! so every shard sees every part of the grid and costs about the same) and writes their
//! rows of `sweep.csv` with a manifest, `shard.toml`; [`merge`] checks that the shards
//! cover the grid exactly once and joins their rows in grid order. Each point's results
//! depend only on the seed and its config, so the merged file is byte-identical to the
//! unsharded run's.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::ExperimentError;
use crate::report::ConditionSummary;
use crate::stats::Interval;
use crate::sweep::{Axis, SweepPoint};

/// One slice of a grid: points whose index is `index` modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

/// Most shards a grid is cut into.
pub const MAX_SHARDS: usize = 10_000;

impl Shard {
    /// Parses `i/N` (1 ≤ i ≤ N ≤ 10000).
    pub fn parse(text: &str) -> Result<Self, ExperimentError> {
        let bad = || ExperimentError::Option {
            name: "--shard",
            value: text.to_string(),
            range: format!("i/N with 1 <= i <= N <= {MAX_SHARDS}, e.g. 3/8"),
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let (i, n): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if !(1..=n).contains(&i) || n > MAX_SHARDS {
            return Err(bad());
        }
        Ok(Shard {
            index: i - 1,
            count: n,
        })
    }

    /// True for the grid points this shard runs.
    pub fn holds(&self, grid_index: usize) -> bool {
        grid_index % self.count == self.index
    }
}

/// `shard.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    format: String,
    version: u32,
    /// 1-based.
    shard: usize,
    of: usize,
    grid: usize,
    /// The condition names, in `sweep.csv`'s order.
    conditions: Vec<String>,
    points: Vec<usize>,
    axes: Vec<ManifestAxis>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ManifestAxis {
    key: String,
    values: Vec<f64>,
}

const FORMAT: &str = "vguide-sweep-shard";

/// Writes `dir/shard.toml` for a shard's run.
pub fn write_manifest(
    dir: &Path,
    shard: Shard,
    axes: &[Axis],
    points: &[SweepPoint],
    conditions: &[&str],
) -> Result<PathBuf, ExperimentError> {
    let manifest = Manifest {
        format: FORMAT.into(),
        version: 1,
        shard: shard.index + 1,
        of: shard.count,
        grid: axes.iter().map(|a| a.values.len()).product(),
        conditions: conditions.iter().map(|c| c.to_string()).collect(),
        points: points.iter().map(|p| p.index).collect(),
        axes: axes
            .iter()
            .map(|a| ManifestAxis {
                key: a.key.clone(),
                values: a.values.clone(),
            })
            .collect(),
    };
    let path = dir.join("shard.toml");
    let text = toml::to_string(&manifest).map_err(|e| ExperimentError::Shard {
        path: path.clone(),
        message: e.to_string(),
    })?;
    std::fs::write(&path, text).map_err(|source| ExperimentError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

fn read_manifest(dir: &Path) -> Result<Manifest, ExperimentError> {
    let path = dir.join("shard.toml");
    let text = std::fs::read_to_string(&path).map_err(|source| ExperimentError::Io {
        path: path.clone(),
        source,
    })?;
    let bad = |message: String| ExperimentError::Shard {
        path: path.clone(),
        message,
    };
    let m: Manifest = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if m.format != FORMAT || m.version != 1 {
        return Err(bad(format!(
            "format {} version {}: expected {FORMAT} version 1",
            m.format, m.version
        )));
    }
    Ok(m)
}

/// What [`merge`] joined.
pub struct Merged {
    /// The axes.
    pub axes: Vec<Axis>,
    /// The condition names.
    pub conditions: Vec<String>,
    /// Every grid point, in grid order, rebuilt from the rows (the statistics `sweep.csv`
    /// holds; the rest of each summary is left at zero).
    pub points: Vec<SweepPoint>,
}

/// Joins the shards in `dirs` into `out/sweep.csv`. Every shard must be of the same grid,
/// and together they must hold each point exactly once; nothing is written otherwise.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Merged, ExperimentError> {
    let first = dirs.first().ok_or_else(|| ExperimentError::Option {
        name: "sweep merge",
        value: "no shard folders".into(),
        range: "one or more folders written by `vguide sweep --shard`".into(),
    })?;
    let reference = read_manifest(first)?;
    let mut header: Option<csv::StringRecord> = None;
    let mut rows: BTreeMap<usize, Vec<csv::StringRecord>> = BTreeMap::new();
    let mut seen_shards = vec![false; reference.of];
    for dir in dirs {
        let m = read_manifest(dir)?;
        let bad = |message: String| ExperimentError::Shard {
            path: dir.clone(),
            message,
        };
        if (m.of, m.grid, &m.axes, &m.conditions)
            != (
                reference.of,
                reference.grid,
                &reference.axes,
                &reference.conditions,
            )
        {
            return Err(bad(format!(
                "shard {}/{} is of another sweep than {} (grid, axes or conditions differ)",
                m.shard,
                m.of,
                first.display()
            )));
        }
        if std::mem::replace(&mut seen_shards[m.shard - 1], true) {
            return Err(bad(format!("shard {}/{} is given twice", m.shard, m.of)));
        }
        let (h, shard_rows) = read_rows(dir, &m)?;
        if header.as_ref().is_some_and(|first| *first != h) {
            return Err(bad("its sweep.csv has another header".into()));
        }
        header.get_or_insert(h);
        for (index, row) in shard_rows {
            rows.entry(index).or_default().push(row);
        }
    }
    if let Some(missing) = seen_shards.iter().position(|s| !s) {
        return Err(ExperimentError::Shard {
            path: out.to_path_buf(),
            message: format!(
                "shard {}/{} is missing: give every shard's folder",
                missing + 1,
                reference.of
            ),
        });
    }
    let axes: Vec<Axis> = reference
        .axes
        .iter()
        .map(|a| Axis {
            key: a.key.clone(),
            values: a.values.clone(),
        })
        .collect();
    let header = header.unwrap_or_default();
    write_merged(out, &header, &rows)?;
    let points = (0..reference.grid)
        .map(|index| rebuild(index, &axes, rows.get(&index).map_or(&[][..], |r| r)))
        .collect();
    Ok(Merged {
        axes,
        conditions: reference.conditions,
        points,
    })
}

/// A shard's rows, each with its grid index (found from its axis values).
fn read_rows(
    dir: &Path,
    m: &Manifest,
) -> Result<(csv::StringRecord, Vec<(usize, csv::StringRecord)>), ExperimentError> {
    let path = dir.join("sweep.csv");
    let bad = |message: String| ExperimentError::Shard {
        path: path.clone(),
        message,
    };
    let mut reader = csv::Reader::from_path(&path).map_err(|e| bad(e.to_string()))?;
    let header = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
    let mut out = Vec::new();
    for (line, row) in reader.records().enumerate() {
        let row = row.map_err(|e| bad(e.to_string()))?;
        let mut index = 0;
        for (k, axis) in m.axes.iter().enumerate() {
            let text = row.get(k).unwrap_or("");
            let position = text
                .parse::<f64>()
                .ok()
                .and_then(|v| axis.values.iter().position(|a| *a == v))
                .ok_or_else(|| {
                    bad(format!(
                        "line {}: {} = {text:?} is not one of the grid's values",
                        line + 2,
                        axis.key
                    ))
                })?;
            index = index * axis.values.len() + position;
        }
        if !m.points.contains(&index) {
            return Err(bad(format!(
                "line {}: grid point {index} is not one of this shard's",
                line + 2
            )));
        }
        out.push((index, row));
    }
    Ok((header, out))
}

fn write_merged(
    out: &Path,
    header: &csv::StringRecord,
    rows: &BTreeMap<usize, Vec<csv::StringRecord>>,
) -> Result<(), ExperimentError> {
    std::fs::create_dir_all(out).map_err(|source| ExperimentError::Io {
        path: out.to_path_buf(),
        source,
    })?;
    let path = out.join("sweep.csv");
    let csv_err = |source| ExperimentError::Csv {
        path: path.clone(),
        source,
    };
    let mut w = csv::Writer::from_path(&path).map_err(csv_err)?;
    w.write_record(header).map_err(csv_err)?;
    for row in rows.values().flatten() {
        w.write_record(row).map_err(csv_err)?;
    }
    w.flush()
        .map_err(|source| ExperimentError::Io { path, source })
}

/// A grid point back from its rows: the statistics `sweep.csv` carries per condition.
fn rebuild(index: usize, axes: &[Axis], rows: &[csv::StringRecord]) -> SweepPoint {
    let mut rest = index;
    let mut values = vec![0.0; axes.len()];
    for (i, axis) in axes.iter().enumerate().rev() {
        values[i] = axis.values[rest % axis.values.len()];
        rest /= axis.values.len();
    }
    let n = axes.len();
    let number = |r: &csv::StringRecord, k: usize| r.get(n + k).and_then(|t| t.parse::<f64>().ok());
    if let Some(error) = rows
        .iter()
        .find_map(|r| r.get(n + 8).filter(|e| !e.is_empty()))
    {
        return SweepPoint {
            index,
            values,
            summary: Err(error.to_string()),
        };
    }
    let summary = rows
        .iter()
        .filter_map(|r| {
            let name = crate::Condition::parse(r.get(n)?)?.name();
            let interval = |k: usize| {
                Some(Interval {
                    mean: number(r, k)?,
                    lo: number(r, k + 1)?,
                    hi: number(r, k + 2)?,
                })
            };
            Some(ConditionSummary {
                vs_freehand: interval(4),
                ..ConditionSummary::from_sweep_row(name, interval(1)?, number(r, 7)? as usize)
            })
        })
        .collect();
    SweepPoint {
        index,
        values,
        summary: Ok(summary),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_stride_the_grid() {
        let s = Shard::parse("2/3").unwrap();
        assert_eq!((s.index, s.count), (1, 3));
        let held: Vec<usize> = (0..8).filter(|i| s.holds(*i)).collect();
        assert_eq!(held, [1, 4, 7]);
        for bad in ["0/3", "4/3", "1/0", "x/2", "3", "1/10001"] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(e.contains("--shard") && e.contains(bad), "{e}");
        }
    }
}
