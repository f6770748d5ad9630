//! # vguide-testkit
//!
//! One builder for the controllers that vguide's tests and benches need, so that the
//! Table I set-up is written once. Depends on `vguide-core` only, so the device and vendor
//! crates can use it without pulling in the simulator.
//!
//! ```
//! use vguide_testkit::ControllerBuilder;
//! // Table I passive fixture with speed guidance, 5 cm circle at 5 cm/s, 3.3 N limit.
//! let controller = ControllerBuilder::circle(0.05).build();
//! assert_eq!(controller.limit().max_force(), 3.3);
//! ```

use vguide_core::prelude::*;

pub mod guides;

/// A controller with Table I gains unless told otherwise: the passive fixture with speed
/// guidance, `k_c` = 50 1/m, a 1 cm end ramp, a 3.3 N force limit (PHANToM Omni), default
/// tracking, the field at the master.
#[derive(Debug, Clone)]
pub struct ControllerBuilder {
    path: Path,
    speed: SpeedProfile,
    fixture: Fixture,
    k_c: f64,
    end_ramp_m: f64,
    max_force_n: f64,
    coupling: Coupling,
}

/// Table I's passive fixture with speed guidance on.
pub fn passive_with_speed_guidance() -> Fixture {
    Fixture::Passive(PassiveParams {
        speed_guidance: true,
        ..PassiveParams::TABLE_I
    })
}

impl ControllerBuilder {
    /// On any path, at 5 cm/s.
    pub fn on(path: Path) -> Self {
        Self {
            path,
            speed: SpeedProfile::constant(0.05).expect("a constant speed"),
            fixture: passive_with_speed_guidance(),
            k_c: 50.0,
            end_ramp_m: 0.01,
            max_force_n: 3.3,
            coupling: Coupling::TABLE_I,
        }
    }

    /// On a circle of `radius_m` about the origin in the x–y plane.
    pub fn circle(radius_m: f64) -> Self {
        let circle = Circle::new(Point::origin(), radius_m, Vector::z()).expect("a valid circle");
        Self::on(circle.into())
    }

    /// On the straight line from the origin to `length_m` along x.
    pub fn line_x(length_m: f64) -> Self {
        let line = LineSegment::new(Point::origin(), Point::new(length_m, 0.0, 0.0))
            .expect("a valid line");
        Self::on(line.into())
    }

    /// A constant desired speed, m/s.
    pub fn speed(mut self, speed_m_per_s: f64) -> Self {
        self.speed = SpeedProfile::constant(speed_m_per_s).expect("a non-negative speed");
        self
    }

    /// The fixture.
    pub fn fixture(mut self, fixture: Fixture) -> Self {
        self.fixture = fixture;
        self
    }

    /// The force limit, N.
    pub fn max_force(mut self, max_force_n: f64) -> Self {
        self.max_force_n = max_force_n;
        self
    }

    /// The end-of-path ramp, m.
    pub fn end_ramp(mut self, end_ramp_m: f64) -> Self {
        self.end_ramp_m = end_ramp_m;
        self
    }

    /// The coupling.
    pub fn coupling(mut self, coupling: Coupling) -> Self {
        self.coupling = coupling;
        self
    }

    /// The controller; panics on gains the core rejects (this is test support).
    pub fn build(self) -> Controller {
        let field = GuidanceField::new(self.path, self.speed, self.k_c, self.end_ramp_m)
            .expect("a valid guidance field");
        Controller::new(
            field,
            self.fixture,
            self.coupling,
            ForceLimit::new(self.max_force_n).expect("a positive force limit"),
            TrackingConfig::default(),
            FieldAt::Master,
        )
        .expect("a valid controller")
    }
}
