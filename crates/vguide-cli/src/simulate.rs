//! `vguide simulate`.

use std::path::PathBuf;

use anyhow::Result;

use crate::progress::Progress;

/// Options of `vguide simulate`.
#[derive(clap::Args)]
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
}

/// Runs the scenario and writes the CSV (and the plot).
pub fn run(args: &Args) -> Result<()> {
    let progress = Progress::new("simulating", args.quiet);
    let sim =
        vguide_report::run::simulate(&args.config, &args.out, args.plot.as_deref(), &|d, t| {
            if t >= 200_000 {
                progress.update(d, t)
            }
        })?;
    progress.finish();
    for w in &sim.warnings {
        eprintln!("warning: {w}");
    }
    if let Some((t, fault)) = &sim.fault {
        eprintln!("warning: fault latched at t = {t:.4} s: {fault}; force was zero from then on");
    }
    if !args.quiet {
        eprintln!("wrote {} ticks to {}", sim.ticks, args.out.display());
    }
    Ok(())
}
