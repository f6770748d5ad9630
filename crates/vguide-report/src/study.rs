//! An experiment from start to files: run it, then write `results.csv`, `summary.md`
//! (Table II, intervals, paired comparisons, learning) and its figures.

use std::path::PathBuf;

use vguide_experiment::report;
use vguide_experiment::{ExperimentOutcome, ExperimentSpec, run_experiment};

use crate::error::{ReportError, io};
use crate::study_figures::figures;

/// What a study wrote.
pub struct Study {
    /// The trials, traces and conditions.
    pub outcome: ExperimentOutcome,
    /// Table II as text.
    pub table_ii: String,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// Runs `spec` on `threads` threads (0: all cores), reporting `progress(done, total)`
/// trials, and writes its files into `spec.work_dir` (with `traces.csv` when
/// [`ExperimentSpec::trace_everyone`] was called). `command_line` is quoted in
/// summary.md as the way to reproduce it.
pub fn run_study(
    spec: &ExperimentSpec,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
    command_line: &str,
) -> Result<Study, ReportError> {
    let outcome = run_experiment(spec, threads, progress)?;
    let summary = report::summarise(&outcome, spec.seed);
    let out = &spec.work_dir;
    let results = out.join("results.csv");
    report::write_results(&results, &outcome.rows)?;
    let md_path = out.join("summary.md");
    let md = report::summary_markdown(&outcome, &summary, command_line, spec.seed);
    std::fs::write(&md_path, &md).map_err(io(&md_path))?;
    figures(out, &outcome, &summary)?;
    let mut written = vec![results, md_path];
    if spec.all_traces {
        let path = out.join("traces.csv");
        report::write_traces(&path, &outcome.traces)?;
        written.push(path);
    }
    if !outcome.retention.is_empty() {
        let path = out.join("retention.csv");
        report::write_results(&path, &outcome.retention)?;
        written.push(path);
    }
    for name in [
        "fig4_speed_vs_position.png",
        "fig5_speed_vs_time.png",
        "learning_curves.png",
    ] {
        written.push(out.join(name));
    }
    if outcome.guide.is_some() && spec.guide.is_none() {
        written.push(out.join("demonstration.guide.json"));
    }
    Ok(Study {
        table_ii: report::table_ii(&summary),
        outcome,
        written,
    })
}
