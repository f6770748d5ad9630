//! `results.csv` and `summary.md`: the paper's Table II layout with across-subject
//! bootstrap intervals, paired comparisons against freehand and learning slopes.

use std::fmt::Write as _;
use std::path::Path as FsPath;

use crate::error::ExperimentError;
use crate::stats::{Interval, bootstrap_mean, mean, sd, slope};
use crate::{ExperimentKind, ExperimentOutcome, TrialRow, stream_seed};

/// Columns of `results.csv`, in order.
pub const RESULTS_HEADER: [&str; 12] = [
    "subject",
    "condition",
    "trial",
    "profile",
    "err",
    "rms_speed_err",
    "mean_path_dev",
    "max_path_dev",
    "duration",
    "completed",
    "err_first_lap",
    "err_last_lap",
];

/// Writes one row per trial. Numbers are printed with Rust's shortest round-trip form, so
/// equal results give byte-identical files.
pub fn write_results(path: &FsPath, rows: &[TrialRow]) -> Result<(), ExperimentError> {
    let csv_err = |source| ExperimentError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut w = csv::Writer::from_path(path).map_err(csv_err)?;
    w.write_record(RESULTS_HEADER).map_err(csv_err)?;
    for r in rows {
        let m = &r.metrics;
        w.write_record([
            r.subject.to_string(),
            r.condition.to_string(),
            r.trial.to_string(),
            r.profile.clone(),
            m.err.to_string(),
            m.rms_speed_err.to_string(),
            m.mean_path_dev.to_string(),
            m.max_path_dev.to_string(),
            m.duration.to_string(),
            u8::from(m.completed).to_string(),
            m.err_first_lap.to_string(),
            m.err_last_lap.to_string(),
        ])
        .map_err(csv_err)?;
    }
    w.flush().map_err(|source| ExperimentError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Columns of `traces.csv`, in order.
pub const TRACE_HEADER: [&str; 7] = ["subject", "condition", "trial", "t", "s", "v", "v_d"];

/// Writes every traced trial's samples (every `TRACE_EVERY` ticks): time in the trial (s),
/// progress along the path (m), device speed and target speed (m/s).
pub fn write_traces(path: &FsPath, traces: &[crate::Trace]) -> Result<(), ExperimentError> {
    let csv_err = |source| ExperimentError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut w = csv::Writer::from_path(path).map_err(csv_err)?;
    w.write_record(TRACE_HEADER).map_err(csv_err)?;
    for trace in traces {
        let (subject, trial) = (trace.subject.to_string(), trace.trial.to_string());
        for x in &trace.samples {
            w.write_record([
                subject.as_str(),
                trace.condition,
                trial.as_str(),
                &x.t.to_string(),
                &x.s.to_string(),
                &x.v.to_string(),
                &x.v_d.to_string(),
            ])
            .map_err(csv_err)?;
        }
    }
    w.flush().map_err(|source| ExperimentError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The statistics of one condition.
#[derive(Debug, Clone, PartialEq)]
pub struct ConditionSummary {
    /// Condition name.
    pub condition: &'static str,
    /// Speed guidance on.
    pub speed_guidance: bool,
    /// Mean `Err` over all trials, m²/s.
    pub mean_err: f64,
    /// Standard deviation of `Err` over all trials, m²/s.
    pub sd_err: f64,
    /// Across-subject mean of per-subject mean `Err`, with its bootstrap interval.
    pub subject_mean_err: Interval,
    /// Paired difference (this − freehand) of per-subject mean `Err`; `None` for freehand.
    pub vs_freehand: Option<Interval>,
    /// Subjects whose mean `Err` is below their freehand one.
    pub better_than_freehand: usize,
    /// Across-subject mean of the per-subject slope of `Err` on trial number, m²/s per trial.
    pub learning_slope: Interval,
    /// Across-subject mean of (last-lap − first-lap) `Err` (circle: within-trial
    /// convergence), m²/s.
    pub within_trial_change: Interval,
    /// Mean of last-lap / first-lap `Err`.
    pub within_trial_ratio: f64,
    /// Trials that did not complete.
    pub incomplete: usize,
    /// Subjects.
    pub subjects: usize,
    /// Trials per subject.
    pub trials: usize,
}

impl ConditionSummary {
    /// What a `sweep.csv` row keeps of a condition: its mean Err with the interval and
    /// its incomplete trials; the other statistics are zero (a merged sweep's points).
    pub fn from_sweep_row(
        condition: &'static str,
        subject_mean_err: Interval,
        incomplete: usize,
    ) -> Self {
        let zero = Interval {
            mean: 0.0,
            lo: 0.0,
            hi: 0.0,
        };
        ConditionSummary {
            condition,
            speed_guidance: condition.ends_with("+sg") || condition == "fading",
            mean_err: subject_mean_err.mean,
            sd_err: 0.0,
            subject_mean_err,
            vs_freehand: None,
            better_than_freehand: 0,
            learning_slope: zero,
            within_trial_change: zero,
            within_trial_ratio: 0.0,
            incomplete,
            subjects: 0,
            trials: 0,
        }
    }
}

/// Per-condition statistics, conditions in the outcome's order; `seed` drives the bootstrap.
pub fn summarise(outcome: &ExperimentOutcome, seed: u64) -> Vec<ConditionSummary> {
    let subjects = outcome.rows.iter().map(|r| r.subject).max().unwrap_or(0);
    let per_subject = |cond: &str, f: &dyn Fn(&[&TrialRow]) -> f64| -> Vec<f64> {
        (1..=subjects)
            .map(|s| {
                let rows: Vec<&TrialRow> = outcome
                    .rows
                    .iter()
                    .filter(|r| r.subject == s && r.condition == cond)
                    .collect();
                f(&rows)
            })
            .collect()
    };
    let mean_err =
        |rows: &[&TrialRow]| mean(&rows.iter().map(|r| r.metrics.err).collect::<Vec<_>>());
    let freehand = outcome
        .conditions
        .iter()
        .find(|c| c.name() == "freehand")
        .map(|c| per_subject(c.name(), &mean_err));
    outcome
        .conditions
        .iter()
        .enumerate()
        .map(|(ci, c)| {
            let name = c.name();
            let errs: Vec<f64> = outcome
                .rows
                .iter()
                .filter(|r| r.condition == name)
                .map(|r| r.metrics.err)
                .collect();
            let subject_means = per_subject(name, &mean_err);
            let k = ci as u64;
            let (vs_freehand, better) = match &freehand {
                Some(f) if name != "freehand" => {
                    let d: Vec<f64> = subject_means.iter().zip(f).map(|(a, b)| a - b).collect();
                    let better = d.iter().filter(|x| **x < 0.0).count();
                    (
                        Some(bootstrap_mean(&d, stream_seed(seed, &[10, k]))),
                        better,
                    )
                }
                _ => (None, 0),
            };
            let slopes = per_subject(name, &|rows| {
                let x: Vec<f64> = rows.iter().map(|r| r.trial as f64).collect();
                let y: Vec<f64> = rows.iter().map(|r| r.metrics.err).collect();
                slope(&x, &y)
            });
            let change = per_subject(name, &|rows| {
                mean(
                    &rows
                        .iter()
                        .map(|r| r.metrics.err_last_lap - r.metrics.err_first_lap)
                        .collect::<Vec<_>>(),
                )
            });
            let ratios: Vec<f64> = outcome
                .rows
                .iter()
                .filter(|r| r.condition == name && r.metrics.err_first_lap > 0.0)
                .map(|r| r.metrics.err_last_lap / r.metrics.err_first_lap)
                .collect();
            ConditionSummary {
                condition: name,
                speed_guidance: c.speed_guidance,
                mean_err: mean(&errs),
                sd_err: sd(&errs),
                subject_mean_err: bootstrap_mean(&subject_means, stream_seed(seed, &[11, k])),
                vs_freehand,
                better_than_freehand: better,
                learning_slope: bootstrap_mean(&slopes, stream_seed(seed, &[12, k])),
                within_trial_change: bootstrap_mean(&change, stream_seed(seed, &[13, k])),
                within_trial_ratio: mean(&ratios),
                incomplete: outcome
                    .rows
                    .iter()
                    .filter(|r| r.condition == name && !r.metrics.completed)
                    .count(),
                subjects,
                trials: errs.len() / subjects.max(1),
            }
        })
        .collect()
}

fn ci(i: &Interval, scale: f64) -> String {
    format!("[{:.2}, {:.2}]", i.lo * scale, i.hi * scale)
}

/// The Table II rows as Markdown (Err in 10⁻³ m²/s).
pub fn table_ii(summary: &[ConditionSummary]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| Condition | Speed guidance? | Mean Err (10⁻³ m²/s) | s.d. | 95% CI of subject means |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for c in summary {
        let fixture = c.condition.trim_end_matches("+sg");
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {:.2} | {} |",
            fixture,
            if c.speed_guidance { "yes" } else { "no" },
            c.mean_err * 1e3,
            c.sd_err * 1e3,
            ci(&c.subject_mean_err, 1e3)
        );
    }
    s
}

/// The whole `summary.md`.
pub fn summary_markdown(
    outcome: &ExperimentOutcome,
    summary: &[ConditionSummary],
    command: &str,
    seed: u64,
) -> String {
    let mut s = String::new();
    let (subjects, trials) = summary
        .first()
        .map(|c| (c.subjects, c.trials))
        .unwrap_or((0, 0));
    let _ = writeln!(s, "# {} — in-silico results\n", outcome.kind.name());
    let _ = writeln!(
        s,
        "{subjects} virtual subjects × {} conditions × {trials} trials. Reproduce with:\n\n    {command}\n",
        summary.len()
    );
    let _ = writeln!(
        s,
        "Err is the paper's speed-matching error (eq. 23; docs/method.md), ∫|v_d(s) − v_u(s)| ds{}. Intervals are percentile-bootstrap 95% intervals over subjects ({} resamples).\n",
        if outcome.kind == ExperimentKind::Circle {
            ", per lap"
        } else {
            ""
        },
        crate::stats::BOOTSTRAP_RESAMPLES
    );
    let _ = writeln!(s, "## Table II\n");
    s.push_str(&table_ii(summary));
    paired_section(&mut s, summary);
    learning_section(&mut s, summary);
    if outcome.kind == ExperimentKind::Circle {
        convergence_section(&mut s, summary);
    }
    let retained = crate::retention::summarise(outcome, seed);
    crate::retention::markdown(outcome, &retained, &mut s);
    let incomplete: usize = summary.iter().map(|c| c.incomplete).sum();
    let _ = writeln!(
        s,
        "\n{incomplete} trial(s) did not complete (timeout or a latched fault)."
    );
    s
}

/// A section of `summary.md`: its heading line (`## Title` or `### Title`), an
/// explanation, and a table's header row with its separator.
pub(crate) fn section(s: &mut String, heading: &str, intro: &str, columns: &[&str]) {
    let _ = writeln!(s, "\n{heading}\n");
    let _ = writeln!(s, "{intro}\n");
    let _ = writeln!(s, "| {} |", columns.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(columns.len()));
}

fn paired_section(s: &mut String, summary: &[ConditionSummary]) {
    section(
        s,
        "## Paired comparison with freehand",
        "Per subject: mean Err in the condition minus mean Err freehand. Negative is better.",
        &[
            "Condition",
            "Mean difference (10⁻³ m²/s)",
            "95% CI",
            "Subjects better",
            "Verdict",
        ],
    );
    for c in summary {
        if let Some(d) = &c.vs_freehand {
            let verdict = d.side().word(
                "lower than freehand",
                "higher than freehand",
                "no clear difference",
            );
            let _ = writeln!(
                s,
                "| {} | {:+.2} | {} | {}/{} | {} |",
                c.condition,
                d.mean * 1e3,
                ci(d, 1e3),
                c.better_than_freehand,
                c.subjects,
                verdict
            );
        }
    }
}

fn learning_section(s: &mut String, summary: &[ConditionSummary]) {
    section(
        s,
        "## Learning over trials",
        "Per subject: least-squares slope of Err on trial number. Negative: Err falls.",
        &[
            "Condition",
            "Slope (10⁻³ m²/s per trial)",
            "95% CI",
            "Trend",
        ],
    );
    for c in summary {
        let l = &c.learning_slope;
        let trend = l.side().word("falls", "rises", "none clear");
        let _ = writeln!(
            s,
            "| {} | {:+.3} | [{:.3}, {:.3}] | {} |",
            c.condition,
            l.mean * 1e3,
            l.lo * 1e3,
            l.hi * 1e3,
            trend
        );
    }
}

fn convergence_section(s: &mut String, summary: &[ConditionSummary]) {
    section(
        s,
        "## Within-trial convergence",
        "Per trial: Err of the last lap minus Err of the first; the operator starts every trial from its own speed.",
        &[
            "Condition",
            "Last − first lap (10⁻³ m²/s)",
            "95% CI",
            "Mean last/first ratio",
        ],
    );
    for c in summary {
        let d = &c.within_trial_change;
        let _ = writeln!(
            s,
            "| {} | {:+.2} | {} | {:.2} |",
            c.condition,
            d.mean * 1e3,
            ci(d, 1e3),
            c.within_trial_ratio
        );
    }
}
