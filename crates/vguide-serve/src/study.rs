//! Study mode: a subject, conditions, trials per condition and an order; one log per trial
//! with the subject, condition and trial in its metadata; a `results.csv` with the columns
//! of `vguide experiment`'s, so one analysis script reads human and simulated studies.

use std::path::{Path, PathBuf};

use vguide_experiment::protocol::Condition;
use vguide_experiment::report::RESULTS_HEADER;
use vguide_log::TrialSummary;

use crate::protocol::{Order, StudySpec};

/// One planned trial.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    /// The condition.
    pub condition: Condition,
    /// 1-based trial number within the condition.
    pub trial: u32,
}

/// The subject's place in a Latin square: the number the ID ends with (`S07` is 7; an ID
/// without digits is 0).
pub fn subject_number(subject: &str) -> usize {
    let digits: String = subject
        .chars()
        .rev()
        .take_while(char::is_ascii_digit)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .collect();
    digits.parse::<usize>().unwrap_or(0)
}

/// The trials in order: each condition's trials in a block; blocks as given (fixed) or
/// rotated by the subject's number (counterbalanced: subjects 1..k of k conditions each
/// start with a different one, and every condition takes every position once).
pub fn plan(spec: &StudySpec) -> Vec<Planned> {
    let conditions: Vec<Condition> = spec
        .conditions
        .iter()
        .filter_map(|c| Condition::parse(c))
        .collect();
    let k = conditions.len().max(1);
    let shift = match spec.order {
        Order::Fixed => 0,
        Order::Counterbalanced => subject_number(&spec.subject) % k,
    };
    (0..conditions.len())
        .map(|i| conditions[(i + shift) % k])
        .flat_map(|condition| {
            (1..=spec.trials_per_condition).map(move |trial| Planned { condition, trial })
        })
        .collect()
}

/// One row of `results.csv`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ResultRow {
    /// Subject ID.
    pub subject: String,
    /// Condition name.
    pub condition: String,
    /// 1-based trial within the condition.
    pub trial: u32,
    /// The target profile's label.
    pub profile: String,
    /// Eq. 23, m²/s.
    pub err: f64,
    /// RMS of `|v| − v_d`, m/s.
    pub rms_speed_err: f64,
    /// Mean distance from the path, m.
    pub mean_path_dev: f64,
    /// Largest distance from the path, m.
    pub max_path_dev: f64,
    /// s.
    pub duration: f64,
    /// Reached the end.
    pub completed: bool,
}

impl ResultRow {
    /// The row of a trial from its log's summary.
    pub fn new(
        subject: &str,
        planned: &Planned,
        profile: &str,
        t: &TrialSummary,
        completed: bool,
    ) -> Self {
        Self {
            subject: subject.to_string(),
            condition: planned.condition.name().to_string(),
            trial: planned.trial,
            profile: profile.to_string(),
            err: t.err,
            rms_speed_err: t.speed_err_rms,
            mean_path_dev: t.path_dev_mean,
            max_path_dev: t.path_dev_max,
            duration: (t.t_end - t.t_start).max(0.0),
            completed,
        }
    }

    fn record(&self) -> [String; 12] {
        [
            self.subject.clone(),
            self.condition.clone(),
            self.trial.to_string(),
            self.profile.clone(),
            self.err.to_string(),
            self.rms_speed_err.to_string(),
            self.mean_path_dev.to_string(),
            self.max_path_dev.to_string(),
            self.duration.to_string(),
            u8::from(self.completed).to_string(),
            // A human trial on an open path is one lap.
            self.err.to_string(),
            self.err.to_string(),
        ]
    }
}

/// Writes `results.csv` whole, through a temporary file renamed over it, so a crash never
/// leaves half a file.
pub fn write_results(path: &Path, rows: &[ResultRow]) -> std::io::Result<()> {
    let tmp = path.with_extension("csv.tmp");
    {
        let mut w = csv::Writer::from_path(&tmp)?;
        w.write_record(RESULTS_HEADER)?;
        for r in rows {
            w.write_record(r.record())?;
        }
        w.flush()?;
    }
    std::fs::rename(&tmp, path)
}

/// A study under way.
#[derive(Debug)]
pub struct Study {
    /// What was asked.
    pub spec: StudySpec,
    /// The trials in order.
    pub plan: Vec<Planned>,
    /// The next trial's index in the plan.
    pub next: usize,
    /// Where its logs and `results.csv` go.
    pub dir: PathBuf,
    /// Finished trials.
    pub rows: Vec<ResultRow>,
}

impl Study {
    /// A study in `out/study-SUBJECT`, refused if that folder already holds results.
    pub fn new(spec: StudySpec, out: &Path) -> Result<Self, String> {
        let dir = out.join(format!("study-{}", spec.subject));
        if dir.join("results.csv").exists() {
            return Err(format!(
                "{} already holds a study's results: give another subject ID, or move that folder away",
                dir.display()
            ));
        }
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        Ok(Self {
            plan: plan(&spec),
            spec,
            next: 0,
            dir,
            rows: Vec::new(),
        })
    }

    /// The next planned trial, if any.
    pub fn upcoming(&self) -> Option<&Planned> {
        self.plan.get(self.next)
    }

    /// The log file of a planned trial.
    pub fn log_path(&self, p: &Planned) -> PathBuf {
        self.dir.join(format!(
            "trial-{}-{:03}.mcap",
            p.condition.name().replace('+', "_"),
            p.trial
        ))
    }

    /// Records a finished trial and rewrites `results.csv`.
    pub fn finish(&mut self, row: ResultRow) -> std::io::Result<PathBuf> {
        self.rows.push(row);
        self.next += 1;
        let path = self.dir.join("results.csv");
        write_results(&path, &self.rows)?;
        Ok(path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(subject: &str, order: Order) -> StudySpec {
        StudySpec {
            subject: subject.into(),
            conditions: vec!["freehand".into(), "passive".into(), "passive+sg".into()],
            trials_per_condition: 2,
            order,
        }
    }

    #[test]
    fn a_fixed_order_blocks_the_conditions_as_given() {
        let names: Vec<_> = plan(&spec("S5", Order::Fixed))
            .iter()
            .map(|p| (p.condition.name(), p.trial))
            .collect();
        assert_eq!(
            names,
            [
                ("freehand", 1),
                ("freehand", 2),
                ("passive", 1),
                ("passive", 2),
                ("passive+sg", 1),
                ("passive+sg", 2)
            ]
        );
    }

    #[test]
    fn counterbalancing_is_a_latin_square_over_subjects() {
        let firsts: Vec<Vec<&str>> = (1..=3)
            .map(|n| {
                plan(&spec(&format!("S{n:02}"), Order::Counterbalanced))
                    .iter()
                    .step_by(2)
                    .map(|p| p.condition.name())
                    .collect()
            })
            .collect();
        // Every condition once per subject, and once in each position across subjects.
        for row in &firsts {
            let mut sorted = row.clone();
            sorted.sort();
            assert_eq!(sorted, ["freehand", "passive", "passive+sg"]);
        }
        for position in 0..3 {
            let mut column: Vec<_> = firsts.iter().map(|r| r[position]).collect();
            column.sort();
            assert_eq!(column, ["freehand", "passive", "passive+sg"], "{firsts:?}");
        }
    }

    #[test]
    fn subject_numbers_come_from_trailing_digits() {
        assert_eq!(subject_number("S07"), 7);
        assert_eq!(subject_number("lab2-subject12"), 12);
        assert_eq!(subject_number("anna"), 0);
    }

    #[test]
    fn results_have_the_experiment_columns_and_an_existing_study_is_kept() {
        let dir = tempfile::tempdir().unwrap();
        let mut study = Study::new(spec("S1", Order::Fixed), dir.path()).unwrap();
        let planned = study.upcoming().unwrap().clone();
        let summary = TrialSummary {
            trial: Some(1),
            t_start: 1.0,
            t_end: 5.5,
            err: 0.0123,
            covered_m: 0.2,
            speed_err_mean: 0.001,
            speed_err_rms: 0.02,
            path_dev_mean: 0.003,
            path_dev_max: 0.009,
            ticks: 4500,
        };
        let row = ResultRow::new("S1", &planned, "sinusoid", &summary, true);
        let path = study.finish(row).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next().unwrap(), RESULTS_HEADER.join(","));
        assert_eq!(
            lines.next().unwrap(),
            "S1,freehand,1,sinusoid,0.0123,0.02,0.003,0.009,4.5,1,0.0123,0.0123"
        );
        let again = Study::new(spec("S1", Order::Fixed), dir.path()).unwrap_err();
        assert!(again.contains("already holds"), "{again}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text, "untouched");
    }
}
