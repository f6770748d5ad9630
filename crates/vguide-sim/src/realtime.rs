//! The simulated device behind `vguide-device`'s [`HapticDevice`] trait, stepped in real
//! time: each read advances the dynamics to the clock's present with the last commanded
//! force and the scripted hand held. The hand's force is reported through a
//! [`ForceCell`] (the simulator's own channel), not through the device trait.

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
        self.enabled = true;
        Ok(())
    }

    fn disable(&mut self) -> Result<(), Self::Error> {
        self.enabled = false;
        self.force = Vector::zeros();
        Ok(())
    }

    fn read(&mut self) -> Result<DeviceSample, Self::Error> {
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
