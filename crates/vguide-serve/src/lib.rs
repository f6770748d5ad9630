//! # vguide-serve
//!
//! The trainer: `vguide serve` runs one session and serves a page to a browser, where a
//! person sees the path with its target speed, the master, the proxy and the correction,
//! the paper's Fig. 4 live (`v_d(s)` with the trainee's `v(s)` over it), changes the
//! fixture and gains (blended), runs a study (subject, conditions, trials, order) with one
//! log per trial and a `results.csv`, records a demonstration and trains on it at once.
//!
//! - [`options`]: [`ServeOptions`] checked into a [`ServeConfig`];
//! - [`server`]: one port for the page (its assets are embedded) and its WebSockets; the
//!   state at 60 Hz to every socket, commands back from the one in control; [`socket`]:
//!   one socket's thread, asleep in `poll(2)` until a command or a state arrives;
//! - [`access`]: the handshake checks (own origin, token);
//! - [`protocol`]: the commands, parsed and checked (docs/serve.md);
//! - [`trainer`]: the session, control, trials, study and recording;
//! - [`study`], [`scene`], [`recording`]: the study's plan and results, what the page
//!   draws, and logs turned into demonstrations and scores.
//!
//! Safety at the socket: loopback by default, a token on any other address, foreign
//! origins refused, frames limited to [`server::MAX_FRAME_BYTES`], bad commands answered
//! with an error while the session goes on, one tab in control, and a controlling socket
//! that drops sends the loop to zero force at its next tick.

pub mod access;
pub mod error;
pub mod http;
pub mod options;
pub mod protocol;
pub mod recording;
pub mod scene;
pub mod server;
pub mod socket;
pub mod study;
pub mod trainer;

pub use error::ServeError;
pub use options::{ServeConfig, ServeOptions, default_trainer_scenario};
pub use server::{Server, run, start};
