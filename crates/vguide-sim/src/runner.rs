//! The sampled-data loop: read the master, tick the controller, hold the force, integrate.

use vguide_core::controller::MasterSample;
use vguide_core::limits::Fault;
use vguide_core::path::{Point, Vector};

use crate::scenario::Scenario;

/// One servo tick of a simulation, as logged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// Time at the start of the tick, s.
    pub t: f64,
    /// Master position, m.
    pub xm: Point,
    /// Master velocity, m/s.
    pub vm: Vector,
    /// Proxy position after the tick, m.
    pub xp: Point,
    /// Proxy velocity, m/s.
    pub vp: Vector,
    /// Commanded device force, N.
    pub fcm: Vector,
    /// Hand force, N.
    pub fh: Vector,
    /// Tracked arclength, m.
    pub s: f64,
    /// Desired speed, m/s.
    pub v_d: f64,
    /// Distance from the tool point to the path, m.
    pub path_distance: f64,
    /// The force was saturated.
    pub saturated: bool,
    /// Latched fault, if any.
    pub fault: Option<Fault>,
}

/// Column names of the per-tick CSV, in order.
pub const CSV_HEADER: [&str; 24] = [
    "t",
    "xm_x",
    "xm_y",
    "xm_z",
    "vm_x",
    "vm_y",
    "vm_z",
    "xp_x",
    "xp_y",
    "xp_z",
    "vp_x",
    "vp_y",
    "vp_z",
    "fcm_x",
    "fcm_y",
    "fcm_z",
    "fh_x",
    "fh_y",
    "fh_z",
    "s",
    "v_d",
    "path_dist",
    "saturated",
    "fault",
];

impl Record {
    /// The numeric fields in [`CSV_HEADER`] order (saturated as 0/1, fault as 0/1).
    pub fn csv_fields(&self) -> [f64; 24] {
        [
            self.t,
            self.xm.x,
            self.xm.y,
            self.xm.z,
            self.vm.x,
            self.vm.y,
            self.vm.z,
            self.xp.x,
            self.xp.y,
            self.xp.z,
            self.vp.x,
            self.vp.y,
            self.vp.z,
            self.fcm.x,
            self.fcm.y,
            self.fcm.z,
            self.fh.x,
            self.fh.y,
            self.fh.z,
            self.s,
            self.v_d,
            self.path_distance,
            f64::from(u8::from(self.saturated)),
            f64::from(u8::from(self.fault.is_some())),
        ]
    }
}

impl Scenario {
    /// Runs every tick, handing each record to `sink`.
    pub fn run(&mut self, mut sink: impl FnMut(&Record)) {
        for k in 0..self.ticks {
            let record = self.step(k as f64 * self.dt);
            sink(&record);
        }
    }

    /// Runs every tick and collects the records.
    pub fn run_to_vec(&mut self) -> Vec<Record> {
        let mut out = Vec::with_capacity(self.ticks);
        self.run(|r| out.push(*r));
        out
    }

    /// One tick at time `t`: controller, hand, then the device over `dt` with both held.
    pub fn step(&mut self, t: f64) -> Record {
        let master = MasterSample {
            position: self.device.position(),
            velocity: self.device.velocity(),
        };
        let out = self.controller.tick(&master, self.dt);
        let fh = self
            .input
            .force(t, &master.position, self.controller.field().path());
        self.device.step(&(out.force + fh), self.dt, self.substeps);
        Record {
            t,
            xm: master.position,
            vm: master.velocity,
            xp: out.proxy_position,
            vp: out.proxy_velocity,
            fcm: out.force,
            fh,
            s: out.field.s,
            v_d: out.field.desired_speed,
            path_distance: out.field.correction.norm(),
            saturated: out.saturated,
            fault: out.fault,
        }
    }
}
