//! # vguide-core
//!
//! The mathematics of velocity-guiding virtual fixtures in a pseudo-admittance framework
//! (Pezzementi, Okamura, Hager, ICRA 2007), as written out in docs/method.md:
//!
//! path + speed profile → [guidance field](field) → [fixture] → proxy
//! ([controller]) → device force ([limits]).
//!
//! No I/O, no threads, no allocation per tick. SI units throughout: m, s, N, kg.

pub mod controller;
pub mod error;
pub mod field;
pub mod fixture;
pub mod gravity;
pub mod lap;
pub mod limits;
mod lookup;
pub mod path;
pub mod pause;
mod prefetch;
pub mod range;
pub mod registration;
pub mod speed;
pub mod stability;
pub mod tank;
pub mod teleop;
pub mod tracking;
pub mod turn;

/// The types most programs need.
pub mod prelude {
    pub use crate::controller::{Controller, FieldAt, MasterSample, TickOutput};
    pub use crate::error::{CoreError, CoreResult};
    pub use crate::field::{FieldSample, GuidanceField};
    pub use crate::fixture::{Coupling, Fixture, PassiveParams, ProxyLaw, SpeedLoopParams};
    pub use crate::limits::{Fault, ForceLimit};
    pub use crate::path::{
        Circle, Curve, Helix, LineSegment, Path, Point, Polyline, Projection, Vector,
    };
    pub use crate::pause::{Pause, PauseSchedule};
    pub use crate::registration::Registration;
    pub use crate::speed::SpeedProfile;
    pub use crate::tank::EnergyTank;
    pub use crate::tracking::{Tracker, TrackingConfig};
}
