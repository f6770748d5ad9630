//! `vguide run`: a guided session in real time on a device, logged to MCAP.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Context, Result, bail};
use clap::{Args as ClapArgs, ValueEnum};
use serde::Deserialize;
use serde_json::json;
use vguide_device::clock::MonotonicClock;
use vguide_device::device::HapticDevice;
use vguide_device::servo::{LiveStatus, LoopConfig, LoopReport, ServoLoop};
use vguide_device::supervisor::{SafetyConfig, Supervisor};
use vguide_sim::ScenarioConfig;
use vguide_sim::realtime::SimulatedDevice;
use vguide_sim::scenario::{FixtureKind, InputKind, PathKind, SpeedKind};
use vguide_vendor::forcedimension::{DhdApi, DhdDevice};
use vguide_vendor::openhaptics::{self, HdApi, HdDevice};

/// Device backends.
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq, Debug)]
pub enum DeviceArg {
    /// The built-in simulated device (a point mass pushed by a scripted hand).
    Sim,
    /// OpenHaptics HD API (libHD.so): PHANToM Omni, 3D Systems Touch.
    Openhaptics,
    /// Force Dimension DHD (libdhd.so): omega, sigma, delta, Novint Falcon.
    Forcedimension,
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
pub struct Args {
    /// Device backend.
    #[arg(long, value_enum, default_value = "sim")]
    pub device: DeviceArg,
    /// The vendor library for --device openhaptics / forcedimension (else
    /// VGUIDE_OPENHAPTICS_LIB / VGUIDE_FORCEDIMENSION_LIB, then the loader path).
    #[arg(long, value_name = "FILE.so")]
    pub lib: Option<PathBuf>,
    /// Follow a guide from `vguide demo import` (path, speed profile, pauses).
    #[arg(long, value_name = "GUIDE.json", conflicts_with = "config")]
    pub guide: Option<PathBuf>,
    /// A scenario file (as for `simulate`; its [safety] table sets the supervisor).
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
}

/// `[safety]` keys, all optional.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SafetyTable {
    max_force: Option<f64>,
    max_force_rate: Option<f64>,
    engage_threshold: Option<f64>,
    engage_ticks: Option<u32>,
    engage_ramp: Option<f64>,
    watchdog_ms: Option<f64>,
    max_velocity: Option<f64>,
    max_stretch: Option<f64>,
    timing_factor: Option<f64>,
    continuous_window: Option<f64>,
    workspace_margin: Option<f64>,
}

fn safety_config(table: &toml::Table, origin: &str) -> Result<SafetyConfig> {
    let t: SafetyTable = table
        .clone()
        .try_into()
        .with_context(|| format!("{origin}: in [safety]"))?;
    let d = SafetyConfig::default();
    Ok(SafetyConfig {
        max_force_n: t.max_force.unwrap_or(d.max_force_n),
        max_force_rate_n_per_s: t.max_force_rate.unwrap_or(d.max_force_rate_n_per_s),
        engage_threshold_n: t.engage_threshold.unwrap_or(d.engage_threshold_n),
        engage_ticks: t.engage_ticks.unwrap_or(d.engage_ticks),
        engage_ramp_s: t.engage_ramp.unwrap_or(d.engage_ramp_s),
        watchdog_ms: t.watchdog_ms.unwrap_or(d.watchdog_ms),
        max_velocity_m_per_s: t.max_velocity.unwrap_or(d.max_velocity_m_per_s),
        max_stretch_m: t.max_stretch.unwrap_or(d.max_stretch_m),
        timing_factor: t.timing_factor.unwrap_or(d.timing_factor),
        continuous_window_s: t.continuous_window.unwrap_or(d.continuous_window_s),
        workspace_margin_m: t.workspace_margin.unwrap_or(d.workspace_margin_m),
        ..d
    })
}

/// The default session: a 5 cm circle at 5 cm/s, passive guidance, a 0.2 N tangential hand.
fn default_scenario() -> ScenarioConfig {
    let mut c = ScenarioConfig::default();
    c.path.kind = PathKind::Circle;
    c.path.radius = 0.05;
    c.speed.kind = SpeedKind::Constant;
    c.speed.value = 0.05;
    c.fixture.kind = FixtureKind::Passive;
    c.fixture.k_sv = 20.0;
    c.fixture.speed_filter_hz = 20.0;
    c.input.kind = InputKind::Tangent;
    c.input.magnitude = 0.2;
    c.initial.position = [0.05, 0.0, 0.0];
    c.sim.duration = 5.0;
    c
}

fn scenario_config(args: &Args) -> Result<(ScenarioConfig, String)> {
    let (mut c, origin) = if let Some(path) = &args.config {
        (ScenarioConfig::from_file(path)?, path.display().to_string())
    } else if let Some(guide) = &args.guide {
        let g = vguide_demo::Guide::load(guide)?;
        let mut c = default_scenario();
        c.path.kind = PathKind::Guide;
        c.path.file =
            Some(std::fs::canonicalize(guide).with_context(|| format!("{}", guide.display()))?);
        c.initial.position = g.points[0];
        (c, guide.display().to_string())
    } else {
        (default_scenario(), "the default session".to_string())
    };
    if let Some(f) = args.fixture {
        c.fixture.kind = match f {
            FixtureArg::None => FixtureKind::None,
            FixtureArg::Free => FixtureKind::Free,
            FixtureArg::Impedance => FixtureKind::Impedance,
            FixtureArg::Active => FixtureKind::Active,
            FixtureArg::Passive => FixtureKind::Passive,
        };
    }
    if let Some(sg) = args.speed_guidance {
        c.fixture.speed_guidance = sg == OnOff::On;
    }
    Ok((c, origin))
}

/// Runs the session.
pub fn run(args: &Args) -> Result<()> {
    if !(args.rate.is_finite() && (100.0..=10_000.0).contains(&args.rate)) {
        bail!("--rate {}: must be between 100 and 10000 Hz", args.rate);
    }
    let (config, origin) = scenario_config(args)?;
    let duration = args.duration.unwrap_or(config.sim.duration);
    if !(duration.is_finite() && duration > 0.0) {
        bail!("--duration {duration}: must be a positive number of seconds");
    }
    let scenario = config.build().with_context(|| format!("in {origin}"))?;
    let safety = safety_config(&config.safety, &origin)?;
    let ticks = (duration * args.rate).round() as u64;
    if let Some(dir) = args.log.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }

    if args.lib.is_some() && args.device == DeviceArg::Sim {
        bail!("--lib is for --device openhaptics or forcedimension");
    }
    let clock = MonotonicClock {
        spin: Duration::from_micros(50),
    };
    match args.device {
        DeviceArg::Sim => {
            let (device, controller, supervisor, clock) =
                sim_parts(scenario, config.device.max_force, safety, args.rate)
                    .with_context(|| format!("in {origin}"))?;
            session(
                args,
                device,
                controller,
                supervisor,
                clock,
                ticks,
                &origin,
                &safety,
                guarded::<_>,
            )
        }
        DeviceArg::Openhaptics => {
            let api = HdApi::load(args.lib.as_deref())?;
            eprintln!(
                "openhaptics: {} (found by {})",
                api.path.display(),
                api.found_by
            );
            let device = HdDevice::open(api, None)?;
            let supervisor = vendor_supervisor(&device, safety, args.rate)?;
            let rate = args.rate;
            session(
                args,
                device,
                scenario.controller,
                supervisor,
                clock,
                ticks,
                &origin,
                &safety,
                move |s| {
                    openhaptics::run_scheduled(s, rate)
                        .map(|(report, _)| report)
                        .map_err(|e| e.to_string())
                },
            )
        }
        DeviceArg::Forcedimension => {
            let api = DhdApi::load(args.lib.as_deref())?;
            eprintln!(
                "forcedimension: {} (found by {})",
                api.path.display(),
                api.found_by
            );
            // The firmware watchdog cuts force if vguide stops commanding it for 4 periods.
            let device = DhdDevice::open(api, 0, Some(4.0 / args.rate))?;
            let info = device.info();
            eprintln!(
                "forcedimension: {} (type {}); ratings: {}; firmware watchdog: {}",
                info.name,
                info.system_type,
                info.ratings_source,
                info.watchdog_s
                    .map_or("not available in this SDK".to_string(), |w| format!(
                        "{:.2} ms",
                        w * 1e3
                    ))
            );
            let supervisor = vendor_supervisor(&device, safety, args.rate)?;
            session(
                args,
                device,
                scenario.controller,
                supervisor,
                clock,
                ticks,
                &origin,
                &safety,
                |mut s: ServoLoop<DhdDevice, MonotonicClock>| {
                    let report = s.run_guarded();
                    if let Some(text) = s.device.first_error() {
                        eprintln!("forcedimension: first error: {text}");
                    }
                    let (timeguards, saturations) = s.device.warnings();
                    if timeguards + saturations > 0 {
                        eprintln!(
                            "forcedimension: {timeguards} reads returned DHD_TIMEGUARD, {saturations} forces DHD_MOTOR_SATURATED (both successes)"
                        );
                    }
                    Ok(report)
                },
            )
        }
    }
}

/// Runs the loop on vguide's own real-time thread (sim and DHD), panics contained.
fn guarded<D: HapticDevice>(
    mut servo: ServoLoop<D, MonotonicClock>,
) -> std::result::Result<LoopReport, String> {
    Ok(servo.run_guarded())
}

/// The supervisor for a vendor device: the configured limits, capped by the force,
/// continuous force and workspace the device reports.
fn vendor_supervisor<D: HapticDevice>(
    device: &D,
    safety: SafetyConfig,
    rate: f64,
) -> Result<Supervisor> {
    let caps = device.capabilities();
    Ok(Supervisor::new(safety, rate, caps.nominal_max_force_n)?
        .with_device_limits(caps.continuous_max_force_n, caps.workspace))
}

type SimParts = (
    SimulatedDevice<MonotonicClock>,
    vguide_core::controller::Controller,
    Supervisor,
    MonotonicClock,
);

/// The simulated device on the monotonic clock, its controller and its supervisor.
fn sim_parts(
    scenario: vguide_sim::Scenario,
    max_force: f64,
    safety: SafetyConfig,
    rate: f64,
) -> Result<SimParts> {
    let clock = MonotonicClock {
        spin: Duration::from_micros(50),
    };
    let path = scenario.controller.field().path().clone();
    let device = SimulatedDevice::new(scenario.device, scenario.input, path, clock, max_force);
    let caps = device.capabilities();
    let supervisor = Supervisor::new(safety, rate, caps.nominal_max_force_n)?
        .with_device_limits(caps.continuous_max_force_n, caps.workspace);
    Ok((device, scenario.controller, supervisor, clock))
}

/// The default session without output or signals, for `bench-loop`: returns the report.
pub fn run_for_bench(rate: f64, seconds: f64, log: &Path) -> Result<LoopReport> {
    let config = default_scenario();
    let (device, controller, supervisor, clock) = sim_parts(
        config.build()?,
        config.device.max_force,
        SafetyConfig::default(),
        rate,
    )?;
    let (producer, consumer) = rtrb::RingBuffer::new(1 << 16);
    let writer = vguide_log::spawn_writer(log, consumer, json!({"bench": true}))?;
    let loop_config = LoopConfig {
        rate_hz: rate,
        ticks: Some((seconds * rate).round() as u64),
        ..LoopConfig::default()
    };
    let report = std::thread::spawn(move || {
        for w in vguide_device::rt::make_current_thread_realtime(80, None) {
            eprintln!("{w}");
        }
        ServoLoop::new(device, controller, supervisor, clock, loop_config)
            .with_log(producer)
            .run()
    })
    .join()
    .map_err(|_| anyhow::anyhow!("the servo thread panicked"))?;
    writer.finish()?;
    Ok(report)
}

#[allow(clippy::too_many_arguments)]
fn session<D, R>(
    args: &Args,
    device: D,
    controller: vguide_core::controller::Controller,
    supervisor: Supervisor,
    clock: MonotonicClock,
    ticks: u64,
    origin: &str,
    safety: &SafetyConfig,
    runner: R,
) -> Result<()>
where
    D: HapticDevice + Send + 'static,
    R: FnOnce(ServoLoop<D, MonotonicClock>) -> std::result::Result<LoopReport, String>
        + Send
        + 'static,
{
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, stop.clone()).context("installing signal handlers")?;
    }
    let panicked = Arc::new(AtomicBool::new(false));
    {
        let (stop, panicked) = (stop.clone(), panicked.clone());
        let default_hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            panicked.store(true, Ordering::SeqCst);
            stop.store(true, Ordering::SeqCst);
            default_hook(info);
        }));
    }
    let (producer, consumer) = rtrb::RingBuffer::new(1 << 16);
    let log_config = json!({
        "source": origin,
        "device": format!("{:?}", args.device),
        "rate_hz": args.rate,
        "ticks": ticks,
        "fixture": format!("{:?}", controller.fixture()),
        "coupling": format!("{:?}", controller.coupling()),
        "force_limit_n": supervisor.force_limit(),
        "safety": format!("{safety:?}"),
        "capabilities": format!("{:?}", device.capabilities()),
    });
    let writer = vguide_log::spawn_writer(&args.log, consumer, log_config)?;
    let status = Arc::new(LiveStatus::default());
    let loop_config = LoopConfig {
        rate_hz: args.rate,
        ticks: Some(ticks),
        ..LoopConfig::default()
    };
    let realtime = args.realtime == OnOff::On;
    let (loop_stop, loop_status) = (stop.clone(), status.clone());
    let servo = std::thread::Builder::new()
        .name("vguide-servo".into())
        .spawn(move || {
            let warnings = if realtime {
                let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
                vguide_device::rt::make_current_thread_realtime(80, Some(cpus - 1))
            } else {
                Vec::new()
            };
            let servo = ServoLoop::new(device, controller, supervisor, clock, loop_config)
                .with_log(producer)
                .with_stop(loop_stop)
                .with_status(loop_status);
            (runner(servo), warnings)
        })?;

    let live = !args.quiet && std::io::stderr().is_terminal();
    while !servo.is_finished() {
        std::thread::sleep(Duration::from_millis(200));
        if live {
            let n = status.ticks.load(Ordering::Relaxed);
            eprint!(
                "\r  t = {:6.2} s   period {:7.1} us   s = {:7.4} m   |f| = {:5.3} N   {}   ",
                n as f64 / args.rate,
                status.last_period_ns.load(Ordering::Relaxed) as f64 / 1e3,
                status.s_um.load(Ordering::Relaxed) as f64 / 1e6,
                status.force_un.load(Ordering::Relaxed) as f64 / 1e6,
                if status.faulted.load(Ordering::Relaxed) {
                    "FAULT"
                } else {
                    "ok"
                }
            );
            let _ = std::io::stderr().flush();
        }
    }
    if live {
        eprintln!();
    }
    let joined = servo.join();
    let messages = writer.finish();
    let (report, warnings) = match joined {
        Ok(r) => r,
        Err(_) => bail!(
            "the servo thread panicked: force output stopped with it; the log {} was closed",
            args.log.display()
        ),
    };
    for w in &warnings {
        eprintln!("{w}");
    }
    let report = report.map_err(|e| anyhow::anyhow!("{e}"))?;
    let messages = messages?;
    print_report(&report, args.rate, &args.log, messages);
    if panicked.load(Ordering::SeqCst) {
        bail!("a thread panicked; force was zeroed and the device disabled");
    }
    if let Some(fault) = report.fault {
        bail!("fault: {fault} (force was zeroed and latched; the device was disabled)");
    }
    Ok(())
}

fn print_report(r: &LoopReport, rate: f64, log: &Path, messages: u64) {
    println!(
        "session: {} ticks in {:.3} s, achieved {:.2} Hz (nominal {rate} Hz), stopped: {}",
        r.ticks, r.elapsed_s, r.achieved_rate_hz, r.stop_reason
    );
    println!(
        "period  us: p50 {:8.1}  p99 {:8.1}  p99.9 {:8.1}  max {:8.1}",
        r.period.p50_us, r.period.p99_us, r.period.p999_us, r.period.max_us
    );
    println!(
        "compute us: p50 {:8.1}  p99 {:8.1}  p99.9 {:8.1}  max {:8.1}",
        r.compute.p50_us, r.compute.p99_us, r.compute.p999_us, r.compute.max_us
    );
    println!(
        "overruns {}  late wake-ups {}  skipped deadlines {}  dropped log events {}  recoverable device errors {}",
        r.overruns, r.late_wakeups, r.skipped_deadlines, r.dropped_log_events, r.recoverable_errors
    );
    println!(
        "fault: {}",
        r.fault.map_or("none".to_string(), |f| f.to_string())
    );
    println!("log: {} ({messages} messages)", log.display());
}
