//! What a run may take from an earlier run of a spec that differs from it only in keys
//! the reused part never reads: a sweep over fixture gains runs freehand once, and each
//! block's familiarisation once per group of points that share what it reads.

use std::collections::HashMap;
use std::sync::OnceLock;

use vguide_sim::operator::Operator;
use vguide_sim::scenario::FixtureKind;

use crate::config::{Familiarisation, fixtures_ignore};
use crate::sweep::Axis;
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

    /// How many blocks it holds a familiarised operator for.
    pub fn filled(&self) -> usize {
        self.blocks.iter().filter(|b| b.get().is_some()).count()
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

/// The grid's familiarisation families: points whose axes differ only where no
/// familiarisation reads (`k_sv` with neutral familiarisation) share one store of
/// familiarised operators, so that each block familiarises once per family.
pub(crate) struct Families {
    /// Per axis: true when no familiarisation reads it.
    ignored: Vec<bool>,
    /// The stores, by the bits of the values of the axes that are read; empty when every
    /// axis is read (each point its own family).
    stores: HashMap<Vec<u64>, Familiarised>,
}

impl Families {
    /// The families of the grid `points` (each point's axis values) over `axes`.
    pub(crate) fn new<'a>(
        spec: &ExperimentSpec,
        axes: &[Axis],
        points: impl IntoIterator<Item = &'a [f64]>,
    ) -> Self {
        let ignored: Vec<bool> = axes
            .iter()
            .map(|a| spec.familiarisation_ignores(&a.key))
            .collect();
        let mut families = Self {
            ignored,
            stores: HashMap::new(),
        };
        if families.ignored.contains(&true) {
            for values in points {
                let key = families.key(values);
                families
                    .stores
                    .entry(key)
                    .or_insert_with(|| Familiarised::for_spec(spec));
            }
        }
        families
    }

    fn key(&self, values: &[f64]) -> Vec<u64> {
        values
            .iter()
            .zip(&self.ignored)
            .filter(|(_, ignored)| !**ignored)
            .map(|(v, _)| v.to_bits())
            .collect()
    }

    /// The store of the family of the point at `values`.
    pub(crate) fn of(&self, values: &[f64]) -> Option<&Familiarised> {
        self.stores.get(&self.key(values))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::sweep::parse_axis;
    use crate::{ExperimentKind, SpecOptions};

    /// The circle experiment at the defaults: 2 subjects, 1 trial.
    pub(crate) fn circle_spec(out: &str) -> ExperimentSpec {
        let options = SpecOptions {
            kind: ExperimentKind::Circle,
            config_file: None,
            subjects: 2,
            trials: 1,
            seed: 5,
            guide: None,
            out: std::env::temp_dir().join(out),
            conditions: None,
            replace: true,
        };
        let table = crate::config::load_with_overrides(None, &[]).unwrap();
        ExperimentSpec::new(&options, table).unwrap()
    }

    fn axes(specs: &[&str]) -> Vec<Axis> {
        specs.iter().map(|a| parse_axis(a).unwrap()).collect()
    }

    #[test]
    fn points_differing_only_in_what_no_familiarisation_reads_share_a_store() {
        let spec = circle_spec("vguide-test-families");
        let grid = [[0.2, 5.0], [0.2, 30.0], [0.8, 5.0], [0.8, 30.0]];
        let points = || grid.iter().map(|p| p.as_slice());
        let families = Families::new(&spec, &axes(&["k_tau=0.2:0.8:2", "k_sv=5:30:2"]), points());
        let store = |i: usize| families.of(&grid[i]).map(|s| s as *const Familiarised);
        assert!(store(0).is_some() && store(2).is_some());
        assert_eq!(store(0), store(1), "k_sv alone differs");
        assert_eq!(store(2), store(3), "k_sv alone differs");
        assert_ne!(store(0), store(2), "k_tau differs");
        assert_eq!(Familiarised::for_spec(&spec).blocks.len(), 2 * 2);
        // Every axis read (k_c shapes the field): no point shares, so no store is made.
        let families = Families::new(
            &spec,
            &axes(&["k_tau=0.2:0.8:2", "k_c=100:400:2"]),
            points(),
        );
        assert!((0..4).all(|i| families.of(&grid[i]).is_none()));
    }
}
