//! What came over the link: the newest sample of each topic, the samples rejected and why,
//! and the round trip of force commands that the device echoes on `setpoint_cf`.

use std::time::Duration;

use vguide_core::path::{Point, Vector};

use crate::msg::{Header, OperatingState, PoseStamped, Time, TwistStamped};

/// Longest `frame_id` accepted, bytes; a longer one marks a sample as oversized.
pub const MAX_FRAME_ID_BYTES: usize = 256;
/// Longest `operating_state.state` accepted, bytes.
pub const MAX_STATE_BYTES: usize = 32;
/// Force commands remembered for matching their echo on `setpoint_cf`.
pub const SENT_STAMPS: usize = 256;

/// Why a sample was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// Not decodable as the topic's type.
    Malformed,
    /// A string over its bound.
    Oversized,
    /// A NaN or infinite value.
    NonFinite,
}

/// A rejected sample: the kind and the reason in words.
pub type Rejected = (Rejection, String);

/// Counts over the link's life.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinkStats {
    /// Samples accepted (`measured_cp`, `measured_cv`, `operating_state`).
    pub accepted: u64,
    /// Samples rejected: malformed (not decodable as the topic's type), oversized or
    /// non-finite.
    pub rejected: u64,
    /// Of which malformed.
    pub malformed: u64,
    /// Of which oversized.
    pub oversized: u64,
    /// Of which non-finite.
    pub non_finite: u64,
    /// Why the first one was rejected.
    pub first_rejection: Option<String>,
    /// `servo_cf` messages published.
    pub commands: u64,
    /// `servo_cf` writes refused.
    pub write_failures: u64,
    /// Echoes on `setpoint_cf` matched to a command vguide sent.
    pub echoes: u64,
    /// Zero wrenches the link thread sent because the servo loop had gone silent.
    pub silences: u64,
}

impl LinkStats {
    /// Counts a rejected sample.
    pub fn reject(&mut self, (kind, why): Rejected) {
        self.rejected += 1;
        *match kind {
            Rejection::Malformed => &mut self.malformed,
            Rejection::Oversized => &mut self.oversized,
            Rejection::NonFinite => &mut self.non_finite,
        } += 1;
        if self.first_rejection.is_none() {
            self.first_rejection = Some(why);
        }
    }

    /// One line for the end-of-session notes.
    pub fn summary(&self, namespace: &str) -> String {
        let mut line = format!(
            "crtk {namespace}: {} samples accepted, {} rejected ({} malformed, {} oversized, {} non-finite), {} servo_cf published ({} refused, {} zeroed by the link after the loop went silent), {} echoed on setpoint_cf",
            self.accepted,
            self.rejected,
            self.malformed,
            self.oversized,
            self.non_finite,
            self.commands,
            self.write_failures,
            self.silences,
            self.echoes
        );
        if let Some(why) = &self.first_rejection {
            line.push_str(&format!("; first rejection: {why}"));
        }
        line
    }
}

/// Checks a header's size.
pub fn check_header(header: &Header, topic: &str) -> Result<(), Rejected> {
    if header.frame_id.len() > MAX_FRAME_ID_BYTES {
        return Err(oversized(format!(
            "{topic}: oversized frame_id of {} bytes (at most {MAX_FRAME_ID_BYTES})",
            header.frame_id.len()
        )));
    }
    Ok(())
}

fn oversized(why: String) -> Rejected {
    (Rejection::Oversized, why)
}

fn non_finite(why: String) -> Rejected {
    (Rejection::NonFinite, why)
}

/// The position of a `measured_cp`, m, if the sample is acceptable.
pub fn position_of(m: &PoseStamped, topic: &str) -> Result<Point, Rejected> {
    check_header(&m.header, topic)?;
    let p = m.pose.position.to_point();
    if p.iter().all(|c| c.is_finite()) {
        Ok(p)
    } else {
        Err(non_finite(format!(
            "{topic}: non-finite position {:?}",
            p.coords.as_slice()
        )))
    }
}

/// The linear velocity of a `measured_cv`, m/s, if the sample is acceptable.
pub fn velocity_of(m: &TwistStamped, topic: &str) -> Result<Vector, Rejected> {
    check_header(&m.header, topic)?;
    let v = m.twist.linear.to_vector();
    if v.iter().all(|c| c.is_finite()) {
        Ok(v)
    } else {
        Err(non_finite(format!(
            "{topic}: non-finite velocity {:?}",
            v.as_slice()
        )))
    }
}

/// The device's reported state.
#[derive(Debug, Clone, PartialEq)]
pub struct DeviceState {
    /// `DISABLED`, `ENABLED`, `PAUSED`, `FAULT`.
    pub state: String,
    /// `is_homed`.
    pub homed: bool,
}

impl DeviceState {
    /// True when force may be sent.
    pub fn allows_force(&self, require_homed: bool) -> bool {
        self.state == "ENABLED" && (self.homed || !require_homed)
    }
}

/// The state of an `operating_state` sample, if acceptable.
pub fn state_of(m: &OperatingState, topic: &str) -> Result<DeviceState, Rejected> {
    check_header(&m.header, topic)?;
    if m.state.len() > MAX_STATE_BYTES {
        return Err(oversized(format!(
            "{topic}: oversized state string of {} bytes (at most {MAX_STATE_BYTES})",
            m.state.len()
        )));
    }
    Ok(DeviceState {
        state: m.state.clone(),
        homed: m.is_homed,
    })
}

/// The stamps of the force commands sent, and when, on vguide's clock: a fixed ring.
#[derive(Debug, Clone)]
pub struct SentStamps {
    ring: [(Time, Duration); SENT_STAMPS],
    next: usize,
}

impl Default for SentStamps {
    fn default() -> Self {
        Self {
            ring: [(Time::default(), Duration::ZERO); SENT_STAMPS],
            next: 0,
        }
    }
}

impl SentStamps {
    /// Remembers a command's stamp and its send time.
    pub fn push(&mut self, stamp: Time, sent_at: Duration) {
        self.ring[self.next % SENT_STAMPS] = (stamp, sent_at);
        self.next += 1;
    }

    /// The send time of the command with this stamp, if it is among the last
    /// [`SENT_STAMPS`].
    pub fn sent_at(&self, stamp: Time) -> Option<Duration> {
        if stamp == Time::default() {
            return None;
        }
        self.ring
            .iter()
            .find(|(s, _)| *s == stamp)
            .map(|(_, at)| *at)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::Pose;

    #[test]
    fn oversized_and_non_finite_samples_are_refused_with_the_reason() {
        let mut m = PoseStamped::default();
        assert!(position_of(&m, "t").is_ok());
        m.header.frame_id = "x".repeat(MAX_FRAME_ID_BYTES + 1);
        let (kind, e) = position_of(&m, "/arm/measured_cp").unwrap_err();
        assert_eq!(kind, Rejection::Oversized);
        assert!(e.contains("257 bytes") && e.contains("at most 256"), "{e}");
        m.header.frame_id.clear();
        m.pose = Pose::default();
        m.pose.position.y = f64::NAN;
        let (kind, e) = position_of(&m, "t").unwrap_err();
        assert_eq!(kind, Rejection::NonFinite);
        assert!(e.contains("non-finite"), "{e}");
    }

    #[test]
    fn only_enabled_and_homed_allows_force() {
        let s = |state: &str, homed| DeviceState {
            state: state.into(),
            homed,
        };
        assert!(s("ENABLED", true).allows_force(true));
        assert!(!s("ENABLED", false).allows_force(true));
        assert!(s("ENABLED", false).allows_force(false));
        for other in ["DISABLED", "PAUSED", "FAULT", "enabled", ""] {
            assert!(!s(other, true).allows_force(false), "{other}");
        }
    }

    #[test]
    fn echoes_match_only_stamps_that_were_sent_recently() {
        let mut sent = SentStamps::default();
        let stamp = |n| Time { sec: 1, nanosec: n };
        for n in 0..(SENT_STAMPS as u32 + 10) {
            sent.push(stamp(n + 1), Duration::from_millis(u64::from(n)));
        }
        assert_eq!(sent.sent_at(stamp(1)), None, "overwritten");
        assert_eq!(
            sent.sent_at(stamp(SENT_STAMPS as u32 + 10)),
            Some(Duration::from_millis(SENT_STAMPS as u64 + 9))
        );
        assert_eq!(sent.sent_at(Time::default()), None);
    }
}
