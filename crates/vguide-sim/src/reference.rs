//! The paper's 1-DOF reference system (method §6) as ready-made scenarios: a master on a
//! long straight line along +x, a step of hand force, and Table I's parameters.

use nalgebra::Unit;
use vguide_core::prelude::*;

use crate::Scenario;
use crate::device::{DeviceParams, SimDevice};
use crate::input::HandInput;

/// Where the 1-DOF master starts: in the middle of a 100 m line along +x.
pub const START_X: f64 = 50.0;

/// A 1-DOF scenario description; [`OneDof::build`] makes it runnable.
#[derive(Debug, Clone)]
pub struct OneDof {
    /// Fixture under test.
    pub fixture: Fixture,
    /// Coupling and proxy admittance.
    pub coupling: Coupling,
    /// Master mass, kg.
    pub mass: f64,
    /// Master viscous damping, N·s/m.
    pub master_damping: f64,
    /// Servo period, s.
    pub dt: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Signed hand force along +x, N.
    pub hand_force: f64,
    /// Constant desired speed, m/s.
    pub desired_speed: f64,
    /// Initial master speed along +x, m/s.
    pub initial_velocity: f64,
    /// Force limit, N.
    pub max_force: f64,
    /// When set, the hand lets go at this time, s.
    pub release_at: Option<f64>,
}

impl OneDof {
    /// Table I: m = 0.06 kg, coupling of Table I, 0.4 N step, v_d = 0, dt = 0.1 ms, 1 s.
    pub fn table_i(fixture: Fixture) -> Self {
        Self {
            fixture,
            coupling: Coupling::TABLE_I,
            mass: 0.06,
            master_damping: 0.0,
            dt: 1e-4,
            duration: 1.0,
            hand_force: 0.4,
            desired_speed: 0.0,
            initial_velocity: 0.0,
            max_force: 1e6,
            release_at: None,
        }
    }

    /// The runnable scenario (hand force as a step at t = 0 unless `input` is given).
    pub fn build(&self) -> Scenario {
        let line = LineSegment::new(Point::origin(), Point::new(100.0, 0.0, 0.0)).unwrap();
        let field = GuidanceField::new(
            line.into(),
            SpeedProfile::constant(self.desired_speed).unwrap(),
            0.0,
            0.0,
        )
        .unwrap();
        let controller = Controller::new(
            field,
            self.fixture,
            self.coupling,
            ForceLimit::new(self.max_force).unwrap(),
            TrackingConfig::default(),
            FieldAt::Master,
        )
        .unwrap();
        let device = SimDevice::new(
            DeviceParams {
                mass: self.mass,
                damping: self.master_damping,
                coulomb_friction: 0.0,
            },
            Point::new(START_X, 0.0, 0.0),
            Vector::new(self.initial_velocity, 0.0, 0.0),
        )
        .unwrap();
        let input = match self.release_at {
            None => HandInput::Step {
                magnitude: self.hand_force,
                direction: Unit::new_normalize(Vector::x()),
                start: 0.0,
            },
            Some(t) => HandInput::Table {
                t: vec![0.0, t, t + 1e-9],
                f: vec![
                    Vector::x() * self.hand_force,
                    Vector::x() * self.hand_force,
                    Vector::zeros(),
                ],
            },
        };
        Scenario {
            dt: self.dt,
            ticks: (self.duration / self.dt).round() as usize,
            substeps: 1,
            controller,
            device,
            input,
            warnings: Vec::new(),
            passivity: vguide_device::passivity::PassivityObserver::new(
                vguide_device::passivity::PassivityMode::Observe,
                0.0,
            ),
            force_limit_n: self.max_force,
            slave: None,
            weight: Vector::zeros(),
            gravity: None,
        }
    }

    /// Master speeds along x, one per tick.
    pub fn speeds(&self) -> Vec<f64> {
        self.build().run_to_vec().iter().map(|r| r.vm.x).collect()
    }
}

/// A passive fixture with `k_v = k_sv = 1` and wide `k_δ` clamps.
pub fn passive(speed_guidance: bool, k_tau: f64) -> Fixture {
    Fixture::Passive(PassiveParams {
        speed_guidance,
        k_v: 1.0,
        k_sv: 1.0,
        k_tau,
        k_delta_min: 1e-3,
        k_delta_max: 1e3,
    })
}

/// An active fixture.
pub fn active(speed_guidance: bool, k_pf: f64, f_push: f64) -> Fixture {
    Fixture::Active(SpeedLoopParams {
        speed_guidance,
        k_pf,
        f_push,
    })
}
