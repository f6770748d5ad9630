//! The sampled-data loop: read the master, tick the controller, hold the force, integrate.
//! Each tick gives the same [`Record`] (and columns) as a real-time session.

use vguide_core::controller::MasterSample;
pub use vguide_device::record::{COLUMNS, TickRecord as Record};

use crate::scenario::Scenario;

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
        let reaction = self
            .slave
            .as_ref()
            .map_or(vguide_core::path::Vector::zeros(), |s| s.reaction());
        let out = self
            .controller
            .tick_with_proxy_force(&master, self.dt, &reaction);
        // Gravity compensation joins the controller's force inside the force limit.
        let gravity = self
            .gravity
            .map_or(vguide_core::path::Vector::zeros(), |g| {
                g.force(&master.position)
            });
        let requested = match self.gravity {
            None => out.force,
            Some(_) => {
                let sum = out.force + gravity;
                let n = sum.norm();
                if n > self.force_limit_n {
                    sum * (self.force_limit_n / n)
                } else {
                    sum
                }
            }
        };
        let port = self.passivity.step(
            &master.position,
            &master.velocity,
            requested,
            self.dt,
            self.force_limit_n,
        );
        let fh = self.input.force_felt(
            t,
            &master.position,
            &master.velocity,
            &port.force,
            self.controller.field().path(),
        );
        self.device
            .step(&(port.force + fh + self.weight), self.dt, self.substeps);
        let slave = match self.slave.as_mut() {
            Some(s) => s.step(&out.proxy_position, self.dt, self.substeps),
            None => vguide_device::record::SlaveRecord::NONE,
        };
        Record {
            t,
            xm: master.position,
            vm: master.velocity,
            xp: out.proxy_position,
            vp: out.proxy_velocity,
            fcm: port.force,
            f_requested: out.force,
            fh,
            s: out.field.s,
            v_d: out.field.desired_speed,
            path_dist: out.field.correction.norm(),
            saturated: out.saturated,
            fault: out.fault.is_some(),
            period_us: self.dt * 1e6,
            compute_us: f64::NAN,
            sample_age_us: 0.0,
            rtt_us: f64::NAN,
            e_obs: port.energy_j,
            pc_damping: port.damping,
            tank_j: out.tank_j,
            pc_scale: port.scale,
            slave,
            fg: gravity,
        }
    }
}
