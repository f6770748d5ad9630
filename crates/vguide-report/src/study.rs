//! An experiment from start to files: run it, then write `results.csv`, `summary.md`
//! (Table II, intervals, paired comparisons, learning) and its figures.

use std::path::PathBuf;

use vguide_experiment::{ExperimentOutcome, ExperimentSpec, run_experiment};
use vguide_experiment::{report, robustness, sensitivity};

use crate::error::{ReportError, io};
use crate::study_figures::figures;

/// What a study wrote.
pub struct Study {
    /// The trials, traces and conditions.
    pub outcome: ExperimentOutcome,
    /// Table II as text.
    pub table_ii: String,
    /// The robustness table, with `--sensitivity`.
    pub robustness: Option<String>,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// Runs `spec` on `threads` threads (0: all cores), reporting `progress(done, total)`
/// trials, and writes its files into `spec.work_dir` (with `traces.csv` when
/// [`ExperimentSpec::trace_everyone`] was called). With `sensitivity`, the study is then
/// re-run over perturbed operator models: `sensitivity.csv`, and a robustness section in
/// summary.md. `command_line` is quoted in summary.md as the way to reproduce it.
pub fn run_study(
    spec: &ExperimentSpec,
    threads: usize,
    sensitivity: Option<&sensitivity::Options>,
    progress: &(dyn Fn(usize, usize) + Sync),
    command_line: &str,
) -> Result<Study, ReportError> {
    if let Some(o) = sensitivity {
        o.validate()?;
    }
    let extra = sensitivity.map_or(0, |o| sensitivity::total_trials(spec, o));
    let outcome = run_experiment(spec, threads, &|d, t| progress(d, t + extra))?;
    let summary = report::summarise(&outcome, spec.seed);
    let out = &spec.work_dir;
    let mut md = report::summary_markdown(&outcome, &summary, command_line, spec.seed);
    let mut robust = None;
    let mut written_extra = Vec::new();
    if let Some(o) = sensitivity {
        let done = outcome.rows.len() + outcome.retention.len();
        let runs = sensitivity::run(spec, o, outcome.guide.as_deref(), threads, &|d, t| {
            progress(done + d, done + t)
        })?;
        robustness::markdown(&runs, &mut md);
        robust = Some(robustness::table(&robustness::summarise(&runs)));
        let path = out.join("sensitivity.csv");
        robustness::write_csv(&path, &runs)?;
        written_extra.push(path);
    }
    let results = out.join("results.csv");
    report::write_results(&results, &outcome.rows)?;
    let md_path = out.join("summary.md");
    std::fs::write(&md_path, &md).map_err(io(&md_path))?;
    figures(out, &outcome, &summary)?;
    let mut written = vec![results, md_path];
    written.extend(written_extra);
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
        robustness: robust,
        outcome,
        written,
    })
}
