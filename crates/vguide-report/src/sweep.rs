//! A sweep from start to files: run the experiment at every grid point, write
//! `sweep.csv`, draw `sweep.png`, and rank the points.

use std::path::PathBuf;

use vguide_experiment::ExperimentSpec;
use vguide_experiment::sweep::{self, Axis, SweepPoint, focus_condition};

use crate::error::ReportError;
use crate::study_figures::sweep_figure;

/// Largest grid run without `force`.
pub const MAX_UNFORCED_GRID: usize = 10_000;

/// What a sweep wrote.
pub struct Sweep {
    /// Every grid point.
    pub points: Vec<SweepPoint>,
    /// The ranking of the focus condition, as lines.
    pub ranking: Vec<String>,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// Runs `spec` over `axes` (from `vguide_experiment::sweep::parse_axis`), the heat map and
/// ranking showing `condition` (default: the first with speed guidance).
pub fn run_sweep(
    spec: &ExperimentSpec,
    table: &toml::Table,
    axes: &[Axis],
    condition: Option<&str>,
    force: bool,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Sweep, ReportError> {
    let focus = focus_condition(spec.kind, condition)?;
    let grid: usize = axes.iter().map(|a| a.values.len()).product();
    if grid > MAX_UNFORCED_GRID && !force {
        return Err(ReportError::TooBig {
            what: format!(
                "a grid of {grid} points would run {} trials",
                grid * spec.subjects * spec.trials * spec.conditions().len()
            ),
            limit: format!("{MAX_UNFORCED_GRID} grid points"),
        });
    }
    let points = sweep::run_sweep(spec, table, axes, threads, progress)?;
    let conditions: Vec<&str> = spec
        .kind
        .conditions()
        .iter()
        .map(|c| c.name())
        .filter(|n| *n != "freehand")
        .collect();
    let csv = spec.work_dir.join("sweep.csv");
    sweep::write_csv(&csv, axes, &points, &conditions)?;
    let png = spec.work_dir.join("sweep.png");
    sweep_figure(&png, axes, &points, focus)?;
    Ok(Sweep {
        ranking: sweep::ranking(axes, &points, focus),
        points,
        written: vec![csv, png],
    })
}
