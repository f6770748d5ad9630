//! `vguide devices`: which vendor libraries are installed, which devices answer, and with
//! `--check` a short zero-force servo run on each. Goes through the session crate's
//! backend registry.

use std::path::PathBuf;

use anyhow::Result;
use vguide_core::range::{Range, check};
use vguide_session::BackendKind;
use vguide_session::backend::probe;

/// Options of `vguide devices`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Also run zero-force servo on each device found and report the achieved rate.
    #[arg(long)]
    pub check: bool,
    /// Length of the --check run, s.
    #[arg(long, default_value_t = 2.0)]
    pub seconds: f64,
    /// libHD.so to use (else VGUIDE_OPENHAPTICS_LIB, then the loader path).
    #[arg(long, value_name = "FILE.so")]
    pub openhaptics_lib: Option<PathBuf>,
    /// libdhd.so to use (else VGUIDE_FORCEDIMENSION_LIB, then the loader path).
    #[arg(long, value_name = "FILE.so")]
    pub forcedimension_lib: Option<PathBuf>,
    /// The DDS domain to look for CRTK devices on (ROS_DOMAIN_ID).
    #[arg(long, value_name = "ID", default_value_t = 0)]
    pub domain: u16,
}

/// Lists the backends. Exits 0 whether or not any library is installed.
pub fn run(args: &Args) -> Result<()> {
    check("--seconds", args.seconds, Range::Closed(0.1, 60.0))?;
    if args.domain > 232 {
        anyhow::bail!("--domain {}: must be 0 to 232 (ROS 2 domains)", args.domain);
    }
    let check = args.check.then_some(args.seconds);
    let mut found = 0;
    for backend in BackendKind::ALL {
        let lib = match backend {
            BackendKind::OpenHaptics => args.openhaptics_lib.as_deref(),
            BackendKind::ForceDimension => args.forcedimension_lib.as_deref(),
            _ => None,
        };
        let p = probe(backend, lib, check, args.domain);
        found += usize::from(p.library_found());
        for line in p.lines() {
            println!("{line}");
        }
    }
    if found == 0 {
        println!(
            "No vendor library was found, so only the simulated device is available. To use a real device, install its SDK (docs/devices.md): OpenHaptics for PHANToM Omni / Touch, Force Dimension's SDK for omega, sigma and the Novint Falcon."
        );
    }
    Ok(())
}
