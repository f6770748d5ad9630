//! The retention block's analysis: after each condition's training, freehand trials show
//! what the guidance taught (the motor-learning measure), against the subjects who trained
//! freehand. And the `fading` condition's guidance level over the trials.

use std::fmt::Write as _;

use crate::stats::{Interval, bootstrap_mean, mean};
use crate::{ExperimentOutcome, TrialRow, stream_seed};

/// One condition's retention.
#[derive(Debug, Clone, PartialEq)]
pub struct RetentionSummary {
    /// The condition trained in.
    pub condition: &'static str,
    /// Across-subject mean of per-subject mean retention Err, m²/s.
    pub err: Interval,
    /// Across-subject mean of per-subject mean Err over the last training trials (as many
    /// as the retention trials), m²/s.
    pub end_of_training: Interval,
    /// Paired difference (this − trained freehand) of per-subject retention Err.
    pub vs_freehand: Option<Interval>,
    /// Subjects whose retention Err is below their freehand-trained one.
    pub better_than_freehand: usize,
}

/// Per-subject mean of `f` over the rows of `condition`, subjects 1..=n.
fn per_subject(
    rows: &[TrialRow],
    condition: &str,
    n: usize,
    keep: &dyn Fn(&TrialRow) -> bool,
) -> Vec<f64> {
    (1..=n)
        .map(|s| {
            let errs: Vec<f64> = rows
                .iter()
                .filter(|r| r.subject == s && r.condition == condition && keep(r))
                .map(|r| r.metrics.err)
                .collect();
            mean(&errs)
        })
        .collect()
}

/// Retention per condition, in the outcome's order (empty without a retention block).
pub fn summarise(outcome: &ExperimentOutcome, seed: u64) -> Vec<RetentionSummary> {
    if outcome.retention.is_empty() {
        return Vec::new();
    }
    let subjects = outcome.rows.iter().map(|r| r.subject).max().unwrap_or(0);
    let trials = outcome.rows.iter().map(|r| r.trial).max().unwrap_or(0);
    let retention_trials = outcome.retention.len() / (subjects * outcome.conditions.len()).max(1);
    let last_block = trials.saturating_sub(retention_trials);
    let retained = |name: &str| per_subject(&outcome.retention, name, subjects, &|_| true);
    let freehand = retained("freehand");
    outcome
        .conditions
        .iter()
        .enumerate()
        .map(|(ci, c)| {
            let name = c.name();
            let err = retained(name);
            let end = per_subject(&outcome.rows, name, subjects, &|r| r.trial > last_block);
            let k = ci as u64;
            let (vs_freehand, better) = if name == "freehand" {
                (None, 0)
            } else {
                let d: Vec<f64> = err.iter().zip(&freehand).map(|(a, b)| a - b).collect();
                let better = d.iter().filter(|x| **x < 0.0).count();
                (
                    Some(bootstrap_mean(&d, stream_seed(seed, &[20, k]))),
                    better,
                )
            };
            RetentionSummary {
                condition: name,
                err: bootstrap_mean(&err, stream_seed(seed, &[21, k])),
                end_of_training: bootstrap_mean(&end, stream_seed(seed, &[22, k])),
                vs_freehand,
                better_than_freehand: better,
            }
        })
        .collect()
}

fn ci(i: &Interval) -> String {
    format!("{:.2} [{:.2}, {:.2}]", i.mean * 1e3, i.lo * 1e3, i.hi * 1e3)
}

/// The retention section of `summary.md`.
pub fn markdown(outcome: &ExperimentOutcome, summary: &[RetentionSummary], s: &mut String) {
    if summary.is_empty() {
        return;
    }
    let subjects = outcome.rows.iter().map(|r| r.subject).max().unwrap_or(0);
    let n = outcome.retention.len() / (subjects * outcome.conditions.len()).max(1);
    crate::report::section(
        s,
        "## Retention",
        &format!(
            "After the training trials, {n} freehand trial(s) per subject and condition: no fixture, nothing shown, nothing learnt from them. Err in 10⁻³ m²/s, mean [95% CI] over subjects; the paired difference is against the same subjects after training freehand. Negative is better."
        ),
        &[
            "Trained in",
            "End of training",
            "Retention (freehand)",
            "Retention − freehand-trained",
            "Subjects better",
            "Verdict",
        ],
    );
    for r in summary {
        let (diff, better, verdict) = match &r.vs_freehand {
            Some(d) => (
                format!(
                    "{:+.2} [{:.2}, {:.2}]",
                    d.mean * 1e3,
                    d.lo * 1e3,
                    d.hi * 1e3
                ),
                format!("{}/{subjects}", r.better_than_freehand),
                d.side()
                    .word("retained better", "retained worse", "no clear difference"),
            ),
            None => ("–".into(), "–".into(), "the baseline"),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {diff} | {better} | {verdict} |",
            r.condition,
            ci(&r.end_of_training),
            ci(&r.err)
        );
    }
    fading_markdown(outcome, s);
}

/// The fading condition's guidance level by trial, if it ran.
fn fading_markdown(outcome: &ExperimentOutcome, s: &mut String) {
    if outcome.fading.is_empty() {
        return;
    }
    let trials = outcome.fading.iter().map(|f| f.trial).max().unwrap_or(0);
    crate::report::section(
        s,
        "### Fading: the guidance level by trial",
        "1 is the full passive+sg gains, 0 a plain proxy (k_τ = 1, k_sv = 0); mean over subjects, with the range.",
        &["Trial", "Mean level", "Min", "Max"],
    );
    for t in 1..=trials {
        let levels: Vec<f64> = outcome
            .fading
            .iter()
            .filter(|f| f.trial == t)
            .map(|f| f.level)
            .collect();
        let (lo, hi) = levels
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        let _ = writeln!(s, "| {t} | {:.2} | {lo:.2} | {hi:.2} |", mean(&levels));
    }
}
