//! What the sensitivity analysis says: for each claim and familiarisation form, the
//! fraction of models under which it holds (with Wilson 95% intervals), which
//! one-at-a-time perturbations break it, and a verdict; as `summary.md`'s section and as
//! `sensitivity.csv`, one row per model.

use std::fmt::Write as _;
use std::path::Path as FsPath;

use vguide_sim::operator::Population;

use crate::ExperimentError;
use crate::config::Familiarisation;
use crate::sensitivity::{Claim, Design, ModelResult, SensitivityOutcome};

/// A claim is robust when it holds at the nominal model, in every one-at-a-time model and
/// in at least this fraction of the Latin-hypercube models, under both familiarisation
/// forms.
pub const ROBUST_LHS_FRACTION: f64 = 0.9;

/// `k` of `n` with its Wilson score 95% interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fraction {
    /// Models under which the claim held.
    pub k: usize,
    /// Models.
    pub n: usize,
    /// Lower end of the interval.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Fraction {
    /// `k / n` with the Wilson score interval at z = 1.96.
    pub fn wilson(k: usize, n: usize) -> Fraction {
        if n == 0 {
            return Fraction {
                k,
                n,
                lo: 0.0,
                hi: 1.0,
            };
        }
        let z = 1.959_963_984_540_054_f64;
        let (nf, p) = (n as f64, k as f64 / n as f64);
        let denom = 1.0 + z * z / nf;
        let centre = (p + z * z / (2.0 * nf)) / denom;
        let half = z * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt() / denom;
        Fraction {
            k,
            n,
            lo: (centre - half).max(0.0),
            hi: (centre + half).min(1.0),
        }
    }

    /// `k / n`.
    pub fn value(&self) -> f64 {
        self.k as f64 / self.n.max(1) as f64
    }
}

/// One claim under one familiarisation form.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaimSummary {
    /// The claim.
    pub claim: Claim,
    /// The familiarisation form.
    pub familiarisation: Familiarisation,
    /// Whether it held at the nominal model.
    pub nominal: bool,
    /// One-at-a-time models under which it held.
    pub one_at_a_time: Fraction,
    /// Latin-hypercube models under which it held.
    pub latin: Fraction,
    /// The one-at-a-time perturbations under which it failed.
    pub broken_by: Vec<String>,
    /// Those under which it held.
    pub held_by: Vec<String>,
}

impl ClaimSummary {
    /// The perturbations that break it, or (when most do) the few under which it holds.
    pub fn exceptions(&self) -> String {
        if self.broken_by.is_empty() {
            "–".to_string()
        } else if self.broken_by.len() > self.held_by.len() {
            if self.held_by.is_empty() {
                "every one".to_string()
            } else {
                format!("all but {}", self.held_by.join(", "))
            }
        } else {
            self.broken_by.join(", ")
        }
    }
}

impl ClaimSummary {
    /// Nominal, every one-at-a-time model, and [`ROBUST_LHS_FRACTION`] of the hypercube.
    pub fn robust(&self) -> bool {
        self.nominal
            && self.one_at_a_time.k == self.one_at_a_time.n
            && self.latin.value() >= ROBUST_LHS_FRACTION
    }
}

fn summarise_one(
    results: &[&ModelResult],
    claim: Claim,
    index: usize,
    familiarisation: Familiarisation,
) -> ClaimSummary {
    let of = |kind: &str| -> Vec<&&ModelResult> {
        results
            .iter()
            .filter(|r| r.model.design.kind() == kind)
            .collect()
    };
    let count = |rs: &[&&ModelResult]| rs.iter().filter(|r| r.claims[index].holds).count();
    let (oat, lhs) = (of("oat"), of("lhs"));
    let labels = |holds: bool| -> Vec<String> {
        oat.iter()
            .filter(|r| r.claims[index].holds == holds)
            .map(|r| r.model.design.label())
            .collect()
    };
    ClaimSummary {
        claim,
        familiarisation,
        nominal: of("nominal").iter().all(|r| r.claims[index].holds),
        one_at_a_time: Fraction::wilson(count(&oat), oat.len()),
        latin: Fraction::wilson(count(&lhs), lhs.len()),
        broken_by: labels(false),
        held_by: labels(true),
    }
}

/// Every claim under each familiarisation form, claim by claim.
pub fn summarise(outcome: &SensitivityOutcome) -> Vec<ClaimSummary> {
    let mut out = Vec::new();
    for (index, claim) in Claim::ALL.into_iter().enumerate() {
        for familiarisation in Familiarisation::ALL {
            let results: Vec<&ModelResult> = outcome
                .results
                .iter()
                .filter(|r| r.familiarisation == familiarisation)
                .collect();
            if !results.is_empty() {
                out.push(summarise_one(&results, claim, index, familiarisation));
            }
        }
    }
    out
}

fn percent(f: &Fraction) -> String {
    format!(
        "{}/{} ({:.0}%, [{:.0}, {:.0}]%)",
        f.k,
        f.n,
        100.0 * f.value(),
        100.0 * f.lo,
        100.0 * f.hi
    )
}

/// The robustness table alone (the README quotes it).
pub fn table(summary: &[ClaimSummary]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| Claim | Familiarisation | Nominal | One at a time | Latin hypercube | Fails under (one at a time) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for c in summary {
        let broken = c.exceptions();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            c.claim.text(),
            c.familiarisation.name(),
            if c.nominal { "holds" } else { "fails" },
            percent(&c.one_at_a_time),
            percent(&c.latin),
            broken
        );
    }
    s
}

/// The verdicts in words: which claims are robust and which hang on the model.
pub fn verdicts(summary: &[ClaimSummary]) -> String {
    let mut s = String::new();
    for claim in Claim::ALL {
        let rows: Vec<&ClaimSummary> = summary.iter().filter(|c| c.claim == claim).collect();
        if rows.is_empty() {
            continue;
        }
        if rows.iter().all(|c| c.robust()) {
            let _ = writeln!(s, "- **Robust**: {}.", claim.text());
        } else {
            let mut why: Vec<String> = rows
                .iter()
                .filter(|c| c.robust())
                .map(|c| format!("Robust with {} familiarisation", c.familiarisation.name()))
                .collect();
            for c in rows.iter().filter(|c| !c.robust()) {
                let mut parts = Vec::new();
                if !c.nominal {
                    parts.push("fails at the nominal model".to_string());
                }
                if !c.broken_by.is_empty() {
                    parts.push(format!(
                        "fails in {} of {} one-at-a-time models",
                        c.broken_by.len(),
                        c.one_at_a_time.n
                    ));
                }
                parts.push(format!(
                    "holds in {:.0}% of the hypercube",
                    100.0 * c.latin.value()
                ));
                why.push(format!(
                    "With {} familiarisation it {}",
                    c.familiarisation.name(),
                    parts.join("; ")
                ));
            }
            let _ = writeln!(
                s,
                "- **Hangs on the model**: {}. {}.",
                claim.text(),
                why.join(". ")
            );
        }
    }
    s
}

/// The section of `summary.md`.
pub fn markdown(outcome: &SensitivityOutcome, s: &mut String) {
    let summary = summarise(outcome);
    let o = &outcome.options;
    let _ = writeln!(s, "\n## Robustness to the operator model\n");
    let _ = writeln!(
        s,
        "The study re-run over perturbed operator models: each of the {} population keys ({}) scaled by {} and {} one at a time, and {} Latin-hypercube models with every key scaled in [{}, {}] together; each model with familiarisation on the neutral form and on the condition itself. A claim holds under a model when its 95% interval lies on the claimed side (within ±10% of freehand for \"changes little\"). Fractions carry Wilson 95% intervals. Robust means: holds at the nominal model, in every one-at-a-time model and in at least {:.0}% of the hypercube, under both forms.\n",
        Population::KEYS.len(),
        Population::KEYS.join(", "),
        1.0 - o.span,
        1.0 + o.span,
        o.lhs_samples,
        1.0 - o.span,
        1.0 + o.span,
        100.0 * ROBUST_LHS_FRACTION
    );
    s.push_str(&table(&summary));
    let _ = writeln!(s);
    s.push_str(&verdicts(&summary));
    let _ = writeln!(
        s,
        "\nEvery model's effects are in `sensitivity.csv` (relative to the reference condition's mean Err)."
    );
}

/// `sensitivity.csv`: design, familiarisation, the factor of every key, and per claim its
/// relative effect, interval and whether it held.
pub fn write_csv(path: &FsPath, outcome: &SensitivityOutcome) -> Result<(), ExperimentError> {
    let io = |e: std::io::Error| ExperimentError::Io {
        path: path.to_path_buf(),
        source: e,
    };
    let mut s = String::from("design,model,familiarisation");
    for key in Population::KEYS {
        let _ = write!(s, ",f_{key}");
    }
    for claim in Claim::ALL {
        let c = claim.column();
        let _ = write!(s, ",{c},{c}_lo,{c}_hi,{c}_holds");
    }
    s.push('\n');
    for r in &outcome.results {
        let label = match r.model.design {
            Design::Latin { index } => (index + 1).to_string(),
            _ => r.model.design.label(),
        };
        let _ = write!(
            s,
            "{},{},{}",
            r.model.design.kind(),
            label,
            r.familiarisation.name()
        );
        for f in r.model.factors {
            let _ = write!(s, ",{f}");
        }
        for c in &r.claims {
            let _ = write!(
                s,
                ",{},{},{},{}",
                c.effect.mean, c.effect.lo, c.effect.hi, c.holds
            );
        }
        s.push('\n');
    }
    std::fs::write(path, s).map_err(io)
}
