//! `vguide simulate`.

use std::path::PathBuf;

use anyhow::Result;

use crate::progress::Progress;

/// Options of `vguide simulate`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Scenario file (TOML); see docs/config.md for every key and its default.
    #[arg(long, value_name = "FILE.toml")]
    pub config: PathBuf,
    /// Where to write one row per servo tick.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Also draw master speed, v_d and force against time (PNG, or SVG by extension).
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
    /// No progress display.
    #[arg(long, short)]
    pub quiet: bool,
    /// Write a CSV larger than 2 GB.
    #[arg(long)]
    pub force: bool,
    /// Run a loop the stability check finds unstable (for studying instability on purpose).
    #[arg(long)]
    pub unchecked: bool,
}

/// Runs the scenario and writes the CSV (and the plot).
pub fn run(args: &Args) -> Result<()> {
    let progress = Progress::new("simulating", args.quiet);
    let show = |d: usize, t: usize| {
        if t >= 200_000 {
            progress.update(d, t)
        }
    };
    let plot = args.plot.as_deref();
    let sim = vguide_report::run::simulate(
        &args.config,
        &args.out,
        plot,
        (args.force, args.unchecked),
        &show,
    )?;
    progress.finish();
    for w in &sim.warnings {
        eprintln!("warning: {w}");
    }
    if !args.quiet {
        eprintln!("wrote {} ticks to {}", sim.ticks, args.out.display());
    }
    if let Some((t, fault)) = &sim.fault {
        anyhow::bail!(
            "fault latched at t = {t:.4} s: {fault}; force was zero from then on (the CSV holds every tick)"
        );
    }
    Ok(())
}
