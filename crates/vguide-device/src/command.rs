//! Commands to a running servo loop, applied at the start of a tick: change the fixture or
//! the coupling (blended, see [`bumpless`](crate::bumpless)), pause or resume guidance,
//! mark a trial's start or end in the log, stop. Commands are `Copy` and travel through a
//! wait-free ring buffer, so applying one allocates nothing on the servo thread.

use vguide_core::fixture::{Coupling, Fixture};

/// A command for the servo loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoopCommand {
    /// Replace the fixture (kind and gains); the force is blended from the old one.
    SetFixture(Fixture),
    /// Replace the coupling gains; the force is blended.
    SetCoupling(Coupling),
    /// Fade guidance force out (the controller keeps tracking).
    PauseGuidance,
    /// Fade guidance force back in, with the proxy re-seated at the master.
    ResumeGuidance,
    /// Zero force at once (no fade: dropping force is always safe) and hold it at zero
    /// until [`ResumeGuidance`](Self::ResumeGuidance). For a controller that went away.
    Release,
    /// Clear a latched fault: the controller and the supervisor restart, and force comes
    /// back only through safe engage.
    ResetFault,
    /// A trial starts (logged as an event).
    TrialStart(u32),
    /// A trial ends (logged as an event).
    TrialEnd(u32),
    /// End the session (zero force, device disabled).
    Stop,
}

impl LoopCommand {
    /// A short name for logs.
    pub fn name(&self) -> &'static str {
        match self {
            Self::SetFixture(_) => "set_fixture",
            Self::SetCoupling(_) => "set_coupling",
            Self::PauseGuidance => "pause",
            Self::ResumeGuidance => "resume",
            Self::Release => "release",
            Self::ResetFault => "reset_fault",
            Self::TrialStart(_) => "trial_start",
            Self::TrialEnd(_) => "trial_end",
            Self::Stop => "stop",
        }
    }
}
