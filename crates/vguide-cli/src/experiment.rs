//! `vguide experiment` and `vguide sweep`: the paper's tests with simulated operators.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use vguide_experiment::config::load_with_overrides;
use vguide_experiment::sweep::{Axis, parse_axis};
use vguide_experiment::{ExperimentKind, ExperimentSpec, SpecOptions};

use crate::progress::Progress;

/// Options shared by `experiment` and `sweep`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Common {
    /// Virtual subjects.
    #[arg(long, default_value_t = 8)]
    pub subjects: usize,
    /// Recorded trials per condition.
    #[arg(long, default_value_t = 10)]
    pub trials: usize,
    /// Seed of every random stream (same seed, same results, whatever --threads is).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads; 0 uses every core.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Experiment config (TOML) laid over the defaults: [sim] [device] [coupling]
    /// [fixture] [tracking] [operator] [protocol]; see docs/experiments.md.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Set one key, e.g. `--set operator.learning_rate=0` or `--set k_sv=30` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Test 3 (trajectory): the guide to reproduce; default: a synthesised demonstration.
    #[arg(long, value_name = "FILE.json")]
    pub guide: Option<PathBuf>,
    /// Output directory (created).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// No progress display.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Options of `vguide experiment`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// speed-matching (test 1), circle (test 2) or trajectory (test 3).
    #[arg(value_name = "NAME")]
    pub name: String,
    /// The conditions, comma-separated (freehand is always run, first): freehand,
    /// passive, passive+sg, active, active+sg, free, impedance, impedance+sg, fading
    /// (passive+sg faded trial by trial as the trainee's Err allows). Default: the test's
    /// own, as in the paper.
    #[arg(long, value_name = "A,B,...")]
    pub conditions: Option<String>,
    /// Replace the results of an earlier study in --out (without it such a folder is
    /// refused, and nothing is written).
    #[arg(long)]
    pub force: bool,
    /// Also write traces.csv: every subject's every trial, sampled every 10 ticks
    /// (subject, condition, trial, t, s, v, v_d), so the figures can be redrawn elsewhere.
    #[arg(long)]
    pub traces: bool,
    /// What each block's familiarisation pass runs on: `neutral` (the condition with its
    /// speed information removed; the default) or `condition` (the condition itself).
    /// Sets [protocol] familiarisation.
    #[arg(long, value_name = "FORM", value_parser = ["neutral", "condition"])]
    pub familiarisation: Option<String>,
    /// Then re-run the study over perturbed operator models (each [operator] key at
    /// ±span one at a time, plus a Latin hypercube of all of them), under both
    /// familiarisation forms, and report in summary.md which claims hold under what
    /// fraction of models (sensitivity.csv has every model).
    #[arg(long)]
    pub sensitivity: bool,
    /// With --sensitivity: the Latin-hypercube models, in [2, 1000].
    #[arg(long, default_value_t = 20, value_name = "N")]
    pub lhs_samples: usize,
    /// With --sensitivity: the relative perturbation of every key, in (0, 0.9].
    #[arg(long, default_value_t = 0.5, value_name = "SPAN")]
    pub sensitivity_span: f64,
    #[command(flatten)]
    pub common: Common,
}

/// Options of `vguide sweep`. (`vguide sweep merge --out DIR SHARD_DIR...` joins the
/// folders of `--shard` runs; see `vguide sweep merge --help`.)
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
    /// Run only this slice of the grid: points i−1, i−1+N, ... (`i/N`, 1-based). It writes
    /// its rows of sweep.csv and shard.toml; `vguide sweep merge` joins the shards into
    /// the sweep.csv of the whole grid, byte for byte, and draws the heat map.
    #[arg(long, value_name = "i/N")]
    pub shard: Option<String>,
    /// The experiment run at every grid point.
    #[arg(long, default_value = "circle")]
    pub experiment: String,
    /// A swept key: `key=start:stop:count` or `key=v1,v2,...` (repeatable; the grid is
    /// their product). Keys: `table.key`, or bare fixture/coupling keys such as k_tau.
    #[arg(long, value_name = "KEY=A:B:N", required = true)]
    pub vary: Vec<String>,
    /// The condition the heat map and ranking show (default: the first with speed
    /// guidance, passive+sg).
    #[arg(long, value_name = "NAME")]
    pub condition: Option<String>,
    /// Run a grid of more than 10000 points.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub common: Common,
}

/// Join the folders of `vguide sweep --shard i/N` runs (every shard once) into one
/// sweep.csv, byte-identical to an unsharded run's, with its heat map and ranking.
#[derive(clap::Parser)]
#[command(name = "vguide sweep merge", bin_name = "vguide sweep merge")]
pub struct MergeArgs {
    /// The shards' --out folders.
    #[arg(value_name = "SHARD_DIR", required = true)]
    pub shards: Vec<PathBuf>,
    /// Where the merged sweep.csv and sweep.png go (created).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The condition the heat map and ranking show.
    #[arg(long, value_name = "NAME")]
    pub condition: Option<String>,
}

impl Common {
    fn table(&self) -> Result<toml::Table> {
        Ok(load_with_overrides(self.config.as_deref(), &self.set)?)
    }

    fn spec(
        &self,
        kind: ExperimentKind,
        table: toml::Table,
        conditions: Option<&str>,
        replace: bool,
    ) -> Result<ExperimentSpec> {
        let options = SpecOptions {
            kind,
            config_file: self.config.clone(),
            subjects: self.subjects,
            trials: self.trials,
            seed: self.seed,
            guide: self.guide.clone(),
            out: self.out.clone(),
            conditions: conditions
                .map(vguide_experiment::Condition::parse_list)
                .transpose()?,
            replace,
        };
        Ok(ExperimentSpec::new(&options, table)?)
    }
}

/// The command line that reproduces a run (for summary.md).
fn command_line() -> String {
    let args: Vec<String> = std::env::args().skip(1).collect();
    format!("vguide {}", args.join(" "))
}

/// Runs `vguide experiment`.
pub fn run(args: &Args) -> Result<()> {
    let common = &args.common;
    let mut table = common.table()?;
    if let Some(form) = &args.familiarisation {
        vguide_experiment::config::set_string(&mut table, "protocol", "familiarisation", form);
    }
    let sensitivity = args
        .sensitivity
        .then_some(vguide_experiment::sensitivity::Options {
            span: args.sensitivity_span,
            lhs_samples: args.lhs_samples,
        });
    if let Some(o) = &sensitivity {
        o.validate()?;
    }
    let mut spec = common.spec(
        ExperimentKind::parse(&args.name)?,
        table,
        args.conditions.as_deref(),
        args.force,
    )?;
    if args.traces {
        spec.trace_everyone();
    }
    let progress = Progress::new("trials", common.quiet);
    let started = Instant::now();
    let study = vguide_report::study::run_study(
        &spec,
        common.threads,
        sensitivity.as_ref(),
        &|d, t| progress.update(d, t),
        &command_line(),
    )?;
    progress.finish();
    println!("{}", study.table_ii);
    if let Some(table) = &study.robustness {
        println!(
            "Robustness to the operator model (summary.md says which claims are robust):\n\n{table}"
        );
    }
    if !common.quiet {
        let names: Vec<String> = study
            .written
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        eprintln!(
            "{} trials in {:.1} s; wrote {}",
            study.outcome.rows.len(),
            started.elapsed().as_secs_f64(),
            names.join(", ")
        );
    }
    Ok(())
}

/// Runs `vguide sweep merge`.
pub fn run_merge(args: &MergeArgs) -> Result<()> {
    let (shards, out) = (&args.shards, &args.out);
    let sweep = vguide_report::sweep::merge_sweep(shards, out, args.condition.as_deref())?;
    for line in &sweep.ranking {
        println!("{line}");
    }
    eprintln!(
        "merged {} shard folder(s), {} grid points; wrote {}/sweep.csv and sweep.png",
        shards.len(),
        sweep.points.len(),
        out.display()
    );
    Ok(())
}

/// Runs `vguide sweep`.
pub fn run_sweep(args: &SweepArgs) -> Result<()> {
    let common = &args.common;
    let shard = args
        .shard
        .as_deref()
        .map(vguide_experiment::shard::Shard::parse)
        .transpose()?;
    let kind = ExperimentKind::parse(&args.experiment)?;
    let axes: Vec<Axis> = args
        .vary
        .iter()
        .map(|v| parse_axis(v))
        .collect::<Result<_, _>>()?;
    vguide_experiment::sweep::focus_condition(kind, args.condition.as_deref())?;
    let table = common.table()?;
    let spec = common.spec(kind, table.clone(), None, true)?;
    let progress = Progress::new("grid points", common.quiet);
    let options = vguide_report::sweep::SweepOptions {
        condition: args.condition.as_deref(),
        force: args.force,
        threads: common.threads,
        shard,
    };
    let sweep = vguide_report::sweep::run_sweep(&spec, &table, &axes, &options, &|d, t| {
        progress.update(d, t)
    })?;
    progress.finish();
    for line in &sweep.ranking {
        println!("{line}");
    }
    if !common.quiet {
        let names: Vec<String> = sweep
            .written
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        eprintln!(
            "{} grid points; wrote {}",
            sweep.points.len(),
            names.join(", ")
        );
    }
    Ok(())
}
