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
    #[command(flatten)]
    pub common: Common,
}

/// Options of `vguide sweep`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct SweepArgs {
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
    let spec = common.spec(
        ExperimentKind::parse(&args.name)?,
        common.table()?,
        args.conditions.as_deref(),
        args.force,
    )?;
    let progress = Progress::new("trials", common.quiet);
    let started = Instant::now();
    let study = vguide_report::study::run_study(
        &spec,
        common.threads,
        &|d, t| progress.update(d, t),
        &command_line(),
    )?;
    progress.finish();
    println!("{}", study.table_ii);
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

/// Runs `vguide sweep`.
pub fn run_sweep(args: &SweepArgs) -> Result<()> {
    let common = &args.common;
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
    let sweep = vguide_report::sweep::run_sweep(
        &spec,
        &table,
        &axes,
        args.condition.as_deref(),
        args.force,
        common.threads,
        &|d, t| progress.update(d, t),
    )?;
    progress.finish();
    for line in &sweep.ranking {
        println!("{line}");
    }
    if !common.quiet {
        eprintln!(
            "{} grid points; wrote {}/sweep.csv and sweep.png",
            sweep.points.len(),
            common.out.display()
        );
    }
    Ok(())
}
