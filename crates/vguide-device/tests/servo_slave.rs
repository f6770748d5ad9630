//! The servo loop with a slave (teleoperation through the proxy): the slave is driven from
//! the proxy every tick, and released when a fault latches and when the session ends.

use std::sync::{Arc, Mutex};

use vguide_core::prelude::*;
use vguide_device::clock::FakeClock;
use vguide_device::record::SlaveRecord;
use vguide_device::servo::LogEvent;
use vguide_device::servo::{LoopConfig, ServoLoop};
use vguide_device::slave::{SlaveFault, SlaveLink};
use vguide_device::supervisor::SafetyFault;
use vguide_device::supervisor::{SafetyConfig, Supervisor};
use vguide_sim::device::{DeviceParams, SimDevice};
use vguide_sim::input::HandInput;
use vguide_sim::realtime::SimulatedDevice;
use vguide_sim::slave::{SimSlave, SlaveTable};

/// What the loop did to the slave.
#[derive(Default, Debug)]
struct Seen {
    steps: usize,
    released_at: Option<usize>,
    moved_m: f64,
}

/// The simulated slave, with the loop's calls recorded.
struct Recorded {
    slave: SimSlave,
    seen: Arc<Mutex<Seen>>,
    start: Option<Point>,
    /// From this step on the slave reports a watchdog fault of its own.
    fault_at: Option<usize>,
}

impl SlaveLink for Recorded {
    fn reaction(&self) -> Vector {
        SlaveLink::reaction(&self.slave)
    }
    fn step(&mut self, x_p: &Point, dt: f64) -> SlaveRecord {
        let r = SlaveLink::step(&mut self.slave, x_p, dt);
        let start = *self.start.get_or_insert(r.xs);
        let mut seen = self.seen.lock().unwrap();
        seen.steps += 1;
        seen.moved_m = seen.moved_m.max((r.xs - start).norm());
        r
    }
    fn fault(&self) -> Option<SlaveFault> {
        let steps = self.seen.lock().unwrap().steps;
        match self.fault_at {
            Some(at) if steps >= at => Some(SlaveFault::Watchdog {
                age_ms: 80.0,
                limit_ms: 50.0,
            }),
            _ => SlaveLink::fault(&self.slave),
        }
    }
    fn release(&mut self) {
        self.slave.release();
        let mut seen = self.seen.lock().unwrap();
        if seen.released_at.is_none() {
            seen.released_at = Some(seen.steps);
        }
    }
}

/// What a run gave: the loop's report, what the slave saw, and the force commanded to the
/// master at each tick.
type Run = (vguide_device::servo::LoopReport, Seen, Vec<Vector>);

fn run(max_velocity: f64, ticks: u64, fault_at: Option<usize>) -> Run {
    let clock = FakeClock::new();
    let device = SimDevice::new(
        DeviceParams {
            mass: 0.06,
            damping: 0.0,
            coulomb_friction: 0.0,
        },
        Point::new(0.05, 0.0, 0.0),
        Vector::zeros(),
    )
    .unwrap();
    let path: Path = Circle::new(Point::origin(), 0.05, Vector::z())
        .unwrap()
        .into();
    let hand = HandInput::tangent(0.2, 0.0, TrackingConfig::default()).unwrap();
    let device = SimulatedDevice::new(device, hand, path, clock.clone(), 3.3);
    let safety = SafetyConfig {
        max_velocity_m_per_s: max_velocity,
        ..SafetyConfig::default()
    };
    let supervisor = Supervisor::new(safety, 1000.0, 3.3).unwrap();
    let controller = vguide_testkit::ControllerBuilder::circle(0.05)
        .end_ramp(0.0)
        .build();
    let seen = Arc::new(Mutex::new(Seen::default()));
    let table = SlaveTable {
        scale: 0.5,
        ..SlaveTable::default()
    };
    let slave = Recorded {
        slave: table.build(1e-3).unwrap(),
        seen: seen.clone(),
        start: None,
        fault_at,
    };
    let config = LoopConfig {
        ticks: Some(ticks),
        ..LoopConfig::default()
    };
    let (producer, mut consumer) = rtrb::RingBuffer::new(1 << 14);
    let mut servo = ServoLoop::new(device, controller, supervisor, clock, config)
        .with_slave(Box::new(slave))
        .with_log(producer);
    let report = servo.run_guarded();
    drop(servo);
    let mut forces = Vec::new();
    while let Ok(event) = consumer.pop() {
        if let LogEvent::Tick(r) = event {
            forces.push(r.fcm);
        }
    }
    let seen = Arc::try_unwrap(seen).unwrap().into_inner().unwrap();
    (report, seen, forces)
}

#[test]
fn the_slave_follows_every_tick_and_is_released_at_the_end() {
    let (report, seen, _) = run(1.0, 2000, None);
    assert_eq!(report.fault, None);
    assert_eq!(seen.steps, 2000, "a step per tick");
    assert!(
        seen.moved_m > 0.01,
        "it followed the proxy: {} m",
        seen.moved_m
    );
    assert_eq!(
        seen.released_at,
        Some(2000),
        "released when the session ended"
    );
}

#[test]
fn a_fault_releases_the_slave_at_once() {
    // The hand pushes the master past 0.05 m/s: a velocity fault latches.
    let (report, seen, _) = run(0.05, 5000, None);
    assert!(report.fault.is_some(), "{report:?}");
    let at = seen.released_at.expect("released");
    assert!(
        at < 5000 && at <= seen.steps,
        "released at step {at} of {}",
        seen.steps
    );
}

#[test]
fn a_slave_fault_latches_as_the_sessions_and_zeroes_the_master() {
    // The slave reports a fault of its own once it has made 1500 steps, well after the
    // safe engage has brought the master's force in.
    let (report, seen, forces) = run(1.0, 3000, Some(1500));
    assert!(
        matches!(
            report.fault,
            Some(SafetyFault::Slave(SlaveFault::Watchdog { .. }))
        ),
        "{report:?}"
    );
    // Its fault is seen at the next tick, before the master is commanded: that tick
    // commands zero, and the loop stops on the fault (the default) after it.
    assert_eq!(forces.len(), 1501, "the loop stopped on the latching tick");
    let pushed = forces[..1500].iter().map(|f| f.norm()).fold(0.0, f64::max);
    assert!(pushed > 0.05, "the master was asked for force: {pushed} N");
    assert_eq!(forces[1500], Vector::zeros());
    assert_eq!(
        seen.released_at,
        Some(1500),
        "released before its next step"
    );
}
