//! Parameter sweeps: an experiment run at every point of a grid over config keys.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::config::{ExperimentConfig, set_key};
use crate::error::ExperimentError;
use crate::report::{ConditionSummary, summarise};
use crate::reuse::Families;
use crate::{ExperimentSpec, Reuse, run_experiment_reusing};

/// One swept key and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The full key, `table.key`.
    pub key: String,
    /// The values, in order.
    pub values: Vec<f64>,
}

/// Parses `key=start:stop:count` (inclusive, evenly spaced; `count` ≥ 1) or
/// `key=v1,v2,...`, checking the key against the config.
pub fn parse_axis(spec: &str) -> Result<Axis, ExperimentError> {
    let bad = |message: &str| ExperimentError::Vary {
        spec: spec.to_string(),
        message: message.to_string(),
    };
    let (key, range) = spec
        .split_once('=')
        .ok_or_else(|| bad("expected key=start:stop:count or key=v1,v2,..."))?;
    let number = |t: &str| -> Result<f64, ExperimentError> {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(&format!("`{t}` is not a finite number")))
    };
    let values = if range.contains(':') {
        let parts: Vec<&str> = range.split(':').collect();
        if parts.len() != 3 {
            return Err(bad("a range is start:stop:count"));
        }
        let (a, b) = (number(parts[0])?, number(parts[1])?);
        let n: usize = parts[2]
            .trim()
            .parse()
            .ok()
            .filter(|n| (1..=1000).contains(n))
            .ok_or_else(|| {
                bad(&format!(
                    "count `{}` must be an integer in [1, 1000]",
                    parts[2]
                ))
            })?;
        if n == 1 {
            vec![a]
        } else {
            (0..n)
                .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
                .collect()
        }
    } else {
        range.split(',').map(number).collect::<Result<_, _>>()?
    };
    // Resolve and check the key on a scratch table.
    let mut scratch = ExperimentConfig::default_table();
    let key = set_key(&mut scratch, key.trim(), values[0])?;
    Ok(Axis { key, values })
}

/// One grid point's result.
#[derive(Debug, Clone)]
pub struct SweepPoint {
    /// Its index in the grid (the first axis varies slowest).
    pub index: usize,
    /// The value of each axis, in axis order.
    pub values: Vec<f64>,
    /// Per-condition statistics (`None` when the config at this point is invalid).
    pub summary: Result<Vec<ConditionSummary>, String>,
}

/// Runs `base` at every grid point (the first axis varies slowest), or with `shard` at
/// that shard's points only; `progress(done, total)` counts grid points.
///
/// Points run side by side, one thread each, on a pool of `threads`: a point's subjects
/// finish at different times, and a whole point per thread keeps every thread busy until
/// the last few points. A point's result depends only on the seed and its config, so the
/// order they run in changes nothing.
pub fn run_sweep(
    base_spec: &ExperimentSpec,
    base_table: &toml::Table,
    axes: &[Axis],
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
    shard: Option<crate::shard::Shard>,
) -> Result<Vec<SweepPoint>, ExperimentError> {
    let grid: usize = axes.iter().map(|a| a.values.len()).product();
    let base_spec = with_guide(base_spec)?;
    // Every point's config is resolved before any runs: a bad key stops the sweep here.
    let pending = (0..grid)
        .filter(|i| shard.is_none_or(|s| s.holds(*i)))
        .map(|index| Pending::new(&base_spec, base_table, axes, index))
        .collect::<Result<Vec<_>, _>>()?;
    let families = Families::new(
        &base_spec,
        axes,
        pending.iter().map(|p| p.values.as_slice()),
    );
    let total = pending.len();
    let done = AtomicUsize::new(0);
    let point_done = || progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
    let mut points = Vec::with_capacity(total);
    let mut pending = pending.into_iter();
    // When no axis is read by the freehand condition, its trials are the same at every
    // point: they run at the first point that runs (on every thread), and are taken from
    // there after.
    let mut freehand: Option<Vec<crate::TrialRow>> = None;
    if axes.iter().all(|a| crate::config::freehand_ignores(&a.key)) {
        for point in pending.by_ref() {
            let (point, rows) = point.run(threads, None, &families);
            point_done();
            points.push(point);
            if rows.is_some() {
                freehand = rows;
                break;
            }
        }
    }
    let rest: Vec<Pending> = pending.collect();
    let pool = crate::thread_pool(threads)?;
    points.extend(pool.install(|| {
        rest.into_par_iter()
            .map(|point| {
                let (point, _) = point.run(1, freehand.as_deref(), &families);
                point_done();
                point
            })
            .collect::<Vec<_>>()
    }));
    Ok(points)
}

/// The spec with test 3's synthesised guide written once, up front, so that points
/// running side by side do not each write it.
fn with_guide(spec: &ExperimentSpec) -> Result<ExperimentSpec, ExperimentError> {
    let mut spec = spec.clone();
    if spec.kind == crate::ExperimentKind::Trajectory && spec.guide.is_none() {
        spec.guide = Some(crate::protocol::synthesise_demonstration(
            spec.seed,
            &spec.work_dir.join("demonstration.guide.json"),
        )?);
    }
    Ok(spec)
}

/// A grid point not yet run: its axis values, and its spec or why its config is invalid.
struct Pending {
    index: usize,
    values: Vec<f64>,
    spec: Result<ExperimentSpec, String>,
}

impl Pending {
    fn new(
        base_spec: &ExperimentSpec,
        base_table: &toml::Table,
        axes: &[Axis],
        index: usize,
    ) -> Result<Self, ExperimentError> {
        let mut rest = index;
        let mut values = vec![0.0; axes.len()];
        for (i, axis) in axes.iter().enumerate().rev() {
            values[i] = axis.values[rest % axis.values.len()];
            rest /= axis.values.len();
        }
        let mut table = base_table.clone();
        for (axis, v) in axes.iter().zip(&values) {
            set_key(&mut table, &axis.key, *v)?;
        }
        let label = axes
            .iter()
            .zip(&values)
            .map(|(a, v)| format!("{}={v}", a.key))
            .collect::<Vec<_>>()
            .join(", ");
        let spec = ExperimentConfig::from_table(table, std::path::Path::new(&label))
            .map(|mut config| {
                // A sweep ranks the training trials; it runs no retention block.
                config.protocol.retention_trials = 0;
                ExperimentSpec {
                    config,
                    traced_subjects: 0,
                    ..base_spec.clone()
                }
            })
            .map_err(|e| e.to_string());
        Ok(Self {
            index,
            values,
            spec,
        })
    }

    /// Runs the point on `threads`, reusing `freehand`'s rows where given and its
    /// family's familiarised operators; also returns the point's own rows when it ran.
    fn run(
        self,
        threads: usize,
        freehand: Option<&[crate::TrialRow]>,
        families: &Families,
    ) -> (SweepPoint, Option<Vec<crate::TrialRow>>) {
        let reuse = Reuse {
            freehand,
            familiarised: families.of(&self.values),
        };
        let (summary, rows) = match &self.spec {
            Ok(spec) => match run_experiment_reusing(spec, threads, &|_, _| {}, reuse) {
                Ok(outcome) => (Ok(summarise(&outcome, spec.seed)), Some(outcome.rows)),
                Err(e) => (Err(e.to_string()), None),
            },
            Err(e) => (Err(e.clone()), None),
        };
        let point = SweepPoint {
            index: self.index,
            values: self.values,
            summary,
        };
        (point, rows)
    }
}

/// A condition's statistics at a grid point, where the point ran.
pub fn condition<'a>(p: &'a SweepPoint, name: &str) -> Option<&'a ConditionSummary> {
    p.summary
        .as_ref()
        .ok()
        .and_then(|s| s.iter().find(|c| c.condition == name))
}

/// The conditions a sweep of `kind` reports (every one but freehand), in order.
pub fn guided_conditions(kind: crate::ExperimentKind) -> Vec<&'static str> {
    kind.conditions()
        .iter()
        .map(|c| c.name())
        .filter(|n| *n != "freehand")
        .collect()
}

/// The guided condition a sweep's heat map and ranking show: `name` where given (it must
/// be one of the experiment's guided conditions), else the first with speed guidance.
pub fn focus_condition(
    kind: crate::ExperimentKind,
    name: Option<&str>,
) -> Result<&'static str, ExperimentError> {
    let guided = guided_conditions(kind);
    match name {
        Some(name) => {
            guided
                .iter()
                .find(|c| **c == name)
                .copied()
                .ok_or_else(|| ExperimentError::Option {
                    name: "--condition",
                    value: name.to_string(),
                    range: format!(
                        "one of the {} experiment's guided conditions: {}",
                        kind.name(),
                        guided.join(", ")
                    ),
                })
        }
        None => Ok(kind
            .conditions()
            .iter()
            .find(|c| c.speed_guidance)
            .map_or("freehand", |c| c.name())),
    }
}

fn csv_row(p: &SweepPoint, name: &str) -> Option<Vec<String>> {
    let mut row: Vec<String> = p.values.iter().map(|v| v.to_string()).collect();
    row.push(name.to_string());
    match (&p.summary, condition(p, name)) {
        (Ok(_), Some(c)) => {
            let d = c.vs_freehand;
            row.extend([
                c.subject_mean_err.mean.to_string(),
                c.subject_mean_err.lo.to_string(),
                c.subject_mean_err.hi.to_string(),
                d.map(|d| d.mean.to_string()).unwrap_or_default(),
                d.map(|d| d.lo.to_string()).unwrap_or_default(),
                d.map(|d| d.hi.to_string()).unwrap_or_default(),
                c.incomplete.to_string(),
                String::new(),
            ]);
        }
        (Err(e), _) => {
            row.extend(std::iter::repeat_n(String::new(), 7));
            row.push(e.clone());
        }
        (Ok(_), None) => return None,
    }
    Some(row)
}

/// Writes `sweep.csv`: one row per grid point and guided condition, the axes' values
/// first, then mean Err with its interval, the paired difference from freehand with its
/// interval, incomplete trials, and the error of a point whose config was invalid.
pub fn write_csv(
    path: &std::path::Path,
    axes: &[Axis],
    points: &[SweepPoint],
    conditions: &[&str],
) -> Result<(), ExperimentError> {
    let csv_err = |source| ExperimentError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut w = csv::Writer::from_path(path).map_err(csv_err)?;
    let mut header: Vec<String> = axes.iter().map(|a| a.key.clone()).collect();
    header.extend(
        [
            "condition",
            "mean_err",
            "ci_lo",
            "ci_hi",
            "vs_freehand",
            "vs_freehand_lo",
            "vs_freehand_hi",
            "incomplete",
            "error",
        ]
        .map(String::from),
    );
    w.write_record(&header).map_err(csv_err)?;
    for p in points {
        for row in conditions.iter().filter_map(|name| csv_row(p, name)) {
            w.write_record(&row).map_err(csv_err)?;
        }
    }
    w.flush().map_err(|source| ExperimentError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The ranking `vguide sweep` prints: the five best grid points of `focus` by mean Err
/// (complete points only), each with its verdict against freehand, and a closing count.
pub fn ranking(axes: &[Axis], points: &[SweepPoint], focus: &str) -> Vec<String> {
    let mut ranked: Vec<(&SweepPoint, &ConditionSummary)> = points
        .iter()
        .filter_map(|p| condition(p, focus).map(|c| (p, c)))
        .filter(|(_, c)| c.incomplete == 0)
        .collect();
    ranked.sort_by(|a, b| {
        a.1.subject_mean_err
            .mean
            .total_cmp(&b.1.subject_mean_err.mean)
    });
    let label = |p: &SweepPoint| {
        axes.iter()
            .zip(&p.values)
            .map(|(a, v)| format!("{}={v:.4}", a.key))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut out = vec![format!(
        "{focus}: grid points ranked by mean Err (10⁻³ m²/s), best first:"
    )];
    for (p, c) in ranked.iter().take(5) {
        let verdict = c.vs_freehand.map_or("", |d| {
            d.side().word(
                "beats freehand",
                "worse than freehand",
                "no clear difference from freehand",
            )
        });
        out.push(format!(
            "  {}  Err {:.3} [{:.3}, {:.3}]  {verdict}",
            label(p),
            c.subject_mean_err.mean * 1e3,
            c.subject_mean_err.lo * 1e3,
            c.subject_mean_err.hi * 1e3
        ));
    }
    let failed = points.iter().filter(|p| p.summary.is_err()).count();
    let unstable = points
        .iter()
        .filter(|p| condition(p, focus).is_some_and(|c| c.incomplete > 0))
        .count();
    let good = ranked
        .iter()
        .filter(|(_, c)| c.vs_freehand.is_some_and(|d| d.below_zero()))
        .count();
    out.push(format!(
        "{good} of {} grid points beat freehand (interval below zero); {unstable} had incomplete trials (timeouts or faults); {failed} were invalid configs.",
        points.len()
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Running a grid point familiarises each of its blocks into its family's store,
    /// which the other point of the family (`k_sv` alone differs) shares.
    #[test]
    fn a_point_fills_its_familys_store() {
        let spec = crate::reuse::tests::circle_spec("vguide-test-family-fill");
        let table = crate::config::load_with_overrides(None, &[]).unwrap();
        let axes = [parse_axis("k_sv=5:30:2").unwrap()];
        let pending = |index| Pending::new(&spec, &table, &axes, index).unwrap();
        let families = Families::new(&spec, &axes, [[5.0].as_slice(), [30.0].as_slice()]);
        let store = families.of(&[5.0]).unwrap();
        assert_eq!(store.filled(), 0);
        let (first, _) = pending(0).run(1, None, &families);
        assert!(first.summary.is_ok(), "{:?}", first.summary);
        // 2 subjects × 2 conditions.
        assert_eq!(store.filled(), 4);
        let (second, _) = pending(1).run(1, None, &families);
        assert!(second.summary.is_ok(), "{:?}", second.summary);
        assert_eq!(store.filled(), 4);
        assert!(std::ptr::eq(store, families.of(&[30.0]).unwrap()));
    }
}
