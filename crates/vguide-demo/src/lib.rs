//! # vguide-demo
//!
//! Demonstrations become fixtures: [`import`] turns a recorded motion into a [`Guide`]
//! (path uniform in arclength, speed profile, pauses, provenance), [`guide`] reads and
//! writes the versioned guide file, [`synth`] makes realistic synthetic demonstrations, and
//! [`smooth`] is the Savitzky–Golay-style filter the import uses.

pub mod error;
pub mod guide;
pub mod import;
pub mod pipeline;
pub mod smooth;
pub mod synth;

pub use error::DemoError;
pub use guide::{Guide, GuidePause, GuideSummary};
pub use import::{ImportOptions, Units, import};
pub use synth::{Shape, SynthOptions, synthesise};
