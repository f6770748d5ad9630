//! A simulated slave arm for teleoperation through the proxy: a mass–damper that the second
//! virtual spring pulls toward its set-point, and an optional stiff wall whose contact
//! force acts on it and comes back to the proxy scaled by `force_scale`. See
//! [`vguide_core::teleop`].

use serde::{Deserialize, Serialize};
use vguide_core::path::{Point, Vector};
use vguide_core::teleop::{SlaveCoupling, SlaveGains};
use vguide_device::record::SlaveRecord;

use crate::device::{DeviceParams, SimDevice};
use crate::error::{SimError, check_non_negative, check_positive, check_within};

/// `[slave]` of a scenario: a second device that follows the proxy.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlaveTable {
    /// `"sim"`: the simulated arm below. (A CRTK arm is not built yet.)
    pub kind: String,
    /// Slave displacement per proxy displacement. Default 1.
    pub scale: f64,
    /// Share of the contact force on the slave felt at the proxy. Default 1.
    pub force_scale: f64,
    /// The second spring's stiffness, N/m. Default 500.
    pub stiffness: f64,
    /// The second spring's damping, N·s/m. Default 5.
    pub damping: f64,
    /// Cutoff of the fourth-order low-pass from proxy to slave, Hz; 0 = off. Default 0.
    pub tremor_filter_hz: f64,
    /// The arm's moving mass, kg. Default 0.2.
    pub mass: f64,
    /// The arm's own viscous damping, N·s/m. Default 2.
    pub arm_damping: f64,
    /// Where the arm starts, m. Default the origin.
    pub position: [f64; 3],
    /// A point on the wall's plane, m.
    pub wall_point: [f64; 3],
    /// The wall's outward normal (toward free space); the arm is in contact when
    /// `(x − wall_point) · n < 0`.
    pub wall_normal: [f64; 3],
    /// The wall's stiffness, N/m; 0 = no wall. Default 0.
    pub wall_stiffness: f64,
    /// The wall's damping while in contact, N·s/m. Default 0.
    pub wall_damping: f64,
}

impl Default for SlaveTable {
    fn default() -> Self {
        Self {
            kind: "sim".into(),
            scale: 1.0,
            force_scale: 1.0,
            stiffness: 500.0,
            damping: 5.0,
            tremor_filter_hz: 0.0,
            mass: 0.2,
            arm_damping: 2.0,
            position: [0.0; 3],
            wall_point: [0.0; 3],
            wall_normal: [0.0, 0.0, 1.0],
            wall_stiffness: 0.0,
            wall_damping: 0.0,
        }
    }
}

/// A stiff wall: a half-space that pushes back along its normal while penetrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// A point on the plane, m.
    pub point: Point,
    /// Unit outward normal.
    pub normal: Vector,
    /// Stiffness, N/m.
    pub stiffness: f64,
    /// Damping in contact, N·s/m.
    pub damping: f64,
}

impl Wall {
    /// The contact force on a body at `x` moving at `v`: zero off the wall, never pulling.
    pub fn force(&self, x: &Point, v: &Vector) -> Vector {
        let depth = -(x - self.point).dot(&self.normal);
        if depth <= 0.0 {
            return Vector::zeros();
        }
        let push = self.stiffness * depth - self.damping * v.dot(&self.normal);
        self.normal * push.max(0.0)
    }
}

/// The simulated slave with its coupling to the proxy.
#[derive(Debug, Clone)]
pub struct SimSlave {
    coupling: SlaveCoupling,
    arm: SimDevice,
    wall: Option<Wall>,
    /// The contact force reflected onto the proxy, from the last tick, N.
    reaction: Vector,
    state: SlaveRecord,
    /// No longer driven: the spring's force is zero from now on.
    released: bool,
}

impl SlaveTable {
    /// Checks every key and builds the slave for a servo period `dt`.
    pub fn build(&self, dt: f64) -> Result<SimSlave, SimError> {
        if self.kind != "sim" {
            return Err(SimError::OutOfRange {
                key: "slave.kind".into(),
                value: format!("{:?}", self.kind),
                range: "\"sim\" (a CRTK slave is not supported yet)".into(),
            });
        }
        let core = |e: vguide_core::error::CoreError| SimError::OutOfRange {
            key: "[slave]".into(),
            value: String::new(),
            range: e.to_string(),
        };
        check_within("slave.scale", self.scale, 1e-3, 1e3)?;
        check_within("slave.force_scale", self.force_scale, 0.0, 1e3)?;
        check_within("slave.stiffness", self.stiffness, 1.0, 1e6)?;
        check_within("slave.damping", self.damping, 0.0, 1e4)?;
        check_within("slave.mass", self.mass, 1e-3, 100.0)?;
        check_non_negative("slave.arm_damping", self.arm_damping)?;
        check_within("slave.wall_stiffness", self.wall_stiffness, 0.0, 1e7)?;
        check_non_negative("slave.wall_damping", self.wall_damping)?;
        let gains = SlaveGains {
            scale: self.scale,
            force_scale: self.force_scale,
            stiffness: self.stiffness,
            damping: self.damping,
        };
        let coupling = SlaveCoupling::new(gains, self.tremor_filter_hz, dt).map_err(core)?;
        let start = crate::scenario::point("slave.position", self.position)?;
        let arm = SimDevice::new(
            DeviceParams {
                mass: self.mass,
                damping: self.arm_damping,
                coulomb_friction: 0.0,
            },
            start,
            Vector::zeros(),
        )?;
        let wall = if self.wall_stiffness > 0.0 {
            let normal = crate::scenario::point("slave.wall_normal", self.wall_normal)?.coords;
            check_positive("slave.wall_normal (length)", normal.norm())?;
            Some(Wall {
                point: crate::scenario::point("slave.wall_point", self.wall_point)?,
                normal: normal.normalize(),
                stiffness: self.wall_stiffness,
                damping: self.wall_damping,
            })
        } else {
            None
        };
        Ok(SimSlave {
            coupling,
            arm,
            wall,
            reaction: Vector::zeros(),
            state: SlaveRecord::NONE,
            released: false,
        })
    }
}

impl SimSlave {
    /// The contact force reflected onto the proxy, from the last tick, N.
    pub fn reaction(&self) -> Vector {
        self.reaction
    }

    /// The state after the last tick.
    pub fn state(&self) -> SlaveRecord {
        self.state
    }

    /// The coupling (gains, the tremor filter's lag).
    pub fn coupling(&self) -> &SlaveCoupling {
        &self.coupling
    }

    /// One tick: the set-point from the proxy at `x_p`, the spring's force held over `dt`
    /// while the arm moves in `substeps` steps, the wall's force re-evaluated at each.
    pub fn step(&mut self, x_p: &Point, dt: f64, substeps: usize) -> SlaveRecord {
        let command = self
            .coupling
            .step(x_p, &self.arm.position(), &self.arm.velocity(), dt);
        let drive = if self.released {
            Vector::zeros()
        } else {
            command.force
        };
        let n = substeps.max(1);
        let h = dt / n as f64;
        let mut contact = Vector::zeros();
        for _ in 0..n {
            contact = self.wall.map_or(Vector::zeros(), |w| {
                w.force(&self.arm.position(), &self.arm.velocity())
            });
            self.arm.step(&(drive + contact), h, 1);
        }
        self.reaction = if self.released {
            Vector::zeros()
        } else {
            self.coupling.reaction(&contact)
        };
        self.state = SlaveRecord {
            xs: self.arm.position(),
            vs: self.arm.velocity(),
            xsd: command.setpoint,
            fs: contact,
        };
        self.state
    }
}

impl vguide_device::slave::SlaveLink for SimSlave {
    fn reaction(&self) -> Vector {
        self.reaction
    }
    fn step(&mut self, x_p: &Point, dt: f64) -> SlaveRecord {
        // A real-time tick of up to 0.1 s, in sub-steps of at most 0.1 ms.
        let substeps = ((dt / 1e-4).ceil() as usize).clamp(1, 1000);
        SimSlave::step(self, x_p, dt, substeps)
    }
    /// A simulated arm has no limits of its own to break.
    fn fault(&self) -> Option<vguide_device::slave::SlaveFault> {
        None
    }
    fn release(&mut self) {
        self.released = true;
    }
}

impl SimSlave {
    /// Whether the slave has been released (no longer driven).
    pub fn is_released(&self) -> bool {
        self.released
    }
}
