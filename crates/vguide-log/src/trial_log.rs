//! Per-trial logs: a log queued for a trial opens at the loop's `TrialStart` mark and
//! closes at its `TrialEnd`, written beside the session's own log by the writer thread.
//! The writer also keeps the latched fault's message here for the session to show.

use std::path::PathBuf;
use std::sync::Mutex;

use serde_json::Value;
use vguide_device::servo::LogEvent;

use crate::writer::{LogError, LogHeader, Sink};

/// A per-trial log, written beside the session's log from a trial's start mark to its end
/// mark.
#[derive(Debug, Clone)]
pub struct TrialLog {
    /// The trial number of the marks.
    pub trial: u32,
    /// The file.
    pub path: PathBuf,
    /// Its header (metadata: subject, condition, trial).
    pub header: LogHeader,
}

/// A closed per-trial log.
#[derive(Debug)]
pub struct ClosedTrialLog {
    /// The trial number.
    pub trial: u32,
    /// The file.
    pub path: PathBuf,
    /// Messages written, or why the file could not be written.
    pub outcome: Result<u64, LogError>,
    /// The end mark was reached (false: the session ended first).
    pub ended: bool,
}

/// Trial logs waiting for their start mark, and those closed.
#[derive(Debug, Default)]
pub(crate) struct TrialLogs {
    pub(crate) queued: Mutex<Vec<TrialLog>>,
    pub(crate) closed: Mutex<Vec<ClosedTrialLog>>,
    /// The latched fault's message, as logged (cleared by a reset).
    pub(crate) fault: Mutex<Option<String>>,
}

/// A trial log being written. A write error is kept and reported when it closes; the
/// session's own log goes on.
pub(crate) struct OpenTrial {
    trial: u32,
    path: PathBuf,
    sink: Result<Sink, LogError>,
}

impl OpenTrial {
    pub(crate) fn write(&mut self, slot: usize, t: f64, body: &Value) {
        let failed = match self.sink.as_mut() {
            Ok(sink) => sink
                .write(slot, t, body)
                .and_then(|()| sink.flush_if_due())
                .err(),
            Err(_) => None,
        };
        if let Some(e) = failed {
            self.sink = Err(e);
        }
    }

    pub(crate) fn close(self, logs: &TrialLogs, ended: bool) {
        let outcome = self.sink.and_then(|mut sink| {
            let result = sink.writer.finish();
            result.map_err(|e| sink.err(e))?;
            Ok(sink.written)
        });
        if let Ok(mut closed) = logs.closed.lock() {
            closed.push(ClosedTrialLog {
                trial: self.trial,
                path: self.path,
                outcome,
                ended,
            });
        }
    }
}

/// Keeps the latest fault's message for [`WriterHandle::fault`].
pub(crate) fn note_fault(event: &LogEvent, logs: &TrialLogs) {
    let update = match event {
        LogEvent::Fault { fault, .. } => Some(Some(fault.to_string())),
        LogEvent::Command {
            command: vguide_device::command::LoopCommand::ResetFault,
            ..
        } => Some(None),
        _ => None,
    };
    if let (Some(value), Ok(mut slot)) = (update, logs.fault.lock()) {
        *slot = value;
    }
}

/// Opens a queued trial log at its start mark (`before` the mark is written, so the mark is
/// in it) and closes it at its end mark (after).
pub(crate) fn trial_mark(
    event: &LogEvent,
    logs: &TrialLogs,
    open: &mut Option<OpenTrial>,
    before: bool,
) {
    use vguide_device::command::LoopCommand;
    let LogEvent::Command { command, .. } = event else {
        return;
    };
    match (*command, before) {
        (LoopCommand::TrialStart(n), true) => {
            if let Some(previous) = open.take() {
                previous.close(logs, false);
            }
            let queued = logs.queued.lock().ok().and_then(|mut q| {
                let i = q.iter().position(|l| l.trial == n)?;
                Some(q.remove(i))
            });
            *open = queued.map(|log| OpenTrial {
                trial: n,
                sink: Sink::open(&log.path, &log.header),
                path: log.path,
            });
        }
        (LoopCommand::TrialEnd(n), false) if open.as_ref().is_some_and(|o| o.trial == n) => {
            if let Some(done) = open.take() {
                done.close(logs, true);
            }
        }
        _ => {}
    }
}
