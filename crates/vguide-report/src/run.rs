//! A simulated run to files (`vguide simulate`): one CSV row per tick with the one column
//! list, and optionally its figure.

use std::io::Write;
use std::path::{Path, PathBuf};

use vguide_sim::{COLUMNS, Record, ScenarioConfig};

use crate::error::{ReportError, io};

/// CSV bytes per tick (35 columns): 418 to 541 measured on the examples, with a margin.
pub const CSV_BYTES_PER_TICK: f64 = 600.0;
/// Largest CSV written without `force`, bytes.
pub const MAX_UNFORCED_CSV_BYTES: f64 = 2e9;

/// What a simulated run did.
pub struct Simulation {
    /// Ticks simulated (rows written).
    pub ticks: usize,
    /// Warnings found while validating the scenario.
    pub warnings: Vec<String>,
    /// When a fault latched and why, if one did.
    pub fault: Option<(f64, String)>,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// Reads and validates the scenario at `config`, then (and only then) runs it, writing one
/// row per tick to `out` and the figure to `plot`; `progress(done, total)` counts ticks.
/// `force` allows a CSV over the size limit, `unchecked` a loop the stability check finds
/// unstable.
pub fn simulate(
    config: &Path,
    out: &Path,
    plot: Option<&Path>,
    (force, unchecked): (bool, bool),
    progress: &dyn Fn(usize, usize),
) -> Result<Simulation, ReportError> {
    let mut scenario = ScenarioConfig::from_file(config)
        .and_then(|mut c| {
            c.unchecked = unchecked;
            c.build()
        })
        .map_err(|source| ReportError::Scenario {
            path: config.to_path_buf(),
            source,
        })?;
    let bytes = scenario.ticks as f64 * CSV_BYTES_PER_TICK;
    if bytes > MAX_UNFORCED_CSV_BYTES && !force {
        return Err(ReportError::TooBig {
            what: format!(
                "{}: {} ticks would write about {:.1} GB of CSV",
                config.display(),
                scenario.ticks,
                bytes / 1e9
            ),
            limit: format!("{:.0} GB", MAX_UNFORCED_CSV_BYTES / 1e9),
        });
    }
    // Written beside `out` and renamed over it when complete: a failure leaves an earlier
    // file whole.
    let dir = out.parent().filter(|d| !d.as_os_str().is_empty());
    let tmp = tempfile::Builder::new()
        .permissions(<std::fs::Permissions as std::os::unix::fs::PermissionsExt>::from_mode(0o644))
        .tempfile_in(dir.unwrap_or(Path::new(".")))
        .map_err(io(out))?;
    let mut w = std::io::BufWriter::new(tmp);
    let header: Vec<&str> = COLUMNS.iter().map(|c| c.name).collect();
    let mut result = writeln!(w, "{}", header.join(","));
    let (ticks, mut done, mut first_fault) = (scenario.ticks, 0usize, None);
    let mut kept: Vec<Record> = Vec::new();
    scenario.run(|r| {
        if result.is_ok() {
            let row: Vec<String> = r.values().iter().map(f64::to_string).collect();
            result = writeln!(w, "{}", row.join(","));
        }
        if first_fault.is_none() && r.fault {
            first_fault = Some(r.t);
        }
        if plot.is_some() {
            kept.push(*r);
        }
        done += 1;
        if done % (ticks / 100).max(1) == 0 {
            progress(done, ticks);
        }
    });
    result.map_err(io(out))?;
    let tmp = w.into_inner().map_err(|e| io(out)(e.into_error()))?;
    tmp.persist(out).map_err(|e| io(out)(e.error))?;
    let mut written = vec![out.to_path_buf()];
    if let Some(path) = plot {
        run_figure(path, &kept)?;
        written.push(path.to_path_buf());
    }
    let fault = first_fault.map(|t| {
        let why = scenario
            .controller
            .fault()
            .map_or("unknown".into(), |f| f.to_string());
        (t, why)
    });
    Ok(Simulation {
        ticks,
        warnings: scenario.warnings,
        fault,
        written,
    })
}
use crate::plot::{self, Panel, Series};

/// Draws master speed, `v_d` and force against time for a simulated run.
pub fn run_figure(path: &Path, records: &[Record]) -> Result<(), ReportError> {
    let step = (records.len() / 4000).max(1);
    let pick = |f: &dyn Fn(&Record) -> f64| -> Vec<(f64, f64)> {
        records.iter().step_by(step).map(|r| (r.t, f(r))).collect()
    };
    plot::draw(
        path,
        &[
            Panel {
                title: "Speed".into(),
                x_label: "time (s)".into(),
                y_label: "speed (m/s)".into(),
                series: vec![
                    Series::solid("master |v_m|", pick(&|r| r.vm.norm()), plot::BLUE),
                    Series::dashed("desired v_d", pick(&|r| r.v_d), plot::GREY),
                ],
                ..Panel::default()
            },
            Panel {
                title: "Force".into(),
                x_label: "time (s)".into(),
                y_label: "force (N)".into(),
                series: vec![
                    Series::solid("commanded |f_cm|", pick(&|r| r.fcm.norm()), plot::ORANGE),
                    Series::dashed("hand |f_h|", pick(&|r| r.fh.norm()), plot::GREEN),
                ],
                ..Panel::default()
            },
        ],
    )
}
