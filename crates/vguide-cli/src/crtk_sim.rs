//! `vguide crtk-sim`: the simulated device served as a CRTK device over ROS 2. Parses its
//! arguments and calls `vguide_session::crtk_sim::run`.

use std::path::PathBuf;

use anyhow::Result;
use vguide_session::ScenarioSource;
use vguide_session::crtk_sim::{self, CrtkSimOptions};

/// Options of `vguide crtk-sim`.
#[derive(clap::Args)]
pub struct Args {
    /// ROS 2 namespace to serve under [default: [crtk] namespace, else /arm].
    #[arg(long, value_name = "NS")]
    pub namespace: Option<String>,
    /// DDS domain (ROS_DOMAIN_ID) [default: [crtk] domain_id, else 0].
    #[arg(long, value_name = "ID")]
    pub domain: Option<u32>,
    /// A scenario file: its [device], [input] and [initial] tables make the simulated
    /// device and its scripted hand [default: the default session's].
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// measured_cp / measured_cv rate, Hz (1 to 1000).
    #[arg(long, default_value_t = 500.0)]
    pub rate: f64,
    /// Serve this long, s [default: until Ctrl-C].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Also take servo_cp set-points, followed by a PD law: serve as a
    /// position-controlled arm (a slave for `[slave] kind = "crtk"`).
    #[arg(long)]
    pub servo_cp: bool,
}

/// Serves until stopped, then prints what happened.
pub fn run(args: &Args) -> Result<()> {
    let options = CrtkSimOptions {
        scenario: args
            .config
            .clone()
            .map_or(ScenarioSource::Default, ScenarioSource::File),
        namespace: args.namespace.clone(),
        domain: args.domain,
        publish_hz: args.rate,
        duration_s: args.duration,
        servo_cp: args.servo_cp,
        signals: true,
    };
    let report = crtk_sim::run(&options, |config, peer| {
        eprintln!(
            "crtk-sim: the simulated device as a CRTK device at {} on DDS domain {}: measured_cp/measured_cv at {} Hz, servo_cf applied and held{}, operating_state DISABLED until a state_command enable; Ctrl-C stops",
            config.namespace(),
            config.domain_id(),
            peer.publish_hz,
            if peer.position_commands {
                format!(
                    ", servo_cp followed by a PD law ({} N/m, {} N·s/m)",
                    peer.position_stiffness, peer.position_damping
                )
            } else {
                String::new()
            }
        );
    })?;
    let f = report.held_force_n;
    println!(
        "crtk-sim: {} ticks, {} samples published, {} servo_cf applied ({} refused as non-finite), {} servo_cp followed ({} refused), {} enables, largest force {:.3} N, command held at the end [{:.4}, {:.4}, {:.4}] N; ticks started up to {:.1} ms late",
        report.ticks,
        report.published,
        report.commands,
        report.refused,
        report.position_commands,
        report.position_refused,
        report.enables,
        report.max_force_n,
        f.x,
        f.y,
        f.z,
        report.max_lateness_us / 1e3
    );
    if let Some(p) = report.held_target {
        println!(
            "crtk-sim: servo_cp set-point held at the end [{:.5}, {:.5}, {:.5}] m",
            p.x, p.y, p.z
        );
    }
    Ok(())
}
