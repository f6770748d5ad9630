//! `vguide run`: a guided session in real time on a device, logged to MCAP. Parses its
//! arguments and calls `vguide_session::run`.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Args as ClapArgs, ValueEnum};
use vguide_device::record::TickRecord;
use vguide_session::{BackendKind, ScenarioSource, SessionOptions};
use vguide_sim::scenario::FixtureKind;

/// Device backends.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
pub enum DeviceArg {
    /// The built-in simulated device (a point mass pushed by a scripted hand).
    Sim,
    /// OpenHaptics HD API (libHD.so): PHANToM Omni, 3D Systems Touch.
    Openhaptics,
    /// Force Dimension DHD (libdhd.so): omega, sigma, delta, Novint Falcon.
    Forcedimension,
    /// A CRTK device over ROS 2 (DDS, no ROS install): dVRK MTM, sawSensablePhantom Omni.
    Crtk,
}

impl DeviceArg {
    /// The session backend.
    pub fn backend(self) -> BackendKind {
        match self {
            Self::Sim => BackendKind::Sim,
            Self::Openhaptics => BackendKind::OpenHaptics,
            Self::Forcedimension => BackendKind::ForceDimension,
            Self::Crtk => BackendKind::Crtk,
        }
    }
}

/// The device and its vendor library, as `serve` and `demo record` take them.
#[derive(ClapArgs)]
pub struct DeviceArgs {
    /// Device backend (with `sim`, the built-in simulated device).
    #[arg(long, value_enum, default_value = "sim")]
    pub device: DeviceArg,
    /// The vendor library for --device openhaptics / forcedimension (else
    /// VGUIDE_OPENHAPTICS_LIB / VGUIDE_FORCEDIMENSION_LIB, then the loader path).
    #[arg(long, value_name = "FILE.so")]
    pub lib: Option<PathBuf>,
    /// The CRTK device's ROS 2 namespace, for --device crtk [default: [crtk] namespace,
    /// else /arm].
    #[arg(long, value_name = "NS")]
    pub namespace: Option<String>,
    /// The DDS domain (ROS_DOMAIN_ID) for --device crtk and --ros-state [default: [crtk]
    /// domain_id, else 0].
    #[arg(long, value_name = "ID")]
    pub domain: Option<u32>,
    /// Publish the session's state on ROS 2 (proxy, master, fixture_cf, s, v_d, path,
    /// operating_state) under this namespace, for rviz or Foxglove.
    #[arg(long, value_name = "NS", num_args = 0..=1, default_missing_value = "/vguide")]
    pub ros_state: Option<String>,
}

impl DeviceArgs {
    /// The session options with this device.
    pub fn apply(&self, options: SessionOptions) -> SessionOptions {
        SessionOptions {
            backend: self.device.backend(),
            lib: self.lib.clone(),
            crtk_namespace: self.namespace.clone(),
            crtk_domain: self.domain,
            ros_state: self.ros_state.clone(),
            ..options
        }
    }
}

/// Fixtures selectable on the command line.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
pub enum FixtureArg {
    /// Zero force.
    None,
    /// Plain proxy.
    Free,
    /// Impedance baseline.
    Impedance,
    /// Active fixture.
    Active,
    /// Passive fixture.
    Passive,
}

impl FixtureArg {
    fn kind(self) -> FixtureKind {
        match self {
            Self::None => FixtureKind::None,
            Self::Free => FixtureKind::Free,
            Self::Impedance => FixtureKind::Impedance,
            Self::Active => FixtureKind::Active,
            Self::Passive => FixtureKind::Passive,
        }
    }
}

/// On or off.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
pub enum OnOff {
    /// On.
    On,
    /// Off.
    Off,
}

/// Options of `vguide run`.
#[derive(ClapArgs)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The device.
    #[command(flatten)]
    pub device: DeviceArgs,
    /// Follow a guide from `vguide demo import` (path, speed profile, pauses).
    #[arg(long, value_name = "GUIDE.json", conflicts_with = "config")]
    pub guide: Option<PathBuf>,
    /// A scenario file (as for `simulate`; its [safety] table sets the supervisor, its
    /// [session] table labels the log).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Override the fixture.
    #[arg(long, value_enum)]
    pub fixture: Option<FixtureArg>,
    /// Override speed guidance.
    #[arg(long, value_enum)]
    pub speed_guidance: Option<OnOff>,
    /// Servo rate, Hz (100 to 10000).
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Session length, s [default: 5, or the scenario's sim.duration].
    #[arg(long)]
    pub duration: Option<f64>,
    /// The MCAP session log to write.
    #[arg(long, value_name = "FILE.mcap", default_value = "out/session.mcap")]
    pub log: PathBuf,
    /// Try SCHED_FIFO and CPU pinning for the servo thread.
    #[arg(long, value_enum, default_value = "on")]
    pub realtime: OnOff,
    /// No live status line.
    #[arg(long, short)]
    pub quiet: bool,
    /// Accept a session longer than an hour (its log grows by about 1.4 GB an hour).
    #[arg(long)]
    pub force: bool,
    /// Let `[safety] max_force` apply above the device's force rating (and lift the
    /// continuous rating's cap). Logged in the session's metadata. For rigs whose limits
    /// are known better than the vendor's rating; the physical bounds still hold.
    #[arg(long)]
    pub unsafe_limits: bool,
    /// Run a loop the stability check finds unstable (for studying instability on purpose;
    /// the supervisor still bounds the force).
    #[arg(long)]
    pub unchecked: bool,
}

impl Args {
    fn options(&self) -> SessionOptions {
        let scenario = match (&self.config, &self.guide) {
            (Some(file), _) => ScenarioSource::File(file.clone()),
            (None, Some(guide)) => ScenarioSource::Guide(guide.clone()),
            (None, None) => ScenarioSource::Default,
        };
        self.device.apply(SessionOptions {
            scenario,
            fixture: self.fixture.map(FixtureArg::kind),
            speed_guidance: self.speed_guidance.map(|s| s == OnOff::On),
            rate_hz: self.rate,
            duration_s: self.duration,
            until_stopped: false,
            log: self.log.clone(),
            realtime: self.realtime == OnOff::On,
            signals: true,
            force: self.force,
            stop_on_fault: true,
            unsafe_limits: self.unsafe_limits,
            unchecked: self.unchecked,
            ..SessionOptions::default()
        })
    }
}

fn status_line(r: &TickRecord) {
    eprint!(
        "\r  t = {:6.2} s   period {:7.1} us   s = {:7.4} m   |v| - v_d = {:+7.4} m/s   |f| = {:5.3} N   {}   ",
        r.t,
        r.period_us,
        r.s,
        r.speed() - r.v_d,
        r.fcm.norm(),
        if r.fault { "FAULT" } else { "ok" }
    );
    let _ = std::io::stderr().flush();
}

/// Runs the session.
pub fn run(args: &Args) -> Result<()> {
    let config = args.options().validate()?;
    for w in &config.warnings {
        eprintln!("warning: {w}");
    }
    let live = !args.quiet && std::io::stderr().is_terminal();
    let report = vguide_session::run(config, |r| {
        if live {
            status_line(r);
        }
    })?;
    if live {
        eprintln!();
    }
    for note in &report.notes {
        eprintln!("{note}");
    }
    for line in report.lines() {
        println!("{line}");
    }
    if let Some(why) = report.failure() {
        bail!("{why}");
    }
    Ok(())
}
