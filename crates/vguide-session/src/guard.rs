//! What the runtime owns besides the loop: signal handlers and the panic hook. Both only
//! set a session's stop flag; the servo loop then commands zero force and disables the
//! device on its own thread, so every way the process ends passes through zero force.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, Once};

use signal_hook::SigId;

use crate::error::SessionError;

/// The signals that stop a session: Ctrl-C, `kill`, and the terminal closing.
pub const STOP_SIGNALS: [i32; 3] = [
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
    signal_hook::consts::SIGHUP,
];

/// Stop flags of the running sessions, and whether any thread has panicked.
static RUNNING: Mutex<Vec<Arc<AtomicBool>>> = Mutex::new(Vec::new());
static PANICKED: AtomicBool = AtomicBool::new(false);
static HOOK: Once = Once::new();

/// Signal handlers for one session, removed when dropped.
pub struct Guard {
    ids: Vec<SigId>,
    stop: Arc<AtomicBool>,
}

/// True once any thread of the process has panicked since the hook was installed.
pub fn panicked() -> bool {
    PANICKED.load(Ordering::SeqCst)
}

fn install_panic_hook() {
    HOOK.call_once(|| {
        let default_hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            PANICKED.store(true, Ordering::SeqCst);
            if let Ok(running) = RUNNING.try_lock() {
                for stop in running.iter() {
                    stop.store(true, Ordering::SeqCst);
                }
            }
            default_hook(info);
        }));
    });
}

impl Guard {
    /// Registers `stop` with the panic hook and, with `signals`, with the stop signals.
    pub fn new(stop: Arc<AtomicBool>, signals: bool) -> Result<Self, SessionError> {
        install_panic_hook();
        let mut ids = Vec::new();
        if signals {
            for signal in STOP_SIGNALS {
                let id = signal_hook::flag::register(signal, stop.clone()).map_err(|source| {
                    SessionError::Io {
                        what: "installing signal handlers".into(),
                        source,
                    }
                })?;
                ids.push(id);
            }
        }
        if let Ok(mut running) = RUNNING.lock() {
            running.push(stop.clone());
        }
        Ok(Self { ids, stop })
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        for id in self.ids.drain(..) {
            signal_hook::low_level::unregister(id);
        }
        if let Ok(mut running) = RUNNING.lock() {
            running.retain(|s| !Arc::ptr_eq(s, &self.stop));
        }
    }
}
