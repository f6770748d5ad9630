//! Real-time scheduling where the process is allowed it.

/// Tries SCHED_FIFO at `priority` and pins the calling thread to `cpu`. Returns a one-line
/// warning for each thing that was not permitted (the thread then runs normally).
pub fn make_current_thread_realtime(priority: i32, cpu: Option<usize>) -> Vec<String> {
    let mut warnings = Vec::new();
    // SAFETY: plain libc calls on the current thread with valid arguments.
    unsafe {
        let param = libc::sched_param {
            sched_priority: priority,
        };
        let rc = libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param);
        if rc != 0 {
            warnings.push(format!(
                "warning: SCHED_FIFO priority {priority} not permitted ({}); the servo thread runs at normal priority",
                std::io::Error::from_raw_os_error(rc)
            ));
        }
        if let Some(cpu) = cpu {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
                warnings.push(format!(
                    "warning: pinning the servo thread to CPU {cpu} not permitted ({}); it may migrate",
                    std::io::Error::last_os_error()
                ));
            }
        }
    }
    warnings
}
