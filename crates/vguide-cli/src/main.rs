//! `vguide`: haptic guidance of velocity. Simulate fixtures on a simulated device and
//! reproduce the paper's results.

mod bench_loop;
mod crtk_sim;
mod demo;
mod demo_record;
mod devices;
mod experiment;
mod log;
mod progress;
mod reproduce;
mod run;
mod serve;
mod simulate;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Haptic guidance of velocity: virtual fixtures that guide direction and speed.
#[derive(Parser)]
#[command(name = "vguide", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a scenario (TOML) on the built-in simulated device; write one CSV row per tick.
    Simulate(simulate::Args),
    /// Regenerate the paper's section V (Figs. 2-3, zero-input response) from Table I.
    Reproduce(reproduce::Args),
    /// Run a guided session in real time on a device (default: the simulated one), logged to MCAP.
    Run(run::Args),
    /// Demonstrations: synthesise, import into a guide file, inspect.
    #[command(subcommand)]
    Demo(demo::Command),
    /// Session logs: summary, CSV export.
    #[command(subcommand)]
    Log(log::Command),
    /// Time the servo loop against a bare clock_nanosleep loop in the same run.
    BenchLoop(bench_loop::Args),
    /// Run one of the paper's tests with simulated operators: results.csv, summary.md
    /// (Table II), figures.
    Experiment(experiment::Args),
    /// List the device backends: vendor libraries found, devices that answer (--check: a
    /// short zero-force servo run).
    Devices(devices::Args),
    /// The trainer: serve a page where a person trains, runs a study and records, on the
    /// session's device (with --device sim, the mouse is the hand).
    Serve(serve::Args),
    /// Run an experiment over a grid of gains: sweep.csv and a heat map of mean Err
    /// (`--shard i/N` and `vguide sweep merge` to spread it over machines).
    Sweep(experiment::SweepArgs),
    /// Serve the simulated device as a CRTK device over ROS 2 (like sawSensablePhantom), for
    /// `vguide run --device crtk` without hardware.
    CrtkSim(crtk_sim::Args),
}

fn main() -> ExitCode {
    // `vguide sweep merge` has options of its own, so it is parsed apart from a sweep run.
    let argv: Vec<std::ffi::OsString> = std::env::args_os().collect();
    if argv.len() > 2 && argv[1] == "sweep" && argv[2] == "merge" {
        let args = <experiment::MergeArgs as clap::Parser>::parse_from(&argv[2..]);
        return finish(experiment::run_merge(&args));
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Run(args) => run::run(&args),
        Command::Demo(command) => demo::run(&command),
        Command::Log(command) => log::run(&command),
        Command::BenchLoop(args) => bench_loop::run(&args),
        Command::Experiment(args) => experiment::run(&args),
        Command::Sweep(args) => experiment::run_sweep(&args),
        Command::Devices(args) => devices::run(&args),
        Command::Serve(args) => serve::run(&args),
        Command::CrtkSim(args) => crtk_sim::run(&args),
    };
    finish(result)
}

/// The exit status of a subcommand, its error printed with its causes.
fn finish(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_chain(&e));
            ExitCode::FAILURE
        }
    }
}

/// The error and its causes, joined by ": ", skipping a cause whose text the message already
/// holds (library errors often repeat their source in their own message).
fn error_chain(error: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in error.chain() {
        let part = cause.to_string();
        if !text.contains(&part) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&part);
        }
    }
    text
}
