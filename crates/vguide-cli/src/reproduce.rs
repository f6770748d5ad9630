//! `vguide reproduce`: the paper's section V from Table I.

use std::path::PathBuf;

use anyhow::Result;

/// Options of `vguide reproduce`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Writes the figures and summary.json, and prints the table.
pub fn run(args: &Args) -> Result<()> {
    let reproduction = vguide_report::reproduce::reproduce(&args.out)?;
    for line in reproduction.lines() {
        println!("{line}");
    }
    Ok(())
}
