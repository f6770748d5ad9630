//! `vguide serve`: the trainer page. Parses its arguments and calls `vguide_serve::run`.

use std::net::IpAddr;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args as ClapArgs;
use vguide_serve::ServeOptions;

use crate::run::{DeviceArgs, OnOff};

/// Options of `vguide serve`.
#[derive(ClapArgs)]
pub struct Args {
    /// The device (with `sim`, the mouse is the hand).
    #[command(flatten)]
    pub device: DeviceArgs,
    /// A scenario file (path, speed profile, fixture, [registration], [safety]).
    #[arg(long, value_name = "FILE.toml", conflicts_with = "guide")]
    pub config: Option<PathBuf>,
    /// Train on a guide from `vguide demo import`.
    #[arg(long, value_name = "GUIDE.json")]
    pub guide: Option<PathBuf>,
    /// Port (0: any free port).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to bind. Anything but loopback needs --token.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// A secret every tab must present (8-128 letters, digits, '-', '_'); printed in the
    /// page's address.
    #[arg(long)]
    pub token: Option<String>,
    /// Where session logs, studies, recordings and guides go.
    #[arg(long, value_name = "DIR", default_value = "out/serve")]
    pub out: PathBuf,
    /// Servo rate, Hz (100 to 10000).
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Try SCHED_FIFO and CPU pinning for the servo thread.
    #[arg(long, value_enum, default_value = "on")]
    pub realtime: OnOff,
}

pub fn run(args: &Args) -> Result<()> {
    let options = ServeOptions {
        backend: args.device.device.backend(),
        lib: args.device.lib.clone(),
        config: args.config.clone(),
        guide: args.guide.clone(),
        bind: args.bind,
        port: args.port,
        token: args.token.clone(),
        out_dir: args.out.clone(),
        rate_hz: args.rate,
        realtime: args.realtime == OnOff::On,
        signals: true,
        crtk_namespace: args.device.namespace.clone(),
        crtk_domain: args.device.domain,
        ros_state: args.device.ros_state.clone(),
    };
    let config = options.validate()?;
    let lines = vguide_serve::run(config, |server| {
        println!("vguide trainer: open {} in a browser", server.url());
        println!(
            "  press Start trial, then drag along the path from its start (dot) to its end (square);"
        );
        println!(
            "  logs go to {}; Ctrl-C ends the session (zero force, device disabled)",
            args.out.display()
        );
    })?;
    for line in lines {
        println!("{line}");
    }
    Ok(())
}
