//! `vguide bench-loop`: the servo loop's timing against a bare `clock_nanosleep` loop,
//! measured in the same run on the same machine.

use std::time::Duration;

use anyhow::Result;
use vguide_core::range::{Range, check};
use vguide_device::clock::{Clock, MonotonicClock};
use vguide_device::stats::{Histogram, Percentiles};

/// Options of `vguide bench-loop`.
#[derive(clap::Args)]
pub struct Args {
    /// Seconds for each of the two loops.
    #[arg(long, default_value_t = 5.0)]
    pub seconds: f64,
    /// Rate, Hz.
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
}

fn bare_loop(rate: f64, ticks: u64, realtime: bool) -> Percentiles {
    let warnings = if realtime {
        vguide_device::rt::make_current_thread_realtime(80, None)
    } else {
        Vec::new()
    };
    for w in warnings {
        eprintln!("{w}");
    }
    let clock = MonotonicClock {
        spin: Duration::from_micros(50),
    };
    let period = Duration::from_secs_f64(1.0 / rate);
    let nominal_ns = period.as_nanos() as u64;
    let mut hist = Histogram::new();
    let mut deadline = clock.now();
    let mut last = None;
    for _ in 0..ticks {
        clock.sleep_until(deadline);
        let now = clock.now();
        if let Some(prev) = last {
            let p = (now - prev).as_nanos() as u64;
            hist.record(p.abs_diff(nominal_ns));
        }
        last = Some(now);
        deadline += period;
    }
    hist.percentiles()
}

/// Runs both loops and prints the p99 period error of each and their ratio.
pub fn run(args: &Args) -> Result<()> {
    check("--seconds", args.seconds, Range::Closed(0.01, 600.0))?;
    check("--rate", args.rate, Range::Closed(100.0, 10_000.0))?;
    let ticks = (args.seconds * args.rate).round() as u64;
    eprintln!(
        "bare clock_nanosleep loop: {} ticks at {} Hz …",
        ticks, args.rate
    );
    let rate = args.rate;
    let bare = std::thread::spawn(move || bare_loop(rate, ticks, true))
        .join()
        .map_err(|_| anyhow::anyhow!("bare loop panicked"))?;
    eprintln!("servo loop (simulated device, passive fixture, MCAP log) …");
    let log = std::env::temp_dir().join(format!("vguide-bench-loop-{}.mcap", std::process::id()));
    let config = vguide_session::SessionOptions {
        rate_hz: args.rate,
        duration_s: Some(args.seconds),
        log: log.clone(),
        signals: false,
        ..vguide_session::SessionOptions::default()
    }
    .validate()?;
    let report = vguide_session::run(config, |_| {})?.servo;
    let _ = std::fs::remove_file(&log);
    let servo = report.period_error;
    println!("period error |T_k - T| (us)   p50       p99     p99.9       max");
    println!(
        "bare clock_nanosleep     {:9.1} {:9.1} {:9.1} {:9.1}",
        bare.p50_us, bare.p99_us, bare.p999_us, bare.max_us
    );
    println!(
        "vguide servo loop        {:9.1} {:9.1} {:9.1} {:9.1}",
        servo.p50_us, servo.p99_us, servo.p999_us, servo.max_us
    );
    let ratio = if bare.p99_us > 0.0 {
        servo.p99_us / bare.p99_us
    } else {
        f64::NAN
    };
    println!(
        "p99 ratio servo / bare: {ratio:.2}  (servo achieved {:.2} Hz, compute p99 {:.1} us)",
        report.achieved_rate_hz, report.compute.p99_us
    );
    Ok(())
}
