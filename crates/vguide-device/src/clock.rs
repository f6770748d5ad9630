//! Time sources: the monotonic clock with absolute-deadline sleeps for the servo loop, and a
//! fake clock that makes loop logic deterministic in tests.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// A monotonic time source that can sleep until an absolute deadline.
pub trait Clock: Send + Sync {
    /// Time since an arbitrary fixed origin.
    fn now(&self) -> Duration;
    /// Blocks until `deadline` (absolute, same origin as [`now`](Clock::now)).
    fn sleep_until(&self, deadline: Duration);
}

/// `CLOCK_MONOTONIC` with `clock_nanosleep(TIMER_ABSTIME)`, optionally finishing each wait
/// with a short spin for lower jitter.
#[derive(Debug, Clone, Copy, Default)]
pub struct MonotonicClock {
    /// Wake this much early and spin the rest of the way.
    pub spin: Duration,
}

fn timespec(d: Duration) -> libc::timespec {
    libc::timespec {
        tv_sec: d.as_secs() as libc::time_t,
        tv_nsec: d.subsec_nanos() as libc::c_long,
    }
}

impl Clock for MonotonicClock {
    fn now(&self) -> Duration {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid out-pointer; CLOCK_MONOTONIC always exists on Linux.
        unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
        Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
    }

    fn sleep_until(&self, deadline: Duration) {
        let wake = deadline.saturating_sub(self.spin);
        let ts = timespec(wake);
        loop {
            // SAFETY: `ts` is a valid timespec; a null remainder is allowed with TIMER_ABSTIME.
            let rc = unsafe {
                libc::clock_nanosleep(
                    libc::CLOCK_MONOTONIC,
                    libc::TIMER_ABSTIME,
                    &ts,
                    std::ptr::null_mut(),
                )
            };
            if rc != libc::EINTR {
                break;
            }
        }
        while self.now() < deadline {
            std::hint::spin_loop();
        }
    }
}

/// A clock that moves only when told to; `sleep_until` jumps straight to the deadline.
#[derive(Debug, Clone, Default)]
pub struct FakeClock {
    nanos: Arc<AtomicU64>,
}

impl FakeClock {
    /// A fake clock at zero.
    pub fn new() -> Self {
        Self::default()
    }
    /// Moves the clock forward.
    pub fn advance(&self, by: Duration) {
        self.nanos.fetch_add(by.as_nanos() as u64, Ordering::SeqCst);
    }
    /// Sets the time.
    pub fn set(&self, to: Duration) {
        self.nanos.store(to.as_nanos() as u64, Ordering::SeqCst);
    }
}

impl Clock for FakeClock {
    fn now(&self) -> Duration {
        Duration::from_nanos(self.nanos.load(Ordering::SeqCst))
    }
    fn sleep_until(&self, deadline: Duration) {
        self.nanos
            .fetch_max(deadline.as_nanos() as u64, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_monotonic_clock_never_wakes_early_with_or_without_a_spin() {
        // Not a deadline test: waking late is allowed (and reported elsewhere); waking
        // before the deadline is a bug, whatever the machine's load.
        for spin in [Duration::ZERO, Duration::from_micros(500)] {
            let clock = MonotonicClock { spin };
            let a = clock.now();
            assert!(a > Duration::ZERO, "CLOCK_MONOTONIC has run since boot");
            for k in 1..=20u64 {
                let deadline = clock.now() + Duration::from_micros(300 * k);
                clock.sleep_until(deadline);
                assert!(clock.now() >= deadline, "woke before the deadline");
            }
            assert!(clock.now() > a);
        }
    }

    #[test]
    fn the_fake_clock_moves_only_when_told() {
        let c = FakeClock::new();
        assert_eq!(c.now(), Duration::ZERO);
        c.advance(Duration::from_millis(3));
        c.set(Duration::from_millis(10));
        assert_eq!(c.now(), Duration::from_millis(10));
        c.sleep_until(Duration::from_millis(4));
        assert_eq!(
            c.now(),
            Duration::from_millis(10),
            "a past deadline does not move it"
        );
        c.sleep_until(Duration::from_millis(12));
        assert_eq!(c.now(), Duration::from_millis(12));
    }

    /// CPU time of the calling thread.
    fn thread_cpu() -> Duration {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid out-pointer.
        unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
    }

    #[test]
    fn the_monotonic_clock_sleeps_in_the_kernel_and_spins_only_its_spin() {
        // Not a deadline test: it checks where the time goes. A wait of 60 ms with a 1 ms
        // spin sleeps in the kernel for 59 ms, so the thread uses far less CPU than the
        // wait; a clock that spun the whole way (a zeroed or wrong timespec) would use it
        // all.
        let clock = MonotonicClock {
            spin: Duration::from_millis(1),
        };
        let wait = Duration::from_millis(60);
        let cpu0 = thread_cpu();
        let deadline = clock.now() + wait;
        clock.sleep_until(deadline);
        let cpu = thread_cpu() - cpu0;
        assert!(clock.now() >= deadline);
        assert!(
            cpu < wait / 3,
            "{cpu:?} of CPU for a {wait:?} wait: it spun"
        );
    }

    #[test]
    fn the_timespec_carries_seconds_and_nanoseconds() {
        let ts = timespec(Duration::new(7, 123_456_789));
        assert_eq!((ts.tv_sec, ts.tv_nsec), (7, 123_456_789));
    }
}
