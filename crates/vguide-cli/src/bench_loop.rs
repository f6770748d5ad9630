//! `vguide bench-loop`: the servo loop's timing against a bare `clock_nanosleep` loop,
//! measured in the same run on the same machine.

use anyhow::Result;

/// Options of `vguide bench-loop`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Seconds for each of the two loops.
    #[arg(long, default_value_t = 5.0)]
    pub seconds: f64,
    /// Rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
}

/// Runs both loops and prints the p99 period error of each and their ratio.
pub fn run(args: &Args) -> Result<()> {
    eprintln!(
        "bare clock_nanosleep loop, then the servo loop (simulated device, passive fixture, MCAP log), {} s each at {} Hz …",
        args.seconds, args.rate
    );
    let comparison = vguide_session::bench::compare_loops(args.rate, args.seconds)?;
    for line in comparison.lines() {
        println!("{line}");
    }
    Ok(())
}
