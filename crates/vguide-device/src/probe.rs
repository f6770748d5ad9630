//! A lock-free cell for a vector shared between threads: a force measured beside the
//! device, for the log (a force/torque sensor on a real rig, or the simulator's hand), or a
//! target point set from outside (the trainer's mouse pointer). The producer stores the
//! latest value; the servo loop reads it once per tick. No locks, no allocation.

use std::sync::atomic::{AtomicU64, Ordering};

use vguide_core::path::Vector;

/// The latest vector stored (NaN until one is stored).
#[derive(Debug)]
pub struct VectorCell([AtomicU64; 3]);

/// The latest force seen by some sensor, N.
pub type ForceCell = VectorCell;

impl Default for VectorCell {
    fn default() -> Self {
        let nan = f64::NAN.to_bits();
        Self([
            AtomicU64::new(nan),
            AtomicU64::new(nan),
            AtomicU64::new(nan),
        ])
    }
}

impl VectorCell {
    /// Stores a vector (a force in N, a point's coordinates in m). Each component is stored on its own: a reader racing a store may
    /// see components of two consecutive values, which is fine for logging.
    pub fn store(&self, force_n: &Vector) {
        for (cell, v) in self.0.iter().zip(force_n.iter()) {
            cell.store(v.to_bits(), Ordering::Relaxed);
        }
    }

    /// Stores NaN: no value (a pointer let go).
    pub fn clear(&self) {
        self.store(&Vector::repeat(f64::NAN));
    }

    /// The latest value.
    pub fn load(&self) -> Vector {
        Vector::new(
            f64::from_bits(self.0[0].load(Ordering::Relaxed)),
            f64::from_bits(self.0[1].load(Ordering::Relaxed)),
            f64::from_bits(self.0[2].load(Ordering::Relaxed)),
        )
    }
}
