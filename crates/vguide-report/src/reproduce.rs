//! `vguide reproduce`: the paper's §V from Table I, read as method §6 says.

use std::path::{Path, PathBuf};

use serde::Serialize;
use vguide_core::fixture::{Coupling, Fixture, PassiveParams};
use vguide_sim::analytic::{LinearProxySystem, passive_steady_speed};
use vguide_sim::reference::{OneDof, active, passive};

use crate::error::{ReportError, io};
use crate::plot::{self, Panel, Series};

type Result<T> = std::result::Result<T, ReportError>;

const MASS: f64 = 0.06;
const K_PF: f64 = 5.0;
const STEP_N: f64 = 0.4;
/// Time shown in the step figures, s.
const STEP_WINDOW_S: f64 = 0.4;
/// Time simulated for the steady speeds, s (ten time constants of the slowest case).
const STEP_SETTLE_S: f64 = 1.5;

#[derive(Serialize)]
pub struct Parameters {
    pub mass_kg: f64,
    pub stiffness_n_per_m: f64,
    pub damping_ns_per_m: f64,
    pub admittance_m_per_ns: f64,
    pub k_pf_ns_per_m: f64,
    pub k_v: f64,
    pub k_sv_s_per_m: f64,
    pub step_n: f64,
    pub desired_speed_m_per_s: f64,
}

#[derive(Serialize)]
pub struct StepCase {
    pub name: String,
    pub fixture: &'static str,
    pub dt_s: f64,
    pub steady_speed_sim: f64,
    pub steady_speed_analytic: f64,
    pub peak_speed_sim: f64,
    pub peak_time_sim_s: f64,
    pub peak_speed_analytic: f64,
    pub peak_time_analytic_s: f64,
    /// What the analytic curve is.
    pub analytic_model: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub omega_n_rad_per_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zeta: Option<f64>,
    /// Largest |sim − analytic| over the window, m/s.
    pub max_abs_error: f64,
}

#[derive(Serialize)]
pub struct ZeroInputCase {
    pub fixture: &'static str,
    pub desired_speed_m_per_s: f64,
    pub release_time_s: f64,
    pub final_speed_sim: f64,
    pub final_speed_expected: f64,
    pub expected_model: &'static str,
}

#[derive(Serialize)]
pub struct Summary {
    pub parameters: Parameters,
    pub step_cases: Vec<StepCase>,
    pub zero_input: Vec<ZeroInputCase>,
}

/// The passive fixture with Table I's `k_v = k_sv = 1`.
const TABLE_I_PASSIVE: PassiveParams = PassiveParams {
    speed_guidance: true,
    k_v: 1.0,
    k_sv: 1.0,
    k_tau: 0.25,
    k_delta_min: 1e-3,
    k_delta_max: 1e3,
};

fn peak(points: &[(f64, f64)]) -> (f64, f64) {
    points.iter().fold(
        (0.0, 0.0),
        |best, &(t, v)| if v > best.1 { (t, v) } else { best },
    )
}

fn simulate(fixture: Fixture, dt: f64) -> Vec<(f64, f64)> {
    let mut case = OneDof::table_i(fixture);
    case.dt = dt;
    case.duration = STEP_SETTLE_S;
    case.hand_force = STEP_N;
    case.build()
        .run_to_vec()
        .iter()
        .map(|r| (r.t, r.vm.x))
        .collect()
}

/// The reference's step response to `force_n` over the figure's window.
fn analytic_curve(sys: &LinearProxySystem, force_n: f64) -> Vec<(f64, f64)> {
    let n = 4000;
    (0..=n)
        .map(|i| {
            let t = STEP_WINDOW_S * i as f64 / n as f64;
            (t, sys.step_velocity(force_n, 0.0, t))
        })
        .collect()
}

/// One simulated step response and the reference it is compared with.
struct StepSpec<'a> {
    fixture_name: &'static str,
    fixture: Fixture,
    dt: f64,
    reference: &'a LinearProxySystem,
    /// The step the reference is driven with: the hand force for a linear fixture; for a
    /// linearisation, the force that puts its steady speed at the fixed point, so the
    /// curve shows the linearised modes approaching it.
    reference_force_n: f64,
    steady_analytic: f64,
    analytic_model: &'static str,
    /// Report `ω_n` and `ζ` (meaningful for the linear active case only).
    with_modes: bool,
}

fn step_case(spec: &StepSpec) -> (StepCase, Vec<(f64, f64)>) {
    let (sys, dt) = (spec.reference, spec.dt);
    let sim = simulate(spec.fixture, dt);
    let analytic = analytic_curve(sys, spec.reference_force_n);
    let (t_sim, v_sim) = peak(&window(&sim));
    let (t_an, v_an) = peak(&analytic);
    let max_abs_error = sim
        .iter()
        .map(|&(t, v)| (v - sys.step_velocity(spec.reference_force_n, 0.0, t)).abs())
        .fold(0.0, f64::max);
    let case = StepCase {
        name: format!("{}_step_dt{}", spec.fixture_name, dt),
        fixture: spec.fixture_name,
        dt_s: dt,
        steady_speed_sim: sim.last().map_or(f64::NAN, |p| p.1),
        steady_speed_analytic: spec.steady_analytic,
        peak_speed_sim: v_sim,
        peak_time_sim_s: t_sim,
        peak_speed_analytic: v_an,
        peak_time_analytic_s: t_an,
        analytic_model: spec.analytic_model,
        omega_n_rad_per_s: spec.with_modes.then(|| sys.natural_frequency()),
        zeta: spec.with_modes.then(|| sys.damping_ratio()),
        max_abs_error,
    };
    (case, sim)
}

/// The step response of `spec(dt)` simulated at T = 0.1 ms and 1 ms: the cases and their
/// curves over the figure's window.
fn at_both_rates<'a>(spec: impl Fn(f64) -> StepSpec<'a>) -> (Vec<StepCase>, Vec<Series>) {
    let mut cases = Vec::new();
    let mut series = Vec::new();
    for (dt, color, label) in [
        (1e-4, plot::BLUE, "sim, T = 0.1 ms"),
        (1e-3, plot::ORANGE, "sim, T = 1 ms"),
    ] {
        let (case, sim) = step_case(&spec(dt));
        series.push(Series::solid(label, ms(&window(&sim)), color));
        cases.push(case);
    }
    (cases, series)
}

/// One panel of master speed for the 0.4 N step (Table I).
fn step_panel(path: &Path, figure: &str, series: Vec<Series>) -> Result<()> {
    plot::draw(
        path,
        &[Panel {
            title: format!("{figure}, master speed for a 0.4 N step (Table I)"),
            x_label: "time (ms)".into(),
            y_label: "speed (m/s)".into(),
            series,
            ..Panel::default()
        }],
    )
}

/// Fig. 2: the active fixture with speed guidance, v_d = 0, at two sample rates against
/// the continuous G(s).
fn fig2(dir: &Path, active_sys: &LinearProxySystem) -> Result<(Vec<StepCase>, PathBuf)> {
    let (cases, mut series) = at_both_rates(|dt| StepSpec {
        fixture_name: "active",
        fixture: active(true, K_PF, 0.0),
        dt,
        reference: active_sys,
        reference_force_n: STEP_N,
        steady_analytic: active_sys.steady_speed(STEP_N, 0.0),
        analytic_model: "continuous G(s) = (s + a)/(m s^2 + m a s + k_r)",
        with_modes: true,
    });
    series.push(Series::dashed(
        "analytic G(s)",
        ms(&analytic_curve(active_sys, STEP_N)),
        plot::GREY,
    ));
    let path = dir.join("fig2_active_step.png");
    step_panel(&path, "Fig. 2: active fixture", series)?;
    Ok((cases, path))
}

/// Fig. 3: the passive fixture; the analytic overlay is the linearisation at the fixed
/// point with the speed gain's slope included (scaled to reach the fixed point).
fn fig3(dir: &Path, coupling: &Coupling) -> Result<(Vec<StepCase>, PathBuf)> {
    let params = TABLE_I_PASSIVE;
    let fixture = Fixture::Passive(params);
    let v_ss = passive_steady_speed(coupling, &params, STEP_N, 0.0, 0.0);
    let passive_sys =
        LinearProxySystem::passive_linearised(MASS, 0.0, coupling, &params, (STEP_N, 0.0, v_ss));
    let force_to_fixed_point = v_ss / passive_sys.steady_speed(1.0, 0.0);
    let (cases, mut series) = at_both_rates(|dt| StepSpec {
        fixture_name: "passive",
        fixture,
        dt,
        reference: &passive_sys,
        reference_force_n: force_to_fixed_point,
        steady_analytic: v_ss,
        analytic_model: "steady speed: fixed point of v = k_s k_d(v) f_h / (1 + k_s k_d(v) b); curve: linearised there with dk_d/dv included",
        with_modes: false,
    });
    series.push(Series::dashed(
        format!(
            "linearised at fixed point, ∂k_δ/∂v included (ζ = {:.2})",
            passive_sys.damping_ratio()
        ),
        ms(&analytic_curve(&passive_sys, force_to_fixed_point)),
        plot::GREY,
    ));
    series.push(Series::dashed(
        format!("fixed-point steady speed {v_ss:.5} m/s"),
        vec![(0.0, v_ss), (STEP_WINDOW_S * 1e3, v_ss)],
        plot::RED,
    ));
    let path = dir.join("fig3_passive_step.png");
    step_panel(&path, "Fig. 3: passive fixture", series)?;
    Ok((cases, path))
}

/// Zero input: the hand lets go while v_d > 0; the active fixture drags the master at
/// `c v_d`, the passive one lets it come to rest.
fn zero_input(dir: &Path, active_sys: &LinearProxySystem) -> Result<(Vec<ZeroInputCase>, PathBuf)> {
    let (release, v_d, dt) = (0.5, 0.05, 1e-3);
    let mut cases = Vec::new();
    let mut curves = Vec::new();
    for (name, fixture, color) in [
        ("active", active(true, K_PF, 0.0), plot::ORANGE),
        ("passive", passive(true, 0.25), plot::BLUE),
    ] {
        let mut case = OneDof::table_i(fixture);
        case.dt = dt;
        case.duration = 1.5;
        case.desired_speed = v_d;
        case.release_at = Some(release);
        let sim: Vec<(f64, f64)> = case
            .build()
            .run_to_vec()
            .iter()
            .map(|r| (r.t, r.vm.x))
            .collect();
        let (expected, model) = if name == "active" {
            (active_sys.c * v_d, "dragged at c * v_d")
        } else {
            (0.0, "comes to rest")
        };
        cases.push(ZeroInputCase {
            fixture: name,
            desired_speed_m_per_s: v_d,
            release_time_s: release,
            final_speed_sim: sim.last().map_or(f64::NAN, |p| p.1),
            final_speed_expected: expected,
            expected_model: model,
        });
        curves.push(Series::solid(format!("{name} fixture"), ms(&sim), color));
    }
    let c_vd = active_sys.c * v_d;
    curves.push(Series::dashed(
        format!("v_d = {v_d} m/s"),
        vec![(0.0, v_d), (1500.0, v_d)],
        plot::GREY,
    ));
    curves.push(Series::dashed(
        format!("c * v_d = {c_vd:.4} m/s"),
        vec![(0.0, c_vd), (1500.0, c_vd)],
        plot::RED,
    ));
    let path = dir.join("zero_input.png");
    plot::draw(
        &path,
        &[Panel {
            title: format!(
                "Zero input: 0.4 N step released at {release} s, v_d = {v_d} m/s, T = 1 ms"
            ),
            x_label: "time (ms)".into(),
            y_label: "master speed (m/s)".into(),
            series: curves,
            ..Panel::default()
        }],
    )?;
    Ok((cases, path))
}

/// What `reproduce` made: the numbers and the files.
pub struct Reproduction {
    /// The numbers, as in summary.json.
    pub summary: Summary,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// Regenerates the paper's section V in `dir` (created if missing): Figs. 2 and 3, the
/// zero-input response, and summary.json.
pub fn reproduce(dir: &Path) -> Result<Reproduction> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let coupling = Coupling::TABLE_I;
    let active_sys = LinearProxySystem::active(MASS, 0.0, &coupling, K_PF);
    let (mut step_cases, fig2) = fig2(dir, &active_sys)?;
    let (passive_cases, fig3) = fig3(dir, &coupling)?;
    step_cases.extend(passive_cases);
    let (zero_input, fig_zero) = zero_input(dir, &active_sys)?;
    let summary = Summary {
        parameters: Parameters {
            mass_kg: MASS,
            stiffness_n_per_m: coupling.stiffness,
            damping_ns_per_m: coupling.damping,
            admittance_m_per_ns: coupling.admittance,
            k_pf_ns_per_m: K_PF,
            k_v: 1.0,
            k_sv_s_per_m: 1.0,
            step_n: STEP_N,
            desired_speed_m_per_s: 0.0,
        },
        step_cases,
        zero_input,
    };
    let path = dir.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).expect("plain numbers serialise") + "\n";
    std::fs::write(&path, text).map_err(io(&path))?;
    Ok(Reproduction {
        summary,
        written: vec![fig2, fig3, fig_zero, path],
    })
}

/// A value for printing with six decimals, without a "-0.000000".
fn tidy(v: f64) -> f64 {
    if v.abs() < 5e-7 { 0.0 } else { v }
}

/// The part of a step response shown in the figures.
fn window(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points
        .iter()
        .copied()
        .take_while(|p| p.0 <= STEP_WINDOW_S)
        .collect()
}

/// Time in ms for the figures' x axes.
fn ms(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points.iter().map(|&(t, v)| (t * 1e3, v)).collect()
}

impl Reproduction {
    /// The table `vguide reproduce` prints.
    pub fn lines(&self) -> Vec<String> {
        let (summary, written) = (&self.summary, &self.written);
        let mut out = Vec::new();
        out.push(format!(
            "{:<22} {:>8} {:>12} {:>12} {:>11} {:>11}",
            "case", "dt (ms)", "v_ss sim", "v_ss ref", "peak sim", "peak ref"
        ));
        for c in &summary.step_cases {
            out.push(format!(
                "{:<22} {:>8} {:>12.6} {:>12.6} {:>11.6} {:>11.6}",
                c.name,
                c.dt_s * 1e3,
                c.steady_speed_sim,
                c.steady_speed_analytic,
                c.peak_speed_sim,
                c.peak_speed_analytic
            ));
        }
        for z in &summary.zero_input {
            out.push(format!(
                "zero input, {:<8} final speed {:.6} m/s (expected {:.6}: {})",
                z.fixture,
                tidy(z.final_speed_sim),
                z.final_speed_expected,
                z.expected_model
            ));
        }
        for p in written {
            out.push(format!("wrote {}", p.display()));
        }
        out
    }
}
