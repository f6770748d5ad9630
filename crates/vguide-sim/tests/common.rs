//! Builders shared by the simulation tests: 1-DOF scenarios along a long straight line.

#![allow(dead_code)]

use nalgebra::Unit;
use vguide_core::prelude::*;
use vguide_sim::Scenario;
use vguide_sim::device::{DeviceParams, SimDevice};
use vguide_sim::input::HandInput;

/// Where the 1-DOF master starts: in the middle of a 100 m line along +x.
pub const START_X: f64 = 50.0;

pub struct OneDof {
    pub fixture: Fixture,
    pub coupling: Coupling,
    pub mass: f64,
    pub master_damping: f64,
    pub dt: f64,
    pub duration: f64,
    /// Signed hand force along +x, N.
    pub hand_force: f64,
    pub desired_speed: f64,
    pub initial_velocity: f64,
    pub max_force: f64,
}

impl OneDof {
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
        }
    }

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
        let input = HandInput::Step {
            magnitude: self.hand_force,
            direction: Unit::new_normalize(Vector::x()),
            start: 0.0,
        };
        Scenario {
            dt: self.dt,
            ticks: (self.duration / self.dt).round() as usize,
            substeps: 1,
            controller,
            device,
            input,
            warnings: Vec::new(),
        }
    }

    /// Master speeds along x, one per tick.
    pub fn speeds(&self) -> Vec<f64> {
        self.build().run_to_vec().iter().map(|r| r.vm.x).collect()
    }
}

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

pub fn active(speed_guidance: bool, k_pf: f64, f_push: f64) -> Fixture {
    Fixture::Active(SpeedLoopParams {
        speed_guidance,
        k_pf,
        f_push,
    })
}

/// Relative error.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A small deterministic generator for parameter draws (SplitMix64), uniform in [lo, hi).
pub struct Draw(pub u64);
impl Draw {
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
    }
}
