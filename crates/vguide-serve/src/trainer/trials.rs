//! Trials: started on the next planned condition (or the current settings), followed to
//! the end of the path, scored from their own full-rate log.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use serde_json::{Value, json};
use vguide_device::command::LoopCommand;

use super::{END_TOLERANCE_M, MAX_TRIAL_S, RunningTrial, Trainer, condition_of, fresh_file};
use crate::scene;
use crate::study::{Planned, ResultRow};

impl Trainer {
    pub(super) fn start_trial(&mut self) -> Result<Value, String> {
        if self.trial.is_some() || self.recording.is_some() {
            return Err("a trial or a recording is already under way".into());
        }
        let (planned, in_study) = match &self.study {
            Some(study) => match study.upcoming() {
                Some(p) => (p.clone(), true),
                None => return Err("the study is complete: start another one".into()),
            },
            None => (
                Planned {
                    condition: condition_of(&self.scenario),
                    trial: self.free_trials + 1,
                },
                false,
            ),
        };
        if in_study {
            let c = planned.condition;
            self.change(|s| {
                s.fixture.kind = c.fixture;
                s.fixture.speed_guidance = c.speed_guidance;
            })?;
        }
        let log = match &self.study {
            Some(study) => study.log_path(&planned),
            None => {
                let dir = self.config.out_dir.join("trials");
                std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                fresh_file(&dir, "trial", "mcap")
            }
        };
        let subject = self
            .study
            .as_ref()
            .map_or(String::new(), |s| s.spec.subject.clone());
        let metadata: BTreeMap<String, String> = [
            ("subject", subject),
            ("condition", planned.condition.name().to_string()),
            ("trial", planned.trial.to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        let mark = self.open_mark(&log, metadata)?;
        let reply = json!({
            "condition": planned.condition.name(),
            "trial": planned.trial,
            "log": log.display().to_string(),
        });
        self.trial = Some(RunningTrial {
            mark,
            planned,
            log,
            in_study,
            progress: 0.0,
            last_s: None,
            started: Instant::now(),
            ending: false,
            completed: false,
        });
        Ok(reply)
    }

    /// Sends the end mark of the trial under way (its log closes; `poll` scores it).
    pub(super) fn end_trial(&mut self, completed: bool) {
        let Some(trial) = self.trial.as_mut() else {
            return;
        };
        if !trial.ending {
            trial.ending = true;
            trial.completed = completed;
            if let Some(s) = &self.session {
                let _ = s.end_trial(trial.mark);
            }
        }
        if !completed {
            // An abandoned trial is not scored; its log stays on disk.
            let mark = trial.mark;
            self.trial = None;
            self.outbox
                .push(json!({"type": "trial_aborted", "mark": mark}));
        }
    }

    /// Guidance back on, and a new trial mark with its own log: the mark's number.
    pub(super) fn open_mark(
        &mut self,
        log: &Path,
        metadata: BTreeMap<String, String>,
    ) -> Result<u32, String> {
        self.marks += 1;
        let session = self.live()?;
        session
            .send(LoopCommand::ResumeGuidance)
            .map_err(|e| e.to_string())?;
        session
            .start_trial(self.marks, log, metadata)
            .map_err(|e| e.to_string())?;
        Ok(self.marks)
    }

    /// Follows the trial under way: forward progress (unwrapped on a closed path) and the
    /// end of the path or the time limit.
    pub(super) fn follow_trial(&mut self, s: f64) {
        let (length, closed) = (self.path_length, self.path_closed);
        let end_at_path_end = self.scenario.session.end_at_path_end != Some(false);
        let Some(trial) = self.trial.as_mut() else {
            return;
        };
        if trial.ending || !s.is_finite() {
            return;
        }
        if let Some(last) = trial.last_s {
            let mut ds = s - last;
            if closed {
                if ds < -length / 2.0 {
                    ds += length;
                } else if ds > length / 2.0 {
                    ds -= length;
                }
            }
            trial.progress += ds;
        }
        trial.last_s = Some(s);
        let done = if closed {
            trial.progress >= length
        } else {
            end_at_path_end && s >= length - END_TOLERANCE_M
        };
        if done {
            self.end_trial(true);
        } else if trial.started.elapsed().as_secs_f64() > MAX_TRIAL_S {
            self.end_trial(false);
        }
    }

    /// Scores the trial whose log closed.
    pub(super) fn score(&mut self) {
        let Some(mark) = self.trial.as_ref().filter(|t| t.ending).map(|t| t.mark) else {
            return;
        };
        let Some(i) = self.closed.iter().position(|c| c.trial == mark) else {
            return;
        };
        let closed = self.closed.remove(i);
        let Some(trial) = self.trial.take() else {
            return;
        };
        let message = match crate::recording::score(&closed, &trial.log) {
            Ok(summary) => {
                let subject = self
                    .study
                    .as_ref()
                    .map_or(String::new(), |s| s.spec.subject.clone());
                let profile = scene::profile_label(&self.scenario);
                let row = ResultRow::new(
                    &subject,
                    &trial.planned,
                    &profile,
                    &summary,
                    trial.completed,
                );
                let saved = if trial.in_study {
                    self.study.as_mut().map(|s| s.finish(row.clone()))
                } else {
                    self.free_trials += 1;
                    self.free_rows.push(row.clone());
                    None
                };
                let mut m = json!({"type": "trial_result", "row": row, "log": trial.log.display().to_string()});
                match saved {
                    Some(Ok(path)) => m["results"] = json!(path.display().to_string()),
                    Some(Err(e)) => m["error"] = json!(format!("results.csv: {e}")),
                    None => {}
                }
                if let Some(study) = &self.study {
                    m["study_done"] = json!(study.upcoming().is_none());
                }
                m
            }
            Err(e) => json!({"type": "error", "message": e}),
        };
        self.outbox.push(message);
    }
}
