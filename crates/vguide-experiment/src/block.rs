//! One block of an experiment: a subject in a condition. Its operator is drawn from the
//! block's seeds, familiarised on the condition's neutral form (or on the condition itself), trained over the trials
//! (with the fading schedule where the condition has one), then tested freehand in the
//! retention block.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vguide_core::path::Curve;
use vguide_sim::Scenario;
use vguide_sim::operator::{Operator, PassLesson};

use crate::config::Familiarisation;
use crate::protocol::{self, Target};
use crate::{
    Condition, ExperimentError, ExperimentKind, ExperimentSpec, FadingStep, Trace, TraceSample,
    TrialMetrics, TrialRow, fade, mean_speed, stream_seed, trial,
};

pub(crate) struct Block {
    pub(crate) subject: usize,
    pub(crate) condition_index: usize,
}

pub(crate) type Templates = Vec<Vec<(Scenario, Scenario)>>;

/// What every block reads: the spec, the conditions and targets, each (condition, target)
/// template with its neutral form, and the freehand template per target (retention).
pub(crate) struct Plan<'a> {
    pub(crate) spec: &'a ExperimentSpec,
    pub(crate) conditions: &'a [Condition],
    pub(crate) targets: &'a [Target],
    pub(crate) templates: &'a Templates,
    pub(crate) freehand: &'a [Scenario],
    /// Familiarised operators shared with other runs, where the caller gives them.
    pub(crate) familiarised: Option<&'a crate::Familiarised>,
}

/// What one block (a subject in a condition) produced.
#[derive(Default)]
pub(crate) struct BlockOutput {
    pub(crate) rows: Vec<TrialRow>,
    pub(crate) retention: Vec<TrialRow>,
    pub(crate) traces: Vec<Trace>,
    pub(crate) fading: Vec<FadingStep>,
}

/// A block's subject: its operator drawn from the population with the block's seeds.
fn block_operator(
    spec: &ExperimentSpec,
    first: &Scenario,
    block: &Block,
) -> Result<Operator, ExperimentError> {
    let subject_seed = stream_seed(spec.seed, &[1, block.subject as u64]);
    let noise_seed = stream_seed(
        spec.seed,
        &[2, block.subject as u64, block.condition_index as u64],
    );
    let path = first.controller.field().path();
    let mean_speed = match spec.kind {
        ExperimentKind::Circle => protocol::CIRCLE_MEAN_SPEED,
        _ => mean_speed(first.controller.field().speed_profile(), path.length()),
    };
    let sim_error = |source| ExperimentError::Sim {
        context: format!("subject {}", block.subject + 1),
        source,
    };
    let params = spec
        .config
        .operator
        .draw(mean_speed, subject_seed)
        .map_err(sim_error)?;
    Operator::new(
        params,
        path,
        first.dt,
        spec.config.protocol.bin_length,
        first.controller.tracker().config(),
        noise_seed,
    )
    .map_err(sim_error)
}

/// Laps per trial: several on the circle, one elsewhere.
fn laps(spec: &ExperimentSpec) -> usize {
    match spec.kind {
        ExperimentKind::Circle => spec.config.protocol.circle_laps,
        _ => 1,
    }
}

/// A trial's time limit: `timeout_factor` times the time at the profile's mean speed, + 2 s.
fn timeout_for(spec: &ExperimentSpec, template: &Scenario) -> f64 {
    let profile = template.controller.field().speed_profile();
    let l = template.controller.field().path().length();
    spec.config.protocol.timeout_factor * laps(spec) as f64 * l
        / crate::mean_speed(profile, l).max(1e-3)
        + 2.0
}

/// The index of a trial's target: the circle's profile is drawn per trial, the same for
/// every condition (paired).
fn target_index(spec: &ExperimentSpec, targets: &[Target], subject: usize, trial: usize) -> usize {
    if targets.len() <= 1 {
        return 0;
    }
    let mut rng =
        ChaCha8Rng::seed_from_u64(stream_seed(spec.seed, &[3, subject as u64, trial as u64]));
    rng.random_range(0..targets.len())
}

/// A freehand block's output taken from an earlier run's rows: that subject's freehand
/// rows, in their order.
pub(crate) fn reused(
    rows: &[TrialRow],
    block: &Block,
    trials: usize,
    trial_done: &dyn Fn(),
) -> BlockOutput {
    let rows: Vec<TrialRow> = rows
        .iter()
        .filter(|r| r.subject == block.subject + 1 && r.condition == "freehand")
        .cloned()
        .collect();
    debug_assert_eq!(rows.len(), trials);
    (0..rows.len()).for_each(|_| trial_done());
    BlockOutput {
        rows,
        ..BlockOutput::default()
    }
}

pub(crate) fn run_block(
    plan: &Plan<'_>,
    block: &Block,
    trial_done: &dyn Fn(),
) -> Result<BlockOutput, ExperimentError> {
    let spec = plan.spec;
    let condition = plan.conditions[block.condition_index];
    let templates = &plan.templates[block.condition_index];
    let drawn = block_operator(spec, &templates[0].0, block)?;
    let familiar = match spec.config.protocol.familiarisation {
        Familiarisation::Neutral => &templates[0].1,
        Familiarisation::Condition => &templates[0].0,
    };
    let familiarised = move || {
        let mut operator = drawn;
        familiarise(spec, familiar, &mut operator);
        operator
    };
    let mut operator = match plan.familiarised {
        Some(store) => store
            .get_or_familiarise(block.subject, block.condition_index, familiarised)
            .ok_or(ExperimentError::Option {
                name: "familiarised",
                value: format!("block {} / {}", block.subject + 1, condition.name()),
                range: "a block of the spec the store was made for".into(),
            })?,
        None => familiarised(),
    };

    let traced = block.subject < spec.traced_subjects;
    let mut out = BlockOutput::default();
    let mut fading = condition
        .fading
        .then(|| fade::Schedule::new(&spec.config.protocol));
    let (subject, name) = (block.subject + 1, condition.name());
    for trial in 0..spec.trials {
        let target_index = target_index(spec, plan.targets, block.subject, trial);
        let template = &templates[target_index].0;
        let faded = fading.as_ref().map(|f| f.apply(template)).transpose()?;
        let template = faded.as_ref().unwrap_or(template);
        let mut samples = Vec::new();
        let metrics = training_trial(
            spec,
            template,
            &mut operator,
            traced.then_some(&mut samples),
        );
        if let Some(schedule) = fading.as_mut() {
            out.fading.push(FadingStep {
                subject,
                trial: trial + 1,
                level: schedule.level(),
                err: metrics.err,
            });
            schedule.update(metrics.err);
        }
        out.rows.push(TrialRow {
            subject,
            condition: name,
            trial: trial + 1,
            profile: plan.targets[target_index].label.clone(),
            metrics,
        });
        if traced {
            out.traces.push(Trace {
                subject,
                condition: name,
                trial: trial + 1,
                samples,
            });
        }
        trial_done();
    }
    // Retention: freehand, nothing shown, nothing learnt from the trial itself. First a
    // familiarisation on the freehand device, as before training: the operator learns
    // that the resistance is gone (its speed belief is kept), so what is measured is the
    // speed it learnt, not an after-effect of the fixture's load.
    if spec.config.protocol.retention_trials > 0 {
        familiarise(spec, &plan.freehand[0], &mut operator);
    }
    for r in 0..spec.config.protocol.retention_trials {
        let trial = spec.trials + r;
        let target_index = target_index(spec, plan.targets, block.subject, trial);
        if spec.kind == ExperimentKind::Circle {
            operator.reset_belief();
        }
        let template = &plan.freehand[target_index];
        let target = template.controller.field().speed_profile().clone();
        let setup = trial::TrialSetup {
            template,
            target: &target,
            laps: laps(spec),
            timeout: timeout_for(spec, template),
            lesson: PassLesson::Nothing,
        };
        out.retention.push(TrialRow {
            subject,
            condition: name,
            trial: trial + 1,
            profile: plan.targets[target_index].label.clone(),
            metrics: trial::run_trial(&setup, &mut operator, None),
        });
        trial_done();
    }
    Ok(out)
}

/// Familiarisation on the fixture's neutral form: the operator learns its resistance.
fn familiarise(spec: &ExperimentSpec, neutral: &Scenario, operator: &mut Operator) {
    for _ in 0..spec.config.protocol.familiarisation_passes {
        let target = neutral.controller.field().speed_profile().clone();
        let setup = trial::TrialSetup {
            template: neutral,
            target: &target,
            laps: 1,
            timeout: timeout_for(spec, neutral),
            lesson: PassLesson::Familiarise,
        };
        trial::run_trial(&setup, operator, None);
    }
}

/// One training trial on `template`: the operator learns from it (toward the displayed
/// target where there is one, else toward the speed it felt).
fn training_trial(
    spec: &ExperimentSpec,
    template: &Scenario,
    operator: &mut Operator,
    trace: Option<&mut Vec<TraceSample>>,
) -> TrialMetrics {
    if spec.kind == ExperimentKind::Circle {
        // A new, unknown profile: the operator starts again from its own speed.
        operator.reset_belief();
    }
    let target = template.controller.field().speed_profile().clone();
    let lesson = if spec.kind.displays_target() {
        PassLesson::Shown(&target)
    } else {
        PassLesson::FeltSpeed
    };
    let setup = trial::TrialSetup {
        template,
        target: &target,
        laps: laps(spec),
        timeout: timeout_for(spec, template),
        lesson,
    };
    trial::run_trial(&setup, operator, trace)
}
