//! 1-DOF checks against the closed-form results of method §6 and independent steady-state
//! balances derived by hand from method §3–§4 (docs/method.md).

mod common;

use common::*;
use vguide_core::prelude::*;
use vguide_sim::analytic::{LinearProxySystem, expm2};

/// Step response of `G(s) = (s + a)/(m s² + m a s + k_r)` to `f_h/s`, by partial fractions
/// over the (possibly complex) poles: an independent route from `expm2`.
fn g_step_by_residues(m: f64, k: f64, a: f64, f_h: f64, t: f64) -> f64 {
    // V(s) = f_h (s + a) / (s · m (s − p1)(s − p2)).
    let disc = a * a - 4.0 * k / m;
    let v_ss = f_h * a / k;
    if disc < 0.0 {
        let (re, im) = (-a / 2.0, (-disc).sqrt() / 2.0);
        // Residue at p = re + i·im: f_h (p + a) / (m p (p − p̄)).
        let p = nalgebra::Complex::new(re, im);
        let r = (p + a) * f_h / (p * nalgebra::Complex::new(0.0, 2.0 * im) * m);
        v_ss + 2.0 * (r * (p * t).exp()).re
    } else {
        let (p1, p2) = ((-a + disc.sqrt()) / 2.0, (-a - disc.sqrt()) / 2.0);
        let r1 = f_h * (p1 + a) / (m * p1 * (p1 - p2));
        let r2 = f_h * (p2 + a) / (m * p2 * (p2 - p1));
        v_ss + r1 * (p1 * t).exp() + r2 * (p2 * t).exp()
    }
}

#[test]
fn table_i_constants_match_spec() {
    let sys = LinearProxySystem::active(0.06, 0.0, &Coupling::TABLE_I, 5.0);
    assert!(rel(sys.a, 31.496) < 1e-4, "a = {}", sys.a);
    assert!(rel(sys.c, 0.78740) < 1e-4, "c = {}", sys.c);
    assert!(rel(sys.steady_speed(0.4, 0.0), 0.062992) < 1e-4);
    assert!(rel(sys.natural_frequency(), 57.735) < 1e-4);
    assert!(rel(sys.damping_ratio(), 0.27276) < 1e-4);
}

#[test]
fn expm2_agrees_with_partial_fractions() {
    let mut d = Draw(7);
    for _ in 0..50 {
        let (m, k, a) = (
            d.uniform(0.02, 1.0),
            d.uniform(20.0, 2000.0),
            d.uniform(1.0, 400.0),
        );
        let sys = LinearProxySystem {
            mass: m,
            master_damping: 0.0,
            stiffness: k,
            a,
            c: 0.0,
        };
        for &t in &[0.0, 0.003, 0.02, 0.1, 0.5] {
            let x = sys.step_velocity(0.4, 0.0, t);
            let y = g_step_by_residues(m, k, a, 0.4, t);
            assert!(
                (x - y).abs() < 1e-9 * (1.0 + y.abs()),
                "m={m} k={k} a={a} t={t}: {x} vs {y}"
            );
        }
    }
    // e^{A·0} = I.
    let i = expm2([[-3.0, 1.0], [-4.0, 0.5]], 0.0);
    assert!(
        (i[0][0] - 1.0).abs() < 1e-15 && i[0][1].abs() < 1e-15 && (i[1][1] - 1.0).abs() < 1e-15
    );
}

fn check_active_step(coupling: Coupling, mass: f64, k_pf: f64, f_h: f64) {
    let sys = LinearProxySystem::active(mass, 0.0, &coupling, k_pf);
    let settle = 8.0 / (sys.damping_ratio() * sys.natural_frequency()).min(sys.a);
    let mut case = OneDof::table_i(active(true, k_pf, 0.0));
    case.coupling = coupling;
    case.mass = mass;
    case.hand_force = f_h;
    case.duration = settle.clamp(0.2, 3.0);
    let speeds = case.speeds();
    let analytic: Vec<f64> = (0..speeds.len())
        .map(|k| g_step_by_residues(mass, coupling.stiffness, sys.a, f_h, k as f64 * case.dt))
        .collect();
    let peak = analytic.iter().cloned().fold(0.0, f64::max);
    let worst = speeds
        .iter()
        .zip(&analytic)
        .map(|(s, a)| (s - a).abs())
        .fold(0.0, f64::max);
    assert!(
        worst <= 0.02 * peak,
        "k_r={} b={} k_s={} m={mass} k_pf={k_pf}: worst error {worst:e} vs 2% of peak {peak:e}",
        coupling.stiffness,
        coupling.damping,
        coupling.admittance
    );
}

#[test]
fn active_step_matches_continuous_g_at_table_i() {
    check_active_step(Coupling::TABLE_I, 0.06, 5.0, 0.4);
}

#[test]
fn active_step_matches_continuous_g_on_random_parameters() {
    let mut d = Draw(2007);
    for _ in 0..8 {
        let coupling = Coupling {
            stiffness: d.uniform(50.0, 1000.0),
            damping: d.uniform(0.0, 1.0),
            admittance: d.uniform(0.3, 3.0),
            coupling_damping: 0.0,
        };
        check_active_step(
            coupling,
            d.uniform(0.03, 0.3),
            d.uniform(1.0, 10.0),
            d.uniform(0.1, 1.0),
        );
    }
}

/// Runs long enough to settle and returns the final master speed.
fn steady(case: &OneDof) -> f64 {
    *case.speeds().last().unwrap()
}

fn base(fixture: Fixture) -> OneDof {
    let mut c = OneDof::table_i(fixture);
    c.dt = 1e-3;
    c.duration = 6.0;
    c.master_damping = 0.2;
    c.desired_speed = 0.05;
    c
}

#[test]
fn steady_speed_of_none_is_hand_force_over_device_damping() {
    let case = base(Fixture::None);
    assert!(rel(steady(&case), 0.4 / 0.2) < 0.005);
}

#[test]
fn steady_speed_of_free_proxy() {
    let case = base(Fixture::Free);
    let k = &case.coupling;
    let alpha = k.admittance / (1.0 + k.admittance * k.damping);
    // v = α (f_h − b_m v).
    assert!(rel(steady(&case), alpha * 0.4 / (1.0 + alpha * 0.2)) < 0.005);
}

#[test]
fn steady_speed_of_impedance_with_and_without_speed_guidance() {
    let with = base(Fixture::Impedance(SpeedLoopParams {
        speed_guidance: true,
        k_pf: 5.0,
        f_push: 0.0,
    }));
    // k_pf (v_d − v) + f_h − b_m v = 0.
    assert!(rel(steady(&with), (5.0 * 0.05 + 0.4) / (5.0 + 0.2)) < 0.005);
    let without = base(Fixture::Impedance(SpeedLoopParams {
        speed_guidance: false,
        k_pf: 5.0,
        f_push: 0.3,
    }));
    assert!(rel(steady(&without), (0.3 + 0.4) / 0.2) < 0.005);
}

#[test]
fn steady_speed_of_active_with_and_without_speed_guidance() {
    for &b_m in &[0.0, 0.2] {
        let mut with = base(active(true, 5.0, 0.0));
        with.master_damping = b_m;
        let k = with.coupling;
        let den = 1.0 + k.admittance * (k.damping + 5.0);
        let (a, c) = (k.admittance * k.stiffness / den, k.admittance * 5.0 / den);
        let expected = (a * 0.4 / k.stiffness + c * 0.05) / (1.0 + a * b_m / k.stiffness);
        assert!(rel(steady(&with), expected) < 0.005, "b_m={b_m}");
    }
    let without = base(active(false, 5.0, 0.3));
    let k = without.coupling;
    let alpha = k.admittance / (1.0 + k.admittance * k.damping);
    // v = α (f_h − b_m v + f_push).
    assert!(rel(steady(&without), alpha * 0.7 / (1.0 + alpha * 0.2)) < 0.005);
}

/// Fixed point of `v = g(v) f / (1 + g(v) b)` with `f = f_h − b_m v`, by fixed-point
/// iteration with damping (independent of the library's bisection).
fn passive_fixed_point(k_s: f64, b: f64, b_m: f64, f_h: f64, k_gain: impl Fn(f64) -> f64) -> f64 {
    let mut v = 0.0;
    for _ in 0..20_000 {
        let g = k_s * k_gain(v);
        let next = g * (f_h - b_m * v) / (1.0 + g * b);
        v += 0.05 * (next - v);
    }
    v
}

#[test]
fn passive_steady_speed_table_i_matches_spec() {
    let mut case = OneDof::table_i(passive(true, 0.25));
    case.dt = 1e-3;
    case.duration = 4.0;
    let v = steady(&case);
    assert!(rel(v, 0.24563) < 0.005, "v_ss = {v}");
}

#[test]
fn passive_steady_speeds_forward_and_backward_with_and_without_guidance() {
    let k_tau = 0.3;
    for &guidance in &[true, false] {
        for &f_h in &[0.4, -0.4] {
            let mut case = base(passive(guidance, k_tau));
            case.hand_force = f_h;
            case.desired_speed = 0.1;
            let k = case.coupling;
            let direction_gain = if f_h < 0.0 { k_tau } else { 1.0 };
            let gain = |v: f64| direction_gain * if guidance { (0.1 - v).exp() } else { 1.0 };
            let expected =
                f_h.signum() * passive_fixed_point(k.admittance, k.damping, 0.2, f_h.abs(), gain);
            let got = steady(&case);
            assert!(
                rel(got, expected) < 0.005,
                "guidance={guidance} f_h={f_h}: {got} vs {expected}"
            );
        }
    }
}

#[test]
fn active_zero_input_drags_master_at_c_times_desired_speed() {
    let mut case = OneDof::table_i(active(true, 5.0, 0.0));
    case.hand_force = 0.0;
    case.desired_speed = 0.05;
    case.dt = 1e-3;
    case.duration = 2.0;
    let sys = LinearProxySystem::active(0.06, 0.0, &case.coupling, 5.0);
    let v = steady(&case);
    assert!(
        rel(v, sys.c * 0.05) < 0.005,
        "{v} vs c·v_d = {}",
        sys.c * 0.05
    );
    assert!(v < 0.05, "the drag is slower than v_d");
}

#[test]
fn passive_zero_input_comes_to_rest() {
    let mut case = OneDof::table_i(passive(true, 0.25));
    case.hand_force = 0.0;
    case.desired_speed = 0.05;
    case.initial_velocity = 0.1;
    case.dt = 1e-3;
    case.duration = 3.0;
    let records = case.build().run_to_vec();
    let last = records.last().unwrap();
    assert!(
        last.vm.norm() < 1e-5,
        "master still moving at {}",
        last.vm.norm()
    );
    assert!(
        last.vp.norm() < 1e-5,
        "proxy still moving at {}",
        last.vp.norm()
    );
}

/// A steep `k_sv` makes the raw last-tick speed feedback ring at the servo rate; the
/// low-pass on `v̂_p` removes the ringing and leaves the fixed point where it was.
#[test]
fn speed_filter_stops_steep_passive_gain_from_ringing_without_moving_its_fixed_point() {
    let params = PassiveParams {
        speed_guidance: true,
        k_v: 1.0,
        k_sv: 40.0,
        k_tau: 0.25,
        k_delta_min: 1e-3,
        k_delta_max: 1e3,
    };
    let mut case = OneDof::table_i(Fixture::Passive(params));
    case.dt = 1e-3;
    case.duration = 4.0;
    case.hand_force = 0.2;
    case.desired_speed = 0.05;
    let ripple_and_mean = |cutoff_hz: f64| {
        let mut scenario = case.build();
        scenario.controller.set_speed_filter(cutoff_hz).unwrap();
        let v: Vec<f64> = scenario
            .run_to_vec()
            .iter()
            .skip(3000)
            .map(|r| r.vm.x)
            .collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let ripple = v.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() / v.len() as f64;
        (ripple, mean)
    };
    let (raw_ripple, _) = ripple_and_mean(0.0);
    let (filtered_ripple, filtered_mean) = ripple_and_mean(20.0);
    assert!(
        raw_ripple > 1e-4,
        "the raw feedback should ring here (ripple {raw_ripple:e} m/s per tick)"
    );
    assert!(
        filtered_ripple < 0.01 * raw_ripple,
        "filtered ripple {filtered_ripple:e} vs raw {raw_ripple:e}"
    );
    let expected =
        vguide_sim::analytic::passive_steady_speed(&case.coupling, &params, 0.2, 0.05, 0.0);
    assert!(
        rel(filtered_mean, expected) < 0.005,
        "{filtered_mean} vs fixed point {expected}"
    );
}

#[test]
fn the_passive_fixture_linearised_with_its_gain_slope_is_slightly_underdamped() {
    // Table I: k_δ = e^{−v} (k_v = k_sv = 1, v_d = 0), k_s = 1, b = 0.35, k_r = 200,
    // m = 0.06, f_h = 0.4, no master damping. By hand: with g = e^{−v} at v_ss,
    // ∂v_p/∂f = G / (1 + f g / (1 + g b)²), G = g / (1 + g b), ζ = k_r ∂v_p/∂f / (2 ω_n).
    let params = match passive(true, 0.25) {
        Fixture::Passive(p) => p,
        _ => unreachable!(),
    };
    let coupling = Coupling::TABLE_I;
    let v_ss = vguide_sim::analytic::passive_steady_speed(&coupling, &params, 0.4, 0.0, 0.0);
    assert!((v_ss - 0.245635).abs() < 1e-6);
    let g = (-v_ss).exp();
    let big_g = g / (1.0 + g * 0.35);
    let slope_term = 0.4 * g / (1.0 + g * 0.35).powi(2);
    let omega = (200.0f64 / 0.06).sqrt();
    let zeta_by_hand = 200.0 * big_g / (1.0 + slope_term) / (2.0 * omega);
    let frozen_by_hand = 200.0 * big_g / (2.0 * omega);
    let sys =
        LinearProxySystem::passive_linearised(0.06, 0.0, &coupling, &params, (0.4, 0.0, v_ss));
    assert!(
        (sys.damping_ratio() - zeta_by_hand).abs() < 1e-6,
        "{}",
        sys.damping_ratio()
    );
    assert!((zeta_by_hand - 0.8917).abs() < 1e-3, "{zeta_by_hand}");
    assert!((frozen_by_hand - 1.0636).abs() < 1e-3, "{frozen_by_hand}");
    let frozen = LinearProxySystem::passive_frozen(0.06, 0.0, &coupling, g);
    assert!((frozen.damping_ratio() - frozen_by_hand).abs() < 1e-9);
}
