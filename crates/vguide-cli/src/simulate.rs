//! `vguide simulate`.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;

use anyhow::{Context, Result};
use vguide_sim::{COLUMNS, Record, ScenarioConfig};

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
    let config = ScenarioConfig::from_file(&args.config)?;
    let mut scenario = config
        .build()
        .with_context(|| format!("in {}", args.config.display()))?;
    for w in &scenario.warnings {
        eprintln!("warning: {w}");
    }
    let file = std::fs::File::create(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut writer = csv::Writer::from_writer(std::io::BufWriter::new(file));
    writer.write_record(COLUMNS.iter().map(|c| c.name))?;
    let keep_for_plot = args.plot.is_some();
    let mut kept: Vec<Record> = Vec::new();
    let ticks = scenario.ticks;
    let show_progress = !args.quiet && std::io::stderr().is_terminal() && ticks >= 200_000;
    let mut write_error: Option<csv::Error> = None;
    let mut done = 0usize;
    let mut first_fault = None;
    scenario.run(|r| {
        if write_error.is_none() {
            if let Err(e) = writer.write_record(r.values().iter().map(|v| format!("{v}"))) {
                write_error = Some(e);
            }
        }
        if first_fault.is_none() && r.fault {
            first_fault = Some(r.t);
        }
        if keep_for_plot {
            kept.push(*r);
        }
        done += 1;
        if show_progress && done % (ticks / 100).max(1) == 0 {
            eprint!("\rsimulating… {:3}%", done * 100 / ticks);
            let _ = std::io::stderr().flush();
        }
    });
    if show_progress {
        eprintln!();
    }
    if let Some(e) = write_error {
        return Err(e).with_context(|| format!("writing {}", args.out.display()));
    }
    writer
        .flush()
        .with_context(|| format!("writing {}", args.out.display()))?;
    if let Some(t) = first_fault {
        let fault = scenario
            .controller
            .fault()
            .map_or("unknown".to_string(), |f| f.to_string());
        eprintln!("warning: fault latched at t = {t:.4} s: {fault}; force was zero from then on");
    }
    if let Some(path) = &args.plot {
        vguide_report::run::run_figure(path, &kept)?;
    }
    if !args.quiet {
        eprintln!("wrote {} ticks to {}", ticks, args.out.display());
    }
    Ok(())
}
