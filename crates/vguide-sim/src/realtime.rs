//! The simulated device behind `vguide-device`'s [`HapticDevice`] trait, stepped in real
//! time: each read advances the dynamics to the clock's present with the last commanded
//! force and the scripted hand held. The hand's force is reported through a
//! [`ForceCell`] (the simulator's own channel), not through the device trait.
//!
//! The simulated world starts at the first enable or read, not when the device is built:
//! the time a session takes to open (its log, its threads: tens of milliseconds on a loaded
//! machine) passes before it, so the first sample is the initial state however late the
//! servo loop starts, and the hand's script starts with the loop.

use std::time::Duration;

use std::sync::Arc;
use thiserror::Error;

use vguide_core::path::{Path, Point, Vector};
use vguide_device::clock::Clock;
use vguide_device::device::{
    Capabilities, DeviceError, DeviceSample, ErrorKind, HapticDevice, Workspace,
};
use vguide_device::probe::ForceCell;

use crate::device::SimDevice;
use crate::input::HandInput;

/// Errors of the simulated device (it has none of its own; this exists for the trait).
#[derive(Debug, Error)]
#[error("simulated device: {0}")]
pub struct SimDeviceError(&'static str);

impl DeviceError for SimDeviceError {
    fn kind(&self) -> ErrorKind {
        ErrorKind::Fatal
    }
}

/// Longest integration sub-step, s.
const SUBSTEP_S: f64 = 1e-4;

/// A simulated master and hand, advanced by a clock.
pub struct SimulatedDevice<C: Clock> {
    device: SimDevice,
    hand: HandInput,
    path: Path,
    clock: C,
    /// Whether the world has started (at the first enable or read).
    started: bool,
    start: Duration,
    last: Duration,
    force: Vector,
    hand_force: Arc<ForceCell>,
    enabled: bool,
    max_force_n: f64,
    weight: Vector,
}

impl<C: Clock> SimulatedDevice<C> {
    /// A simulated device; the hand input may follow `path` (the `tangent` input).
    pub fn new(device: SimDevice, hand: HandInput, path: Path, clock: C, max_force_n: f64) -> Self {
        let now = clock.now();
        Self {
            device,
            hand,
            path,
            clock,
            started: false,
            start: now,
            last: now,
            force: Vector::zeros(),
            hand_force: Arc::new(ForceCell::default()),
            enabled: false,
            max_force_n,
            weight: Vector::zeros(),
        }
    }

    /// This device with the stylus's weight acting on it (`[device] weight`), N.
    pub fn with_weight(mut self, weight: Vector) -> Self {
        self.weight = weight;
        self
    }

    /// The target cell of a pointer-led hand (`[input] kind = "pointer"`), device frame, m.
    pub fn pointer(&self) -> Option<Arc<vguide_device::probe::VectorCell>> {
        self.hand.pointer()
    }

    /// The cell the hand's force is stored in at every read, for the servo loop's log.
    pub fn hand_force(&self) -> Arc<ForceCell> {
        self.hand_force.clone()
    }

    /// Starts the simulated world at the clock's present, unless it has started.
    fn start_world(&mut self) {
        if !self.started {
            self.started = true;
            self.start = self.clock.now();
            self.last = self.start;
        }
    }
}

impl<C: Clock> HapticDevice for SimulatedDevice<C> {
    type Error = SimDeviceError;

    fn capabilities(&self) -> Capabilities {
        Capabilities {
            model: "vguide simulated device".into(),
            nominal_max_force_n: self.max_force_n,
            continuous_max_force_n: self.max_force_n,
            workspace: Workspace {
                min: Point::new(-0.2, -0.2, -0.2),
                max: Point::new(0.2, 0.2, 0.2),
            },
            nominal_rate_hz: 1000.0,
        }
    }

    fn enable(&mut self) -> Result<(), Self::Error> {
        self.start_world();
        self.enabled = true;
        Ok(())
    }

    fn disable(&mut self) -> Result<(), Self::Error> {
        self.enabled = false;
        self.force = Vector::zeros();
        Ok(())
    }

    fn read(&mut self) -> Result<DeviceSample, Self::Error> {
        self.start_world();
        let now = self.clock.now();
        let elapsed = now.saturating_sub(self.last).as_secs_f64();
        if elapsed > 0.0 {
            let t = self.last.saturating_sub(self.start).as_secs_f64();
            let applied = if self.enabled {
                self.force
            } else {
                Vector::zeros()
            };
            let hand = self.hand.force_felt(
                t,
                &self.device.position(),
                &self.device.velocity(),
                &applied,
                &self.path,
            );
            self.hand_force.store(&hand);
            let steps = (elapsed / SUBSTEP_S).ceil().max(1.0) as usize;
            self.device
                .step(&(applied + hand + self.weight), elapsed, steps);
            self.last = now;
        }
        Ok(DeviceSample {
            position: self.device.position(),
            velocity: Some(self.device.velocity()),
            buttons: 0,
            timestamp: now,
        })
    }

    fn command_force(&mut self, force_n: Vector) -> Result<(), Self::Error> {
        self.force = force_n;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::device::DeviceParams;
    use vguide_core::path::Circle;
    use vguide_core::tracking::TrackingConfig;
    use vguide_device::clock::FakeClock;

    const MASS_KG: f64 = 0.06;
    const PUSH_N: f64 = 0.2;
    const HAND_START_S: f64 = 0.010;

    /// A free mass at rest on a circle of radius 5 cm, pushed along it from 10 ms on.
    fn device(clock: FakeClock) -> SimulatedDevice<FakeClock> {
        let params = DeviceParams {
            mass: MASS_KG,
            damping: 0.0,
            coulomb_friction: 0.0,
        };
        let device = SimDevice::new(params, Point::new(0.05, 0.0, 0.0), Vector::zeros()).unwrap();
        let path = Circle::new(Point::origin(), 0.05, Vector::z()).unwrap();
        let hand = HandInput::tangent(PUSH_N, HAND_START_S, TrackingConfig::default()).unwrap();
        SimulatedDevice::new(device, hand, path.into(), clock, 3.3)
    }

    #[test]
    fn the_world_starts_when_the_loop_starts_however_late_after_the_device_is_built() {
        let clock = FakeClock::new();
        let mut sim = device(clock.clone());
        // The session takes 50 ms to open after building the device: had the world started
        // then, the hand would have pushed for 40 ms (2.7 mm) before the first read.
        clock.advance(Duration::from_millis(50));
        sim.enable().unwrap();
        let start = Point::new(0.05, 0.0, 0.0);
        for _ in 0..=10 {
            let sample = sim.read().unwrap();
            assert_eq!(sample.position, start, "moved before the hand's start");
            clock.advance(Duration::from_millis(1));
        }
        // Reads at 11 .. 19 ms of the world's time, then the last at 20 ms.
        for _ in 0..9 {
            sim.read().unwrap();
            clock.advance(Duration::from_millis(1));
        }
        // The hand pushed a free mass from rest for 10 ms (each read steps with the force
        // felt at the start of its interval): y = (F/m) t² / 2 to the integration's error
        // (a 0.1 ms sub-step).
        let y = sim.read().unwrap().position.y;
        let expected = PUSH_N / MASS_KG * 0.010f64.powi(2) / 2.0;
        assert!(
            (y / expected - 1.0).abs() < 0.05,
            "y {y}, expected {expected}"
        );
    }
}
