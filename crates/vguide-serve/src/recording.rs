//! From a log to a demonstration CSV, and from a trial's log to its score: both read the
//! full-rate record the session wrote, not the page's 60 Hz stream.

use std::path::Path;

use vguide_log::{ClosedTrialLog, TrialSummary};

/// Writes `t,x,y,z` (s, m) of every tick in `log` to `csv`, through a temporary file so a
/// failure leaves no half file. Times start at zero.
pub fn write_demonstration(log: &Path, csv: &Path) -> Result<usize, String> {
    let records = vguide_log::records(log).map_err(|e| e.to_string())?;
    let t0 = records.first().map_or(0.0, |r| r.t);
    let tmp = csv.with_extension("csv.tmp");
    let write = || -> Result<(), csv::Error> {
        let mut w = csv::Writer::from_path(&tmp)?;
        w.write_record(["t", "x", "y", "z"])?;
        for r in &records {
            w.write_record([
                (r.t - t0).to_string(),
                r.xm.x.to_string(),
                r.xm.y.to_string(),
                r.xm.z.to_string(),
            ])?;
        }
        w.flush()?;
        Ok(())
    };
    write().map_err(|e| format!("{}: {e}", csv.display()))?;
    std::fs::rename(&tmp, csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    Ok(records.len())
}

/// The summary of a closed trial log: eq. 23, the speed error and the path deviation.
pub fn score(closed: &ClosedTrialLog, log: &Path) -> Result<TrialSummary, String> {
    if let Err(e) = &closed.outcome {
        return Err(format!("the trial's log could not be written: {e}"));
    }
    let summary = vguide_log::summarise(log).map_err(|e| e.to_string())?;
    summary
        .trials
        .into_iter()
        .next()
        .ok_or_else(|| format!("{}: no trial marks in the log", log.display()))
}

/// What `vguide demo record` did.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordReport {
    /// Samples written.
    pub samples: usize,
    /// The CSV.
    pub csv: std::path::PathBuf,
    /// The session's full log beside it.
    pub log: std::path::PathBuf,
    /// The session's report lines.
    pub lines: Vec<String>,
}

/// Records a demonstration without the page: a session with a free fixture (the plain
/// proxy) for its duration, then every tick's master position as `t,x,y,z` in `csv`, which
/// `vguide demo import` reads. The log is kept beside it (`csv` with `.mcap`). An existing
/// `csv` is never overwritten.
pub fn record_demonstration(
    mut options: vguide_session::SessionOptions,
    csv: &Path,
) -> Result<RecordReport, String> {
    if csv.exists() {
        return Err(format!(
            "{}: exists; give --out a new file (a recording is never overwritten)",
            csv.display()
        ));
    }
    options.fixture = Some(vguide_sim::scenario::FixtureKind::Free);
    options.speed_guidance = Some(false);
    options.log = csv.with_extension("mcap");
    let config = options.validate().map_err(|e| e.to_string())?;
    let report = vguide_session::run(config, |_| {}).map_err(|e| e.to_string())?;
    if let Some(failure) = report.failure() {
        return Err(format!(
            "the recording session failed ({failure}); its log is {}",
            report.log.display()
        ));
    }
    let samples = write_demonstration(&report.log, csv)?;
    Ok(RecordReport {
        samples,
        csv: csv.to_path_buf(),
        log: report.log.clone(),
        lines: report.lines(),
    })
}
