//! Findings against the operator model's uncertainty: the study re-run over perturbed
//! operator models, and for each of the paper's claims the fraction of models under which
//! it holds.
//!
//! A model multiplies every key of the `[operator]` population (both ends of a range) by a
//! factor. The designs: the nominal model (every factor 1); one key at a time at
//! `1 − span` and `1 + span`; and a Latin-hypercube sample of all keys together, each
//! factor in `[1 − span, 1 + span]`. Every model runs twice, with familiarisation on the
//! neutral form and on the condition itself. Models run freehand, passive and passive+sg
//! only (what the claims compare), with no retention block; the same subjects' seeds, so
//! models differ in the population and nothing else.

use std::path::{Path as FsPath, PathBuf};

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vguide_sim::operator::Population;

use crate::config::Familiarisation;
use crate::stats::{Interval, bootstrap_mean, mean, slope};
use crate::{Condition, ExperimentError, ExperimentOutcome, ExperimentSpec, stream_seed};

/// Keys of the operator population perturbed.
pub const KEYS: usize = 12;

/// A claim "changes little" holds when the paired change's whole interval lies within
/// this fraction of freehand's mean Err.
pub const LITTLE: f64 = 0.10;

/// How the models are chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Relative perturbation: factors in `[1 − span, 1 + span]`. Default 0.5.
    pub span: f64,
    /// Latin-hypercube models. Default 20.
    pub lhs_samples: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            span: 0.5,
            lhs_samples: 20,
        }
    }
}

impl Options {
    /// Checks the span in (0, 0.9] and the sample count in [2, 1000].
    pub fn validate(&self) -> Result<(), ExperimentError> {
        if !(self.span > 0.0 && self.span <= 0.9) {
            return Err(ExperimentError::Option {
                name: "--sensitivity-span",
                value: self.span.to_string(),
                range: "in (0, 0.9]".into(),
            });
        }
        if !(2..=1000).contains(&self.lhs_samples) {
            return Err(ExperimentError::Option {
                name: "--lhs-samples",
                value: self.lhs_samples.to_string(),
                range: "in [2, 1000]".into(),
            });
        }
        Ok(())
    }
}

/// How a model was chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Design {
    /// Every factor 1.
    Nominal,
    /// Key `key` of [`Population::KEYS`] scaled by `factor`, the others 1.
    OneAtATime {
        /// Index into [`Population::KEYS`].
        key: usize,
        /// Its factor.
        factor: f64,
    },
    /// Sample `index` of the Latin hypercube.
    Latin {
        /// 0-based.
        index: usize,
    },
}

impl Design {
    /// `nominal`, `oat` or `lhs`.
    pub fn kind(&self) -> &'static str {
        match self {
            Design::Nominal => "nominal",
            Design::OneAtATime { .. } => "oat",
            Design::Latin { .. } => "lhs",
        }
    }

    /// e.g. `cue_compliance ×0.5`, `lhs 3`, `nominal`.
    pub fn label(&self) -> String {
        match *self {
            Design::Nominal => "nominal".into(),
            Design::OneAtATime { key, factor } => format!("{} ×{factor}", Population::KEYS[key]),
            Design::Latin { index } => format!("lhs {}", index + 1),
        }
    }
}

/// One perturbed operator model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// How it was chosen.
    pub design: Design,
    /// The factor of each key of [`Population::KEYS`].
    pub factors: [f64; KEYS],
}

/// `n` points of a Latin hypercube in `[1 − span, 1 + span]^KEYS`: along every key each of
/// the `n` equal strata holds exactly one point, placed uniformly within it.
pub fn latin_hypercube(n: usize, span: f64, seed: u64) -> Vec<[f64; KEYS]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points = vec![[1.0; KEYS]; n];
    for key in 0..KEYS {
        let mut strata: Vec<usize> = (0..n).collect();
        strata.shuffle(&mut rng);
        for (point, stratum) in points.iter_mut().zip(strata) {
            let u = (stratum as f64 + rng.random::<f64>()) / n as f64;
            point[key] = 1.0 - span + 2.0 * span * u;
        }
    }
    points
}

/// The models: nominal, one at a time (each key down, then up), then the hypercube.
pub fn models(options: &Options, seed: u64) -> Vec<Model> {
    let mut out = vec![Model {
        design: Design::Nominal,
        factors: [1.0; KEYS],
    }];
    for key in 0..KEYS {
        for factor in [1.0 - options.span, 1.0 + options.span] {
            let mut factors = [1.0; KEYS];
            factors[key] = factor;
            out.push(Model {
                design: Design::OneAtATime { key, factor },
                factors,
            });
        }
    }
    let lhs = latin_hypercube(options.lhs_samples, options.span, stream_seed(seed, &[40]));
    out.extend(lhs.into_iter().enumerate().map(|(index, factors)| Model {
        design: Design::Latin { index },
        factors,
    }));
    out
}

/// The paper's claims, as the README states them for the trajectory test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Claim {
    /// passive+sg has a lower Err than passive: the paired difference's interval lies
    /// below zero.
    SpeedGuidanceLowersErr,
    /// With passive+sg, Err falls over the trials: the learning slope's interval lies
    /// below zero.
    ErrFallsWithSpeedGuidance,
    /// passive (no speed guidance) against freehand: the paired change's interval lies
    /// within ±[`LITTLE`] of freehand's mean Err.
    PassiveAloneChangesLittle,
}

impl Claim {
    /// Every claim, in the order reported.
    pub const ALL: [Claim; 3] = [
        Claim::SpeedGuidanceLowersErr,
        Claim::ErrFallsWithSpeedGuidance,
        Claim::PassiveAloneChangesLittle,
    ];

    /// The claim in words.
    pub fn text(self) -> &'static str {
        match self {
            Claim::SpeedGuidanceLowersErr => "speed guidance lowers Err (passive+sg vs passive)",
            Claim::ErrFallsWithSpeedGuidance => "Err falls over trials with speed guidance",
            Claim::PassiveAloneChangesLittle => {
                "the passive fixture without speed guidance changes little (vs freehand, within ±10%)"
            }
        }
    }

    /// A short column name for `sensitivity.csv`.
    pub fn column(self) -> &'static str {
        match self {
            Claim::SpeedGuidanceLowersErr => "sg_lowers_err",
            Claim::ErrFallsWithSpeedGuidance => "err_falls_with_sg",
            Claim::PassiveAloneChangesLittle => "passive_changes_little",
        }
    }
}

/// One claim under one model: its effect (relative, see [`evaluate`]) and whether it held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClaimResult {
    /// The effect with its 95% interval, as a fraction of the reference condition's mean
    /// Err (per trial, for the slope).
    pub effect: Interval,
    /// Whether the claim held.
    pub holds: bool,
}

/// Per-subject mean Err of `condition`, subjects 1..=n.
fn subject_means(outcome: &ExperimentOutcome, condition: &str, n: usize) -> Vec<f64> {
    (1..=n)
        .map(|s| {
            let errs: Vec<f64> = outcome
                .rows
                .iter()
                .filter(|r| r.subject == s && r.condition == condition)
                .map(|r| r.metrics.err)
                .collect();
            mean(&errs)
        })
        .collect()
}

/// Paired `(a − b) / mean(b)` per subject, with its bootstrap interval.
fn relative_difference(a: &[f64], b: &[f64], seed: u64) -> Interval {
    let scale = mean(b);
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| (x - y) / scale).collect();
    bootstrap_mean(&d, seed)
}

/// The claims evaluated on one outcome (which must hold freehand, passive and passive+sg);
/// `seed` drives the bootstrap.
pub fn evaluate(outcome: &ExperimentOutcome, seed: u64) -> [ClaimResult; 3] {
    let n = outcome.rows.iter().map(|r| r.subject).max().unwrap_or(0);
    let freehand = subject_means(outcome, "freehand", n);
    let passive = subject_means(outcome, "passive", n);
    let guided = subject_means(outcome, "passive+sg", n);
    let lowers = relative_difference(&guided, &passive, stream_seed(seed, &[41]));
    let guided_mean = mean(&guided);
    let slopes: Vec<f64> = (1..=n)
        .map(|s| {
            let rows: Vec<_> = outcome
                .rows
                .iter()
                .filter(|r| r.subject == s && r.condition == "passive+sg")
                .collect();
            let x: Vec<f64> = rows.iter().map(|r| r.trial as f64).collect();
            let y: Vec<f64> = rows.iter().map(|r| r.metrics.err / guided_mean).collect();
            slope(&x, &y)
        })
        .collect();
    let falls = bootstrap_mean(&slopes, stream_seed(seed, &[42]));
    let little = relative_difference(&passive, &freehand, stream_seed(seed, &[43]));
    [
        ClaimResult {
            effect: lowers,
            holds: lowers.below_zero(),
        },
        ClaimResult {
            effect: falls,
            holds: falls.below_zero(),
        },
        ClaimResult {
            effect: little,
            holds: little.lo >= -LITTLE && little.hi <= LITTLE,
        },
    ]
}

/// One model's run.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelResult {
    /// The model.
    pub model: Model,
    /// What familiarisation ran on.
    pub familiarisation: Familiarisation,
    /// Each claim of [`Claim::ALL`].
    pub claims: [ClaimResult; 3],
}

/// Every model's run, neutral familiarisation first.
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityOutcome {
    /// The options the models were chosen with.
    pub options: Options,
    /// One per model and familiarisation form.
    pub results: Vec<ModelResult>,
}

/// The conditions a model runs.
fn claim_conditions() -> Vec<Condition> {
    ["freehand", "passive", "passive+sg"]
        .iter()
        .map(|n| Condition::parse(n).expect("a built-in condition"))
        .collect()
}

/// The spec of one model's run: `spec` with the population scaled, the claims' conditions,
/// no retention block, no traces, and the guide `guide` (test 3's, so that it is not
/// synthesised again).
fn model_spec(
    spec: &ExperimentSpec,
    model: &Model,
    familiarisation: Familiarisation,
    guide: Option<PathBuf>,
) -> ExperimentSpec {
    let mut s = spec.clone();
    s.config.operator = spec.config.operator.scaled(&model.factors);
    s.config.protocol.familiarisation = familiarisation;
    s.config.protocol.retention_trials = 0;
    s.conditions = Some(claim_conditions());
    s.traced_subjects = 0;
    s.all_traces = false;
    s.guide = guide.or_else(|| spec.guide.clone());
    s
}

/// Trials the whole analysis runs.
pub fn total_trials(spec: &ExperimentSpec, options: &Options) -> usize {
    models(options, spec.seed).len() * Familiarisation::ALL.len() * 3 * spec.subjects * spec.trials
}

/// Runs every model under both familiarisation forms on `threads` threads, calling
/// `progress(done, total)` after each trial. `guide` is test 3's guide (from the nominal
/// study), `None` for the other tests.
pub fn run(
    spec: &ExperimentSpec,
    options: &Options,
    guide: Option<&FsPath>,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SensitivityOutcome, ExperimentError> {
    options.validate()?;
    let models = models(options, spec.seed);
    let total = total_trials(spec, options);
    let per_run = 3 * spec.subjects * spec.trials;
    let mut results = Vec::with_capacity(models.len() * 2);
    for familiarisation in Familiarisation::ALL {
        for model in &models {
            let s = model_spec(spec, model, familiarisation, guide.map(FsPath::to_path_buf));
            let offset = results.len() * per_run;
            let outcome = crate::run_experiment(&s, threads, &|d, _| progress(offset + d, total))
                .map_err(|e| ExperimentError::Option {
                name: "--sensitivity",
                value: model.design.label(),
                range: format!("an operator model that runs ({e})"),
            })?;
            results.push(ModelResult {
                model: *model,
                familiarisation,
                claims: evaluate(&outcome, spec.seed),
            });
        }
    }
    Ok(SensitivityOutcome {
        options: *options,
        results,
    })
}
