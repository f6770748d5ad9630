//! The paper's three tests (method §7): their tasks, conditions and target profiles.

use std::f64::consts::{PI, TAU};
use std::path::{Path as FsPath, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vguide_demo::import::{Demonstration, ImportOptions, Units, build_guide};
use vguide_sim::scenario::{
    FixtureKind, PathConfig, PathKind, ScenarioConfig, SimConfig, SpeedConfig, SpeedKind,
};

use crate::config::ExperimentConfig;
use crate::error::ExperimentError;

/// Which of the paper's tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExperimentKind {
    /// Test 1: a 1-D speed profile on a straight path, the target shown on screen.
    SpeedMatching,
    /// Test 2: a circle, haptics only, the profile drawn per trial from four functions.
    Circle,
    /// Test 3: reproduce a demonstration, haptics only.
    Trajectory,
}

impl ExperimentKind {
    /// Every experiment, in the paper's order.
    pub const ALL: [ExperimentKind; 3] = [
        ExperimentKind::SpeedMatching,
        ExperimentKind::Circle,
        ExperimentKind::Trajectory,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            ExperimentKind::SpeedMatching => "speed-matching",
            ExperimentKind::Circle => "circle",
            ExperimentKind::Trajectory => "trajectory",
        }
    }

    /// Parses a command-line name.
    pub fn parse(name: &str) -> Result<Self, ExperimentError> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| ExperimentError::Option {
                name: "experiment",
                value: name.to_string(),
                range: "one of speed-matching, circle, trajectory".into(),
            })
    }

    /// The conditions run, freehand first.
    pub fn conditions(self) -> &'static [Condition] {
        match self {
            ExperimentKind::Circle => &[Condition::FREEHAND, Condition::PASSIVE_SG],
            _ => &Condition::FIVE,
        }
    }

    /// True when the target speed is displayed (the operator learns toward it).
    pub fn displays_target(self) -> bool {
        self == ExperimentKind::SpeedMatching
    }
}

/// A fixture with speed guidance on or off, and with its gains faded trial by trial or
/// held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Condition {
    /// The fixture.
    pub fixture: FixtureKind,
    /// Speed guidance on.
    pub speed_guidance: bool,
    /// Guidance as needed: the gains fade while the trainee's Err stays under the
    /// threshold and come back when it rises (`[protocol] fading_*`).
    pub fading: bool,
}

impl Condition {
    /// No fixture.
    pub const FREEHAND: Condition = Condition {
        fixture: FixtureKind::None,
        speed_guidance: false,
        fading: false,
    };
    /// Passive fixture with speed guidance.
    pub const PASSIVE_SG: Condition = Condition {
        fixture: FixtureKind::Passive,
        speed_guidance: true,
        fading: false,
    };
    /// The passive fixture with speed guidance, faded as the trainee learns.
    pub const FADING: Condition = Condition {
        fixture: FixtureKind::Passive,
        speed_guidance: true,
        fading: true,
    };
    /// The five conditions of tests 1 and 3.
    pub const FIVE: [Condition; 5] = [
        Condition::FREEHAND,
        Condition {
            fixture: FixtureKind::Passive,
            speed_guidance: false,
            fading: false,
        },
        Condition::PASSIVE_SG,
        Condition {
            fixture: FixtureKind::Active,
            speed_guidance: false,
            fading: false,
        },
        Condition {
            fixture: FixtureKind::Active,
            speed_guidance: true,
            fading: false,
        },
    ];

    /// A short name for tables and files: `freehand`, `passive`, `passive+sg`, ...
    pub fn name(&self) -> &'static str {
        if self.fading {
            return "fading";
        }
        match (self.fixture, self.speed_guidance) {
            (FixtureKind::None, _) => "freehand",
            (FixtureKind::Passive, false) => "passive",
            (FixtureKind::Passive, true) => "passive+sg",
            (FixtureKind::Active, false) => "active",
            (FixtureKind::Active, true) => "active+sg",
            (FixtureKind::Free, _) => "free",
            (FixtureKind::Impedance, false) => "impedance",
            (FixtureKind::Impedance, true) => "impedance+sg",
        }
    }

    /// Every condition a name stands for, in [`name`](Self::name)'s spelling.
    pub fn all() -> Vec<Condition> {
        use FixtureKind::*;
        [None, Passive, Active, Free, Impedance]
            .into_iter()
            .flat_map(|fixture| {
                [false, true].map(|speed_guidance| Condition {
                    fixture,
                    speed_guidance,
                    fading: false,
                })
            })
            .filter(|c| !(matches!(c.fixture, None | Free) && c.speed_guidance))
            .chain([Condition::FADING])
            .collect()
    }

    /// The condition named `name` (`freehand`, `passive`, `passive+sg`, ...).
    pub fn parse(name: &str) -> Option<Condition> {
        Self::all().into_iter().find(|c| c.name() == name)
    }

    /// What familiarisation runs: the condition with its speed information removed.
    /// Passive with guidance: `k_δ = k_v`; active with guidance: the plain proxy (no push,
    /// no speed loop); a condition without guidance is its own neutral form.
    pub fn neutral(&self) -> Condition {
        if !self.speed_guidance {
            return Condition {
                fading: false,
                ..*self
            };
        }
        let fixture = match self.fixture {
            FixtureKind::Active | FixtureKind::Impedance => FixtureKind::Free,
            other => other,
        };
        Condition {
            fixture,
            speed_guidance: false,
            fading: false,
        }
    }

    /// Parses a comma-separated list (`freehand,passive+sg,fading`); freehand is put
    /// first (added if missing), since every comparison is against it.
    pub fn parse_list(list: &str) -> Result<Vec<Condition>, ExperimentError> {
        let mut out = vec![Condition::FREEHAND];
        for name in list.split(',').map(str::trim) {
            let c = Condition::parse(name).ok_or_else(|| ExperimentError::Option {
                name: "--conditions",
                value: name.to_string(),
                range: format!(
                    "a comma-separated list of {}",
                    Condition::all()
                        .iter()
                        .map(|c| c.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })?;
            if !out.contains(&c) {
                out.push(c);
            }
        }
        Ok(out)
    }
}

/// The path and target profile of one trial, as scenario tables.
#[derive(Debug, Clone)]
pub struct Target {
    /// `[path]`.
    pub path: PathConfig,
    /// `[speed]` (ignored for guides).
    pub speed: SpeedConfig,
    /// A label for results (the circle's profile function).
    pub label: String,
}

/// Straight path of test 1, m.
pub const LINE_LENGTH_M: f64 = 0.15;
/// Circle radius of test 2, m.
pub const CIRCLE_RADIUS_M: f64 = 0.05;

/// Test 1's target: `v(x) = 0.05 − 0.025 cos(3πx/L)` m/s over a 0.15 m line.
pub fn speed_matching_target() -> Target {
    Target {
        path: PathConfig {
            kind: PathKind::Line,
            start: [0.0; 3],
            end: [LINE_LENGTH_M, 0.0, 0.0],
            ..PathConfig::default()
        },
        speed: SpeedConfig {
            kind: SpeedKind::Sinusoid,
            mean: 0.05,
            amplitude: 0.025,
            cycles: 1.5,
            phase: PI,
            ..SpeedConfig::default()
        },
        label: "0.05-0.025cos(3pi x/L)".into(),
    }
}

/// Test 2's four profile functions of the angle θ: two constants and two sinusoids.
pub fn circle_targets() -> [Target; 4] {
    let circle = PathConfig {
        kind: PathKind::Circle,
        center: [0.0; 3],
        radius: CIRCLE_RADIUS_M,
        normal: [0.0, 0.0, 1.0],
        ..PathConfig::default()
    };
    let constant = |v: f64| SpeedConfig {
        kind: SpeedKind::Constant,
        value: v,
        ..SpeedConfig::default()
    };
    let sinusoid = |v0: f64, v1: f64| SpeedConfig {
        kind: SpeedKind::Sinusoid,
        mean: v0,
        amplitude: v1,
        cycles: 1.0,
        phase: 0.0,
        ..SpeedConfig::default()
    };
    [
        Target {
            path: circle.clone(),
            speed: constant(0.04),
            label: "0.04".into(),
        },
        Target {
            path: circle.clone(),
            speed: constant(0.07),
            label: "0.07".into(),
        },
        Target {
            path: circle.clone(),
            speed: sinusoid(0.055, 0.02),
            label: "0.055+0.02cos".into(),
        },
        Target {
            path: circle,
            speed: sinusoid(0.055, -0.02),
            label: "0.055-0.02cos".into(),
        },
    ]
}

/// The mean speed over the circle profiles (a fresh operator's guess is relative to it).
pub const CIRCLE_MEAN_SPEED: f64 = 0.055;

/// Test 3's target: a guide file.
pub fn trajectory_target(guide: &FsPath) -> Target {
    Target {
        path: PathConfig {
            kind: PathKind::Guide,
            file: Some(guide.to_path_buf()),
            ..PathConfig::default()
        },
        speed: SpeedConfig::default(),
        label: guide
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
    }
}

/// Synthesises test 3's demonstration and writes it as a guide to `out`: a slalom (two
/// periods of a 30 mm sine over 0.2 m) traced at 100 Hz with the speed of the two-thirds
/// power law, `v ∝ (κ² + κ₀²)^(-1/6)` (Lacquaniti et al., 1983), mean moving speed about
/// 0.06 m/s, easing in and out over 15 mm, with 0.1 mm of position noise.
pub fn synthesise_demonstration(seed: u64, out: &FsPath) -> Result<PathBuf, ExperimentError> {
    let (amplitude, wavelength, width) = (0.03, 0.1, 0.2);
    let k = TAU / wavelength;
    let n = 20_000;
    // Dense arclength table of the curve y = A sin(kx).
    let mut xs = Vec::with_capacity(n + 1);
    let mut s = Vec::with_capacity(n + 1);
    let mut length = 0.0;
    for i in 0..=n {
        let x = width * i as f64 / n as f64;
        if i > 0 {
            let xp: f64 = xs[i - 1];
            let (y0, y1) = (amplitude * (k * xp).sin(), amplitude * (k * x).sin());
            length += ((x - xp).powi(2) + (y1 - y0).powi(2)).sqrt();
        }
        xs.push(x);
        s.push(length);
    }
    let kappa0 = 10.0;
    let speed_at = |x: f64, s_here: f64| {
        let d1 = amplitude * k * (k * x).cos();
        let d2 = -amplitude * k * k * (k * x).sin();
        let kappa = d2.abs() / (1.0 + d1 * d1).powf(1.5);
        let ease = |d: f64| 0.15 + 0.85 * 0.5 * (1.0 - (PI * (d / 0.015).min(1.0)).cos());
        (kappa * kappa + kappa0 * kappa0).powf(-1.0 / 6.0) * ease(s_here) * ease(length - s_here)
    };
    // Scale so the mean moving speed (length / duration) is 0.06 m/s.
    let mut raw_time = 0.0;
    for i in 1..=n {
        let v = 0.5 * (speed_at(xs[i], s[i]) + speed_at(xs[i - 1], s[i - 1]));
        raw_time += (s[i] - s[i - 1]) / v;
    }
    let scale = 0.06 * raw_time / length;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_de70);
    let (mut t_acc, mut next, mut i) = (0.0, 0.0, 0usize);
    let mut t = Vec::new();
    let mut p = Vec::new();
    let noise = 1e-4;
    while i < n {
        let v = scale * 0.5 * (speed_at(xs[i], s[i]) + speed_at(xs[i + 1], s[i + 1]));
        let dt = (s[i + 1] - s[i]) / v;
        while next <= t_acc + dt {
            let u = (next - t_acc) / dt;
            let x = xs[i] + u * (xs[i + 1] - xs[i]);
            t.push(next);
            p.push([
                x + noise * rng.random_range(-1.0..1.0),
                amplitude * (k * x).sin() + noise * rng.random_range(-1.0..1.0),
                0.0,
            ]);
            next += 0.01;
        }
        t_acc += dt;
        i += 1;
    }
    let demonstration = Demonstration {
        t,
        p,
        rows_read: 0,
        duplicates_dropped: 0,
        source: PathBuf::from("synthesised slalom"),
        units: Units::Metres,
    };
    let guide = build_guide(&demonstration, &ImportOptions::default()).map_err(|source| {
        ExperimentError::Demo {
            context: "synthesised demonstration".into(),
            source,
        }
    })?;
    std::fs::create_dir_all(out.parent().unwrap_or(FsPath::new("."))).map_err(|source| {
        ExperimentError::Io {
            path: out.to_path_buf(),
            source,
        }
    })?;
    guide.save(out).map_err(|source| ExperimentError::Demo {
        context: format!("writing {}", out.display()),
        source,
    })?;
    Ok(out.to_path_buf())
}

/// The scenario tables for `condition` on `target` (the hand force comes from the
/// operator, so `[input]` stays at its default and is not used).
pub fn scenario_config(
    config: &ExperimentConfig,
    condition: &Condition,
    target: &Target,
    base_dir: &FsPath,
) -> ScenarioConfig {
    let mut fixture = config.fixture.clone();
    fixture.kind = condition.fixture;
    fixture.speed_guidance = condition.speed_guidance;
    ScenarioConfig {
        sim: SimConfig {
            dt: config.sim.dt,
            duration: config.sim.dt,
            substeps: config.sim.substeps,
        },
        device: config.device.clone(),
        coupling: config.coupling.clone(),
        path: target.path.clone(),
        speed: target.speed.clone(),
        fixture,
        tracking: config.tracking.clone(),
        base_dir: base_dir.to_path_buf(),
        ..ScenarioConfig::default()
    }
}
