//! A simulated slave arm for teleoperation through the proxy: a mass–damper that the second
//! virtual spring pulls toward its set-point, and an optional stiff wall whose contact
//! force acts on it and comes back to the proxy scaled by `force_scale`. See
//! [`vguide_core::teleop`].

use serde::{Deserialize, Serialize};
use vguide_core::path::{Point, Vector};
use vguide_core::teleop::{SlaveCoupling, SlaveGains};
use vguide_device::device::Workspace;
use vguide_device::record::SlaveRecord;
use vguide_device::slave::{ArmCommand, SlaveLimits};

use crate::device::{DeviceParams, SimDevice};
use crate::error::{SimError, check_non_negative, check_positive, check_within};

/// `[slave]` of a scenario: a second device that follows the proxy.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlaveTable {
    /// `"sim"`: the simulated arm below; `"crtk"`: a CRTK arm (real-time sessions only).
    pub kind: String,
    /// Slave displacement per proxy displacement. Default 1.
    pub scale: f64,
    /// Share of the contact force on the slave felt at the proxy. Default 1 for the
    /// simulated arm; a CRTK arm's contact force is not measured, so it reflects none.
    pub force_scale: Option<f64>,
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
    /// CRTK: the arm's namespace. Default `/PSM1`.
    pub namespace: String,
    /// CRTK: the DDS domain. Default the session's (`--domain`, `[crtk] domain_id`).
    pub domain_id: Option<u32>,
    /// CRTK: `"servo_cp"` (the arm follows the set-point with its own controller; the
    /// default) or `"servo_cf"` (vguide closes the second spring and sends its force).
    pub command: String,
    /// CRTK: the arm's workspace, lower corner, m, in its own frame. Required.
    pub workspace_min: Option<[f64; 3]>,
    /// CRTK: the arm's workspace, upper corner, m. Required.
    pub workspace_max: Option<[f64; 3]>,
    /// CRTK: the fastest the arm or its set-point may move, m/s. Default 0.2.
    pub max_speed: f64,
    /// CRTK: the oldest `measured_cp` accepted, ms. Default 50.
    pub watchdog_ms: f64,
    /// CRTK, `servo_cf`: the largest force sent, N. Default 5.
    pub max_force: f64,
}

/// A CRTK slave, checked: everything `vguide-session` needs to connect it.
#[derive(Debug, Clone)]
pub struct CrtkSlaveSpec {
    /// The coupling to the proxy.
    pub coupling: SlaveCoupling,
    /// The arm's limits.
    pub limits: SlaveLimits,
    /// How it is commanded.
    pub command: ArmCommand,
    /// Its namespace (checked by the CRTK configuration).
    pub namespace: String,
    /// Its domain, if not the session's.
    pub domain_id: Option<u32>,
}

impl Default for SlaveTable {
    fn default() -> Self {
        Self {
            kind: "sim".into(),
            scale: 1.0,
            force_scale: None,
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
            namespace: "/PSM1".into(),
            domain_id: None,
            command: "servo_cp".into(),
            workspace_min: None,
            workspace_max: None,
            max_speed: 0.2,
            watchdog_ms: 50.0,
            max_force: 5.0,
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
    /// The coupling to the proxy for a servo period `dt`, with `force_scale` (checked).
    fn coupling(&self, dt: f64, force_scale: f64) -> Result<SlaveCoupling, SimError> {
        let core = |e: vguide_core::error::CoreError| SimError::OutOfRange {
            key: "[slave]".into(),
            value: String::new(),
            range: e.to_string(),
        };
        check_within("slave.scale", self.scale, 1e-3, 1e3)?;
        check_within("slave.force_scale", force_scale, 0.0, 1e3)?;
        check_within("slave.stiffness", self.stiffness, 1.0, 1e6)?;
        check_within("slave.damping", self.damping, 0.0, 1e4)?;
        let gains = SlaveGains {
            scale: self.scale,
            force_scale,
            stiffness: self.stiffness,
            damping: self.damping,
        };
        SlaveCoupling::new(gains, self.tremor_filter_hz, dt).map_err(core)
    }

    /// Checks every key of either kind for a servo period `dt`.
    pub fn check(&self, dt: f64) -> Result<(), SimError> {
        match self.kind.as_str() {
            "crtk" => self.crtk(dt).map(drop),
            _ => self.build(dt).map(drop),
        }
    }

    /// Checks every key and builds the simulated slave for a servo period `dt`.
    pub fn build(&self, dt: f64) -> Result<SimSlave, SimError> {
        if self.kind != "sim" {
            let range = if self.kind == "crtk" {
                "\"sim\" here: a CRTK arm is driven only by a real-time session (vguide run, vguide serve), not by a simulation"
            } else {
                "\"sim\" or \"crtk\""
            };
            return Err(SimError::OutOfRange {
                key: "slave.kind".into(),
                value: format!("{:?}", self.kind),
                range: range.into(),
            });
        }
        let coupling = self.coupling(dt, self.force_scale.unwrap_or(1.0))?;
        check_within("slave.mass", self.mass, 1e-3, 100.0)?;
        check_non_negative("slave.arm_damping", self.arm_damping)?;
        check_within("slave.wall_stiffness", self.wall_stiffness, 0.0, 1e7)?;
        check_non_negative("slave.wall_damping", self.wall_damping)?;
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
        Ok(SimSlave {
            coupling,
            arm,
            wall: self.wall()?,
            reaction: Vector::zeros(),
            state: SlaveRecord::NONE,
            released: false,
        })
    }

    fn wall(&self) -> Result<Option<Wall>, SimError> {
        if self.wall_stiffness <= 0.0 {
            return Ok(None);
        }
        let normal = crate::scenario::point("slave.wall_normal", self.wall_normal)?.coords;
        check_positive("slave.wall_normal (length)", normal.norm())?;
        Ok(Some(Wall {
            point: crate::scenario::point("slave.wall_point", self.wall_point)?,
            normal: normal.normalize(),
            stiffness: self.wall_stiffness,
            damping: self.wall_damping,
        }))
    }

    /// Checks every key of a CRTK slave for a servo period `dt`.
    pub fn crtk(&self, dt: f64) -> Result<CrtkSlaveSpec, SimError> {
        if self.force_scale.is_some_and(|f| f != 0.0) {
            return Err(SimError::OutOfRange {
                key: "slave.force_scale".into(),
                value: vguide_core::range::number(self.force_scale.unwrap_or(0.0)),
                range: "0 or left out for a CRTK slave: its contact force is not measured, so none is reflected".into(),
            });
        }
        let coupling = self.coupling(dt, 0.0)?;
        let command = match self.command.as_str() {
            "servo_cp" => ArmCommand::Position,
            "servo_cf" => ArmCommand::Force,
            other => {
                return Err(SimError::OutOfRange {
                    key: "slave.command".into(),
                    value: format!("{other:?}"),
                    range: "\"servo_cp\" or \"servo_cf\"".into(),
                });
            }
        };
        let corner = |key: &str, c: Option<[f64; 3]>| {
            let c = c.ok_or_else(|| SimError::MissingKey {
                key: key.into(),
                context: "slave.kind = \"crtk\" (the arm's workspace in its own frame, m: vguide refuses to drive a real arm without one)".into(),
            })?;
            crate::scenario::point(key, c)
        };
        let workspace = Workspace {
            min: corner("slave.workspace_min", self.workspace_min)?,
            max: corner("slave.workspace_max", self.workspace_max)?,
        };
        let limits = SlaveLimits::new(workspace, self.max_speed, self.watchdog_ms, self.max_force)
            .map_err(|e| SimError::OutOfRange {
                key: format!("slave.{}", e.name),
                value: e.value,
                range: e.range.into(),
            })?;
        Ok(CrtkSlaveSpec {
            coupling,
            limits,
            command,
            namespace: self.namespace.clone(),
            domain_id: self.domain_id,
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
