//! A progress bar on a terminal for long runs, nothing when piped.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::Instant;

/// A progress line on a terminal, nothing otherwise.
pub struct Progress {
    label: &'static str,
    enabled: bool,
    last: Mutex<Option<Instant>>,
    start: Instant,
}

impl Progress {
    pub fn new(label: &'static str, quiet: bool) -> Self {
        Self {
            label,
            enabled: !quiet && std::io::stderr().is_terminal(),
            last: Mutex::new(None),
            start: Instant::now(),
        }
    }
    pub fn update(&self, done: usize, total: usize) {
        if !self.enabled {
            return;
        }
        let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        let now = Instant::now();
        if done < total && last.is_some_and(|t| now.duration_since(t).as_millis() < 100) {
            return;
        }
        *last = Some(now);
        let width = 30;
        let filled = width * done / total.max(1);
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = if done > 0 {
            elapsed * (total - done) as f64 / done as f64
        } else {
            0.0
        };
        eprint!(
            "\r{} [{}{}] {done}/{total}  {elapsed:.0} s elapsed, ~{eta:.0} s left ",
            self.label,
            "#".repeat(filled),
            "-".repeat(width - filled)
        );
        let _ = std::io::stderr().flush();
    }
    pub fn finish(&self) {
        if self.enabled {
            eprintln!();
        }
    }
}
