//! `vguide demo record`: a demonstration recorded on a device, without the page. Parses its
//! arguments and calls `vguide_serve::recording::record_demonstration`.

use std::path::PathBuf;

use anyhow::{Result, anyhow};
use clap::Args as ClapArgs;
use vguide_session::{ScenarioSource, SessionOptions};

use crate::run::DeviceArgs;

/// Options of `vguide demo record`.
#[derive(ClapArgs)]
pub struct Args {
    /// The device (with `sim`, the scenario's scripted hand moves it).
    #[command(flatten)]
    pub device: DeviceArgs,
    /// A scenario file (its [safety] table and, on `sim`, its hand input are used).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// How long to record, s.
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// Servo rate, Hz (100 to 10000).
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// The CSV to write (never overwritten); the session log goes beside it as .mcap.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
}

pub fn run(args: &Args) -> Result<()> {
    let options = args.device.apply(SessionOptions {
        scenario: args
            .config
            .clone()
            .map_or(ScenarioSource::Default, ScenarioSource::File),
        duration_s: Some(args.duration),
        rate_hz: args.rate,
        ..SessionOptions::default()
    });
    let report = vguide_serve::recording::record_demonstration(options, &args.out)
        .map_err(|e| anyhow!(e))?;
    for line in &report.lines {
        println!("{line}");
    }
    println!(
        "recorded {} samples to {} (log {}); next: vguide demo import {} --out guide.json",
        report.samples,
        report.csv.display(),
        report.log.display(),
        report.csv.display()
    );
    Ok(())
}
