//! method §6's energy `E = ½ m |ẋ_m|² + ½ k_r |x_m − x_p|²` under the passive fixture with no
//! hand force: under `κ E₀` and decaying at ω_n T ≤ 0.05, `κ ≈ 1 + ω_n T` derived from the
//! sampled loop's map; at 1 kHz the sampled-data excess is measured and reported.

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use vguide_core::prelude::*;
use vguide_sim::Scenario;
use vguide_sim::device::{DeviceParams, SimDevice};
use vguide_sim::input::HandInput;

#[derive(Debug, Clone)]
struct Case {
    mass: f64,
    coupling: Coupling,
    params: PassiveParams,
    desired_speed: f64,
    velocity: Vector,
    stretch: Vector,
    dt: f64,
}

fn scenario(case: &Case, duration: f64) -> Scenario {
    let line = LineSegment::new(Point::new(-10.0, 0.0, 0.0), Point::new(10.0, 0.0, 0.0)).unwrap();
    let mut controller = vguide_testkit::ControllerBuilder::on(line.into())
        .speed(case.desired_speed)
        .end_ramp(0.0)
        .fixture(Fixture::Passive(case.params))
        .coupling(case.coupling)
        .max_force(1e9)
        .build();
    let start = Point::new(0.0, 0.001, 0.0);
    controller
        .place_proxy(start - case.stretch, Vector::zeros())
        .unwrap();
    Scenario {
        dt: case.dt,
        ticks: (duration / case.dt).round() as usize,
        substeps: 1,
        controller,
        device: SimDevice::new(
            DeviceParams {
                mass: case.mass,
                damping: 0.0,
                coulomb_friction: 0.0,
            },
            start,
            case.velocity,
        )
        .unwrap(),
        input: HandInput::None,
        warnings: Vec::new(),
        passivity: vguide_device::passivity::PassivityObserver::new(
            vguide_device::passivity::PassivityMode::Observe,
            0.0,
        ),
        force_limit_n: 1e9,
        slave: None,
        weight: vguide_core::path::Vector::zeros(),
        gravity: None,
    }
}

/// (start energy, peak energy, final energy).
fn energies(case: &Case, duration: f64) -> (f64, f64, f64) {
    let e0 = energy(case, &case.velocity, &case.stretch);
    let (mut peak, mut last) = (e0, e0);
    scenario(case, duration).run(|r| {
        last = energy(case, &r.vm, &(r.xm - r.xp));
        peak = peak.max(last);
    });
    (e0, peak, last)
}

/// `½ m |ẋ_m|² + ½ k_r |x_m − x_p|²`, J.
fn energy(case: &Case, vm: &Vector, stretch: &Vector) -> f64 {
    0.5 * case.mass * vm.norm_squared() + 0.5 * case.coupling.stiffness * stretch.norm_squared()
}

/// The smallest admittance the passive proxy can have: `k_s k_δ,min k_τ`, in series with `b`.
fn min_admittance(case: &Case) -> f64 {
    let p = &case.params;
    let g = case.coupling.admittance * p.k_delta_min.min(p.k_v) * p.k_tau;
    g / (1.0 + g * case.coupling.damping)
}

/// Holding the force over a tick injects energy at the relative rate `ω_n² T / 2` per unit
/// time (the map of a mass on a held spring has determinant `1 + ω_n² T² / 2` per tick); the
/// proxy's series admittance `g` removes it at `g k_r`. So the sampled loop loses energy
/// on average when `g > T / (2m)`. The property test asks for twice that margin.
fn dissipation_margin(case: &Case) -> f64 {
    min_admittance(case) * 2.0 * case.mass / case.dt
}

/// The admittances the proxy can take over the run, `[g_min, g_max]`, m/(N·s): each tick's
/// is a symmetric matrix `g∥ δδᵀ + g⊥ (I − δδᵀ)` with both gains in this range.
fn admittance_range(case: &Case) -> (f64, f64) {
    let p = &case.params;
    let (lo, hi) = if p.speed_guidance {
        (p.k_delta_min * p.k_tau, p.k_delta_max)
    } else {
        (p.k_v * p.k_tau, p.k_v)
    };
    let damped = |k: f64| {
        let g = case.coupling.admittance * k;
        g / (1.0 + g * case.coupling.damping)
    };
    (damped(lo), damped(hi))
}

/// A quadratic form that no tick of the sampled loop can increase, and what it bounds.
///
/// In the scaled state `q = √(k_r/2) (x_m − x_p)`, `p = √(m/2) ẋ_m` the energy is
/// `|q|² + |p|²`. A tick holds the force (`q ← (1 − h²/2) q + h p`, `p ← p − h q`,
/// `h = ω_n T`), then the proxy's semi-implicit step shrinks the stretch by
/// `(I + T k_r G)⁻¹`, whose eigenvalues `λ` lie in `[1/(1 + T k_r g_max), 1/(1 + T k_r g_min)]`.
/// `P = |q|² + 2c q·p + r |p|²` is non-increasing if `Hᵀ D(λ) P D(λ) H ⪯ P` for each such
/// `λ` (`D = diag(λ, 1)`; the 3-D case splits along the eigenvectors of `G`). For each
/// state that condition is convex in `λ`, so the interval's two ends settle it. Then the
/// energy never exceeds `κ E₀`, `κ` being the ratio of `P`'s eigenvalues: the held force's
/// phase distortion, from about `1 + ω_n T` (`c ≈ −h/2`, `r ≈ 1`, a narrow gain range) to
/// `1 + 2 ω_n T` (a proxy that can also be stiff, `λ → 0`, wants `c = −h r`). Returns
/// `(c, r, κ)` for the smallest `κ` on a grid, or `None` when no form on the grid works.
fn energy_form(case: &Case) -> Option<(f64, f64, f64)> {
    let h = (case.coupling.stiffness / case.mass).sqrt() * case.dt;
    let (g_min, g_max) = admittance_range(case);
    let shrink = |g: f64| 1.0 / (1.0 + case.dt * case.coupling.stiffness * g);
    let ends = [shrink(g_min), shrink(g_max)];
    let held = nalgebra::Matrix2::new(1.0 - h * h / 2.0, h, -h, 1.0);
    let mut best: Option<(f64, f64, f64)> = None;
    for i in -150..=150 {
        for j in -20..=20 {
            let (c, r) = (f64::from(i) * h / 100.0, 1.0 + f64::from(j) * h / 10.0);
            let form = nalgebra::Matrix2::new(1.0, c, c, r);
            let eig = form.symmetric_eigenvalues();
            let kappa = eig.max() / eig.min();
            if eig.min() <= 0.0 || best.is_some_and(|b| kappa >= b.2) {
                continue;
            }
            let holds = ends.iter().all(|&l| {
                let d = nalgebra::Matrix2::new(l, 0.0, 0.0, 1.0);
                let gain = held.transpose() * d * form * d * held - form;
                gain.symmetric_eigenvalues().max() <= 0.0
            });
            if holds {
                best = Some((c, r, kappa));
            }
        }
    }
    best
}

/// The form's value on a record: `|q|² + 2c q·p + r |p|²`.
fn form_value(case: &Case, (c, r): (f64, f64), vm: &Vector, stretch: &Vector) -> f64 {
    let q = stretch * (0.5 * case.coupling.stiffness).sqrt();
    let p = vm * (0.5 * case.mass).sqrt();
    q.norm_squared() + 2.0 * c * q.dot(&p) + r * p.norm_squared()
}

/// Over a run with `form`: (peak energy, no tick's form above the last's, the last form
/// below the first).
fn form_run(case: &Case, form: (f64, f64), duration: f64) -> (f64, bool, bool) {
    let (mut peak, mut first, mut last) = (0.0f64, None, f64::INFINITY);
    let mut monotone = true;
    scenario(case, duration).run(|r| {
        let stretch = r.xm - r.xp;
        peak = peak.max(energy(case, &r.vm, &stretch));
        let value = form_value(case, form, &r.vm, &stretch);
        // Rounding of positions near 1 mm (an ulp of 2e-19 m) is allowed 1e-12 of the start.
        let floor = *first.get_or_insert(value) * 1e-12;
        monotone &= value <= last * (1.0 + 1e-12) + floor;
        last = value;
    });
    (peak, monotone, first.is_some_and(|f| last < f))
}

/// Gains in the fixture's working range: `k_s ∈ [0.2, 3]`, `k_v ∈ [0.3, 3]`, `k_sv ∈ [0, 5]`,
/// `k_τ ∈ [0.1, 1]`, `k_δ ∈ [0.1, 10]`, `b ∈ [0, 1]`; masses 0.03–0.5 kg, `k_r` 50–2000 N/m;
/// master speeds up to 0.3 m/s per axis and stretches up to 2 mm.
fn case_strategy(omega_t: std::ops::Range<f64>) -> impl Strategy<Value = Case> {
    (
        (0.03f64..0.5, 50.0f64..2000.0, 0.2f64..3.0, 0.0f64..1.0),
        (
            any::<bool>(),
            0.3f64..3.0,
            0.0f64..5.0,
            0.1f64..=1.0,
            0.0f64..0.2,
        ),
        (
            prop::array::uniform3(-0.3f64..0.3),
            prop::array::uniform3(-0.002f64..0.002),
            omega_t,
        ),
    )
        .prop_map(
            |((mass, k_r, k_s, b), (sg, k_v, k_sv, k_tau, v_d), (v, stretch, wt))| Case {
                mass,
                coupling: Coupling {
                    stiffness: k_r,
                    damping: b,
                    admittance: k_s,
                    coupling_damping: 0.0,
                },
                params: PassiveParams {
                    speed_guidance: sg,
                    k_v,
                    k_sv,
                    k_tau,
                    k_delta_min: 0.1,
                    k_delta_max: 10.0,
                },
                desired_speed: v_d,
                velocity: Vector::from(v),
                stretch: Vector::from(stretch),
                dt: wt / (k_r / mass).sqrt(),
            },
        )
        .prop_filter("some energy to start with", |c| {
            c.velocity.norm() > 0.01 || c.stretch.norm() > 2e-4
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// With the dissipation margin a form `P` within `κ ≤ 1 + 2.5 ω_n T` of the energy exists
    /// ([`energy_form`]). The simulated loop never increases it from one tick to the next,
    /// it ends the second below its start, and the energy never passes `κ E₀`.
    #[test]
    fn passive_energy_stays_below_its_sampled_bound_and_decays(
        case in case_strategy(0.002..0.05).prop_filter("dissipation margin >= 2", |c| dissipation_margin(c) >= 2.0),
    ) {
        let e0 = energy(&case, &case.velocity, &case.stretch);
        let (c, r, kappa) = energy_form(&case)
            .ok_or_else(|| TestCaseError::fail(format!("no form for {case:?}")))?;
        let omega_t = (case.coupling.stiffness / case.mass).sqrt() * case.dt;
        // A weak proxy wants `c = −h/2` (the held map's own invariant), a stiff one
        // (`λ → 0`) `c = −h r`, so a wide gain range costs up to `(1 + h)/(1 − h)`.
        prop_assert!(kappa <= 1.0 + 2.5 * omega_t, "kappa {} at omega T {}", kappa, omega_t);
        let (peak, monotone, decayed) = form_run(&case, (c, r), 1.0);
        prop_assert!(monotone, "the form grew in a tick: {:?}", case);
        prop_assert!(decayed, "the form did not decay: {:?}", case);
        prop_assert!(
            peak <= kappa * e0,
            "peak {} is {:.3}% above start, bound {:.3}%: {:?}",
            peak, 100.0 * (peak / e0 - 1.0), 100.0 * (kappa - 1.0), case
        );
    }
}

/// The break-even admittance `T / (2m)` predicts which side of passivity the sampled loop
/// is on: well below it the held spring pumps energy in, well above it the proxy drains it.
#[test]
fn dissipation_margin_predicts_energy_growth_or_decay() {
    let (mass, k_r): (f64, f64) = (0.1, 1000.0);
    let dt = 0.05 / (k_r / mass).sqrt();
    let break_even = dt / (2.0 * mass);
    for (factor, grows) in [(0.2, true), (5.0, false)] {
        let case = Case {
            mass,
            coupling: Coupling {
                stiffness: k_r,
                damping: 0.0,
                admittance: break_even * factor,
                coupling_damping: 0.0,
            },
            params: PassiveParams {
                speed_guidance: false,
                k_v: 1.0,
                k_sv: 0.0,
                k_tau: 1.0,
                k_delta_min: 0.1,
                k_delta_max: 10.0,
            },
            desired_speed: 0.0,
            velocity: Vector::new(0.0, 0.1, 0.0),
            stretch: Vector::zeros(),
            dt,
        };
        let (e0, peak, last) = energies(&case, 2.0);
        eprintln!(
            "admittance {factor} x break-even: peak {:+.1}%, end {:+.1}%",
            100.0 * (peak / e0 - 1.0),
            100.0 * (last / e0 - 1.0)
        );
        assert_eq!(last > e0, grows, "factor {factor}: {e0} -> {last}");
    }
}

/// At 1 kHz a stiff spring on a light device breaks passivity transiently (method §5–§6 (docs/method.md)).
/// Over the same working ranges this measures the worst excess and prints it; it asserts
/// only what holds there: every draw ends below its start.
#[test]
fn passive_energy_excess_at_1khz_is_measured() {
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let config = Config {
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let strategy = case_strategy(0.01..0.02).prop_map(|mut c| {
        c.dt = 1e-3;
        c
    });
    let mut worst = (0.0, String::new());
    for _ in 0..2000 {
        let case = strategy.new_tree(&mut runner).unwrap().current();
        let (e0, peak, last) = energies(&case, 2.0);
        assert!(
            last < e0,
            "energy did not decay at 1 kHz: {e0} -> {last}: {case:?}"
        );
        let excess = peak / e0 - 1.0;
        if excess > worst.0 {
            worst = (
                excess,
                format!(
                    "m = {:.3} kg, k_r = {:.0} N/m, ω_n T = {:.3}, margin {:.2}",
                    case.mass,
                    case.coupling.stiffness,
                    (case.coupling.stiffness / case.mass).sqrt() * 1e-3,
                    dissipation_margin(&case)
                ),
            );
        }
    }
    eprintln!(
        "worst transient energy excess at 1 kHz over 2000 draws: {:.2}% ({})",
        100.0 * worst.0,
        worst.1
    );
}
