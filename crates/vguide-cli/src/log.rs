//! `vguide log`: read session logs back.

use std::path::PathBuf;

use anyhow::Result;
use clap::Subcommand;

/// `vguide log …`
#[derive(Subcommand)]
pub enum Command {
    /// Duration, rate, faults and simple metrics of a session log.
    Summary {
        /// An MCAP file from `vguide run`.
        file: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Write the per-tick state as CSV, with the columns of `vguide simulate`.
    Export {
        /// An MCAP file from `vguide run`.
        file: PathBuf,
        /// The CSV to write.
        #[arg(long, value_name = "OUT.csv")]
        csv: PathBuf,
    },
}

/// Runs a `log` subcommand.
pub fn run(command: &Command) -> Result<()> {
    match command {
        Command::Summary { file, json } => {
            let s = vguide_log::summarise(file)?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&s)?);
            } else {
                println!(
                    "log       {}{}",
                    file.display(),
                    if s.truncated {
                        "  (cut short: read up to its last complete chunk)"
                    } else {
                        ""
                    }
                );
                println!("duration  {:.3} s", s.duration_s);
                println!(
                    "rate      {:.2} Hz ({} state messages)",
                    s.rate_hz, s.state_messages
                );
                println!(
                    "force     mean {:.4} N, max {:.4} N",
                    s.force_mean_n, s.force_max_n
                );
                println!(
                    "speed     mean {:.4} m/s;  furthest s {:.4} m",
                    s.speed_mean, s.s_max
                );
                println!(
                    "faults    {}",
                    if s.faults.is_empty() {
                        "none".to_string()
                    } else {
                        s.faults.join("; ")
                    }
                );
                for e in &s.events {
                    println!("event     {e}");
                }
            }
        }
        Command::Export { file, csv } => {
            let rows = vguide_log::export_csv(file, csv)?;
            eprintln!("wrote {rows} rows to {}", csv.display());
        }
    }
    Ok(())
}
