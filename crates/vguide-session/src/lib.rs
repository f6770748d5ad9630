//! # vguide-session
//!
//! The real-time session as a library, for every front end (the CLI, the browser trainer,
//! the Python bindings):
//!
//! - [`config`]: [`SessionOptions`] parsed, then validated once into a [`SessionConfig`]
//!   (the scenario, a typed `[safety]` table, a `[session]` table of labels);
//! - [`backend`]: the registry of devices (`sim`, `openhaptics`, `forcedimension`, `crtk`), each
//!   with a typed [`probe`](backend::probe) and a way to open it;
//! - [`driver`]: the two ways ticks are driven (vguide's deadline loop, a vendor's
//!   scheduler callback) behind one trait;
//! - [`runtime`]: [`start`] returns a [`SessionHandle`] with a lock-free latest-state
//!   snapshot, a command channel applied at tick boundaries (bumpless fixture and gain
//!   changes, pause and resume, trial marks, stop) and a typed [`SessionReport`] at the
//!   end. The runtime owns the signal handlers, contains panics (zero force, device
//!   disabled) and runs the MCAP writer, and with `ros_state` publishes the session on
//!   ROS 2;
//! - [`crtk_sim`]: the simulated device served as a CRTK device (`vguide crtk-sim`).
//!
//! ```no_run
//! use vguide_session::{SessionOptions, start};
//! let config = SessionOptions { duration_s: Some(2.0), ..SessionOptions::default() }
//!     .validate()
//!     .unwrap();
//! let session = start(config).unwrap();
//! session.update(|s| s.fixture.k_sv = 40.0).unwrap(); // blended over 200 ms
//! let report = session.wait().unwrap();
//! assert!(report.failure().is_none());
//! ```

pub mod backend;
pub mod bench;
pub mod calibrate;
pub mod config;
pub mod crtk_sim;
pub mod driver;
pub mod error;
pub mod guard;
mod open;
pub mod report;
pub mod runtime;

pub use backend::{BackendKind, BackendProbe, Probe};
pub use config::{ScenarioSource, SessionConfig, SessionOptions, default_scenario};
pub use error::SessionError;
pub use report::SessionReport;
pub use runtime::{SessionHandle, run, start};
pub use vguide_device::command::LoopCommand;
