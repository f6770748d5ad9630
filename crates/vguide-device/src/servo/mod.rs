//! The servo loop: read → controller → supervisor → command, at absolute deadlines, with
//! per-tick statistics and a wait-free hand-off of every tick to the logger thread.
//!
//! The hot path (`ServoLoop::tick`) allocates nothing, takes no lock and makes no system
//! call besides the device I/O; the sleep between ticks is `clock_nanosleep` with an
//! absolute deadline. A late tick is caught up (the deadline stays on the grid) unless the
//! loop falls more than `max_catch_up` behind, when it skips to the present and counts the
//! skipped deadlines.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use vguide_core::controller::{Controller, MasterSample};
use vguide_core::path::{Point, Vector};

use crate::bumpless::Bumpless;
use crate::clock::Clock;
use crate::command::LoopCommand;
use crate::device::{DeviceError, HapticDevice};
use crate::passivity::PassivityObserver;
use crate::probe::ForceCell;
pub use crate::record::TickRecord;
use crate::snapshot::Snapshot;
use crate::stats::Histogram;
use crate::supervisor::{SafetyFault, Supervisor, SupervisorInput};

mod run;
mod types;
pub use types::{LogEvent, LoopConfig, LoopReport};

/// The servo loop over any device and clock.
pub struct ServoLoop<D: HapticDevice, C: Clock> {
    /// The device (wrapped by the supervisor's decisions).
    pub device: D,
    /// The controller.
    pub controller: Controller,
    /// The safety supervisor.
    pub supervisor: Supervisor,
    clock: C,
    config: LoopConfig,
    log: Option<rtrb::Producer<LogEvent>>,
    stop: Arc<AtomicBool>,
    snapshot: Arc<Snapshot>,
    commands: Option<rtrb::Consumer<LoopCommand>>,
    bumpless: Bumpless,
    passivity: PassivityObserver,
    hand_force: Option<Arc<ForceCell>>,
    period_hist: Histogram,
    compute_hist: Histogram,
    period_error_hist: Histogram,
    start: Duration,
    last_tick: Option<Duration>,
    last_position: Option<Point>,
    velocity_estimate: Vector,
    last_sample_time: Duration,
    last_position_read: Point,
    overruns: u64,
    dropped: u64,
    ticks: u64,
    reached_end: bool,
    passivity_acting: bool,
    slave: Option<Box<dyn crate::slave::SlaveLink>>,
}

impl<D: HapticDevice, C: Clock> ServoLoop<D, C> {
    /// A loop with no log, its own stop flag and status.
    pub fn new(
        device: D,
        controller: Controller,
        supervisor: Supervisor,
        clock: C,
        config: LoopConfig,
    ) -> Self {
        let start = clock.now();
        let passivity = PassivityObserver::new(
            supervisor.config().passivity,
            supervisor.config().max_pc_damping,
        );
        Self {
            passivity,
            device,
            controller,
            supervisor,
            clock,
            config,
            log: None,
            stop: Arc::new(AtomicBool::new(false)),
            snapshot: Arc::new(Snapshot::default()),
            commands: None,
            bumpless: Bumpless::new(config.blend_s),
            hand_force: None,
            period_hist: Histogram::new(),
            compute_hist: Histogram::new(),
            period_error_hist: Histogram::new(),
            start,
            last_tick: None,
            last_position: None,
            velocity_estimate: Vector::zeros(),
            last_sample_time: start,
            last_position_read: Point::origin(),
            overruns: 0,
            dropped: 0,
            ticks: 0,
            reached_end: false,
            passivity_acting: false,
            slave: None,
        }
    }

    /// Drives `slave` from the proxy every tick (teleoperation through the proxy): its
    /// reflected force joins the proxy update, and it is released on a fault and at the
    /// end.
    pub fn with_slave(mut self, slave: Box<dyn crate::slave::SlaveLink>) -> Self {
        self.slave = Some(slave);
        self
    }

    /// Latches the slave's own fault (from its last step) as the session's.
    fn latch_slave_fault(&mut self, t: f64) {
        if let Some(cause) = self.slave.as_ref().and_then(|s| s.fault()) {
            if let Some(fault) = self.supervisor.latch(SafetyFault::Slave(cause)) {
                self.emit(LogEvent::Fault { t, fault });
            }
        }
    }

    /// Stops driving the slave, if there is one.
    fn release_slave(&mut self) {
        if let Some(s) = self.slave.as_mut() {
            s.release();
        }
    }

    /// Hands every tick and event to a logger through this ring buffer.
    pub fn with_log(mut self, producer: rtrb::Producer<LogEvent>) -> Self {
        self.log = Some(producer);
        self
    }

    /// A flag that ends the loop from any thread (signal handlers set it).
    pub fn with_stop(mut self, stop: Arc<AtomicBool>) -> Self {
        self.stop = stop;
        self
    }

    /// Publishes every tick to this snapshot, for readers on other threads.
    pub fn with_snapshot(mut self, snapshot: Arc<Snapshot>) -> Self {
        self.snapshot = snapshot;
        self
    }

    /// Takes commands from this ring buffer, applied at the start of each tick.
    pub fn with_commands(mut self, commands: rtrb::Consumer<LoopCommand>) -> Self {
        self.commands = Some(commands);
        self
    }

    /// The snapshot the loop publishes to.
    pub fn snapshot(&self) -> Arc<Snapshot> {
        self.snapshot.clone()
    }

    /// Applies the commands that arrived since the last tick.
    fn apply_commands(&mut self, t: f64) {
        while let Some(command) = self.commands.as_mut().and_then(|c| c.pop().ok()) {
            match command {
                LoopCommand::SetFixture(fixture) => {
                    if self.controller.set_fixture(fixture).is_ok() {
                        self.bumpless.switch();
                    }
                }
                LoopCommand::SetCoupling(coupling) => {
                    if self.controller.set_coupling(coupling).is_ok() {
                        self.bumpless.switch();
                    }
                }
                LoopCommand::PauseGuidance => self.bumpless.set_guidance(false),
                LoopCommand::ResumeGuidance => {
                    // Re-seat the proxy at the master so the spring starts relaxed.
                    let _ = self
                        .controller
                        .place_proxy(self.last_position_read, self.velocity_estimate);
                    self.bumpless.set_guidance(true);
                }
                LoopCommand::Release => self.bumpless.release(),
                LoopCommand::ResetFault => {
                    self.controller.reset();
                    self.supervisor.reset();
                    self.passivity.clear();
                    self.bumpless.clear();
                }
                LoopCommand::TrialStart(_) | LoopCommand::TrialEnd(_) => {}
                LoopCommand::Stop => self.stop.store(true, Ordering::SeqCst),
            }
            self.emit(LogEvent::Command { t, command });
        }
    }

    /// Logs the hand force that a sensor beside the device (or the simulator) stores here.
    pub fn with_hand_force(mut self, cell: Arc<ForceCell>) -> Self {
        self.hand_force = Some(cell);
        self
    }

    fn emit(&mut self, event: LogEvent) {
        if let Some(log) = self.log.as_mut() {
            if log.push(event).is_err() {
                self.dropped += 1;
            }
        }
    }

    fn device_error<E: DeviceError>(&mut self, error: &E, t: f64) {
        if let Some(fault) = self.supervisor.device_error(error.kind(), error.code()) {
            self.emit(LogEvent::Fault { t, fault });
        } else if error.kind() == crate::device::ErrorKind::Recoverable {
            self.emit(LogEvent::RecoverableError { t });
        }
    }

    /// Reads the device; on an error, the last good sample stands (the watchdog decides).
    fn read_master(&mut self, t: f64, dt: f64) -> MasterSample {
        match self.device.read() {
            Ok(sample) => {
                let velocity = match sample.velocity {
                    Some(v) => v,
                    None => {
                        // A filtered difference where the device gives no velocity.
                        if let Some(prev) = self.last_position {
                            let raw = (sample.position - prev) / dt;
                            self.velocity_estimate += (raw - self.velocity_estimate) * 0.3;
                        }
                        self.velocity_estimate
                    }
                };
                self.last_position = Some(sample.position);
                self.last_position_read = sample.position;
                self.velocity_estimate = velocity;
                self.last_sample_time = sample.timestamp;
            }
            Err(e) => self.device_error(&e, t),
        }
        MasterSample {
            position: self.last_position_read,
            velocity: self.velocity_estimate,
        }
    }

    /// One tick at the clock's present. Allocation-free.
    pub fn tick(&mut self) -> TickRecord {
        let now = self.clock.now();
        let t = now.saturating_sub(self.start).as_secs_f64();
        let period = self
            .last_tick
            .map_or(Duration::ZERO, |last| now.saturating_sub(last));
        self.last_tick = Some(now);
        let nominal = 1.0 / self.config.rate_hz;
        let dt = if period.is_zero() {
            nominal
        } else {
            period.as_secs_f64().min(0.1)
        };

        self.apply_commands(t);
        let master = self.read_master(t, dt);
        let reaction = match (&self.slave, self.supervisor.fault()) {
            (Some(s), None) => s.reaction(),
            _ => Vector::zeros(),
        };
        let out = self
            .controller
            .tick_with_proxy_force(&master, dt, &reaction);
        if out.fault.is_none() && self.config.end_at_s.is_some_and(|end| out.field.s >= end) {
            self.reached_end = true;
        }
        let gravity = self
            .config
            .gravity
            .map_or(Vector::zeros(), |g| g.force(&master.position));
        let from_controller = self.bumpless.apply(out.force, dt);
        let requested = from_controller + gravity;
        if let Some(cause) = out.fault {
            if let Some(fault) = self.supervisor.latch(SafetyFault::Controller(cause)) {
                self.emit(LogEvent::Fault { t, fault });
            }
        }
        self.latch_slave_fault(t);
        let decision = self.supervisor.step(&SupervisorInput {
            now,
            sample_time: self.last_sample_time,
            period,
            position: master.position,
            velocity: master.velocity,
            stretch_m: (master.position - out.proxy_position).norm(),
            requested,
            held: gravity,
        });
        if self.supervisor.fault().is_some() {
            self.bumpless.clear();
        }
        if let Some(fault) = decision.new_fault {
            self.emit(LogEvent::Fault { t, fault });
        }
        if decision.engaged_now {
            self.emit(LogEvent::Engaged { t });
        }
        // The passivity layer acts on what the supervisor lets through; a fault's zero
        // stays zero.
        let port = self.passivity.step(
            &master.position,
            &master.velocity,
            decision.force,
            dt,
            self.supervisor.force_limit(),
        );
        let acting = port.scale < 1.0 || port.damping > 0.0;
        if acting && !self.passivity_acting {
            self.emit(LogEvent::PassivityActing {
                t,
                energy_j: port.energy_j,
            });
        }
        self.passivity_acting = acting;
        let force = if self.supervisor.fault().is_some() {
            Vector::zeros()
        } else {
            port.force
        };
        if let Err(e) = self.device.command_force(force) {
            self.device_error(&e, t);
        }
        if self.supervisor.fault().is_some() {
            self.release_slave();
        }
        let slave = match self.slave.as_mut() {
            Some(s) => s.step(&out.proxy_position, dt),
            None => crate::record::SlaveRecord::NONE,
        };
        let compute = self.clock.now().saturating_sub(now);
        let period_ns = period.as_nanos() as u64;
        let compute_ns = compute.as_nanos() as u64;
        let record = TickRecord {
            t,
            xm: master.position,
            vm: master.velocity,
            xp: out.proxy_position,
            vp: out.proxy_velocity,
            fcm: force,
            f_requested: from_controller,
            fh: self
                .hand_force
                .as_ref()
                .map_or(Vector::repeat(f64::NAN), |cell| cell.load()),
            s: out.field.s,
            v_d: out.field.desired_speed,
            path_dist: out.field.correction.norm(),
            saturated: out.saturated,
            fault: self.supervisor.fault().is_some(),
            period_us: if period.is_zero() {
                f64::NAN
            } else {
                period_ns as f64 / 1e3
            },
            compute_us: compute_ns as f64 / 1e3,
            sample_age_us: now.saturating_sub(self.last_sample_time).as_secs_f64() * 1e6,
            rtt_us: self
                .device
                .round_trip()
                .map_or(f64::NAN, |d| d.as_secs_f64() * 1e6),
            e_obs: port.energy_j,
            pc_damping: port.damping,
            tank_j: out.tank_j,
            pc_scale: port.scale,
            slave,
            fg: gravity,
        };
        if !period.is_zero() {
            self.period_hist.record(period_ns);
            let nominal_ns = (nominal * 1e9) as u64;
            self.period_error_hist
                .record(period_ns.abs_diff(nominal_ns));
        }
        self.compute_hist.record(compute_ns);
        if compute.as_secs_f64() > nominal {
            self.overruns += 1;
        }
        self.ticks += 1;
        self.emit(LogEvent::Tick(record));
        self.snapshot.publish(&record);
        record
    }

    /// The clock the loop reads.
    pub fn clock(&self) -> &C {
        &self.clock
    }
}
