//! A sweep from start to files: run the experiment at every grid point, write
//! `sweep.csv`, draw `sweep.png`, and rank the points.

use std::path::PathBuf;

use vguide_experiment::ExperimentSpec;
use vguide_experiment::shard::{self, Shard};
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

/// What `vguide sweep` was asked for besides the spec and the axes.
pub struct SweepOptions<'a> {
    /// The condition the heat map and ranking show (default: the first with speed
    /// guidance).
    pub condition: Option<&'a str>,
    /// Run a grid larger than [`MAX_UNFORCED_GRID`].
    pub force: bool,
    /// Worker threads (0: every core).
    pub threads: usize,
    /// Run only this slice of the grid (`--shard i/N`).
    pub shard: Option<Shard>,
}

/// Runs `spec` over `axes` (from `vguide_experiment::sweep::parse_axis`): `sweep.csv`, the
/// heat map and the ranking; with a shard, its rows of `sweep.csv` and `shard.toml` (the
/// heat map waits for `vguide sweep merge`).
pub fn run_sweep(
    spec: &ExperimentSpec,
    table: &toml::Table,
    axes: &[Axis],
    options: &SweepOptions<'_>,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Sweep, ReportError> {
    let (condition, force, threads) = (options.condition, options.force, options.threads);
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
    let points = sweep::run_sweep(spec, table, axes, threads, progress, options.shard)?;
    let conditions = sweep::guided_conditions(spec.kind);
    let csv = spec.work_dir.join("sweep.csv");
    sweep::write_csv(&csv, axes, &points, &conditions)?;
    let mut written = vec![csv];
    if let Some(s) = options.shard {
        written.push(shard::write_manifest(
            &spec.work_dir,
            s,
            axes,
            &points,
            &conditions,
        )?);
    } else {
        let png = spec.work_dir.join("sweep.png");
        sweep_figure(&png, axes, &points, focus)?;
        written.push(png);
    }
    Ok(Sweep {
        ranking: sweep::ranking(axes, &points, focus),
        points,
        written,
    })
}

/// `vguide sweep merge`: joins shard folders into `out/sweep.csv` (byte-identical to the
/// unsharded run's), draws `out/sweep.png` and ranks the points of `condition` (default:
/// the first condition with speed guidance).
pub fn merge_sweep(
    dirs: &[PathBuf],
    out: &std::path::Path,
    condition: Option<&str>,
) -> Result<Sweep, ReportError> {
    let merged = shard::merge(dirs, out)?;
    let focus = match condition {
        Some(name) => merged
            .conditions
            .iter()
            .find(|c| *c == name)
            .ok_or_else(|| {
                ReportError::Experiment(vguide_experiment::ExperimentError::Option {
                    name: "--condition",
                    value: name.to_string(),
                    range: format!(
                        "one of the sweep's conditions: {}",
                        merged.conditions.join(", ")
                    ),
                })
            })?
            .clone(),
        None => merged
            .conditions
            .iter()
            .find(|c| c.ends_with("+sg"))
            .or(merged.conditions.first())
            .cloned()
            .unwrap_or_default(),
    };
    let csv = out.join("sweep.csv");
    let png = out.join("sweep.png");
    sweep_figure(&png, &merged.axes, &merged.points, &focus)?;
    Ok(Sweep {
        ranking: sweep::ranking(&merged.axes, &merged.points, &focus),
        points: merged.points,
        written: vec![csv, png],
    })
}
