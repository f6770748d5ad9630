//! An experiment's figures: Fig. 4 and Fig. 5 in the paper's style with the median and
//! interquartile band across subjects, learning curves with 95% intervals, and a sweep's
//! heat map.

use std::path::Path;

use vguide_experiment::protocol::CIRCLE_RADIUS_M;
use vguide_experiment::report::ConditionSummary;
use vguide_experiment::stats::bootstrap_mean;
use vguide_experiment::sweep::{Axis, SweepPoint, condition};
use vguide_experiment::{ExperimentKind, ExperimentOutcome, Trace, TraceSample, stream_seed};

use crate::bands::{Spread, spread};
use crate::error::ReportError;
use crate::plot::{
    self, BLUE, Band, GREEN, GREY, Marker, ORANGE, PURPLE, Panel, RED, Series, Style,
};

const PALETTE: [plotters::style::RGBColor; 6] = [GREY, BLUE, ORANGE, GREEN, RED, PURPLE];
/// Line style and marker per condition, so that no two conditions look alike.
const LOOKS: [(Style, Marker); 6] = [
    (Style::Solid, Marker::Circle),
    (Style::Dashed, Marker::Square),
    (Style::Dotted, Marker::Triangle),
    (Style::Solid, Marker::Cross),
    (Style::Dashed, Marker::Ring),
    (Style::Dotted, Marker::Circle),
];

/// Fig. 4 style (target and speed against arclength, first and last trial, per
/// condition), Fig. 5 style (speed and its error against normalised time for freehand and
/// the best guided condition), both as the median and interquartile band across subjects;
/// and the learning curves (mean Err by trial per condition with 95% intervals).
pub fn figures(
    out: &Path,
    outcome: &ExperimentOutcome,
    summary: &[ConditionSummary],
) -> Result<(), ReportError> {
    let trials = summary.first().map(|c| c.trials).unwrap_or(0);
    if outcome.kind == ExperimentKind::Circle {
        fig4_circle(out, outcome)?;
    } else {
        fig4(out, outcome, trials)?;
    }
    fig5(out, outcome, summary, trials)?;
    learning_curves(out, outcome, trials)
}

/// The median line and IQR band of one group of traces, labelled.
fn banded(
    series: &mut Vec<Series>,
    bands: &mut Vec<Band>,
    label: &str,
    color: plotters::style::RGBColor,
    s: Spread,
) {
    series.push(Series::solid(format!("{label}: median"), s.median, color));
    bands.push(Band {
        label: format!("{label}: IQR"),
        points: s.iqr,
        color,
    });
}

fn traces_of<'a>(outcome: &'a ExperimentOutcome, condition: &str, trial: usize) -> Vec<&'a Trace> {
    outcome
        .traces
        .iter()
        .filter(|t| t.condition == condition && t.trial == trial)
        .collect()
}

fn x_extent(traces: &[&[TraceSample]], x: &dyn Fn(&TraceSample) -> f64) -> (f64, f64) {
    let hi = traces
        .iter()
        .flat_map(|t| t.iter().map(x))
        .fold(0.0_f64, f64::max);
    (0.0, if hi > 0.0 { hi } else { 1.0 })
}

/// The target a group of traces had (the median of `v_d` per bin: the same curve when
/// every trace had one target), in mm/s against `x`.
fn target_of(
    traces: &[&[TraceSample]],
    range: (f64, f64),
    x: &dyn Fn(&TraceSample) -> f64,
) -> Vec<(f64, f64)> {
    spread(traces, range, &|p| Some((x(p), p.v_d * 1e3))).median
}

fn fig4(out: &Path, outcome: &ExperimentOutcome, trials: usize) -> Result<(), ReportError> {
    let mut panels = Vec::new();
    let subjects = outcome.rows.iter().map(|r| r.subject).max().unwrap_or(0);
    let s_mm = |p: &TraceSample| p.s * 1e3;
    for c in &outcome.conditions {
        let mut series = Vec::new();
        let mut bands = Vec::new();
        let shown: Vec<usize> = if trials > 1 { vec![1, trials] } else { vec![1] };
        let groups: Vec<Vec<&[TraceSample]>> = shown
            .iter()
            .map(|&k| {
                traces_of(outcome, c.name(), k)
                    .iter()
                    .map(|t| t.samples.as_slice())
                    .collect()
            })
            .collect();
        let all: Vec<&[TraceSample]> = groups.iter().flatten().copied().collect();
        let range = x_extent(&all, &s_mm);
        let targets: Vec<Vec<(f64, f64)>> =
            groups.iter().map(|g| target_of(g, range, &s_mm)).collect();
        // One line when every trial shown had the same target profile.
        let profiles = |k: usize| {
            let mut p: Vec<&str> = outcome
                .rows
                .iter()
                .filter(|r| r.condition == c.name() && r.trial == k)
                .map(|r| r.profile.as_str())
                .collect();
            p.sort_unstable();
            p.dedup();
            p
        };
        let same_target = shown.windows(2).all(|w| {
            let (a, b) = (profiles(w[0]), profiles(w[1]));
            a.len() == 1 && a == b
        });
        for ((k, group), color) in shown.iter().zip(&groups).zip([ORANGE, BLUE]) {
            let sp = spread(group, range, &|p| Some((s_mm(p), p.v * 1e3)));
            banded(&mut series, &mut bands, &format!("trial {k}"), color, sp);
        }
        if same_target {
            series.push(Series::dashed("target v_d", targets[0].clone(), GREY));
        } else {
            for ((k, t), color) in shown.iter().zip(targets).zip([ORANGE, BLUE]) {
                series.push(Series::dashed(format!("target, trial {k}"), t, color));
            }
        }
        let mut panel = Panel::new(
            format!("{} — {subjects} subjects", c.name()),
            "arclength s (mm)",
            "speed (mm/s)",
            series,
        );
        panel.bands = bands;
        panels.push(panel);
    }
    plot::draw_grid(&out.join("fig4_speed_vs_position.png"), &panels, 2)
}

/// The circle's Fig. 4: for each target profile (rows) and condition (columns), speed
/// against the arclength within the lap, for the first and the last lap of every trial
/// that had that profile; the profile's own target.
fn fig4_circle(out: &Path, outcome: &ExperimentOutcome) -> Result<(), ReportError> {
    let lap = std::f64::consts::TAU * CIRCLE_RADIUS_M;
    let laps = outcome
        .traces
        .iter()
        .flat_map(|t| t.samples.last())
        .map(|p| (p.s / lap).floor() as usize)
        .max()
        .unwrap_or(0)
        .max(1);
    let mut profiles: Vec<&str> = outcome.rows.iter().map(|r| r.profile.as_str()).collect();
    profiles.sort_unstable();
    profiles.dedup();
    let range = (0.0, lap * 1e3);
    let mut panels = Vec::new();
    for profile in profiles {
        for c in &outcome.conditions {
            let group: Vec<&[TraceSample]> = outcome
                .traces
                .iter()
                .filter(|t| t.condition == c.name() && profile_of(outcome, t) == Some(profile))
                .map(|t| t.samples.as_slice())
                .collect();
            let in_lap = |n: usize| {
                move |p: &TraceSample| {
                    let k = (p.s / lap).floor() as usize;
                    (k == n).then_some(((p.s - n as f64 * lap) * 1e3, p.v * 1e3))
                }
            };
            let (mut series, mut bands) = (Vec::new(), Vec::new());
            banded(
                &mut series,
                &mut bands,
                "lap 1",
                ORANGE,
                spread(&group, range, &in_lap(0)),
            );
            let last = laps - 1;
            if last > 0 {
                let label = format!("lap {laps}");
                banded(
                    &mut series,
                    &mut bands,
                    &label,
                    BLUE,
                    spread(&group, range, &in_lap(last)),
                );
            }
            let wrap = |p: &TraceSample| (p.s % lap) * 1e3;
            series.push(Series::dashed(
                "target v_d",
                target_of(&group, range, &wrap),
                GREY,
            ));
            let mut panel = Panel::new(
                format!(
                    "{} — target {profile} m/s, {} trials",
                    c.name(),
                    group.len()
                ),
                "arclength within the lap (mm)",
                "speed (mm/s)",
                series,
            );
            panel.bands = bands;
            panels.push(panel);
        }
    }
    plot::draw_grid(
        &out.join("fig4_speed_vs_position.png"),
        &panels,
        outcome.conditions.len().max(1),
    )
}

fn profile_of<'a>(outcome: &'a ExperimentOutcome, t: &Trace) -> Option<&'a str> {
    outcome
        .rows
        .iter()
        .find(|r| r.subject == t.subject && r.condition == t.condition && r.trial == t.trial)
        .map(|r| r.profile.as_str())
}

fn fig5(
    out: &Path,
    outcome: &ExperimentOutcome,
    summary: &[ConditionSummary],
    trials: usize,
) -> Result<(), ReportError> {
    // Freehand and the guided condition with the lowest mean Err; the last trial, or on
    // the circle every trial of the profile freehand matched worst.
    let best = summary
        .iter()
        .filter(|c| c.condition != "freehand")
        .min_by(|a, b| a.mean_err.total_cmp(&b.mean_err))
        .map(|c| c.condition);
    let worst_profile = if outcome.kind == ExperimentKind::Circle {
        let mut profiles: Vec<(&str, f64)> = Vec::new();
        for r in outcome.rows.iter().filter(|r| r.condition == "freehand") {
            match profiles.iter_mut().find(|p| p.0 == r.profile) {
                Some(p) => p.1 += r.metrics.err,
                None => profiles.push((r.profile.as_str(), r.metrics.err)),
            }
        }
        profiles
            .into_iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|p| p.0)
    } else {
        None
    };
    let chosen = |t: &&Trace| match worst_profile {
        Some(p) => profile_of(outcome, t) == Some(p),
        None => t.trial == trials.max(1),
    };
    let normalised = |samples: &[TraceSample]| -> Vec<TraceSample> {
        let end = samples.last().map(|p| p.t).unwrap_or(1.0).max(1e-9);
        samples
            .iter()
            .map(|p| TraceSample { t: p.t / end, ..*p })
            .collect()
    };
    let (mut speed, mut speed_bands, mut error, mut error_bands) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut names = vec!["freehand"];
    names.extend(best);
    let mut count = 0;
    for (name, color) in names.into_iter().zip([ORANGE, BLUE]) {
        let group: Vec<Vec<TraceSample>> = outcome
            .traces
            .iter()
            .filter(|t| t.condition == name)
            .filter(chosen)
            .map(|t| normalised(&t.samples))
            .collect();
        count = count.max(group.len());
        let group: Vec<&[TraceSample]> = group.iter().map(Vec::as_slice).collect();
        let range = (0.0, 1.0 + 1e-9);
        banded(
            &mut speed,
            &mut speed_bands,
            name,
            color,
            spread(&group, range, &|p| Some((p.t, p.v * 1e3))),
        );
        speed.push(Series::dashed(
            format!("{name}: target"),
            target_of(&group, range, &|p| p.t),
            color,
        ));
        banded(
            &mut error,
            &mut error_bands,
            name,
            color,
            spread(&group, range, &|p| Some((p.t, (p.v - p.v_d) * 1e3))),
        );
    }
    let which = match worst_profile {
        Some(p) => format!("trials with target {p} m/s"),
        None => format!("trial {}", trials.max(1)),
    };
    let mut top = Panel::new(
        format!("speed over the target — {which}, {count} per condition"),
        "normalised time t / T (each trial's own duration T)",
        "speed (mm/s)",
        speed,
    );
    top.bands = speed_bands;
    let mut bottom = Panel::new(
        "speed error v_u − v_d",
        "normalised time t / T",
        "error (mm/s)",
        error,
    );
    bottom.bands = error_bands;
    plot::draw(&out.join("fig5_speed_vs_time.png"), &[top, bottom])
}

fn learning_curves(
    out: &Path,
    outcome: &ExperimentOutcome,
    trials: usize,
) -> Result<(), ReportError> {
    // Mean Err across subjects by trial, with the bootstrap 95% interval of that mean;
    // conditions dodged sideways so that their bars do not overlap.
    let n = outcome.conditions.len().max(1);
    let curves = outcome
        .conditions
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let dodge = 0.4 * (i as f64 - 0.5 * (n - 1) as f64) / n as f64;
            let (points, errors): (Vec<_>, Vec<_>) = (1..=trials)
                .map(|k| {
                    let e: Vec<f64> = outcome
                        .rows
                        .iter()
                        .filter(|r| r.condition == c.name() && r.trial == k)
                        .map(|r| r.metrics.err * 1e3)
                        .collect();
                    let ci = bootstrap_mean(&e, stream_seed(1, &[50, i as u64, k as u64]));
                    ((k as f64 + dodge, ci.mean), (ci.lo, ci.hi))
                })
                .unzip();
            let (style, marker) = LOOKS[i % LOOKS.len()];
            Series::solid(c.name(), points, PALETTE[i % PALETTE.len()])
                .styled(style, Some(marker))
                .with_errors(errors)
        })
        .collect();
    let subjects = outcome.rows.iter().map(|r| r.subject).max().unwrap_or(0);
    let mut panel = Panel::new(
        format!(
            "{}: mean Err by trial, {subjects} subjects (bars: 95% bootstrap interval)",
            outcome.kind.name()
        ),
        "trial",
        "Err (10⁻³ m²/s)",
        curves,
    );
    panel.integer_x = true;
    plot::draw(&out.join("learning_curves.png"), &[panel])
}

/// The sweep's figure: mean Err of `focus` against one axis (with its interval), or a
/// heat map over the first two (further axes at their first value) with a colour bar.
pub fn sweep_figure(
    path: &Path,
    axes: &[Axis],
    points: &[SweepPoint],
    focus: &str,
) -> Result<(), ReportError> {
    let value = |p: &SweepPoint| condition(p, focus).map(|c| c.subject_mean_err);
    let label = |a: &Axis| vguide_experiment::config::key_label(&a.key);
    match axes.len() {
        1 => {
            let (pts, errors): (Vec<_>, Vec<_>) = points
                .iter()
                .filter_map(|p| {
                    value(p).map(|v| ((p.values[0], v.mean * 1e3), (v.lo * 1e3, v.hi * 1e3)))
                })
                .unzip();
            let series = Series::solid(format!("{focus}: mean Err"), pts, BLUE)
                .styled(Style::Solid, Some(Marker::Circle))
                .with_errors(errors);
            plot::draw(
                path,
                &[Panel::new(
                    format!(
                        "{focus}: mean Err against {} (bars: 95% interval)",
                        axes[0].key
                    ),
                    label(&axes[0]),
                    "Err (10⁻³ m²/s)",
                    vec![series],
                )],
            )
        }
        _ => crate::heat_map::heat_map(
            path,
            &crate::heat_map::HeatMap {
                title: &format!("{focus}: mean Err across subjects"),
                x: (&label(&axes[0]), &axes[0].values),
                y: (&label(&axes[1]), &axes[1].values),
                unit: "Err (10⁻³ m²/s)",
            },
            &|i, j| {
                // Further axes, if any, are shown at their first value.
                let stride: usize = axes[2..].iter().map(|a| a.values.len()).product();
                let index = (i * axes[1].values.len() + j) * stride;
                points.get(index).and_then(value).map(|v| v.mean * 1e3)
            },
        ),
    }
}
