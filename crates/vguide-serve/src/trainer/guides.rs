//! Guides: loaded from the page, recorded and previewed, saved and trained on; and the
//! registration of the path at the stylus.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use vguide_core::path::Curve;
use vguide_demo::Guide;
use vguide_log::ClosedTrialLog;
use vguide_sim::scenario::{FixtureKind, PathKind};

use super::{CLOSE_WAIT, Recording, Trainer, fresh_file};
use crate::scene;

impl Trainer {
    pub(super) fn load_guide(&mut self, name: &str, text: &str) -> Result<Value, String> {
        let file = PathBuf::from(format!("{name}.json"));
        let guide = Guide::from_json(text, &file).map_err(|e| e.to_string())?;
        let path = self.save_guide(name, &guide)?;
        self.train_on(&path, &guide)?;
        Ok(json!({"saved": path.display().to_string()}))
    }

    pub(super) fn save_guide(&self, name: &str, guide: &Guide) -> Result<PathBuf, String> {
        let dir = self.config.out_dir.join("guides");
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let path = dir.join(format!("{name}.json"));
        if path.exists() {
            return Err(format!(
                "{} exists: give the guide another name",
                path.display()
            ));
        }
        guide.save(&path).map_err(|e| e.to_string())?;
        Ok(path)
    }

    pub(super) fn train_on(&mut self, path: &Path, guide: &Guide) -> Result<(), String> {
        let mut next = self.scenario.clone();
        next.path.kind = PathKind::Guide;
        next.path.file = Some(std::fs::canonicalize(path).map_err(|e| e.to_string())?);
        next.registration = Default::default();
        next.initial.position = guide.points[0];
        next.initial.velocity = [0.0; 3];
        self.restart(next)
    }

    pub(super) fn place_here(&mut self) -> Result<Value, String> {
        let (record, _) = self
            .live()?
            .snapshot()
            .ok_or_else(|| "no tick yet: wait for the session to start".to_string())?;
        let mut next = self.scenario.clone();
        let mut in_own_frame = next.clone();
        in_own_frame.registration = Default::default();
        let start_path = in_own_frame
            .build_controller()
            .map_err(|e| e.to_string())?
            .field()
            .path()
            .point(0.0);
        let placed = next
            .registration()
            .map_err(|e| e.to_string())?
            .placed_at(&start_path, &record.xm);
        next.registration.translation = placed.translation_m().into();
        let controller = next.build_controller().map_err(|e| e.to_string())?;
        let workspace = self.live()?.capabilities().workspace;
        scene::check_fits(controller.field().path(), &workspace)?;
        next.initial.position = in_own_frame.initial.position;
        self.restart(next)?;
        Ok(json!({"translation": placed.translation_m().as_slice()}))
    }

    pub(super) fn record_start(&mut self) -> Result<Value, String> {
        if self.trial.is_some() || self.recording.is_some() {
            return Err("a trial or a recording is already under way".into());
        }
        let fixture = self.scenario.fixture.kind;
        self.change(|s| s.fixture.kind = FixtureKind::Free)?;
        let dir = self.config.out_dir.join("recordings");
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let log = fresh_file(&dir, "demo", "mcap");
        let metadata = [("recording".to_string(), "demonstration".to_string())].into();
        let mark = self.open_mark(&log, metadata)?;
        self.recording = Some(Recording { mark, log, fixture });
        Ok(json!({}))
    }

    /// Waits for trial log `mark` to close.
    pub(super) fn wait_closed(&mut self, mark: u32) -> Result<ClosedTrialLog, String> {
        let deadline = Instant::now() + CLOSE_WAIT;
        loop {
            if let Some(s) = &self.session {
                self.closed.extend(s.closed_trial_logs());
            }
            if let Some(i) = self.closed.iter().position(|c| c.trial == mark) {
                return Ok(self.closed.remove(i));
            }
            if Instant::now() > deadline {
                return Err("the log did not close in time".into());
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    pub(super) fn record_stop(&mut self) -> Result<Value, String> {
        let recording = self
            .recording
            .take()
            .ok_or_else(|| "no recording is under way".to_string())?;
        self.live()?
            .end_trial(recording.mark)
            .map_err(|e| e.to_string())?;
        let closed = self.wait_closed(recording.mark)?;
        let previous = recording.fixture;
        self.change(|s| s.fixture.kind = previous)?;
        closed.outcome.map_err(|e| e.to_string())?;
        let csv = recording.log.with_extension("csv");
        crate::recording::write_demonstration(&recording.log, &csv)?;
        let guide = vguide_demo::import(&csv, &vguide_demo::ImportOptions::default())
            .map_err(|e| format!("the recording did not make a guide: {e}"))?;
        let preview = scene::guide_preview(&guide);
        self.preview = Some(guide);
        Ok(json!({"csv": csv.display().to_string(), "preview": preview}))
    }

    pub(super) fn record_save(&mut self, name: &str) -> Result<Value, String> {
        let guide = self
            .preview
            .clone()
            .ok_or_else(|| "nothing to save: record a demonstration first".to_string())?;
        let path = self.save_guide(name, &guide)?;
        self.train_on(&path, &guide)?;
        self.preview = None;
        Ok(json!({"saved": path.display().to_string()}))
    }
}
