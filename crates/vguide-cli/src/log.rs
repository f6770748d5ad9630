//! `vguide log`: read session logs back.

use std::path::PathBuf;

use anyhow::Result;
use clap::Subcommand;

/// `vguide log …`
#[derive(Subcommand)]
pub enum Command {
    /// Duration, rate, faults, and the paper's speed-matching error (eq. 23) with the mean and
    /// RMS of |v| - v_d, per trial where trials are marked.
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

fn print_summary(file: &std::path::Path, s: &vguide_log::LogSummary) {
    let cut = if s.truncated {
        "  (cut short: read up to its last complete chunk)"
    } else {
        ""
    };
    println!("log       {}{cut}", file.display());
    let label = |k: &str| s.metadata.get(k).filter(|v| !v.is_empty()).cloned();
    if let Some(device) = label("device") {
        let who: Vec<String> = ["subject", "condition", "trial"]
            .iter()
            .filter_map(|k| label(k).map(|v| format!("{k} {v}")))
            .collect();
        println!(
            "session   device {device}; {}",
            if who.is_empty() {
                "no subject labels".into()
            } else {
                who.join(", ")
            }
        );
    }
    if label("unsafe_limits").as_deref() == Some("true") {
        println!(
            "limits    UNSAFE: run with --unsafe-limits (max_force above the device's rating)"
        );
    }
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
    for t in &s.trials {
        let name = t
            .trial
            .map_or("session".to_string(), |n| format!("trial {n}"));
        println!(
            "{name:<9} Err (eq. 23) {:.6} m^2/s over {:.4} m;  |v| - v_d mean {:+.5} m/s, RMS {:.5} m/s  ({:.3} to {:.3} s)",
            t.err, t.covered_m, t.speed_err_mean, t.speed_err_rms, t.t_start, t.t_end
        );
    }
    let faults = if s.faults.is_empty() {
        "none".to_string()
    } else {
        s.faults.join("; ")
    };
    println!("faults    {faults}");
    for e in &s.events {
        println!("event     {e}");
    }
}

/// Runs a `log` subcommand.
pub fn run(command: &Command) -> Result<()> {
    match command {
        Command::Summary { file, json } => {
            let s = vguide_log::summarise(file)?;
            if *json {
                println!("{}", serde_json::to_string_pretty(&s)?);
            } else {
                print_summary(file, &s);
            }
            if let Some(why) = &s.damaged {
                anyhow::bail!(
                    "{} is damaged ({why}); the summary covers only what precedes the damage",
                    file.display()
                );
            }
        }
        Command::Export { file, csv } => {
            let (rows, integrity) = vguide_log::export_csv(file, csv)?;
            eprintln!("wrote {rows} rows to {}", csv.display());
            match integrity {
                vguide_log::Integrity::Complete => {}
                vguide_log::Integrity::CutShort => eprintln!(
                    "warning: {} was cut short (a killed run): exported up to its last complete chunk",
                    file.display()
                ),
                vguide_log::Integrity::Damaged(why) => anyhow::bail!(
                    "{} is damaged ({why}): exported only the {rows} rows before the damage",
                    file.display()
                ),
            }
        }
    }
    Ok(())
}
