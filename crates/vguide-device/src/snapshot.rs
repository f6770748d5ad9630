//! The latest-state snapshot: the servo thread publishes every tick's record, and any
//! number of readers take the newest one at any rate. A sequence lock over atomic words:
//! the writer never waits, never locks and never allocates; a reader retries only if the
//! writer was mid-store while it read.
//!
//! Written here rather than taken from a crate: the seqlock crates read the payload through
//! `UnsafeCell` with volatile reads (formally a data race), and the triple-buffer crates
//! serve a single reader. A record of `f64` columns fits atomic words exactly.

use std::sync::atomic::{AtomicU64, Ordering, fence};

use crate::record::{COLUMN_COUNT, TickRecord};

/// The newest tick, readable from any thread.
#[derive(Debug)]
pub struct Snapshot {
    seq: AtomicU64,
    words: [AtomicU64; COLUMN_COUNT],
}

impl Default for Snapshot {
    fn default() -> Self {
        Self {
            seq: AtomicU64::new(0),
            words: std::array::from_fn(|_| AtomicU64::new(f64::NAN.to_bits())),
        }
    }
}

impl Snapshot {
    /// Publishes a record. One writer only (the servo thread).
    pub fn publish(&self, record: &TickRecord) {
        let seq = self.seq.load(Ordering::Relaxed);
        self.seq.store(seq.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        for (word, value) in self.words.iter().zip(record.values()) {
            word.store(value.to_bits(), Ordering::Relaxed);
        }
        self.seq.store(seq.wrapping_add(2), Ordering::Release);
    }

    /// The newest record and how many have been published (`None` before the first).
    pub fn read(&self) -> Option<(TickRecord, u64)> {
        loop {
            let before = self.seq.load(Ordering::Acquire);
            if before % 2 == 1 {
                std::hint::spin_loop();
                continue;
            }
            let mut values = [0.0; COLUMN_COUNT];
            for (v, word) in values.iter_mut().zip(&self.words) {
                *v = f64::from_bits(word.load(Ordering::Relaxed));
            }
            fence(Ordering::Acquire);
            if self.seq.load(Ordering::Relaxed) == before {
                return (before > 0).then(|| (TickRecord::from_values(&values), before / 2));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readers_never_see_a_torn_record() {
        // The writer publishes records whose every column equals the tick number; a torn
        // read would mix two tick numbers.
        let snap = std::sync::Arc::new(Snapshot::default());
        assert!(snap.read().is_none());
        let writer = {
            let snap = snap.clone();
            std::thread::spawn(move || {
                for k in 1..=200_000u64 {
                    let mut v = [k as f64; COLUMN_COUNT];
                    v[27] = 0.0;
                    v[28] = 0.0;
                    snap.publish(&TickRecord::from_values(&v));
                }
            })
        };
        let mut last = 0;
        while !writer.is_finished() {
            if let Some((r, n)) = snap.read() {
                assert_eq!(r.xm.x, r.t);
                assert_eq!(r.compute_us, r.t);
                assert_eq!(r.t as u64, n, "the count matches the record");
                assert!(n >= last, "the count never goes back");
                last = n;
            }
        }
        writer.join().unwrap();
        assert_eq!(snap.read().unwrap().1, 200_000);
    }
}
