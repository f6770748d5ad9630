//! # vguide-py
//!
//! The Python module `vguide._vguide`: thin bindings over the library crates. Each
//! function parses its arguments and calls one library function; tables come back as
//! ordered `(column, values)` pairs, which `python/vguide/__init__.py` turns into numpy
//! arrays and pandas DataFrames. Errors become `ValueError` with the library's message
//! (which names the file, key or value at fault).

use std::path::{Path, PathBuf};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use vguide_device::record::{COLUMNS, TickRecord};
use vguide_experiment::report::{self, RESULTS_HEADER};
use vguide_experiment::shard::{self, Shard};
use vguide_experiment::sweep::{self, Axis};
use vguide_experiment::{Condition, ExperimentKind, ExperimentSpec, SpecOptions, TrialRow};
use vguide_sim::ScenarioConfig;

/// Columns of a table, in order.
type Table = Vec<(String, Vec<f64>)>;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn tick_table(records: &[TickRecord]) -> Table {
    COLUMNS
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let values = records.iter().map(|r| r.values()[i]).collect();
            (c.name.to_string(), values)
        })
        .collect()
}

/// The per-tick columns, with their units: `[(name, unit, description)]`.
#[pyfunction]
fn columns() -> Vec<(&'static str, &'static str, &'static str)> {
    COLUMNS
        .iter()
        .map(|c| (c.name, c.unit, c.description))
        .collect()
}

/// Simulates a scenario file, one row per tick in `vguide simulate`'s columns.
#[pyfunction]
#[pyo3(signature = (path, unchecked = false))]
fn simulate_file(path: PathBuf, unchecked: bool) -> PyResult<Table> {
    let mut config = ScenarioConfig::from_file(&path).map_err(value_error)?;
    config.unchecked = unchecked;
    run_scenario(&config)
}

/// Simulates a scenario given as TOML text; relative file names resolve against `base_dir`.
#[pyfunction]
#[pyo3(signature = (text, base_dir, unchecked = false))]
fn simulate_toml(text: &str, base_dir: PathBuf, unchecked: bool) -> PyResult<Table> {
    let mut config = ScenarioConfig::from_toml_str(text, Path::new("<python>"), &base_dir)
        .map_err(value_error)?;
    config.unchecked = unchecked;
    run_scenario(&config)
}

fn run_scenario(config: &ScenarioConfig) -> PyResult<Table> {
    let records = config.build().map_err(value_error)?.run_to_vec();
    Ok(tick_table(&records))
}

/// Every tick of a session log (MCAP), in the same columns.
#[pyfunction]
fn read_log(path: PathBuf) -> PyResult<Table> {
    let records = vguide_log::records(&path).map_err(value_error)?;
    Ok(tick_table(&records))
}

/// One trial of a log: `(trial or -1, t_start, t_end, err, covered_m, speed_err_mean,
/// speed_err_rms, ticks)`.
type LogTrial = (i64, f64, f64, f64, f64, f64, f64, u64);

/// A log's speed matching per marked trial (or once for the session).
#[pyfunction]
fn log_trials(path: PathBuf) -> PyResult<Vec<LogTrial>> {
    let summary = vguide_log::summarise(&path).map_err(value_error)?;
    Ok(summary
        .trials
        .iter()
        .map(|t| {
            let trial = t.trial.map_or(-1, i64::from);
            let (a, b) = (t.t_start, t.t_end);
            (
                trial,
                a,
                b,
                t.err,
                t.covered_m,
                t.speed_err_mean,
                t.speed_err_rms,
                t.ticks,
            )
        })
        .collect())
}

/// A guide from `vguide demo import`: `(length_m, duration_s, s, points, speed, pauses)`.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn load_guide(
    path: PathBuf,
) -> PyResult<(f64, f64, Vec<f64>, Vec<[f64; 3]>, Vec<f64>, Vec<(f64, f64)>)> {
    let g = vguide_demo::Guide::load(&path).map_err(value_error)?;
    let pauses = g.pauses.iter().map(|p| (p.s, p.dwell_s)).collect();
    Ok((g.length_m, g.duration_s, g.s, g.points, g.speed, pauses))
}

/// Imports a demonstration CSV (t, x, y, z) into a guide file at `out`, as `vguide demo
/// import` does: `units` is "m" or "mm", `options` maps the import options (seconds,
/// metres, m/s) by name. Returns the guide's path.
#[pyfunction]
#[pyo3(signature = (path, out, units="m", options=Vec::new()))]
fn import_demo(
    path: PathBuf,
    out: PathBuf,
    units: &str,
    options: Vec<(String, f64)>,
) -> PyResult<PathBuf> {
    use vguide_demo::import::{ImportOptions, Units};
    let mut o = ImportOptions {
        units: match units {
            "m" => Units::Metres,
            "mm" => Units::Millimetres,
            other => {
                return Err(PyValueError::new_err(format!(
                    "units = {other:?}: must be \"m\" or \"mm\""
                )));
            }
        },
        ..ImportOptions::default()
    };
    for (key, value) in options {
        let slot = match key.as_str() {
            "position_window" => &mut o.position_window_s,
            "speed_window" => &mut o.speed_window_s,
            "pause_speed" => &mut o.pause_speed,
            "pause_min" => &mut o.pause_min_s,
            "resample_step" => &mut o.resample_step_m,
            "filter_order" => {
                if !(value.fract() == 0.0 && (1.0..=3.0).contains(&value)) {
                    return Err(PyValueError::new_err(format!(
                        "filter_order = {value}: must be 1, 2 or 3"
                    )));
                }
                o.filter_order = value as usize;
                continue;
            }
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown import option {other:?}: position_window, speed_window, filter_order, pause_speed, pause_min, resample_step"
                )));
            }
        };
        *slot = value;
    }
    let guide = vguide_demo::import(&path, &o).map_err(value_error)?;
    guide.save(&out).map_err(value_error)?;
    Ok(out)
}

fn spec(
    name: &str,
    (subjects, trials, seed): (usize, usize, u64),
    out: PathBuf,
    conditions: Option<&str>,
    sets: &[String],
    replace: bool,
) -> PyResult<(ExperimentSpec, toml::Table)> {
    let table = vguide_experiment::config::load_with_overrides(None, sets).map_err(value_error)?;
    let options = SpecOptions {
        kind: ExperimentKind::parse(name).map_err(value_error)?,
        config_file: None,
        subjects,
        trials,
        seed,
        guide: None,
        out,
        conditions: conditions
            .map(Condition::parse_list)
            .transpose()
            .map_err(value_error)?,
        replace,
    };
    let spec = ExperimentSpec::new(&options, table.clone()).map_err(value_error)?;
    Ok((spec, table))
}

/// One `results.csv` row as Python values, in its columns.
type Row = (
    usize,
    String,
    usize,
    String,
    f64,
    f64,
    f64,
    f64,
    f64,
    u8,
    f64,
    f64,
);

fn row(r: &TrialRow) -> Row {
    let m = &r.metrics;
    (
        r.subject,
        r.condition.to_string(),
        r.trial,
        r.profile.clone(),
        m.err,
        m.rms_speed_err,
        m.mean_path_dev,
        m.max_path_dev,
        m.duration,
        u8::from(m.completed),
        m.err_first_lap,
        m.err_last_lap,
    )
}

/// Runs one of the paper's tests into `out` (`results.csv`, `summary.md`, `retention.csv`;
/// no figures) and returns `(header, rows)` of `results.csv`.
#[pyfunction]
#[pyo3(signature = (name, out, subjects = 8, trials = 10, seed = 1, conditions = None, sets = Vec::new(), threads = 0, force = false))]
#[allow(clippy::too_many_arguments)]
fn experiment(
    py: Python<'_>,
    name: &str,
    out: PathBuf,
    subjects: usize,
    trials: usize,
    seed: u64,
    conditions: Option<String>,
    sets: Vec<String>,
    threads: usize,
    force: bool,
) -> PyResult<(Vec<&'static str>, Vec<Row>)> {
    let (spec, _) = spec(
        name,
        (subjects, trials, seed),
        out.clone(),
        conditions.as_deref(),
        &sets,
        force,
    )?;
    let outcome = py
        .detach(|| vguide_experiment::run_experiment(&spec, threads, &|_, _| {}))
        .map_err(value_error)?;
    report::write_results(&out.join("results.csv"), &outcome.rows).map_err(value_error)?;
    if !outcome.retention.is_empty() {
        report::write_results(&out.join("retention.csv"), &outcome.retention)
            .map_err(value_error)?;
    }
    let summary = report::summarise(&outcome, seed);
    let md = report::summary_markdown(&outcome, &summary, "vguide (Python) experiment", seed);
    std::fs::write(out.join("summary.md"), md).map_err(value_error)?;
    Ok((
        RESULTS_HEADER.to_vec(),
        outcome.rows.iter().map(row).collect(),
    ))
}

/// Runs shard `shard` ("i/N") of a sweep into `out` (its rows of `sweep.csv` and
/// `shard.toml`), as `vguide sweep --shard` does. Returns `out`.
#[pyfunction]
#[pyo3(signature = (experiment, vary, shard, out, subjects = 8, trials = 10, seed = 1, sets = Vec::new(), threads = 1))]
#[allow(clippy::too_many_arguments)]
fn sweep_shard(
    py: Python<'_>,
    experiment: &str,
    vary: Vec<String>,
    shard: &str,
    out: PathBuf,
    subjects: usize,
    trials: usize,
    seed: u64,
    sets: Vec<String>,
    threads: usize,
) -> PyResult<PathBuf> {
    let shard = Shard::parse(shard).map_err(value_error)?;
    let axes: Vec<Axis> = vary
        .iter()
        .map(|v| sweep::parse_axis(v))
        .collect::<Result<_, _>>()
        .map_err(value_error)?;
    let (spec, table) = spec(
        experiment,
        (subjects, trials, seed),
        out.clone(),
        None,
        &sets,
        true,
    )?;
    let points = py
        .detach(|| sweep::run_sweep(&spec, &table, &axes, threads, &|_, _| {}, Some(shard)))
        .map_err(value_error)?;
    let conditions = sweep::guided_conditions(spec.kind);
    sweep::write_csv(&out.join("sweep.csv"), &axes, &points, &conditions).map_err(value_error)?;
    shard::write_manifest(&out, shard, &axes, &points, &conditions).map_err(value_error)?;
    Ok(out)
}

/// Joins shard folders into `out/sweep.csv`, as `vguide sweep merge` does (no figure).
/// Returns the path of the merged `sweep.csv`.
#[pyfunction]
fn sweep_merge(shards: Vec<PathBuf>, out: PathBuf) -> PyResult<PathBuf> {
    shard::merge(&shards, &out).map_err(value_error)?;
    Ok(out.join("sweep.csv"))
}

/// The module.
#[pymodule]
fn _vguide(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    for f in [
        wrap_pyfunction!(columns, m)?,
        wrap_pyfunction!(simulate_file, m)?,
        wrap_pyfunction!(simulate_toml, m)?,
        wrap_pyfunction!(read_log, m)?,
        wrap_pyfunction!(log_trials, m)?,
        wrap_pyfunction!(load_guide, m)?,
        wrap_pyfunction!(import_demo, m)?,
        wrap_pyfunction!(experiment, m)?,
        wrap_pyfunction!(sweep_shard, m)?,
        wrap_pyfunction!(sweep_merge, m)?,
    ] {
        m.add_function(f)?;
    }
    Ok(())
}
