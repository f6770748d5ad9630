//! # vguide-experiment
//!
//! The paper's three tests (method §7) run in simulation with many virtual subjects:
//! [protocol] defines the tasks and conditions, [trial] runs one trial in closed loop
//! (device + [`vguide_sim::operator`] + fixture) and measures it, [stats] gives bootstrap
//! intervals and paired comparisons, [report] writes `results.csv` and `summary.md`, and
//! [sweep] runs a grid of gains, and [sensitivity] re-runs a study over perturbed
//! operator models ([robustness] says which claims survive).
//!
//! Subjects × conditions run in parallel (rayon); every random stream is seeded from the
//! experiment seed, the subject and the condition, so results do not depend on the number
//! of threads.

mod block;
pub mod config;
pub mod error;
pub mod fade;
pub mod protocol;
pub mod report;
pub mod retention;
pub mod reuse;
pub mod robustness;
pub mod sensitivity;
pub mod shard;
pub mod stats;
pub mod sweep;
pub mod trial;

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use vguide_core::speed::SpeedProfile;
use vguide_sim::Scenario;

use block::{Block, BlockOutput, Plan, run_block};

pub use config::ExperimentConfig;
pub use error::ExperimentError;
use protocol::Target;
pub use protocol::{Condition, ExperimentKind};
pub use reuse::{Familiarised, Reuse};
pub use trial::{TraceSample, TrialMetrics};

/// What to run.
#[derive(Debug, Clone)]
pub struct ExperimentSpec {
    /// Which test.
    pub kind: ExperimentKind,
    /// Gains, device and operator population.
    pub config: ExperimentConfig,
    /// Virtual subjects.
    pub subjects: usize,
    /// Recorded trials per condition.
    pub trials: usize,
    /// Seed of every random stream.
    pub seed: u64,
    /// Test 3's guide (`None`: synthesise a demonstration into `work_dir`).
    pub guide: Option<PathBuf>,
    /// Where a synthesised demonstration is written and relative files resolve.
    pub work_dir: PathBuf,
    /// Subjects whose every trial is traced for figures (from subject 1; every subject by
    /// default).
    pub traced_subjects: usize,
    /// The conditions run, freehand first (`None`: the test's own, as in the paper).
    pub conditions: Option<Vec<Condition>>,
    /// Trace every subject and write `traces.csv` (`--traces`).
    pub all_traces: bool,
}

/// What a front end gives to make an [`ExperimentSpec`].
#[derive(Debug, Clone)]
pub struct SpecOptions {
    /// Which test.
    pub kind: ExperimentKind,
    /// The config file, if any (named in errors; `<defaults and --set>` otherwise).
    pub config_file: Option<PathBuf>,
    /// Virtual subjects.
    pub subjects: usize,
    /// Trials per condition.
    pub trials: usize,
    /// Seed.
    pub seed: u64,
    /// Test 3's guide.
    pub guide: Option<PathBuf>,
    /// Output directory.
    pub out: PathBuf,
    /// The conditions (`None`: the test's own).
    pub conditions: Option<Vec<Condition>>,
    /// Replace the results of an earlier study in `out` (`--force`); otherwise a folder
    /// that already holds a `results.csv` is refused.
    pub replace: bool,
}

/// Subjects in [1, 10000] and trials in [1, 1000].
fn check_counts(subjects: usize, trials: usize) -> Result<(), ExperimentError> {
    for (name, value, max) in [("--subjects", subjects, 10_000), ("--trials", trials, 1000)] {
        if !(1..=max).contains(&value) {
            return Err(ExperimentError::Option {
                name,
                value: value.to_string(),
                range: format!("in [1, {max}]"),
            });
        }
    }
    Ok(())
}

impl ExperimentSpec {
    /// Validates the table and the options, then (and only then) creates the output
    /// directory.
    pub fn new(options: &SpecOptions, table: toml::Table) -> Result<Self, ExperimentError> {
        check_counts(options.subjects, options.trials)?;
        let origin = options
            .config_file
            .clone()
            .unwrap_or_else(|| PathBuf::from("<defaults and --set>"));
        let config = ExperimentConfig::from_table(table, &origin)?;
        // Every condition's fixture and the coupling must validate before any output.
        let conditions = options
            .conditions
            .clone()
            .unwrap_or_else(|| options.kind.conditions().to_vec());
        for condition in &conditions {
            let mut tables = vguide_sim::ScenarioConfig {
                fixture: config.fixture.clone(),
                coupling: config.coupling.clone(),
                ..vguide_sim::ScenarioConfig::default()
            };
            tables.fixture.kind = condition.fixture;
            tables.fixture.speed_guidance = condition.speed_guidance;
            tables
                .fixture_and_coupling()
                .map_err(|source| ExperimentError::Sim {
                    context: format!("{}: condition {}", origin.display(), condition.name()),
                    source,
                })?;
        }
        if let Some(g) = &options.guide {
            let bad = |range: &str| ExperimentError::Option {
                name: "--guide",
                value: g.display().to_string(),
                range: range.into(),
            };
            if options.kind != ExperimentKind::Trajectory {
                return Err(bad("given only for the trajectory experiment"));
            }
            if !g.is_file() {
                return Err(bad("an existing guide file"));
            }
        }
        if !options.replace && options.out.join("results.csv").exists() {
            return Err(ExperimentError::Option {
                name: "--out",
                value: options.out.display().to_string(),
                range: "a folder without an earlier study's results.csv (--force replaces them)"
                    .into(),
            });
        }
        std::fs::create_dir_all(&options.out).map_err(|source| ExperimentError::Io {
            path: options.out.clone(),
            source,
        })?;
        Ok(ExperimentSpec {
            kind: options.kind,
            config,
            subjects: options.subjects,
            trials: options.trials,
            seed: options.seed,
            guide: options.guide.clone(),
            work_dir: options.out.clone(),
            // Every subject is traced (kept in memory) for the figures' bands across
            // subjects; traces.csv is written only when asked (`trace_everyone`).
            traced_subjects: options.subjects,
            conditions: options.conditions.clone(),
            all_traces: false,
        })
    }
}

/// One row of `results.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialRow {
    /// 1-based subject.
    pub subject: usize,
    /// Condition name.
    pub condition: &'static str,
    /// 1-based trial.
    pub trial: usize,
    /// The target profile's label.
    pub profile: String,
    /// The measures.
    pub metrics: TrialMetrics,
}

/// A traced trial.
#[derive(Debug, Clone)]
pub struct Trace {
    /// 1-based subject.
    pub subject: usize,
    /// Condition name.
    pub condition: &'static str,
    /// 1-based trial.
    pub trial: usize,
    /// Samples.
    pub samples: Vec<TraceSample>,
}

impl ExperimentSpec {
    /// Traces every subject's every trial, for `traces.csv`.
    pub fn trace_everyone(&mut self) {
        self.all_traces = true;
        self.traced_subjects = self.subjects;
    }

    /// The conditions run, freehand first.
    pub fn conditions(&self) -> Vec<Condition> {
        self.conditions
            .clone()
            .unwrap_or_else(|| self.kind.conditions().to_vec())
    }
}

/// The guidance level of a `fading` trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FadingStep {
    /// 1-based subject.
    pub subject: usize,
    /// 1-based trial.
    pub trial: usize,
    /// The level the trial ran at (1: the full gains, 0: none).
    pub level: f64,
    /// Its Err, m²/s.
    pub err: f64,
}

/// Everything a run produced.
#[derive(Debug, Clone)]
pub struct ExperimentOutcome {
    /// The test.
    pub kind: ExperimentKind,
    /// Conditions, freehand first.
    pub conditions: Vec<Condition>,
    /// One row per training trial, sorted by subject, condition, trial.
    pub rows: Vec<TrialRow>,
    /// One row per retention trial (freehand, after each condition's training), sorted
    /// the same way; trials numbered on from the training trials.
    pub retention: Vec<TrialRow>,
    /// The `fading` condition's level per trial.
    pub fading: Vec<FadingStep>,
    /// Traces of the traced subjects.
    pub traces: Vec<Trace>,
    /// The guide test 3 used.
    pub guide: Option<PathBuf>,
}

/// A 64-bit mix of the seed and indices (SplitMix64 finaliser), so that each stream is
/// independent of the others and of scheduling.
pub fn stream_seed(seed: u64, parts: &[u64]) -> u64 {
    let mut z = seed;
    for &p in parts {
        z = z
            .wrapping_add(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(p.wrapping_mul(0xD1B5_4A32_D192_ED03));
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

/// Runs an experiment on `threads` threads (0: one per core), calling `progress(done,
/// total)` after each trial.
pub fn run_experiment(
    spec: &ExperimentSpec,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<ExperimentOutcome, ExperimentError> {
    run_experiment_reusing(spec, threads, progress, Reuse::default())
}

/// [`run_experiment`], taking what `reuse` holds from earlier runs instead of running it
/// again:
/// - the freehand blocks from `reuse.freehand` (the freehand rows of an earlier run),
///   when that run's spec differs from this one only in what the freehand condition
///   never reads (see [`config::freehand_ignores`]). Ignored (everything runs) when the
///   spec traces subjects or has a retention block, whose freehand parts are not in the
///   rows;
/// - each block's familiarised operator from `reuse.familiarised`, when every run that
///   shares it differs only in what no familiarisation reads (see
///   [`ExperimentSpec::familiarisation_ignores`]).
///
/// Both are the caller's promise; the outcome is then exactly `run_experiment`'s.
pub fn run_experiment_reusing(
    spec: &ExperimentSpec,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
    reuse: Reuse<'_>,
) -> Result<ExperimentOutcome, ExperimentError> {
    let freehand_rows = reuse
        .freehand
        .filter(|_| spec.traced_subjects == 0 && spec.config.protocol.retention_trials == 0);
    check_counts(spec.subjects, spec.trials)?;
    let guide = match (spec.kind, &spec.guide) {
        (ExperimentKind::Trajectory, Some(g)) => Some(g.clone()),
        (ExperimentKind::Trajectory, None) => Some(protocol::synthesise_demonstration(
            spec.seed,
            &spec.work_dir.join("demonstration.guide.json"),
        )?),
        _ => None,
    };
    // Relative guide names are relative to the working directory, not to `work_dir`.
    let guide = guide
        .map(|g| {
            std::fs::canonicalize(&g).map_err(|source| ExperimentError::Io { path: g, source })
        })
        .transpose()?;
    let targets: Vec<Target> = match spec.kind {
        ExperimentKind::SpeedMatching => vec![protocol::speed_matching_target()],
        ExperimentKind::Circle => protocol::circle_targets().to_vec(),
        ExperimentKind::Trajectory => vec![protocol::trajectory_target(
            guide.as_deref().expect("set above"),
        )],
    };
    let conditions = spec.conditions();
    // Build every (condition, target) template once, to report a bad config before any run.
    let mut templates = Vec::new();
    for condition in &conditions {
        let mut row = Vec::new();
        for target in &targets {
            let with = build(spec, condition, target)?;
            let neutral = build(spec, &condition.neutral(), target)?;
            row.push((with, neutral));
        }
        templates.push(row);
    }
    let freehand = targets
        .iter()
        .map(|target| build(spec, &Condition::FREEHAND, target))
        .collect::<Result<Vec<_>, _>>()?;
    let blocks: Vec<Block> = (0..spec.subjects)
        .flat_map(|subject| {
            (0..conditions.len()).map(move |condition_index| Block {
                subject,
                condition_index,
            })
        })
        .collect();
    let total = blocks.len() * (spec.trials + spec.config.protocol.retention_trials);
    let done = AtomicUsize::new(0);
    let plan = Plan {
        spec,
        conditions: &conditions,
        targets: &targets,
        templates: &templates,
        freehand: &freehand,
        familiarised: reuse.familiarised,
    };
    let run = |block: &Block| {
        let trial_done = || {
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(d, total);
        };
        match freehand_rows {
            Some(rows) if conditions[block.condition_index] == Condition::FREEHAND => {
                Ok(block::reused(rows, block, spec.trials, &trial_done))
            }
            _ => run_block(&plan, block, &trial_done),
        }
    };
    // One thread runs the blocks here, in order: a sweep runs its points so, side by side
    // on its own pool.
    let results: Vec<Result<BlockOutput, ExperimentError>> = if threads == 1 {
        blocks.iter().map(run).collect()
    } else {
        thread_pool(threads)?.install(|| blocks.par_iter().map(run).collect())
    };
    let mut outcome = ExperimentOutcome {
        kind: spec.kind,
        conditions: conditions.clone(),
        rows: Vec::with_capacity(blocks.len() * spec.trials),
        retention: Vec::new(),
        fading: Vec::new(),
        traces: Vec::new(),
        guide,
    };
    for r in results {
        let block = r?;
        outcome.rows.extend(block.rows);
        outcome.retention.extend(block.retention);
        outcome.traces.extend(block.traces);
        outcome.fading.extend(block.fading);
    }
    Ok(outcome)
}

/// A pool of `threads` workers (0: one per core), or the `--threads` error.
pub(crate) fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, ExperimentError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| ExperimentError::Option {
            name: "--threads",
            value: threads.to_string(),
            range: format!("a thread count the system allows ({e})"),
        })
}

fn build(
    spec: &ExperimentSpec,
    condition: &Condition,
    target: &Target,
) -> Result<Scenario, ExperimentError> {
    protocol::scenario_config(&spec.config, condition, target, &spec.work_dir)
        .build()
        .map_err(|source| ExperimentError::Sim {
            context: format!("{} / {}", condition.name(), target.label),
            source,
        })
}

/// Length over duration of a profile on a path of length `l` (the mean moving speed).
pub fn mean_speed(profile: &SpeedProfile, l: f64) -> f64 {
    profile.mean_moving_speed(l)
}
