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
    /// Instead of listing: hold the stylus still at a few poses and fit the force that
    /// holds it ([device] gravity_compensation), printed as the line to put in a scenario.
    /// On a real device you move the stylus to each pose and press Enter.
    #[arg(long)]
    pub calibrate_gravity: bool,
    /// With --calibrate-gravity: the device.
    #[arg(long, value_enum, default_value = "sim")]
    pub device: crate::run::DeviceArg,
    /// With --calibrate-gravity: the scenario whose [device], [coupling] and [safety] the
    /// holds use (on the simulated device, also its [device] weight and [initial] pose).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// With --calibrate-gravity: poses held, 1 to 5 (4 or more fit a model that varies
    /// with position).
    #[arg(long, default_value_t = 5)]
    pub poses: usize,
    /// With --calibrate-gravity: seconds each pose is held, 0.5 to 30.
    #[arg(long, default_value_t = 1.5)]
    pub hold: f64,
    /// With --calibrate-gravity: where the holds' session logs go.
    #[arg(long, value_name = "DIR", default_value = "out/calibration")]
    pub out: PathBuf,
}

/// `vguide devices --calibrate-gravity`: the holds, the fit, the line to configure.
fn calibrate(args: &Args) -> Result<()> {
    let scenario = match &args.config {
        Some(path) => vguide_sim::ScenarioConfig::from_file(path)?,
        None => vguide_sim::ScenarioConfig::default(),
    };
    let backend = args.device.backend();
    let lib = match backend {
        BackendKind::OpenHaptics => args.openhaptics_lib.clone(),
        BackendKind::ForceDimension => args.forcedimension_lib.clone(),
        _ => None,
    };
    let calibration = vguide_session::calibrate::GravityCalibration {
        backend,
        lib,
        scenario,
        poses: args.poses,
        hold_s: args.hold,
        log_dir: args.out.clone(),
    };
    calibration.validate()?;
    std::fs::create_dir_all(&args.out)?;
    let simulated = backend == BackendKind::Sim;
    let fit = calibration.run(&mut |k, n| {
        if simulated {
            eprintln!("pose {k} of {n}: holding the simulated stylus for {} s", args.hold);
        } else {
            eprintln!(
                "pose {k} of {n}: move the stylus to a new pose, hold it there and press Enter; let go once the hold has engaged"
            );
            let mut line = String::new();
            std::io::stdin().read_line(&mut line).map_err(|source| {
                vguide_session::SessionError::Io {
                    what: "reading Enter from the terminal".into(),
                    source,
                }
            })?;
        }
        Ok(())
    })?;
    for (k, (x, f)) in fit.samples.iter().enumerate() {
        println!(
            "pose {}: at [{:.4}, {:.4}, {:.4}] m held by [{:.4}, {:.4}, {:.4}] N",
            k + 1,
            x.x,
            x.y,
            x.z,
            f.x,
            f.y,
            f.z
        );
    }
    let c = fit.model.constant;
    let g = fit.model.gradient;
    // Print the constant form when the position dependence is below 1 mN across the poses.
    let spread = fit
        .samples
        .iter()
        .flat_map(|(a, _)| fit.samples.iter().map(move |(b, _)| (a - b).norm()))
        .fold(0.0, f64::max);
    if g.abs().max() * spread < 1e-3 {
        println!(
            "gravity_compensation = [{:.5}, {:.5}, {:.5}]   # put under [device]",
            c.x, c.y, c.z
        );
    } else {
        let row = |i: usize| format!("[{:.4}, {:.4}, {:.4}]", g[(i, 0)], g[(i, 1)], g[(i, 2)]);
        println!(
            "gravity_compensation = {{ constant = [{:.5}, {:.5}, {:.5}], gradient = [{}, {}, {}] }}   # put under [device]",
            c.x,
            c.y,
            c.z,
            row(0),
            row(1),
            row(2)
        );
    }
    Ok(())
}

/// Lists the backends. Exits 0 whether or not any library is installed.
pub fn run(args: &Args) -> Result<()> {
    if args.calibrate_gravity {
        return calibrate(args);
    }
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
