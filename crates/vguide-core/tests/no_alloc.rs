//! The per-tick path allocates nothing: a counting global allocator around steady ticks
//! on a circle and on a large polyline, for every fixture.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use vguide_core::prelude::*;

struct Counting;

thread_local! {
    // Per thread, so that tests running in parallel do not count each other.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the slot may already be gone while a thread shuts down.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn fixtures() -> Vec<Fixture> {
    let speed_loop = |speed_guidance| SpeedLoopParams {
        speed_guidance,
        k_pf: 5.0,
        f_push: 0.3,
    };
    let passive = |speed_guidance| PassiveParams {
        speed_guidance,
        ..PassiveParams::TABLE_I
    };
    vec![
        Fixture::None,
        Fixture::Free,
        Fixture::Impedance(speed_loop(true)),
        Fixture::Impedance(speed_loop(false)),
        Fixture::Active(speed_loop(true)),
        Fixture::Active(speed_loop(false)),
        Fixture::Passive(passive(true)),
        Fixture::Passive(passive(false)),
    ]
}

fn paths() -> Vec<Path> {
    let r = 0.05;
    let n = 100_000;
    let ring: Vec<Point> = (0..n)
        .map(|i| {
            let th = std::f64::consts::TAU * i as f64 / n as f64;
            Point::new(r * th.cos(), r * th.sin(), 0.0)
        })
        .collect();
    vec![
        Circle::new(Point::origin(), r, Vector::z()).unwrap().into(),
        Polyline::new(ring, true).unwrap().into(),
        Helix::new(Point::origin(), Vector::z(), r, 0.01, 3.0)
            .unwrap()
            .into(),
    ]
}

#[test]
fn steady_ticks_allocate_nothing() {
    for path in paths() {
        for fixture in fixtures() {
            let mut c = vguide_testkit::ControllerBuilder::on(path.clone())
                .fixture(fixture)
                .max_force(3.0)
                .build();
            let dt = 1e-3;
            let sample = |k: usize| {
                let th = 0.2 * k as f64 * dt * 5.0;
                MasterSample {
                    position: Point::new(0.051 * th.cos(), 0.051 * th.sin(), 0.001),
                    velocity: Vector::new(-th.sin(), th.cos(), 0.0) * 0.05,
                }
            };
            // The first tick acquires the path globally (the BVH query may use scratch space).
            c.tick(&sample(0), dt);
            let before = allocations();
            for k in 1..2000 {
                let out = c.tick(&sample(k), dt);
                assert!(out.fault.is_none());
            }
            let after = allocations();
            assert_eq!(
                after - before,
                0,
                "{fixture:?} on {path:?} allocated {} times",
                after - before
            );
        }
    }
}

#[test]
fn the_counter_counts() {
    let before = allocations();
    let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
    assert!(allocations() > before);
    drop(v);
}
