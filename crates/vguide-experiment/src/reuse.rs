//! What a run may take from an earlier run of a spec that differs from it only in keys
//! the reused part never reads: a sweep over fixture gains runs freehand once, and each
//! block's familiarisation once per group of points that share what it reads.

use std::sync::OnceLock;

use vguide_sim::operator::Operator;
use vguide_sim::scenario::FixtureKind;

use crate::config::{Familiarisation, fixtures_ignore};
use crate::{ExperimentSpec, TrialRow};

/// The parts of an experiment taken from earlier runs instead of run again; the default
/// runs everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct Reuse<'a> {
    /// The freehand rows of an earlier run whose spec differs only in keys
    /// [`crate::config::freehand_ignores`] accepts.
    pub freehand: Option<&'a [TrialRow]>,
    /// Familiarised operators shared by runs whose specs differ only in keys
    /// [`ExperimentSpec::familiarisation_ignores`] accepts.
    pub familiarised: Option<&'a Familiarised>,
}

/// Each block's operator as its familiarisation left it: the first run to reach a block
/// familiarises it and keeps a copy, and later runs start from that copy. The outcome is
/// the same as familiarising every time, since nothing the familiarisation reads differs
/// between the runs that share it (the caller's promise).
#[derive(Debug)]
pub struct Familiarised {
    conditions: usize,
    blocks: Vec<OnceLock<Operator>>,
}

impl Familiarised {
    /// An empty store for the blocks of `spec` (its subjects × its conditions).
    pub fn for_spec(spec: &ExperimentSpec) -> Self {
        let conditions = spec.conditions().len();
        Self {
            conditions,
            blocks: (0..spec.subjects * conditions)
                .map(|_| OnceLock::new())
                .collect(),
        }
    }

    /// The familiarised operator of block (`subject`, `condition_index`): the stored one,
    /// or `familiarise()`'s, stored for the next run. `None` for a block outside the
    /// store's spec.
    pub(crate) fn get_or_familiarise(
        &self,
        subject: usize,
        condition_index: usize,
        familiarise: impl FnOnce() -> Operator,
    ) -> Option<Operator> {
        if condition_index >= self.conditions {
            return None;
        }
        let slot = self
            .blocks
            .get(subject * self.conditions + condition_index)?;
        Some(slot.get_or_init(familiarise).clone())
    }
}

impl ExperimentSpec {
    /// True when `key` (bare, or `fixture.name`) is a fixture gain that no block's
    /// familiarisation reads: not each condition's neutral form, nor the condition itself
    /// under `protocol.familiarisation = "condition"`. Every familiarised operator is then
    /// the same whatever the key's value.
    pub fn familiarisation_ignores(&self, key: &str) -> bool {
        let fixtures: Vec<(FixtureKind, bool)> = self
            .conditions()
            .iter()
            .map(|c| {
                let f = match self.config.protocol.familiarisation {
                    Familiarisation::Neutral => c.neutral(),
                    Familiarisation::Condition => *c,
                };
                (f.fixture, f.speed_guidance)
            })
            .collect();
        fixtures_ignore(key, &fixtures)
    }
}
