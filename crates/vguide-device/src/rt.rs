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

/// The CPU a real-time servo thread is pinned to: the last one.
pub fn servo_cpu() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get()) - 1
}

/// Keeps the calling thread off `cpu` (it may run on any other), so that helper threads
/// (a trainer's sockets) leave the servo thread's CPU to it. Does nothing on one CPU.
/// Returns a warning if not permitted.
pub fn keep_off_cpu(cpu: usize) -> Option<String> {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cpus < 2 {
        return None;
    }
    // SAFETY: plain libc calls on the current thread with a valid, zeroed set.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for other in (0..cpus).filter(|&c| c != cpu) {
            libc::CPU_SET(other, &mut set);
        }
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Some(format!(
                "warning: keeping a helper thread off CPU {cpu} not permitted ({})",
                std::io::Error::last_os_error()
            ));
        }
    }
    None
}
