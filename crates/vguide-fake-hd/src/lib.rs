//! # vguide-fake-hd — a test double of OpenHaptics' `libHD.so`
//!
//! This is **not** OpenHaptics and drives no hardware. It exports the HD API functions
//! vguide binds, with the same C signatures and constant values, over a simulated 1-D-per-
//! axis point mass, so that vguide's real `dlopen` and FFI path runs in CI. It behaves
//! like the real library on the points vguide relies on:
//!
//! - `hdStartScheduler` starts a scheduler thread of its own that calls every scheduled
//!   callback at the rate set by `hdSetSchedulerRate`, until a callback returns
//!   `HD_CALLBACK_DONE` or is unscheduled;
//! - `hdBeginFrame` / `hdEndFrame` bracket a servo frame: the force set in a frame is applied
//!   at its end, over one scheduler period; `hdBeginFrame` twice pushes `HD_ILLEGAL_BEGIN`;
//! - errors go on a stack that `hdGetError` pops, most recent first (`HD_SUCCESS` when empty);
//! - positions are in mm, velocities in mm/s, forces in N;
//! - a force above the nominal maximum is clamped and pushes `HD_EXCEEDED_MAX_FORCE`.
//!
//! A simulated hand holds the stylus: a spring (60 N/m, 1 N·s/m) to a point going round a
//! 50 mm circle in the x–y plane at 50 mm/s, starting at (50, 0, 0) mm. Set
//! `VGUIDE_FAKE_HAND=none` to let go.
//!
//! Fault injection, read by `hdInitDevice`:
//! - `VGUIDE_FAKE_HD_FAIL_INIT=1`: `hdInitDevice` fails with `HD_COMM_CONFIG_ERROR`;
//! - `VGUIDE_FAKE_HD_FAULT=NAME@FRAME[,NAME@FRAME...]`: at the end of that frame, push the
//!   error `NAME` (e.g. `HD_COMM_ERROR@1500`, `HD_WARM_MOTORS@800`,
//!   `HD_EXCEEDED_MAX_VELOCITY@600`). After `HD_COMM_ERROR` or `HD_DEVICE_FAULT` every
//!   later frame fails the same way and the device stops moving. `NAN_POSITION@FRAME` makes
//!   every later position read NaN, with no error (corrupt data, not a reported fault).

#![allow(clippy::missing_safety_doc)]

use std::ffi::{CStr, c_char, c_ulong, c_void};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

mod codes;
use codes::*;

const MAX_FORCE_N: f64 = 3.3;
const CONTINUOUS_FORCE_N: f64 = 0.88;
const WORKSPACE_MM: [f64; 6] = [-80.0, -60.0, -35.0, 80.0, 60.0, 35.0];
const MASS_KG: f64 = 0.08;
const DAMPING: f64 = 0.5;

/// `HDErrorInfo`, returned by value.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct HDErrorInfo {
    error_code: u32,
    internal_error_code: i32,
    h_hd: u32,
}

type Callback = unsafe extern "C" fn(*mut c_void) -> u32;

struct Scheduled {
    handle: c_ulong,
    callback: Callback,
    data: usize,
}

#[derive(Default)]
struct Physics {
    position_m: [f64; 3],
    velocity: [f64; 3],
    t: f64,
}

struct State {
    initialized: bool,
    dead: Option<u32>,
    errors: Vec<HDErrorInfo>,
    force_enabled: bool,
    in_frame: bool,
    frames: u64,
    rate_hz: f64,
    commanded: [f64; 3],
    physics: Physics,
    hand: bool,
    faults: Vec<(u32, u64)>,
    nan_position: bool,
    callbacks: Vec<Scheduled>,
    next_handle: c_ulong,
    last_frame: Option<Instant>,
    instantaneous_rate: f64,
}

impl State {
    const fn new() -> Self {
        Self {
            initialized: false,
            dead: None,
            errors: Vec::new(),
            force_enabled: false,
            in_frame: false,
            frames: 0,
            rate_hz: 1000.0,
            commanded: [0.0; 3],
            physics: Physics {
                position_m: [0.05, 0.0, 0.0],
                velocity: [0.0; 3],
                t: 0.0,
            },
            hand: true,
            faults: Vec::new(),
            nan_position: false,
            callbacks: Vec::new(),
            next_handle: 1,
            last_frame: None,
            instantaneous_rate: 0.0,
        }
    }
    fn push(&mut self, code: u32) {
        self.errors.push(HDErrorInfo {
            error_code: code,
            internal_error_code: 0,
            h_hd: 0,
        });
    }
}

static STATE: Mutex<State> = Mutex::new(State::new());
static SCHEDULER: Mutex<Option<(Arc<AtomicBool>, JoinHandle<()>)>> = Mutex::new(None);

fn state() -> MutexGuard<'static, State> {
    STATE.lock().unwrap_or_else(|p| p.into_inner())
}

/// Advances the mass by `dt` under the applied force and the simulated hand.
fn step(s: &mut State, force: [f64; 3], dt: f64) {
    let n = 10;
    let h = dt / n as f64;
    for _ in 0..n {
        let p = &mut s.physics;
        // 50 mm/s on a 50 mm radius: 1 rad/s.
        let (omega, r) = (1.0, 0.05);
        let target = [r * (omega * p.t).cos(), r * (omega * p.t).sin(), 0.0];
        let target_v = [
            -r * omega * (omega * p.t).sin(),
            r * omega * (omega * p.t).cos(),
            0.0,
        ];
        for i in 0..3 {
            let hand = if s.hand {
                60.0 * (target[i] - p.position_m[i]) + 1.0 * (target_v[i] - p.velocity[i])
            } else {
                0.0
            };
            let a = (force[i] + hand - DAMPING * p.velocity[i]) / MASS_KG;
            p.velocity[i] += a * h;
            p.position_m[i] += p.velocity[i] * h;
        }
        p.t += h;
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn hdInitDevice(_name: *const c_char) -> u32 {
    let mut s = state();
    s.hand = std::env::var("VGUIDE_FAKE_HAND").map_or(true, |v| v != "none");
    if std::env::var("VGUIDE_FAKE_HD_FAIL_INIT").is_ok_and(|v| v == "1") {
        s.push(HD_COMM_CONFIG_ERROR);
        return HD_INVALID_HANDLE;
    }
    if s.initialized {
        s.push(HD_DEVICE_ALREADY_INITIATED);
        return HD_INVALID_HANDLE;
    }
    s.faults.clear();
    if let Ok(spec) = std::env::var("VGUIDE_FAKE_HD_FAULT") {
        for item in spec.split(',').filter(|i| !i.is_empty()) {
            let parsed = item
                .split_once('@')
                .and_then(|(n, f)| Some((code_by_name(n)?, f.parse::<u64>().ok()?)));
            match parsed {
                Some(f) => s.faults.push(f),
                None => {
                    s.push(HD_INVALID_VALUE);
                    return HD_INVALID_HANDLE;
                }
            }
        }
    }
    s.initialized = true;
    s.dead = None;
    s.nan_position = false;
    s.frames = 0;
    s.force_enabled = false;
    s.commanded = [0.0; 3];
    s.physics = Physics {
        position_m: [0.05, 0.0, 0.0],
        velocity: [0.0; 3],
        t: 0.0,
    };
    0
}

#[unsafe(no_mangle)]
pub extern "C" fn hdDisableDevice(_h: u32) {
    let mut s = state();
    s.initialized = false;
    s.force_enabled = false;
}

#[unsafe(no_mangle)]
pub extern "C" fn hdMakeCurrentDevice(h: u32) {
    if h != 0 {
        state().push(HD_BAD_HANDLE);
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn hdGetError() -> HDErrorInfo {
    state().errors.pop().unwrap_or(HDErrorInfo {
        error_code: HD_SUCCESS,
        internal_error_code: 0,
        h_hd: 0,
    })
}

#[unsafe(no_mangle)]
pub extern "C" fn hdGetErrorString(code: u32) -> *const c_char {
    let text: &'static CStr = match code {
        HD_SUCCESS => c"No error (test double)",
        HD_INVALID_ENUM => c"Invalid enumeration (test double)",
        HD_INVALID_VALUE => c"Invalid value (test double)",
        HD_BAD_HANDLE => c"Invalid device handle (test double)",
        HD_WARM_MOTORS => c"Motors are warm: allow them to cool (test double)",
        HD_EXCEEDED_MAX_FORCE => c"Exceeded maximum force (test double)",
        HD_EXCEEDED_MAX_FORCE_IMPULSE => c"Exceeded maximum force impulse (test double)",
        HD_EXCEEDED_MAX_VELOCITY => c"Exceeded maximum velocity (test double)",
        HD_FORCE_ERROR => c"Force error (test double)",
        HD_DEVICE_FAULT => c"Device fault (test double)",
        HD_COMM_ERROR => c"Communication error (test double)",
        HD_COMM_CONFIG_ERROR => {
            c"Communication configuration error: failed to initialise (test double)"
        }
        HD_ILLEGAL_BEGIN => c"Illegal begin frame (test double)",
        HD_ILLEGAL_END => c"Illegal end frame (test double)",
        HD_FRAME_ERROR => c"Frame error (test double)",
        _ => c"Unknown error (test double)",
    };
    text.as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn hdBeginFrame(_h: u32) {
    let mut s = state();
    if !s.initialized {
        s.push(HD_BAD_HANDLE);
        return;
    }
    if s.in_frame {
        s.push(HD_ILLEGAL_BEGIN);
        return;
    }
    s.in_frame = true;
}

#[unsafe(no_mangle)]
pub extern "C" fn hdEndFrame(_h: u32) {
    let mut s = state();
    if !s.in_frame {
        s.push(HD_ILLEGAL_END);
        return;
    }
    s.in_frame = false;
    s.frames += 1;
    let now = Instant::now();
    if let Some(last) = s.last_frame {
        let dt = now.duration_since(last).as_secs_f64();
        if dt > 0.0 {
            s.instantaneous_rate = 1.0 / dt;
        }
    }
    s.last_frame = Some(now);
    if let Some(code) = s.dead {
        s.push(code);
        return;
    }
    let mut force = if s.force_enabled {
        s.commanded
    } else {
        [0.0; 3]
    };
    let norm = force.iter().map(|f| f * f).sum::<f64>().sqrt();
    if norm > MAX_FORCE_N {
        force.iter_mut().for_each(|f| *f *= MAX_FORCE_N / norm);
        s.push(HD_EXCEEDED_MAX_FORCE);
    }
    let dt = 1.0 / s.rate_hz;
    step(&mut s, force, dt);
    let frame = s.frames;
    let due: Vec<u32> = s
        .faults
        .iter()
        .filter(|(_, at)| *at == frame)
        .map(|(c, _)| *c)
        .collect();
    for code in due {
        if code == FAKE_NAN_POSITION {
            s.nan_position = true;
            continue;
        }
        s.push(code);
        if code == HD_COMM_ERROR || code == HD_DEVICE_FAULT {
            s.dead = Some(code);
        }
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn hdEnable(cap: u32) {
    let mut s = state();
    match cap {
        HD_FORCE_OUTPUT => s.force_enabled = true,
        0x4001 | 0x4003 => {}
        _ => s.push(HD_INVALID_ENUM),
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn hdDisable(cap: u32) {
    let mut s = state();
    match cap {
        HD_FORCE_OUTPUT => {
            s.force_enabled = false;
            s.commanded = [0.0; 3];
        }
        0x4001 | 0x4003 => {}
        _ => s.push(HD_INVALID_ENUM),
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn hdIsEnabled(cap: u32) -> u8 {
    u8::from(cap == HD_FORCE_OUTPUT && state().force_enabled)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn hdGetDoublev(what: u32, out: *mut f64) {
    let mut s = state();
    let values: Vec<f64> = match what {
        HD_CURRENT_POSITION if s.nan_position => vec![f64::NAN; 3],
        HD_CURRENT_POSITION => s.physics.position_m.iter().map(|p| p * 1e3).collect(),
        HD_CURRENT_VELOCITY => s.physics.velocity.iter().map(|v| v * 1e3).collect(),
        HD_CURRENT_FORCE => s.commanded.to_vec(),
        HD_NOMINAL_MAX_FORCE => vec![MAX_FORCE_N],
        HD_NOMINAL_MAX_CONTINUOUS_FORCE => vec![CONTINUOUS_FORCE_N],
        HD_MAX_WORKSPACE_DIMENSIONS | HD_USABLE_WORKSPACE_DIMENSIONS => WORKSPACE_MM.to_vec(),
        HD_UPDATE_RATE => vec![s.rate_hz],
        HD_INSTANTANEOUS_UPDATE_RATE => vec![s.instantaneous_rate],
        _ => {
            s.push(HD_INVALID_ENUM);
            return;
        }
    };
    if s.dead.is_some() && (what == HD_CURRENT_POSITION || what == HD_CURRENT_VELOCITY) {
        let code = s.dead.unwrap_or(HD_COMM_ERROR);
        s.push(code);
    }
    for (i, v) in values.into_iter().enumerate() {
        // SAFETY: the caller allocates an array large enough for the parameter (HD API).
        unsafe { *out.add(i) = v };
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn hdGetIntegerv(what: u32, out: *mut i32) {
    let mut s = state();
    let v = match what {
        HD_CURRENT_BUTTONS => 0,
        HD_UPDATE_RATE => s.rate_hz.round() as i32,
        HD_INSTANTANEOUS_UPDATE_RATE => s.instantaneous_rate.round() as i32,
        _ => {
            s.push(HD_INVALID_ENUM);
            return;
        }
    };
    // SAFETY: the caller passes room for one HDint.
    unsafe { *out = v };
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn hdSetDoublev(what: u32, values: *const f64) {
    let mut s = state();
    if what != HD_CURRENT_FORCE {
        s.push(HD_INVALID_ENUM);
        return;
    }
    // SAFETY: the caller passes three doubles for HD_CURRENT_FORCE.
    let f = unsafe { [*values, *values.add(1), *values.add(2)] };
    if f.iter().any(|v| !v.is_finite()) {
        s.push(HD_INVALID_VALUE);
        return;
    }
    s.commanded = f;
}

#[unsafe(no_mangle)]
pub extern "C" fn hdGetString(what: u32) -> *const c_char {
    match what {
        HD_DEVICE_MODEL_TYPE => c"vguide fake PHANToM (test double)".as_ptr(),
        HD_DEVICE_SERIAL_NUMBER => c"FAKE-HD-0001".as_ptr(),
        _ => {
            state().push(HD_INVALID_ENUM);
            std::ptr::null()
        }
    }
}

#[unsafe(no_mangle)]
pub extern "C" fn hdSetSchedulerRate(hz: c_ulong) {
    let mut s = state();
    if !(100..=10_000).contains(&hz) {
        s.push(HD_INVALID_VALUE);
        return;
    }
    s.rate_hz = hz as f64;
}

#[unsafe(no_mangle)]
pub extern "C" fn hdScheduleAsynchronous(
    cb: Callback,
    data: *mut c_void,
    _priority: u16,
) -> c_ulong {
    let mut s = state();
    let handle = s.next_handle;
    s.next_handle += 1;
    s.callbacks.push(Scheduled {
        handle,
        callback: cb,
        data: data as usize,
    });
    handle
}

#[unsafe(no_mangle)]
pub extern "C" fn hdUnschedule(handle: c_ulong) {
    state().callbacks.retain(|c| c.handle != handle);
}

#[unsafe(no_mangle)]
pub extern "C" fn hdGetSchedulerTimeStamp() -> f64 {
    state().physics.t
}

#[unsafe(no_mangle)]
pub extern "C" fn hdStartScheduler() {
    let mut slot = SCHEDULER.lock().unwrap_or_else(|p| p.into_inner());
    if slot.is_some() {
        return;
    }
    let running = Arc::new(AtomicBool::new(true));
    let flag = running.clone();
    let thread = std::thread::Builder::new()
        .name("fake-hd-scheduler".into())
        .spawn(move || {
            let mut next = Instant::now();
            while flag.load(Ordering::Acquire) {
                let period = Duration::from_secs_f64(1.0 / state().rate_hz);
                let now = Instant::now();
                if next > now {
                    std::thread::sleep(next - now);
                }
                next += period;
                // Call each callback without holding the state lock: callbacks call hd*.
                let pending: Vec<(c_ulong, Callback, usize)> = state()
                    .callbacks
                    .iter()
                    .map(|c| (c.handle, c.callback, c.data))
                    .collect();
                for (handle, cb, data) in pending {
                    // SAFETY: the client scheduled `cb` with `data` and keeps both valid
                    // until it unschedules the callback or the callback returns DONE.
                    let code = unsafe { cb(data as *mut c_void) };
                    if code == HD_CALLBACK_DONE {
                        state().callbacks.retain(|c| c.handle != handle);
                    }
                }
            }
        })
        .expect("spawn the fake scheduler thread");
    *slot = Some((running, thread));
}

#[unsafe(no_mangle)]
pub extern "C" fn hdStopScheduler() {
    let taken = SCHEDULER.lock().unwrap_or_else(|p| p.into_inner()).take();
    if let Some((running, thread)) = taken {
        running.store(false, Ordering::Release);
        let _ = thread.join();
    }
}
