//! An experiment's figures: Fig. 4 and Fig. 5 in the paper's style, learning curves, and a
//! sweep's heat map.

use std::path::Path;

use vguide_experiment::report::ConditionSummary;
use vguide_experiment::sweep::{Axis, SweepPoint, condition};
use vguide_experiment::{ExperimentKind, ExperimentOutcome, Trace};

use crate::error::ReportError;
use crate::plot::{self, BLUE, GREEN, GREY, ORANGE, Panel, RED, Series};

const PALETTE: [plotters::style::RGBColor; 5] = [GREY, BLUE, ORANGE, GREEN, RED];

/// Fig. 4 style (v_d(s) and the trainee's speed, first and last trial, per condition),
/// Fig. 5 style (speed and its error against time for freehand and the best guided
/// condition) and the learning curves (mean Err by trial per condition), for subject 1.
pub fn figures(
    out: &Path,
    outcome: &ExperimentOutcome,
    summary: &[ConditionSummary],
) -> Result<(), ReportError> {
    let trials = summary.first().map(|c| c.trials).unwrap_or(0);
    fig4(out, outcome, trials)?;
    fig5(out, outcome, summary, trials)?;
    learning_curves(out, outcome, trials)
}

/// Subject 1's trace of `condition`, trial `trial`.
fn trace<'a>(outcome: &'a ExperimentOutcome, condition: &str, trial: usize) -> Option<&'a Trace> {
    outcome
        .traces
        .iter()
        .find(|t| t.subject == 1 && t.condition == condition && t.trial == trial)
}

fn fig4(out: &Path, outcome: &ExperimentOutcome, trials: usize) -> Result<(), ReportError> {
    let trace = |c: &str, k: usize| trace(outcome, c, k);
    // Fig. 4 style: v_d(x) and v_u(x), first and last trial, one panel per condition.
    let mut panels = Vec::new();
    for c in &outcome.conditions {
        let mut series = Vec::new();
        if let Some(t) = trace(c.name(), 1) {
            series.push(Series::dashed(
                "target v_d",
                t.samples.iter().map(|s| (s.s, s.v_d)).collect(),
                GREY,
            ));
            series.push(Series::solid(
                "trial 1",
                t.samples.iter().map(|s| (s.s, s.v)).collect(),
                ORANGE,
            ));
        }
        if trials > 1 {
            if let Some(t) = trace(c.name(), trials) {
                series.push(Series::solid(
                    format!("trial {trials}"),
                    t.samples.iter().map(|s| (s.s, s.v)).collect(),
                    BLUE,
                ));
            }
        }
        panels.push(Panel {
            title: format!("{} — subject 1", c.name()),
            x_label: "arclength s (m)".into(),
            y_label: "speed (m/s)".into(),
            series,
            legend_lower_right: false,
        });
    }
    let fig4 = out.join("fig4_speed_vs_position.png");
    plot::draw_grid(&fig4, &panels, 2)?;

    Ok(())
}

fn fig5(
    out: &Path,
    outcome: &ExperimentOutcome,
    summary: &[ConditionSummary],
    trials: usize,
) -> Result<(), ReportError> {
    let trace = |c: &str, k: usize| trace(outcome, c, k);
    // Fig. 5 style: speed against time over the target, and the error against time, for
    // freehand and the guided condition with the lowest mean Err (last trial).
    let best = summary
        .iter()
        .filter(|c| c.condition != "freehand")
        .min_by(|a, b| a.mean_err.total_cmp(&b.mean_err))
        .map(|c| c.condition);
    // The last trial, or on the circle (a new profile every trial) the trial freehand
    // matched worst, where there is most to converge.
    let shown = if outcome.kind == ExperimentKind::Circle {
        outcome
            .rows
            .iter()
            .filter(|r| r.subject == 1 && r.condition == "freehand")
            .max_by(|a, b| a.metrics.err.total_cmp(&b.metrics.err))
            .map(|r| r.trial)
            .unwrap_or(1)
    } else {
        trials.max(1)
    };
    let mut speed = Vec::new();
    let mut error = Vec::new();
    for (name, color) in [("freehand", ORANGE), (best.unwrap_or("freehand"), BLUE)] {
        if let Some(t) = trace(name, shown) {
            if speed.is_empty() {
                speed.push(Series::dashed(
                    "target v_d",
                    t.samples.iter().map(|s| (s.t, s.v_d)).collect(),
                    GREY,
                ));
            }
            speed.push(Series::solid(
                name,
                t.samples.iter().map(|s| (s.t, s.v)).collect(),
                color,
            ));
            error.push(Series::solid(
                name,
                t.samples.iter().map(|s| (s.t, s.v - s.v_d)).collect(),
                color,
            ));
        }
        if best.is_none() {
            break;
        }
    }
    let fig5 = out.join("fig5_speed_vs_time.png");
    plot::draw(
        &fig5,
        &[
            Panel {
                title: format!("speed over the target — subject 1, trial {shown}"),
                x_label: "time (s)".into(),
                y_label: "speed (m/s)".into(),
                series: speed,
                legend_lower_right: false,
            },
            Panel {
                title: "speed error v_u − v_d".into(),
                x_label: "time (s)".into(),
                y_label: "error (m/s)".into(),
                series: error,
                legend_lower_right: false,
            },
        ],
    )?;

    Ok(())
}

fn learning_curves(
    out: &Path,
    outcome: &ExperimentOutcome,
    trials: usize,
) -> Result<(), ReportError> {
    // Learning curves: mean Err by trial per condition.
    let curves = outcome
        .conditions
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let points = (1..=trials)
                .map(|k| {
                    let e: Vec<f64> = outcome
                        .rows
                        .iter()
                        .filter(|r| r.condition == c.name() && r.trial == k)
                        .map(|r| r.metrics.err * 1e3)
                        .collect();
                    (k as f64, e.iter().sum::<f64>() / e.len().max(1) as f64)
                })
                .collect();
            Series::solid(c.name(), points, PALETTE[i % PALETTE.len()])
        })
        .collect();
    let curves_path = out.join("learning_curves.png");
    plot::draw(
        &curves_path,
        &[Panel {
            title: format!("{}: mean Err across subjects by trial", outcome.kind.name()),
            x_label: "trial".into(),
            y_label: "Err (10⁻³ m²/s)".into(),
            series: curves,
            legend_lower_right: false,
        }],
    )?;
    Ok(())
}

/// The sweep's figure: mean Err of `focus` against one axis, or a heat map over the first
/// two (further axes at their first value).
pub fn sweep_figure(
    path: &Path,
    axes: &[Axis],
    points: &[SweepPoint],
    focus: &str,
) -> Result<(), ReportError> {
    let value = |p: &SweepPoint| condition(p, focus).map(|c| c.subject_mean_err.mean * 1e3);
    match axes.len() {
        1 => {
            let pts: Vec<(f64, f64)> = points
                .iter()
                .filter_map(|p| value(p).map(|v| (p.values[0], v)))
                .collect();
            plot::draw(
                path,
                &[Panel {
                    title: format!("{focus}: mean Err against {}", axes[0].key),
                    x_label: axes[0].key.clone(),
                    y_label: "Err (10⁻³ m²/s)".into(),
                    series: vec![Series::solid(focus, pts, BLUE)],
                    legend_lower_right: false,
                }],
            )
        }
        _ => plot::heat_map(
            path,
            &format!("{focus}: mean Err (10⁻³ m²/s)"),
            (&axes[0].key, &axes[0].values),
            (&axes[1].key, &axes[1].values),
            &|i, j| {
                // Further axes, if any, are shown at their first value.
                let stride: usize = axes[2..].iter().map(|a| a.values.len()).product();
                let index = (i * axes[1].values.len() + j) * stride;
                points.get(index).and_then(value)
            },
        ),
    }
}
